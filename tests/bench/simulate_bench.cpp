// The core benchmark scenario: the paper's plant under PD at 1 kHz, 6 Hz 10 mm sine,
// 10 s. Reports the real-time factor of each integrator and the fast path's deviation from CVODE,
// then the same run as `hydtune simulate` does it in-process (read, simulate, write) and the
// CSV writing alone.
#include <benchmark/benchmark.h>

#include <stdlib.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "core/controller.h"
#include "io/experiment.h"
#include "io/plant_config.h"
#include "core/simulate.h"

namespace hydtune {
namespace {

constexpr double kDuration = 10.0;

const PlantParams<double>& Paper() {
  static const PlantParams<double> p =
      LoadPlantFile(HYDTUNE_SOURCE_DIR "/models/paper_rig.json").params;
  return p;
}

RunSettings Scenario(const std::string& type, int substeps, bool warm_start = false) {
  const auto& p = Paper();
  RunSettings s;
  s.duration = kDuration;
  s.sample_rate = 1000.0;
  s.integrator.type = type;
  s.integrator.substeps = substeps;
  s.integrator.warm_start = warm_start;
  s.supply = MakeConstant(p.supply_pressure);
  const double x0 = p.retracted_length + 0.15;
  std::vector<std::unique_ptr<Signal>> terms;
  terms.push_back(MakeSine(0.01, 6.0, 0.0, 0.0));
  terms.push_back(MakeConstant(x0));
  s.reference = MakeSum(std::move(terms));
  s.initial = Equilibrium(p, x0, p.supply_pressure);
  return s;
}

const PdGains kGains{0.44034, 0.00177828};  // fig2's grid-search optimum (scripts/pd_grid.sh)

// A fresh folder for the benchmark's files, removed at exit.
const std::string& TempDir() {
  static const std::string dir = [] {
    std::string templ = std::filesystem::temp_directory_path().string() + "/simulate_bench_XXXXXX";
    if (mkdtemp(templ.data()) == nullptr) std::abort();
    std::atexit([] { std::filesystem::remove_all(TempDir()); });
    return templ;
  }();
  return dir;
}

const RunTrace& CvodeReference() {
  static const RunTrace tr = [] {
    auto pd = MakePd(kGains);
    RunSettings s = Scenario("cvode", 1);
    s.integrator.rtol = 1e-10;
    return SimulateRun(Paper(), *pd, s);
  }();
  return tr;
}

double MaxDeviation(const RunTrace& a, const RunTrace& b) {
  const std::size_t c = a.Column("x");
  double m = 0.0;
  for (std::size_t i = 0; i < a.rows(); ++i) m = std::max(m, std::abs(a.at(i, c) - b.at(i, c)));
  return m;
}

double Rms(const RunTrace& tr) {
  const std::size_t cx = tr.Column("x"), cr = tr.Column("ref");
  double s = 0.0;
  std::size_t n = 0;
  for (std::size_t i = tr.rows() / 2; i < tr.rows(); ++i, ++n)
    s += std::pow(tr.at(i, cx) - tr.at(i, cr), 2);
  return std::sqrt(s / n);
}

void BM_PdSine10s(benchmark::State& state, std::string type, int substeps, bool warm = false) {
  auto pd = MakePd(kGains);
  const RunSettings s = Scenario(type, substeps, warm);
  RunTrace tr;
  for (auto _ : state) {
    tr = SimulateRun(Paper(), *pd, s);
    benchmark::DoNotOptimize(tr.data.data());
  }
  state.counters["realtime_x"] = benchmark::Counter(
      kDuration * state.iterations(), benchmark::Counter::kIsRate);
  state.counters["dev_vs_cvode_m"] = MaxDeviation(tr, CvodeReference());
  state.counters["rms_error_m"] = Rms(tr);
}

BENCHMARK_CAPTURE(BM_PdSine10s, cvode, std::string("cvode"), 1)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PdSine10s, cvode_warm, std::string("cvode"), 1, true)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PdSine10s, arkode, std::string("arkode"), 1)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PdSine10s, rk4_10, std::string("rk"), 10)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PdSine10s, rk4_4, std::string("rk"), 4)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PdSine10s, rk4_2, std::string("rk"), 2)->Unit(benchmark::kMillisecond);

