// optimize's cost per candidate: the stability check (RK4/4 map) plus N scenarios of 2 s at
// 1 kHz (RK4/4), backstepping with exact derivatives. items_per_second = candidate evaluations per second.
// Issue target: >= 2000 candidates x 3 scenarios x 2 s in < 60 s on 2 cores (>= 33 evals/s).
#include <benchmark/benchmark.h>

#include <string>

#include "io/json_reader.h"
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
  WriteFileAtomic(path, std::string(R"({"schema": "hydtune.tune/1", "name": "bench",
    "plant": ")") + HYDTUNE_SOURCE_DIR + R"(/models/paper_rig.json",
    "defaults": { "duration": "2 s", "integrator": { "type": "rk", "substeps": 4 } },
    "controller": { "type": "backstepping", "k1": 4e5, "k2": 1e4, "k3": 100, "k4": 200, "k5": 200,
                    "gamma4": 3e10, "gamma5": 3e7, "free": { "k3": [1, 1e4] } },
    "scenarios": [)" + list + "]}");
  return LoadTune(path);
}

// Arg 0: scenarios, arg 1: threads.
void BM_EvaluateCandidate(benchmark::State& state) {
  const TuneConfig c = Config(static_cast<int>(state.range(0)));
  double sum = 0.0;
  for (auto _ : state) {
    const Evaluation e = EvaluateCandidate(c, c.controller, {100.0}, static_cast<int>(state.range(1)));
    if (!e.feasible) state.SkipWithError("candidate unexpectedly infeasible");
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
