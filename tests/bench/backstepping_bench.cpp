// The backstepping benchmark's scenario: analytic-derivative backstepping, 6 Hz sine, 1 kHz, 10 s.
// The paper judged the exact derivatives "not suitable for real-time implementation"; this
// measures one control step (nested forward-mode AD, three levels deep) and the closed loop.
// BM_ObserverControlStep: the output-feedback step (observer Update, law, Predict) on the
// measurements of a closed-loop run; BM_FourWay*: the same three on the four-way example
// plant (models/four_way_example.json) with the force law (core/four_way_law.h) and its default
// gains, the observer the two-pressure one (FourWayObserver), a 2 Hz 20 mm sine; the counting operator new (this binary only) turns a step
// that allocates into an error instead of a timing. Median: --benchmark_repetitions=10.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <new>

#include "core/backstepping.h"
#include "core/four_way_law.h"
#include "io/plant_config.h"
#include "core/simulate.h"

namespace {
std::atomic<long> g_allocations{0};
}  // namespace

#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
void* operator new(std::size_t n) {
  ++g_allocations;
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace hydtune {
namespace {

const PlantParams<double>& Paper() {
  static const PlantParams<double> p =
      LoadPlantFile(HYDTUNE_SOURCE_DIR "/models/paper_rig.json").params;
  return p;
}

// flow 1: the exact flow with smoothed edges (the default; Newton for x4d), 2: the same
// unsmoothed (piecewise inverse), 0: the paper's approximation.
void BM_AnalyticControlStep(benchmark::State& state) {
  BacksteppingConfig c;
  c.model = Paper();
  c.flow = state.range(0) ? FlowVariant::kExact : FlowVariant::kPaper;
  if (state.range(0) == 2) c.flow_smoothing = -1.0;
  auto ctl = MakeBackstepping(c);
  const auto& p = Paper();
  const State<double> s = Equilibrium(p, p.retracted_length + 0.15, p.supply_pressure);
  auto ref = MakeSine(0.01, 6.0, 0.0, s[kX]);
  Measurement m{s[kX], 0.01, s[kPc], p.supply_pressure, s[kXv], 0.0};
  double t = 0.0, u = 0.0;
  for (auto _ : state) {
    t += 1e-3;
    m.v = 0.01 * std::sin(t);  // vary the input so nothing is hoisted
    u += ctl->Step(t, m, ref->Eval(t), 1e-3);
  }
  benchmark::DoNotOptimize(u);
}
BENCHMARK(BM_AnalyticControlStep)->Arg(1)->Arg(2)->Arg(0)->ArgName("flow");

// range(0): computation_delay (0 or 1).
void BM_ObserverControlStep(benchmark::State& state) {
  const auto& p = Paper();
  BacksteppingConfig c;
  c.model = p;
  c.observer = ObserverConfig{};
  const int delay = static_cast<int>(state.range(0));
  // The measurements of a closed-loop 6 Hz sine under rig noise, without velocity sensors.
  RunSettings s;
  s.duration = 2.0;
  s.sample_rate = 1000.0;
  s.supply = MakeConstant(p.supply_pressure);
  s.initial = Equilibrium(p, p.retracted_length + 0.15, p.supply_pressure);
  s.reference = MakeSine(0.01, 6.0, 0.0, s.initial[kX]);
  s.sensors.x.noise = 1e-6;
  s.sensors.pc.noise = 1e4;
  s.sensors.xv.noise = 1e-7;
  s.sensors.v.source = s.sensors.xv_dot.source = "none";
  auto ctl = MakeBackstepping(c, delay);
  const RunTrace tr = SimulateRun(p, *ctl, s);
  const std::size_t rows = tr.measured.size() / kMeasuredColumns.size();  // t,x,xv,pc,ps,u
  std::vector<Measurement> ms(rows);
  std::vector<SignalSample> refs(rows);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (std::size_t i = 0; i < rows; ++i) {
    const double* r = &tr.measured[i * kMeasuredColumns.size()];
    ms[i] = {r[1], nan, r[3], r[4], r[2], nan};
    refs[i] = s.reference->Eval(r[0]);
  }
  ctl->Reset();
  {  // the counter sees allocations (so a zero below means something)
    const long a0 = g_allocations.load();
    auto* probe = new double(1.0);
    benchmark::DoNotOptimize(probe);
    delete probe;
    if (g_allocations.load() == a0) state.SkipWithError("the allocation counter is not active");
  }
  const long before = g_allocations.load();
  std::size_t i = 0;
  double u = 0.0;
  for (auto _ : state) {
    u += ctl->Step(i * 1e-3, ms[i], refs[i], 1e-3);
    if (++i == rows) i = 0;  // the observer sees one jump per 2 s of replay
  }
  benchmark::DoNotOptimize(u);
  const long allocations = g_allocations.load() - before;
  if (allocations != 0) state.SkipWithError("the observer-based Step allocated");
  state.counters["allocations"] = static_cast<double>(allocations);
}
BENCHMARK(BM_ObserverControlStep)->Arg(0)->Arg(1)->ArgName("computation_delay");

void BM_BacksteppingSine10s(benchmark::State& state, std::string type, int substeps) {
  const auto& p = Paper();
  BacksteppingConfig c;
  c.model = p;
  auto ctl = MakeBackstepping(c);
  RunSettings s;
  s.duration = 10.0;
  s.sample_rate = 1000.0;
  s.integrator.type = type;
  s.integrator.substeps = substeps;
  s.supply = MakeConstant(p.supply_pressure);
  s.initial = Equilibrium(p, p.retracted_length + 0.15, p.supply_pressure);
  s.reference = MakeSine(0.01, 6.0, 0.0, s.initial[kX]);
  for (auto _ : state) {
    RunTrace tr = SimulateRun(p, *ctl, s);
    benchmark::DoNotOptimize(tr.data.data());
  }
  state.counters["realtime_x"] =
      benchmark::Counter(10.0 * state.iterations(), benchmark::Counter::kIsRate);
}
BENCHMARK_CAPTURE(BM_BacksteppingSine10s, rk4_10, std::string("rk"), 10)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_BacksteppingSine10s, rk4_4, std::string("rk"), 4)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_BacksteppingSine10s, cvode, std::string("cvode"), 1)
    ->Unit(benchmark::kMillisecond);

const PlantParams<double>& FourWayExample() {
  static const PlantParams<double> p =
      LoadPlantFile(HYDTUNE_SOURCE_DIR "/models/four_way_example.json").params;
  return p;
}

BacksteppingConfig FourWayConfig() {
  BacksteppingConfig c;
  c.model = FourWayExample();
  c.gains = FourWayDefaultGains();  // what the experiment reader gives a four-way plant
  return c;
}

// One step of the four-way force law with true states (analytic derivatives, smoothed edges).
void BM_FourWayAnalyticControlStep(benchmark::State& state) {
  const auto& p = FourWayExample();
  auto ctl = MakeBackstepping(FourWayConfig());
  const FourWayState<double> s =
      FourWayEquilibrium(p, p.retracted_length + 0.15, p.supply_pressure);
  auto ref = MakeSine(0.02, 2.0, 0.0, s[kFwX]);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  Measurement m{s[kFwX], 0.0, nan, p.supply_pressure, s[kFwXv], 0.0, s[kPa], s[kPb]};
  {  // a four-way law, not the three-way one: it logs force_desired
    bool force_law = false;
    for (const auto& n : ctl->LogColumns()) force_law = force_law || n == "force_desired";
    if (!force_law) state.SkipWithError("MakeBackstepping did not build the four-way law");
  }
  double t = 0.0, u = 0.0;
  for (auto _ : state) {
    t += 1e-3;
    m.v = 0.01 * std::sin(t);  // vary the input so nothing is hoisted
    u += ctl->Step(t, m, ref->Eval(t), 1e-3);
  }
  benchmark::DoNotOptimize(u);
  if (!std::isfinite(u)) state.SkipWithError("the four-way law returned a non-finite command");
}
BENCHMARK(BM_FourWayAnalyticControlStep);

// The four-way law on the two-pressure observer (Update, law, Predict) on replayed rig
// measurements (x 1 um, each chamber 10 kPa, x_v 0.1 um, no velocity channels: bs_2hz_rig of
// experiments/examples/four_way_backstepping.json); allocations are an error, as above.
void BM_FourWayObserverControlStep(benchmark::State& state) {
  const auto& p = FourWayExample();
  BacksteppingConfig c = FourWayConfig();
  c.observer = ObserverConfig{};
  RunSettings s;
  s.duration = 2.0;
  s.sample_rate = 1000.0;
  s.supply = MakeConstant(p.supply_pressure);
  s.initial_four_way = FourWayEquilibrium(p, p.retracted_length + 0.15, p.supply_pressure);
  s.reference = MakeSine(0.02, 2.0, 0.0, s.initial_four_way[kFwX]);
  s.sensors.x.noise = 1e-6;
  s.sensors.pc.noise = 1e4;
  s.sensors.xv.noise = 1e-7;
  s.sensors.v.source = s.sensors.xv_dot.source = "none";
  s.seed = 7;
  auto ctl = MakeBackstepping(c);
  const RunTrace tr = SimulateRun(p, *ctl, s);
  if (tr.measured_columns != kFourWayMeasuredColumns) {
    state.SkipWithError("not a four-way run");
    return;
  }
  const std::size_t w = kFourWayMeasuredColumns.size();  // t,x,xv,pa,pb,ps,u
  const std::size_t rows = tr.measured.size() / w;
  std::vector<Measurement> ms(rows);
  std::vector<SignalSample> refs(rows);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (std::size_t i = 0; i < rows; ++i) {
    const double* r = &tr.measured[i * w];
    ms[i] = {r[1], nan, nan, r[5], r[2], nan, r[3], r[4]};
    refs[i] = s.reference->Eval(r[0]);
  }
  ctl->Reset();
  {
    const long a0 = g_allocations.load();
    auto* probe = new double(1.0);
    benchmark::DoNotOptimize(probe);
    delete probe;
    if (g_allocations.load() == a0) state.SkipWithError("the allocation counter is not active");
  }
  const long before = g_allocations.load();
  std::size_t i = 0;
  double u = 0.0;
  for (auto _ : state) {
    u += ctl->Step(i * 1e-3, ms[i], refs[i], 1e-3);
    if (++i == rows) i = 0;
  }
  benchmark::DoNotOptimize(u);
  const long allocations = g_allocations.load() - before;
  if (allocations != 0) state.SkipWithError("the observer-based four-way Step allocated");
  if (!std::isfinite(u)) state.SkipWithError("the four-way law returned a non-finite command");
  state.counters["allocations"] = static_cast<double>(allocations);
}
BENCHMARK(BM_FourWayObserverControlStep);

// The closed loop: four-way plant, force law with true states, 1 kHz, 2 Hz 20 mm sine, 10 s.
double FourWayRms(const RunTrace& tr) {
  const std::size_t cx = tr.Column("x"), cr = tr.Column("ref");
  double sum = 0.0;
  std::size_t n = 0;
  for (std::size_t i = tr.rows() / 2; i < tr.rows(); ++i, ++n)
    sum += std::pow(tr.at(i, cx) - tr.at(i, cr), 2);
  return std::sqrt(sum / n);
}

RunSettings FourWaySine10s(const std::string& type, int substeps) {
  const auto& p = FourWayExample();
  RunSettings s;
  s.duration = 10.0;
  s.sample_rate = 1000.0;
  s.integrator.type = type;
  s.integrator.substeps = substeps;
  s.supply = MakeConstant(p.supply_pressure);
  s.initial_four_way = FourWayEquilibrium(p, p.retracted_length + 0.15, p.supply_pressure);
  s.reference = MakeSine(0.02, 2.0, 0.0, s.initial_four_way[kFwX]);
  return s;
}

const RunTrace& FourWayBacksteppingCvode() {
  static const RunTrace tr = [] {
    auto ctl = MakeBackstepping(FourWayConfig());
    RunSettings s = FourWaySine10s("cvode", 1);
    s.integrator.rtol = 1e-10;
    return SimulateRun(FourWayExample(), *ctl, s);
  }();
  return tr;
}

void BM_FourWayBacksteppingSine10s(benchmark::State& state, std::string type, int substeps) {
  const auto& p = FourWayExample();
  auto ctl = MakeBackstepping(FourWayConfig());
  const RunSettings s = FourWaySine10s(type, substeps);
  RunTrace tr;
  for (auto _ : state) {
    tr = SimulateRun(p, *ctl, s);
    benchmark::DoNotOptimize(tr.data.data());
  }
  state.counters["realtime_x"] =
      benchmark::Counter(10.0 * state.iterations(), benchmark::Counter::kIsRate);
  state.counters["rms_error_m"] = FourWayRms(tr);
  const RunTrace& ref = FourWayBacksteppingCvode();
  const std::size_t c = tr.Column("x");
  double dev = 0.0;
  for (std::size_t i = 0; i < tr.rows(); ++i)
    dev = std::max(dev, std::abs(tr.at(i, c) - ref.at(i, c)));
  state.counters["dev_vs_cvode_m"] = dev;
}
BENCHMARK_CAPTURE(BM_FourWayBacksteppingSine10s, rk4_10, std::string("rk"), 10)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_FourWayBacksteppingSine10s, rk4_4, std::string("rk"), 4)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_FourWayBacksteppingSine10s, cvode, std::string("cvode"), 1)
    ->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace hydtune

BENCHMARK_MAIN();
