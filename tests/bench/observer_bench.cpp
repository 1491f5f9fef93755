// One observer sample (Update + Predict, with the exact Jacobian by duals) on the paper's plant
// at 1 kHz; the budget is 2 us per step at the default substeps. The counting operator new
// (this binary only) makes a step that allocates an error instead of a timing.
#include <benchmark/benchmark.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <new>

#include "core/observer.h"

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

void BM_ObserverStep(benchmark::State& state) {
  const PlantParams<double> p;
  ObserverConfig c;
  c.substeps = static_cast<int>(state.range(0));
  Observer obs(p, c);
  const State<double> s = Equilibrium(p, p.retracted_length + 0.15, p.supply_pressure);
  obs.Reset(s, p.supply_pressure);
  const double ps = p.supply_pressure;
  double t = 0.0;
  unsigned flags = 0;
  {  // the counter sees allocations (so a zero below means something)
    const long a0 = g_allocations.load();
    auto* probe = new double(1.0);
    benchmark::DoNotOptimize(probe);
    delete probe;
    if (g_allocations.load() == a0) state.SkipWithError("the allocation counter is not active");
  }
  const long before = g_allocations.load();
  for (auto _ : state) {
    t += 1e-3;
    const double w = std::sin(20.0 * t);  // vary the inputs so nothing is hoisted
    flags |= obs.Update(s[kX] + 1e-4 * w, s[kPc] + 1e5 * w, s[kXv] + 1e-5 * w, ps);
    flags |= obs.Predict(s[kXv] + 1e-5 * w, ps, 1e-3);
    benchmark::DoNotOptimize(obs.InternalState().data());
  }
  const long allocations = g_allocations.load() - before;
  if (allocations != 0) state.SkipWithError("Update/Predict allocated");
  if (flags != kObserverOk) state.SkipWithError("a step was flagged");
  state.counters["allocations"] = static_cast<double>(allocations);
}
BENCHMARK(BM_ObserverStep)->Arg(2)->Arg(1)->Arg(4)->ArgName("substeps");

void BM_ObserverStepFrozen(benchmark::State& state) {
  const PlantParams<double> p;
  Observer obs(p, ObserverConfig{});
  const State<double> s = Equilibrium(p, p.retracted_length + 0.15, p.supply_pressure);
  obs.Reset(s, p.supply_pressure);
  obs.FreezeCovariance(true);
  const double ps = p.supply_pressure;
  double t = 0.0;
  for (auto _ : state) {
    t += 1e-3;
    const double w = std::sin(20.0 * t);
    obs.Update(s[kX] + 1e-4 * w, s[kPc] + 1e5 * w, s[kXv] + 1e-5 * w, ps);
    obs.Predict(s[kXv] + 1e-5 * w, ps, 1e-3);
    benchmark::DoNotOptimize(obs.InternalState().data());
  }
}
BENCHMARK(BM_ObserverStepFrozen);

}  // namespace
}  // namespace hydtune

BENCHMARK_MAIN();
