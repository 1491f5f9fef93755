// TraceCsvStream: a run's CSVs written while it runs are TraceCsv's bytes; a run that throws
// leaves neither its files nor temporaries; a failed write names the path.
#include "io/trace_stream.h"

#include <gtest/gtest.h>
#include <sys/stat.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>

#include "core/controller.h"
#include "core/errors.h"
#include "core/sensors.h"
#include "core/signals.h"
#include "core/simulate.h"
#include "io/experiment.h"
#include "io/plant_config.h"
#include "test_util.h"
#include "test_paths.h"

namespace hydtune {
namespace {

using testing::NanAfter;

class TraceStreamTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string templ = ::testing::TempDir() + "hydtune_stream_XXXXXX";
    ASSERT_NE(mkdtemp(templ.data()), nullptr);
    dir_ = templ;
    p_ = LoadPlantFile(hydtune::test::Source("/models/paper_rig.json")).params;
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  // A PD on a 6 Hz sine, long enough for many blocks of RowObserver::kRowsPerReady rows and an
  // incomplete last one; with a noisy x, so that the measured CSV is written too.
  RunSettings Sine(double duration) const {
    RunSettings s;
    s.duration = duration;
    s.sample_rate = 1000.0;
    s.integrator.type = "rk";
    s.integrator.substeps = 4;
    s.sensors.x.noise = 1e-6;  // measured rows (the PD still reads the true velocity)
    const double x0 = p_.retracted_length + 0.15;
    std::vector<std::unique_ptr<Signal>> terms;
    terms.push_back(MakeSine(0.01, 6.0, 0.0, 0.0));
    terms.push_back(MakeConstant(x0));
    s.reference = MakeSum(std::move(terms));
    s.initial = Equilibrium(p_, x0, p_.supply_pressure);
    return s;
  }
  static std::string ReadAll(const std::string& path) {
    std::ifstream f(path, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
  }
  int Entries() const {
    int n = 0;
    for ([[maybe_unused]] const auto& e : std::filesystem::directory_iterator(dir_)) ++n;
    return n;
  }
  std::string dir_;
  PlantParams<double> p_;
};

TEST_F(TraceStreamTest, WritesTheBytesOfTheTextWriters) {
  const RunSettings s = Sine(2.345);  // 2345 rows: 9 whole blocks and a part
  auto pd = MakePd({0.3, 0.0005});
  const RunTrace plain = SimulateRun(p_, *pd, s);
  const std::string plain_csv = TraceCsv(plain), plain_measured = MeasuredCsv(plain);
  ASSERT_FALSE(plain.measured.empty());
  for (const bool threaded : {true, false}) {
    SCOPED_TRACE(threaded ? "threaded" : "after the run");
    std::filesystem::remove(dir_ + "/run.csv");
    std::filesystem::remove(dir_ + "/run_measured.csv");
    TraceCsvStream stream(dir_ + "/run.csv", dir_ + "/run_measured.csv", threaded);
    const RunTrace tr = SimulateRun(p_, *pd, s, &stream);
    stream.Finish(tr);
    const std::vector<std::string> written = stream.Commit();
    EXPECT_EQ(written, (std::vector<std::string>{dir_ + "/run.csv", dir_ + "/run_measured.csv"}));
    EXPECT_EQ(tr.data, plain.data);  // watching the rows does not change the run
    const std::string text = ReadAll(dir_ + "/run.csv");
    EXPECT_GT(text.size(), 256u * 1024);  // more than one buffer
    EXPECT_EQ(text, plain_csv);
    EXPECT_EQ(ReadAll(dir_ + "/run_measured.csv"), plain_measured);
    EXPECT_EQ(Entries(), 2);  // no temporaries
  }
}

TEST_F(TraceStreamTest, WithoutSensorsThereIsNoMeasuredFile) {
  RunSettings s = Sine(0.3);
  s.sensors = SensorsConfig{};
  auto pd = MakePd({0.3, 0.0005});
  TraceCsvStream stream(dir_ + "/run.csv", dir_ + "/run_measured.csv");
  const RunTrace tr = SimulateRun(p_, *pd, s, &stream);
  stream.Finish(tr);
  EXPECT_EQ(stream.Commit(), std::vector<std::string>{dir_ + "/run.csv"});
  EXPECT_EQ(Entries(), 1);
}

TEST_F(TraceStreamTest, ARunThatThrowsLeavesNoFiles) {
  // Blocks were handed to the thread before the failure at 1.5 s; the old file stays as it was.
  std::ofstream(dir_ + "/run.csv") << "old\n";
  NanAfter c(1.5);
  {
    TraceCsvStream stream(dir_ + "/run.csv", dir_ + "/run_measured.csv");
    EXPECT_THROW(SimulateRun(p_, c, Sine(3.0), &stream), NumericalError);
  }
  EXPECT_EQ(ReadAll(dir_ + "/run.csv"), "old\n");
  EXPECT_EQ(Entries(), 1);
}

// What the stream relies on: a run that throws calls Abandon while the rows it handed over are
// still alive (read here: after a free, ASan would report it), and a run that returns does not.
// Without it the writer thread could still be formatting rows the unwinding run had freed.
class Recorder final : public RowObserver {
 public:
  void Begin(const std::vector<std::string>& columns, const std::vector<std::string>&,
             const double* data, const double*) override {
    columns_ = columns.size();
    data_ = data;
  }
  void Ready(std::size_t rows) override { ready = rows; }
  void Abandon() noexcept override {
    abandoned = true;
    for (std::size_t i = 0; i < ready * columns_; ++i) sum += data_[i];
  }
  std::size_t ready = 0;
  bool abandoned = false;
  double sum = 0.0;

