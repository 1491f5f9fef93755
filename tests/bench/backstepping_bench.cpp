// Backstepping issue's scenario: analytic-derivative backstepping, 6 Hz sine, 1 kHz, 10 s.
// The paper judged the exact derivatives "not suitable for real-time implementation"; this
// measures one control step (nested forward-mode AD, three levels deep) and the closed loop.
// BM_ObserverControlStep: the output-feedback step (observer Update, law, Predict) on the
// measurements of a closed-loop run; the counting operator new (this binary only) turns a step
// that allocates into an error instead of a timing. Median: --benchmark_repetitions=10.
#include <benchmark/benchmark.h>

#include <atomic>
#include <cstdlib>
#include <limits>
#include <new>

#include "core/backstepping.h"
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

}  // namespace
}  // namespace hydtune

BENCHMARK_MAIN();
