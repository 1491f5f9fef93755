// The named scenario of the core issue: the paper's plant under PD at 1 kHz, 6 Hz 10 mm sine,
// 10 s. Reports the real-time factor of each integrator and the fast path's deviation from CVODE.
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdio>

#include "core/controller.h"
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

RunSettings Scenario(const std::string& type, int substeps) {
  const auto& p = Paper();
  RunSettings s;
  s.duration = kDuration;
  s.sample_rate = 1000.0;
  s.integrator.type = type;
  s.integrator.substeps = substeps;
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

void BM_PdSine10s(benchmark::State& state, std::string type, int substeps) {
  auto pd = MakePd(kGains);
  const RunSettings s = Scenario(type, substeps);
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
BENCHMARK_CAPTURE(BM_PdSine10s, arkode, std::string("arkode"), 1)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PdSine10s, rk4_10, std::string("rk"), 10)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PdSine10s, rk4_4, std::string("rk"), 4)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PdSine10s, rk4_2, std::string("rk"), 2)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace hydtune

BENCHMARK_MAIN();
