#include "io/trace_stream.h"

#include <stdexcept>
#include <utility>

namespace hydtune {

TraceCsvStream::TraceCsvStream(std::string csv, std::string measured_csv, bool threaded)
    : csv_path_(std::move(csv)), measured_path_(std::move(measured_csv)), threaded_(threaded) {}

TraceCsvStream::~TraceCsvStream() { Stop(); }

void TraceCsvStream::Stop() {
  if (!thread_.joinable()) return;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    abandon_ = true;
  }
  cv_.notify_one();
  thread_.join();
}

void TraceCsvStream::Begin(const std::vector<std::string>& columns,
                           const std::vector<std::string>& measured_columns, const double* data,
                           const double* measured) {
  if (begun_) throw std::logic_error("TraceCsvStream: a second run");
  begun_ = true;
  csv_.emplace(csv_path_, columns);
  if (measured) measured_.emplace(measured_path_, measured_columns);
  data_ = data;
  measured_data_ = measured;
  columns_ = columns.size();
  measured_columns_ = measured_columns.size();
  if (threaded_ && std::thread::hardware_concurrency() > 1)
    thread_ = std::thread([this] { Work(); });
}

void TraceCsvStream::Ready(std::size_t rows) {
  if (!thread_.joinable()) return;
  bool failed;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    ready_ = rows;
    failed = failed_;
  }
  // A write failed: the run stops with its error (and its Abandon joins the finished thread).
  if (failed) std::rethrow_exception(error_);
  cv_.notify_one();
}

void TraceCsvStream::Abandon() noexcept { Stop(); }

void TraceCsvStream::Finish(const RunTrace& trace) {
  if (!begun_) throw std::logic_error("TraceCsvStream::Finish: no run began");
  if (trace.data.data() != data_ || (measured_data_ && trace.measured.data() != measured_data_))
    throw std::logic_error("TraceCsvStream::Finish: not the trace of this run");
  {
    std::lock_guard<std::mutex> lock(mutex_);
    ready_ = trace.rows();
    finished_ = true;
  }
  cv_.notify_one();
}

void TraceCsvStream::Write(std::size_t from, std::size_t to) {
  for (std::size_t i = from; i < to; ++i) {
    csv_->Row(data_ + i * columns_, columns_);
    if (measured_) measured_->Row(measured_data_ + i * measured_columns_, measured_columns_);
  }
  written_ = to;
}

std::vector<std::string> TraceCsvStream::PutInPlace() {
  if (!csv_) throw std::logic_error("TraceCsvStream: committed already");
  std::vector<std::string> paths = {csv_path_};
  try {
    csv_->Commit();
    if (measured_) {
      measured_->Commit();
      paths.push_back(measured_path_);
    }
  } catch (...) {
    Discard();
    throw;
  }
  csv_.reset();
  measured_.reset();
  return paths;
}

void TraceCsvStream::Discard() {
  csv_.reset();  // a writer destroyed before its Commit removes its temporary file
  measured_.reset();
}

void TraceCsvStream::Work() {
  try {
    for (;;) {
      std::size_t to;
      bool last;
      {
        std::unique_lock<std::mutex> lock(mutex_);
        cv_.wait(lock, [&] { return abandon_ || ready_ > written_ || finished_; });
        if (abandon_) return;
        to = ready_;
        last = finished_;
      }
      Write(written_, to);
      if (last) {
        paths_ = PutInPlace();
        return;
      }
    }
  } catch (...) {
    error_ = std::current_exception();
    Discard();
    std::lock_guard<std::mutex> lock(mutex_);
    failed_ = true;
  }
}

std::vector<std::string> TraceCsvStream::Commit() {
  std::size_t rows;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!finished_) throw std::logic_error("TraceCsvStream::Commit before Finish");
    rows = ready_;
  }
  if (!thread_.joinable()) {  // one core, or committed already (nothing left; PutInPlace refuses)
    Write(written_, rows);
    return PutInPlace();
  }
  thread_.join();
  if (error_) std::rethrow_exception(error_);
  return paths_;
}

}  // namespace hydtune
