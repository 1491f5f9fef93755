// optimize's cost per candidate: the stability check (RK4/4 map) plus N scenarios of 2 s at
// 1 kHz (RK4/4), backstepping with exact derivatives. The candidate must pass the check, or
// nothing is simulated: the paper's gains with k3 = 100, used until 17 Dec 2026, no longer do
// (spectral radius 1.10 along the 6 Hz sine). items_per_second = candidate evaluations per second.
// Target: >= 2000 candidates x 3 scenarios x 2 s in < 60 s on 2 cores (>= 33 evals/s).
#include <benchmark/benchmark.h>

#include <string>
#include <vector>

#include "io/json_reader.h"
#include "tune/evaluation.h"
#include "tune/optimize.h"

namespace hydtune::tune {
namespace {

TuneConfig Config(int scenarios) {
  const char* refs[] = {
      R"({ "name": "sine_6hz", "reference": { "type": "sine", "amplitude": "10 mm", "frequency": "6 Hz", "offset": "0.15 m" } })",
      R"({ "name": "sine_2hz", "reference": { "type": "sine", "amplitude": "10 mm", "frequency": "2 Hz", "offset": "0.15 m" } })",
      R"({ "name": "hold", "initial": { "extension": "0.151 m" }, "reference": { "type": "constant", "value": "0.15 m" } })"};
  std::string list;
  for (int i = 0; i < scenarios; ++i) {
    if (i) list += ',';
    list += refs[i];
  }
  const std::string path = "/tmp/hydtune_tune_bench_" + std::to_string(scenarios) + ".json";
  // The candidate is the spec's start: the gains of the worked example's deployable backstepping
  // (experiments/tuned/tune_backstepping.controller.json), here on true states, at that tune's
  // stroke points. Tuned on the observer, these gains have on true states a gain margin of 1.67
  // at rest and a delay margin of 0.41 ms along the 6 Hz sine, so the floors here are 1.5 and
  // 0.25 ms, not the defaults 2 and 1 ms: the check's work is the same at any floor, and only a
  // candidate that passes it is simulated.
  WriteFileAtomic(path, std::string(R"({"schema": "hydtune.tune/1", "name": "bench",
    "plant": ")") + HYDTUNE_SOURCE_DIR + R"(/models/paper_rig.json",
    "defaults": { "duration": "2 s", "integrator": { "type": "rk", "substeps": 4 } },
    "controller": { "type": "backstepping", "k1": 1448490.9805653845, "k2": 16978.73605493751,
                    "k3": 454.97547203567655, "k4": 64.02544412455795, "k5": 285.63354029955957,
                    "gamma4": 149085384088.27637, "gamma5": 1063593.0128875042,
                    "free": { "k3": [1, 1e4] } },
    "stability": { "extensions": ["0.15 m", "0.2 m", "0.25 m", "0.292 m"],
                   "min_gain_margin": 1.5, "min_delay_margin": "0.25 ms" },
    "scenarios": [)" + list + "]}");
  return LoadTune(path);
}

// Arg 0: scenarios, arg 1: threads.
void BM_EvaluateCandidate(benchmark::State& state) {
  const TuneConfig c = Config(static_cast<int>(state.range(0)));
  const std::vector<double> gains = StartGains(c.controller);
  double sum = 0.0;
  for (auto _ : state) {
    const Evaluation e =
        EvaluateCandidate(c, c.controller, gains, static_cast<int>(state.range(1)));
    if (!e.feasible) {
      const std::string why = "candidate unexpectedly infeasible: " +
                              DescribeViolation(e, c.controller.stability, c.sample_rate);
      state.SkipWithError(why.c_str());
      break;
    }
    sum += e.cost;
  }
  benchmark::DoNotOptimize(sum);
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_EvaluateCandidate)
    ->ArgNames({"scenarios", "threads"})
    ->Args({1, 1})->Args({2, 1})->Args({3, 1})->Args({3, 2})
    ->Unit(benchmark::kMillisecond)->UseRealTime()->MeasureProcessCPUTime();

}  // namespace
}  // namespace hydtune::tune

BENCHMARK_MAIN();