 private:
  std::size_t columns_ = 0;
  const double* data_ = nullptr;
};

TEST_F(TraceStreamTest, ARunThatThrowsAbandonsItsObserverBeforeFreeingTheRows) {
  NanAfter c(1.5);
  Recorder thrown;
  EXPECT_THROW(SimulateRun(p_, c, Sine(3.0), &thrown), NumericalError);
  EXPECT_TRUE(thrown.abandoned);
  EXPECT_EQ(thrown.ready, 1280u);  // the last whole block before t = 1.5 s
  EXPECT_TRUE(std::isfinite(thrown.sum));
  auto pd = MakePd({0.3, 0.0005});
  Recorder returned;
  const RunTrace tr = SimulateRun(p_, *pd, Sine(0.3), &returned);
  EXPECT_FALSE(returned.abandoned);
  EXPECT_EQ(returned.ready, tr.rows());
}

TEST_F(TraceStreamTest, AFailedWriteNamesThePathAndLeavesNoTemporary) {
  // The rename onto a non-empty directory fails after the text was written.
  const std::string target = dir_ + "/run.csv";
  ASSERT_EQ(mkdir(target.c_str(), 0777), 0);
  ASSERT_EQ(mkdir((target + "/x").c_str(), 0777), 0);
  auto pd = MakePd({0.3, 0.0005});
  TraceCsvStream stream(target, dir_ + "/run_measured.csv");
  const RunTrace tr = SimulateRun(p_, *pd, Sine(0.6), &stream);
  stream.Finish(tr);
  try {
    stream.Commit();
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(target + ": cannot write (rename failed: "),
              std::string::npos)
        << e.what();
  }
  for (const auto& e : std::filesystem::directory_iterator(dir_))
    EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos) << e.path();
}

TEST_F(TraceStreamTest, CommitComesAfterFinish) {
  TraceCsvStream stream(dir_ + "/run.csv", dir_ + "/run_measured.csv");
  EXPECT_THROW(stream.Commit(), std::logic_error);
  auto pd = MakePd({0.3, 0.0005});
  const RunTrace tr = SimulateRun(p_, *pd, Sine(0.1), &stream);
  const RunTrace other = SimulateRun(p_, *pd, Sine(0.1));
  EXPECT_THROW(stream.Finish(other), std::logic_error);  // not the trace the rows came from
  stream.Finish(tr);
  EXPECT_EQ(stream.Commit().size(), 2u);
  EXPECT_THROW(stream.Commit(), std::logic_error);  // once
}

}  // namespace
}  // namespace hydtune
