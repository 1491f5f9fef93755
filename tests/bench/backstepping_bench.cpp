// Backstepping issue's scenario: analytic-derivative backstepping, 6 Hz sine, 1 kHz, 10 s.
// The paper judged the exact derivatives "not suitable for real-time implementation"; this
// measures one control step (nested forward-mode AD, three levels deep) and the closed loop.
#include <benchmark/benchmark.h>

#include "core/backstepping.h"
#include "io/plant_config.h"
#include "core/simulate.h"

namespace hydtune {
namespace {

const PlantParams<double>& Paper() {
  static const PlantParams<double> p =
      LoadPlantFile(HYDTUNE_SOURCE_DIR "/models/paper_rig.json").params;
  return p;
}

void BM_AnalyticControlStep(benchmark::State& state) {
  BacksteppingConfig c;
  c.model = Paper();
  c.flow = state.range(0) ? FlowVariant::kExact : FlowVariant::kPaper;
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
BENCHMARK(BM_AnalyticControlStep)->Arg(1)->Arg(0)->ArgName("exact_flow");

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
