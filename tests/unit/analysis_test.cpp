// hydtune analyze: the rest linearisation is the check's, and its closed loop x / x^d has unit
// gain at low frequency, and agrees with a simulated small sine (the case
// analyze_vs_simulation does this for the committed controllers through the CLI).
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "core/controller.h"
#include "core/metrics.h"
#include "core/signals.h"
#include "core/simulate.h"
#include "io/plant_config.h"
#include "tune/analysis.h"
#include "tune/stability.h"
#include "test_paths.h"

namespace hydtune::tune {
namespace {

PlantParams<double> Paper() {
  return LoadPlantFile(hydtune::test::Source("/models/paper_rig.json")).params;
}

TEST(Analysis, RestLinearizationIsTheChecksPoint) {
  const auto p = Paper();
  const auto pd = MakePd(PdGains{0.07, 2e-5, PdVelocity::kFilter, 2e-3});
  StabilityOptions o;
  o.report_loop = true;
  const PointReport c = CheckEquilibrium(p, *pd, 0.15, 1000.0, o, "mid");
  const RestLinearization l = LinearizeAtRest(p, *pd, 0.15, 1000.0, o, "mid", true);
  ASSERT_TRUE(l.report.error.empty()) << l.report.error;
  EXPECT_EQ(l.report.spectral_radius, c.spectral_radius);
  EXPECT_EQ(l.report.gain_margin, c.gain_margin);
  EXPECT_EQ(l.report.delay_margin_s, c.delay_margin_s);
  EXPECT_EQ(l.n, static_cast<int>(l.scale.size()));
  EXPECT_EQ(l.b.size(), static_cast<std::size_t>(l.n * kSignalOrder));
  // Position servo: x follows a slow reference one to one.
  const auto t = ClosedLoopAt(l, 0.01);
  EXPECT_NEAR(std::abs(t), 1.0, 1e-3);
  EXPECT_NEAR(std::arg(t), 0.0, 1e-2);
}

TEST(Analysis, ClosedLoopMatchesASimulatedSmallSine) {
  const auto p = Paper();
  const PdGains g{0.07, 2e-5, PdVelocity::kFilter, 2e-3};
  const double hz = 5.0;
  const AnalysisPoint a = AnalyzeAtRest(p, *MakePd(g), 0.15, 1000.0, StabilityOptions{},
                                        "nominal", AnalysisFrequencies(1000.0, {hz}));
  ASSERT_TRUE(a.error().empty()) << a.error();
  const ResponsePoint* at = nullptr;
  for (const auto& r : a.closed_loop)
    if (std::abs(r.frequency_hz - hz) < 1e-12) at = &r;
  ASSERT_NE(at, nullptr);

  std::vector<std::unique_ptr<Signal>> parts;
  parts.push_back(MakeSine(2e-4, hz, 0.0, 0.0));
  parts.push_back(MakeConstant(p.retracted_length + 0.15));
  RunSettings s;
  s.duration = 2.0;
  s.sample_rate = 1000.0;
  s.integrator.substeps = 10;
  s.reference = MakeSum(std::move(parts));
  s.initial = Equilibrium(p, p.retracted_length + 0.15, p.supply_pressure);
  auto pd = MakePd(g);
  const RunTrace tr = SimulateRun(p, *pd, s);
  const RunMetrics m = ComputeMetrics("pd", tr, p, s, std::nullopt);
  ASSERT_TRUE(m.amplitude_ratio && m.phase_lag_deg);
  EXPECT_NEAR(at->magnitude_db, 20.0 * std::log10(*m.amplitude_ratio), 0.05);
  EXPECT_NEAR(-at->phase_deg, *m.phase_lag_deg, 0.5);
  // The phase is unwrapped and the grid ends at Nyquist.
  EXPECT_NEAR(a.closed_loop.back().frequency_hz, 500.0, 1e-9);
  EXPECT_LT(a.closed_loop.back().phase_deg, -180.0);
}

}  // namespace
}  // namespace hydtune::tune
