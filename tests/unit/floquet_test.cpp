// Floquet (periodic) margins of the check along a reference (tune/stability.h): the k-scaled and
// delayed monodromy on small loops with analytic answers, margins along the worked example's
// 6 Hz sine that do not depend on the scenario's length, and map substeps that a steep Coulomb
// corner cannot break.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "core/controller_config.h"
#include "io/controller_reader.h"
#include "io/json_reader.h"
#include "io/plant_config.h"
#include "io/tune_file.h"
#include "tune/stability.h"
#include "test_paths.h"

namespace hydtune::tune {
namespace {

// A scalar plant y+ = y + T u over `pieces` equal RK4 steps (the integrator y' = u, T = 1 in
// the scaled units), no law state, u = -g_k y at sample k.
SampledLoop Integrator(const std::vector<double>& gains, int pieces, double delay_fraction = 0.0) {
  SampledLoop l;
  l.np = 1;
  l.nc = 0;
  l.dt = 1e-3;
  l.delay_s = delay_fraction * l.dt;
  for (double g : gains) {
    LoopSample s;
    s.a = {1.0};
    for (int j = 0; j < pieces; ++j) {
      s.g.push_back(1.0 / pieces);
      s.piece_end.push_back(static_cast<double>(j + 1) / pieces);
    }
    s.k = {-g};
    l.samples.push_back(s);
  }
  return l;
}

// Period 2: Phi(k) = (1 - 0.5 k)(1 - 1.5 k). rho(Phi) reaches 1 at k = 8/3 (Phi = 1) and
// nowhere below 1; the frozen loops' gain margins are 4 and 4/3, neither of them the answer.
TEST(Floquet, GainMarginOfAPeriodicScalarLoopIsAnalytic) {
  const SampledLoop l = Integrator({0.5, 1.5}, 1);
  auto phi = [](double k) { return std::abs((1.0 - 0.5 * k) * (1.0 - 1.5 * k)); };
  for (double k : {0.3, 1.0, 2.0, 2.5, 3.0})
    EXPECT_NEAR(LoopRadius(l, k, 0.0), std::sqrt(phi(k)), 1e-12) << "k " << k;
  const FloquetMargins m = ComputeFloquetMargins(l);
  EXPECT_NEAR(m.radius, 0.5, 1e-12);
  EXPECT_NEAR(m.gain_high, 8.0 / 3.0, 8.0 / 3.0 * 3e-3);
  EXPECT_EQ(m.gain_low, 0.0);
  EXPECT_NEAR(m.gain_margin, 8.0 / 3.0, 8.0 / 3.0 * 3e-3);
  // Each sample frozen: the LTI loops 1 - 0.5 k and 1 - 1.5 k (gain margins 4 and 4/3).
  for (std::size_t i = 0; i < 2; ++i) {
    std::vector<double> A, B, K;
    int n = 0;
    SampleLoopMatrices(l, i, A, B, K, n);
    const LoopMargins lm = ComputeLoopMargins(A, B, K, n, l.dt);
    EXPECT_NEAR(lm.gain_margin, i == 0 ? 4.0 : 4.0 / 3.0, 1e-2);
  }
}

// y+ = y + (1 - F) u_k + F u_{k-1} (a fraction F T of pure delay on the integrator loop, the
// valve seeing the previous command first): z^2 + (g (1 - F) - 1) z + g F = 0, complex roots on
// the unit circle at g F = 1. So for g = 1.5 the delay margin is 2/3 T, for g = 1.2 5/6 T, and
// with 0.25 T of the plant's own delay 0.25 T less; the gain margin (F = 0) is 2 / g.
TEST(Floquet, FractionalDelayMarginOfAnIntegratorLoopIsAnalytic) {
  for (double g : {1.5, 1.2}) {
    const FloquetMargins m = ComputeFloquetMargins(Integrator({g}, 4));
    const double T = 1e-3;
    EXPECT_NEAR(m.delay_margin_s, T / g, 3e-3 * T / g) << "g " << g;
    EXPECT_NEAR(m.gain_high, 2.0 / g, 3e-3 * 2.0 / g);
    EXPECT_EQ(m.gain_low, 0.0);
    const FloquetMargins own = ComputeFloquetMargins(Integrator({g}, 4, 0.25));
    EXPECT_NEAR(own.delay_margin_s, T / g - 0.25 * T, 3e-3 * T / g) << "g " << g;
    // The delay split inside a piece (F = 2/3 of 4 pieces) is shared in proportion: the loop
    // just inside and outside the margin.
    EXPECT_LT(LoopRadius(Integrator({g}, 4), 1.0, 0.99 * T / g), 1.0);
    EXPECT_GT(LoopRadius(Integrator({g}, 4), 1.0, 1.01 * T / g), 1.0);
  }
  // Whole samples of delay: u_{k-1} alone (F = 1) on z (z - 1) + g = 0 is stable for g < 1.
  EXPECT_LT(LoopRadius(Integrator({0.9}, 4), 1.0, 1e-3), 1.0);
  EXPECT_GT(LoopRadius(Integrator({1.1}, 4), 1.0, 1e-3), 1.0);
  // An unstable loop has no margins.
  const FloquetMargins u = ComputeFloquetMargins(Integrator({2.5}, 4));
  EXPECT_GT(u.radius, 1.0);
  EXPECT_TRUE(std::isnan(u.gain_margin));
  EXPECT_TRUE(std::isnan(u.delay_margin_s));
}

struct Sine6Hz {
  TuneConfig tune;
  const Scenario* scenario = nullptr;
};

Sine6Hz WorkedExample() {
  Sine6Hz w{LoadTune(hydtune::test::Source("/experiments/tune_backstepping.json")), nullptr};
  for (const Scenario& s : w.tune.scenarios)
    if (s.name == "sine_6hz") w.scenario = &s;
  return w;
}

std::unique_ptr<Controller> CommittedBlock(const TuneConfig& t, const std::string& use) {
  const Json ref = {
      {"file", hydtune::test::Source("/experiments/tuned/tune_backstepping.controller.json")},
      {"use", use}};
  return MakeController(ControllerConfigFromJson(ObjectReader(ref, "test", ""), t.plant.params, "."));
}

// The committed controller and baseline along the worked example's 6 Hz sine: the verdict and
// margins within 10 % for scenarios of 1 to 3 s (frozen-time margins at 12 instants gave GM 2.57
// to 1.03 and DM 1.55 to 0.035 ms for the controller over these lengths).
TEST(FloquetAlongTheSine, MarginsDoNotDependOnTheScenarioLength) {
  const Sine6Hz w = WorkedExample();
  ASSERT_NE(w.scenario, nullptr);
  const Scenario& s = *w.scenario;
  for (const std::string use : {"controller", "baseline"}) {
    const auto c = CommittedBlock(w.tune, use);
    StabilityOptions o = use == "baseline" ? w.tune.baseline->stability : w.tune.controller.stability;
    o.report_loop = true;  // as the check reports them: the margins' searches not capped
    std::vector<PointReport> r;
    for (double duration : {1.0, 1.25, 1.5, 2.0, 3.0}) {
      r.push_back(CheckAlongReference(s.plant, *c, *s.settings.reference, s.settings.initial,
                                      duration, s.settings.sample_rate, o, "along"));
      const PointReport& p = r.back();
      std::printf("%-10s %.2f s: radius %.5f GM %.3g (k %.3g..%.3g) DM %.3g ms pass %d %s\n",
                  use.c_str(), duration, p.spectral_radius, p.gain_margin, p.gain_low,
                  p.gain_high, 1e3 * p.delay_margin_s, p.pass, p.error.c_str());
      ASSERT_TRUE(p.error.empty()) << p.error;
      EXPECT_EQ(p.kind, MarginKind::kFloquet);
      EXPECT_LT(p.spectral_radius, 1.0);
      EXPECT_TRUE(std::isfinite(p.gain_margin));
      EXPECT_TRUE(std::isfinite(p.delay_margin_s));
      EXPECT_EQ(p.pass, r.front().pass);
      EXPECT_NEAR(p.gain_margin, r.front().gain_margin, 0.1 * r.front().gain_margin);
      EXPECT_NEAR(p.delay_margin_s, r.front().delay_margin_s, 0.1 * r.front().delay_margin_s);
      EXPECT_NEAR(p.spectral_radius, r.front().spectral_radius, 1e-3);
    }
  }
}

// A steep Coulomb corner (60 N smoothed over 0.1 mm/s: the tanh's slope over the mass is
// 2e4 1/s, h |lambda| = 5 at RK4/4 and 1 kHz): with the substeps fixed at 4 the map's friction
// mode was RK4's amplification (radius 171), with 16 0.998. The map now takes the substeps the
// stiffest mode needs (21 here) whatever the options' floor: from a floor of 4 the verdict,
// radius and margin of 16 (raised to the same 21) and of a genuine 64.
TEST(MapSubsteps, SteepCoulombCornerGivesTheVerdictOf16Substeps) {
  const Sine6Hz w = WorkedExample();
  PlantParams<double> p = w.tune.plant.params;
  p.friction.coulomb = 60.0;
  p.friction.smoothing_velocity = 1e-4;
  const auto c = CommittedBlock(w.tune, "controller");
  for (double ext : {0.15, 0.25}) {
    std::vector<PointReport> r;
    for (int floor : {4, 16, 64}) {
      StabilityOptions o = w.tune.controller.stability;
      o.substeps = floor;
      r.push_back(CheckEquilibrium(p, *c, ext, w.tune.sample_rate, o, std::to_string(floor)));
      std::printf("rest %.2f m, floor %d: substeps %d radius %.6f GM %.4g DM %.4g ms pass %d\n", ext,
                  floor, r.back().substeps, r.back().spectral_radius, r.back().gain_margin,
                  1e3 * r.back().delay_margin_s, r.back().pass);
      ASSERT_TRUE(r.back().error.empty()) << r.back().error;
    }
    EXPECT_GE(r[0].substeps, 16);
    EXPECT_EQ(r[2].substeps, 64);
    for (const PointReport& x : r) {
      EXPECT_LT(x.spectral_radius, 1.0);
      EXPECT_EQ(x.pass, r[2].pass);
      EXPECT_NEAR(x.spectral_radius, r[2].spectral_radius, 1e-4);
      EXPECT_NEAR(x.gain_margin, r[2].gain_margin, 0.01 * r[2].gain_margin);
      EXPECT_NEAR(x.delay_margin_s, r[2].delay_margin_s, 0.01 * r[2].delay_margin_s);
    }
  }
  // The default smoothing (1 mm/s: 2e3 1/s) keeps the options' 4.
  PlantParams<double> soft = p;
  soft.friction.smoothing_velocity = 1e-3;
  EXPECT_EQ(CheckEquilibrium(soft, *c, 0.15, w.tune.sample_rate, w.tune.controller.stability, "")
                .substeps,
            w.tune.controller.stability.substeps);
}

}  // namespace
}  // namespace hydtune::tune