// The four-way example plant under PD (kp 0.25, experiments/examples/four_way_pd.json)
// at 1 kHz, a 2 Hz 20 mm sine, 10 s: the six-state plant's real-time factor per integrator and
// its max |x - x_ref| against a tight CVODE run (rtol 1e-10), as the paper plant's above. The
// fast path: the fewest RK4 substeps that keep that deviation <= 1e-6 m.
const PlantParams<double>& FourWayExample() {
  static const PlantParams<double> p =
      LoadPlantFile(HYDTUNE_SOURCE_DIR "/models/four_way_example.json").params;
  return p;
}

RunSettings FourWayScenario(const std::string& type, int substeps) {
  const auto& p = FourWayExample();
  RunSettings s;
  s.duration = kDuration;
  s.sample_rate = 1000.0;
  s.integrator.type = type;
  s.integrator.substeps = substeps;
  s.supply = MakeConstant(p.supply_pressure);
  const double x0 = p.retracted_length + 0.15;
  std::vector<std::unique_ptr<Signal>> terms;
  terms.push_back(MakeSine(0.02, 2.0, 0.0, 0.0));
  terms.push_back(MakeConstant(x0));
  s.reference = MakeSum(std::move(terms));
  s.initial_four_way = FourWayEquilibrium(p, x0, p.supply_pressure);
  return s;
}

PdGains FourWayPdGains() {
  PdGains g;
  g.kp = 0.25;
  return g;
}

const RunTrace& FourWayCvodeReference() {
  static const RunTrace tr = [] {
    auto pd = MakePd(FourWayPdGains());
    RunSettings s = FourWayScenario("cvode", 1);
    s.integrator.rtol = 1e-10;
    return SimulateRun(FourWayExample(), *pd, s);
  }();
  return tr;
}

void BM_FourWayPdSine10s(benchmark::State& state, std::string type, int substeps) {
  const auto& p = FourWayExample();
  auto pd = MakePd(FourWayPdGains());
  const RunSettings s = FourWayScenario(type, substeps);
  RunTrace tr;
  for (auto _ : state) {
    tr = SimulateRun(p, *pd, s);
    benchmark::DoNotOptimize(tr.data.data());
  }
  state.counters["realtime_x"] = benchmark::Counter(
      kDuration * state.iterations(), benchmark::Counter::kIsRate);
  state.counters["dev_vs_cvode_m"] = MaxDeviation(tr, FourWayCvodeReference());
  state.counters["rms_error_m"] = Rms(tr);
}
BENCHMARK_CAPTURE(BM_FourWayPdSine10s, cvode, std::string("cvode"), 1)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_FourWayPdSine10s, rk4_10, std::string("rk"), 10)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_FourWayPdSine10s, rk4_4, std::string("rk"), 4)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_FourWayPdSine10s, rk4_2, std::string("rk"), 2)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_FourWayPdSine10s, rk4_1, std::string("rk"), 1)
    ->Unit(benchmark::kMillisecond);

// The rest of `hydtune simulate tests/bench/pd_10s.json --out DIR --no-plots` in one process,
// without the process start (scripts/bench-simulate.sh times the whole process): read the
// experiment, simulate, write the run CSV and metrics.json.
void BM_SimulateExperimentPd10s(benchmark::State& state) {
  const std::string dir = TempDir();
  for (auto _ : state) {
    const ExperimentConfig e = LoadExperiment(HYDTUNE_SOURCE_DIR "/tests/bench/pd_10s.json");
    const ExperimentOutcome o = SimulateExperiment(e, dir, {false});
    benchmark::DoNotOptimize(o.written.data());
  }
  state.counters["realtime_x"] =
      benchmark::Counter(kDuration * state.iterations(), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_SimulateExperimentPd10s)->Unit(benchmark::kMillisecond);

// The run CSV of the 10 s RK4 trace (10001 rows, 10 columns), streamed to a file.
void BM_WriteTraceCsv(benchmark::State& state) {
  auto pd = MakePd(kGains);
  const RunTrace tr = SimulateRun(Paper(), *pd, Scenario("rk", 4));
  const std::string path = TempDir() + "/pd.csv";
  for (auto _ : state) WriteTraceCsv(path, tr);
  state.counters["ns_per_number"] = benchmark::Counter(
      static_cast<double>(tr.data.size()) * state.iterations(),
      benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.SetBytesProcessed(static_cast<std::int64_t>(TraceCsv(tr).size()) * state.iterations());
}
BENCHMARK(BM_WriteTraceCsv)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace hydtune

BENCHMARK_MAIN();
