// A run's CSV files written while the run goes on: SimulateRun hands each block of rows to a
// second thread, which formats and writes it through CsvFileWriter and, once the run has
// returned, puts the files in place. On two cores the text and the file system's work then cost
// almost no wall time (they were a third of a 10 s `simulate`; docs/benchmarks.md). The bytes are
// TraceCsv's and MeasuredCsv's (io/experiment.h). With one core, Commit writes everything after
// the run.
#pragma once

#include <condition_variable>
#include <cstddef>
#include <exception>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "core/simulate.h"
#include "io/log.h"

namespace hydtune {

class TraceCsvStream final : public RowObserver {
 public:
  // csv: the run CSV; measured_csv: the measured CSV, written only when the run has sensors.
  // threaded false, or a single core: everything is written by Commit.
  TraceCsvStream(std::string csv, std::string measured_csv, bool threaded = true);
  // Without Commit (the run threw): stops the thread and removes the temporary files.
  ~TraceCsvStream() override;
  TraceCsvStream(const TraceCsvStream&) = delete;
  TraceCsvStream& operator=(const TraceCsvStream&) = delete;

  void Begin(const std::vector<std::string>& columns,
             const std::vector<std::string>& measured_columns, const double* data,
             const double* measured) override;
  void Ready(std::size_t rows) override;
  // The run is throwing: the thread stops (joined) before the rows it reads are freed.
  void Abandon() noexcept override;

  // Right after SimulateRun has returned `trace` (it must stay alive and unchanged until
  // Commit): the thread writes the last rows and renames the files into place, while the caller
  // goes on. A run that threw never gets here, so its files never appear.
  void Finish(const RunTrace& trace);
  // Waits for the files (writing them here with one core) and returns the paths written.
  // InputError "<path>: cannot write (...)" on failure.
  std::vector<std::string> Commit();

 private:
  void Work();
  void Write(std::size_t from, std::size_t to);
  std::vector<std::string> PutInPlace();
  void Discard();
  void Stop();

  std::string csv_path_, measured_path_;
  bool threaded_;
  bool begun_ = false;
  std::optional<CsvFileWriter> csv_, measured_;  // until put in place or discarded
  const double* data_ = nullptr;
  const double* measured_data_ = nullptr;
  std::size_t columns_ = 0, measured_columns_ = 0;
  std::size_t written_ = 0;         // rows written; the thread's while it runs
  std::vector<std::string> paths_;  // the files put in place

  std::mutex mutex_;
  std::condition_variable cv_;
  std::size_t ready_ = 0;  // guarded by mutex_
  bool finished_ = false;  // guarded by mutex_: Finish came, ready_ is every row
  bool abandon_ = false;   // guarded by mutex_
  bool failed_ = false;    // guarded by mutex_; error_ is set before it
  std::exception_ptr error_;
  std::thread thread_;
};

}  // namespace hydtune
