// The backstepping law's exact derivatives (nested forward-mode AD along the model's vector
// field) against an independent reference: Richardson-extrapolated central differences along the
// flow, in long double, nested level by level (law_finite_differences.h), at random states in
// all three valve regions and, for the smooth law, on its edges.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <utility>
#include <vector>

#include "core/backstepping.h"
#include "io/plant_config.h"
#include "law_finite_differences.h"
#include "test_paths.h"

namespace hydtune {
namespace {

using law_fd::LD;

PlantParams<double> Paper() {
  return LoadPlantFile(hydtune::test::Source("/models/paper_rig.json")).params;
}

int Region(double xv, double d) { return xv < -d ? 0 : (xv > d ? 2 : 1); }

struct Variant {
  FlowVariant flow = FlowVariant::kExact;
  double flow_smoothing = 0.0;  // LawModel::flow_smoothing: 0 the default, < 0 off
  bool supply_rates = false;    // random p_s rates instead of a constant supply
};

// AD against finite differences at random states: 5 in each valve region (of x4d for the exact
// flow, of the measured x_v for the paper's) and, for the smooth law, 5 more within
// min(eps, d) / 2 of each edge (categories 3 and 4), where the piecewise laws have kinks and are
// not checked.
void CheckAllRegions(const Variant& v) {
  const auto p = Paper();
  LawModel m;
  m.SetPlant(p);
  m.flow = v.flow;
  m.flow_smoothing = v.flow_smoothing;
  const bool exact = v.flow == FlowVariant::kExact;
  const double eps = exact ? m.FlowSmoothing() : 0.0;
  const int categories = eps > 0.0 ? 5 : 3;
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  int count[5] = {0, 0, 0, 0, 0};
  auto done = [&] { return std::all_of(count, count + categories, [](int c) { return c >= 5; }); };
  int tries = 0;
  while (!done() && ++tries < 20000) {
    LawInput<double> in;
    const double ext = 0.15 + 0.1 * U(rng);
    in.x = {p.retracted_length + ext, 0.3 * U(rng), p.supply_pressure * (0.5 + 0.3 * U(rng)),
            4 * p.underlap * U(rng), 0.02 * U(rng)};
    in.r = {in.x[kX] + 1e-4 * U(rng), in.x[kV] + 0.01 * U(rng), 20 * U(rng), 2e3 * U(rng),
            2e5 * U(rng), 2e7 * U(rng)};
    in.ps = p.supply_pressure;
    if (v.supply_rates) in.dps = {1e8 * U(rng), 1e11 * U(rng), 1e14 * U(rng)};
    const LawOutput ad = AnalyticLaw(m, in);
    const double xr = exact ? ad.x4d : in.x[kXv];
    const double dist = std::min(std::abs(xr - p.underlap), std::abs(xr + p.underlap));
    int cat = Region(xr, p.underlap);
    if (eps > 0.0 && dist < 0.5 * std::min(eps, p.underlap)) cat = xr < 0.0 ? 3 : 4;
    // Stay off the region boundaries of the piecewise laws, where eq. (3) has a kink.
    if (eps == 0.0 && dist < 0.05 * p.underlap) continue;
    if (count[cat] >= 5) continue;
    if (exact && std::abs(ad.x4d) > 5e-3) continue;
    // h = 10 us, O(h^4): truncation and round-off (nested three deep) balance near 1e-10 here;
    // 30 us starts to straddle the kinks of eq. (3), 3 us lets round-off through. The smooth law
    // bends on the time tau that x4d takes to cross eps near an edge: O(h^6) (steps h, h/2, h/4)
    // with h = tau / 20 between 10 and 40 us; a state with tau < 200 us (x4d' above 0.14 m/s on
    // an edge, 3 x fig. 2's) is too fast for this reference in long double and is not used.
    int order = 4;
    LD h = 1e-5L;
    if (eps > 0.0) {
      const double tau = std::hypot(eps, dist) / std::abs(ad.dx4d);
      if (tau < 2e-4) continue;
      order = 6;
      h = std::min(0.05 * tau, 4e-5);
    }
    ++count[cat];
    const law_fd::Reference fd = law_fd::FiniteDifferences(m, law_fd::ToLongDouble(in), h, order);
    auto rel = [](double a, LD b, double floor = 0.0) {
      return static_cast<double>(std::abs(a - b) / std::max(std::abs(b), (LD)floor));
    };
    // x5d' = x4d'' - (gamma3/gamma4) (g3 e3)' - k4 e4' can cancel to near zero, below the
    // reference's absolute accuracy (about 1e-6 m/s^2): it is compared relative to the larger of
    // |x5d'| and its term k4 |e4'|.
    const double k4e4 = m.g.k4 * std::abs(in.x[kXvDot] - ad.dx4d);
    EXPECT_LT(rel(ad.dx3d, fd.dx3d), 1e-8) << "category " << cat << " x3d' " << ad.dx3d << " vs " << static_cast<double>(fd.dx3d);
    EXPECT_LT(rel(ad.dx4d, fd.dx4d), 1e-8) << "category " << cat << " x4d' " << ad.dx4d << " vs " << static_cast<double>(fd.dx4d);
    EXPECT_LT(rel(ad.dx5d, fd.dx5d, k4e4), 1e-8) << "category " << cat << " x5d' " << ad.dx5d << " vs " << static_cast<double>(fd.dx5d);
  }
  for (int c = 0; c < categories; ++c) EXPECT_EQ(count[c], 5) << "category " << c;
}

// The default law: eq. (3) with smoothed metering edges (backstepping_law.h, SoftPlus).
TEST(Backstepping, AnalyticDerivativesMatchFiniteDifferencesExactFlow) {
  CheckAllRegions({FlowVariant::kExact, 0.0});
}

// The law before smoothing: piecewise-linear eq. (3) and its exact inverse.
TEST(Backstepping, AnalyticDerivativesMatchFiniteDifferencesExactFlowUnsmoothed) {
  CheckAllRegions({FlowVariant::kExact, -1.0});
}

TEST(Backstepping, AnalyticDerivativesMatchFiniteDifferencesPaperFlow) {
  CheckAllRegions({FlowVariant::kPaper});
}

// A moving supply: the p_s rates seeded in Lift reach x3d' (through a p_s' / A) up to x5d'.
TEST(Backstepping, AnalyticDerivativesMatchFiniteDifferencesWithSupplyRates) {
  CheckAllRegions({FlowVariant::kExact, 0.0, true});
  CheckAllRegions({FlowVariant::kPaper, 0.0, true});
}

// Eq. (9): x3d carries (a / A) p_s, so a supply rate adds (a / A) p_s' to x3d'; the rates
// default to zero (a constant supply, the law before they existed).
TEST(Backstepping, SupplyRateEntersX3dRateThroughTheAnnulus) {
  const auto p = Paper();
  LawModel m;
  m.SetPlant(p);
  LawInput<double> in;
  in.x = Equilibrium(p, p.retracted_length + 0.15, p.supply_pressure);
  in.r = {in.x[kX], 0, 0, 0, 0, 0};
  in.ps = p.supply_pressure;
  EXPECT_EQ(in.dps, (std::array<double, 3>{0.0, 0.0, 0.0}));
  const LawOutput still = AnalyticLaw(m, in);
  in.dps = {-2e7, 0.0, 0.0};  // p_s falling by 2 MPa in 0.1 s
  const LawOutput falling = AnalyticLaw(m, in);
  EXPECT_NEAR(falling.dx3d - still.dx3d, p.annulus_area / p.piston_area * -2e7, 1e-6);
  EXPECT_NE(falling.u, still.u);
}

// Eq. (22): with the plant equal to the model and exact derivatives, the continuous-time law
// makes V4 decrease: checked on the closed-loop vector field at random states.
//   Unsmoothed: the model is the plant's eq. (3); x4 sits in x4d's valve region, where eq. (3) is
//   linear in x_v and the slope g3 equals the secant, so (14)-(18) hold exactly.
//   Smoothed: the model's flow is the law's (LawFlow), which is not linear between x4d and x4,
//   so V4' = bound + gamma3 e3 R with the remainder R = (beta/V) c (phi(x4) - phi(x4d) - phi'(x4d) e4)
//   (O(e4^2 / eps)), checked to the same tolerance.
void CheckEq22(double flow_smoothing) {
  const auto p = Paper();
  LawModel m;
  m.SetPlant(p);
  m.flow_smoothing = flow_smoothing;
  const double eps = m.FlowSmoothing();
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  int checked = 0;
  for (int n = 0; n < 50; ++n) {
    LawInput<double> in;
    in.x = {p.retracted_length + 0.15, 0.1 * U(rng), p.supply_pressure * (0.53 + 0.05 * U(rng)),
            2 * p.underlap * U(rng), 0.01 * U(rng)};
    in.r = {in.x[kX] + 1e-3 * U(rng), 0.1 * U(rng), 0, 0, 0, 0};
    in.ps = p.supply_pressure;
    // x4d does not depend on x4 (exact flow).
    in.x[kXv] = AnalyticLaw(m, in).x4d + 1e-6 * U(rng);
    const LawOutput o = AnalyticLaw(m, in);
    if (eps == 0.0 && std::abs(std::abs(o.x4d) - p.underlap) < 2e-6) continue;
    State<double> f = Derivatives(p, in.x, o.u, in.ps);
    if (std::abs(o.u) >= p.valve.spool_limit) continue;  // saturated: (22) does not apply
    const auto& g = m.g;
    const double e1 = in.x[kX] - in.r[0], e2 = in.x[kV] - in.r[1], e3 = in.x[kPc] - o.x3d,
                 e4 = in.x[kXv] - o.x4d, e5 = in.x[kXvDot] - o.x5d;
    double remainder = 0.0;
    if (eps > 0.0) {
      // The plant equal to the law's model (p_c is inside the guard band here, so unclamped).
      const double rs = SignedRoot(in.ps - in.x[kPc], p.laminar_pressure);
      const double rc = SignedRoot(in.x[kPc] - p.tank_pressure, p.laminar_pressure);
      const double k = EffectiveBulkModulus(p, in.x[kPc]) / ControlVolume(p, in.x[kX]);
      const auto at4 = SmoothFlow(p.underlap, rs, rc, in.x[kXv], eps);
      const auto at4d = SmoothFlow(p.underlap, rs, rc, o.x4d, eps);
      const double phi0 = SmoothFlowAtNull(p.underlap, rs, rc, eps);
      f[kPc] = k * (p.flow_coefficient * (at4.phi - phi0) + p.leakage * (in.ps - in.x[kPc]) -
                    p.piston_area * in.x[kV]);
      remainder = g.gamma3 * e3 * k * p.flow_coefficient * (at4.phi - at4d.phi - at4d.dphi * e4);
    }
    const double dV = g.k1 * e1 * (f[kX] - in.r[1]) + p.mass * e2 * (f[kV] - in.r[2]) +
                      g.gamma3 * e3 * (f[kPc] - o.dx3d) + g.gamma4 * e4 * (f[kXv] - o.dx4d) +
                      g.gamma5 * e5 * (f[kXvDot] - o.dx5d);
    const double bound = -(g.k2 * e2 * e2 + g.gamma3 * g.k3 * e3 * e3 + g.gamma4 * g.k4 * e4 * e4 +
                           g.gamma5 * g.k5 * e5 * e5);
    EXPECT_NEAR(dV, bound + remainder, 1e-6 * std::abs(bound) + 1e-12) << n;
    EXPECT_LE(dV, 1e-12) << n;
    ++checked;
  }
  EXPECT_GE(checked, 25);
}

TEST(Backstepping, Eq22LyapunovDerivativeIsNegative) { CheckEq22(-1.0); }

TEST(Backstepping, Eq22LyapunovDerivativeIsNegativeSmoothFlow) { CheckEq22(0.0); }

// Clones share the law model's casts until one adapts (copy on write): an adaptive law's clone
// that adapts leaves the original as it was, and the original adapting leaves the clone.
TEST(Backstepping, AdaptiveClonesAdaptIndependently) {
  const auto p = Paper();
  BacksteppingConfig bc;
  bc.model = p;
  const auto original = MakeAdaptiveBackstepping(bc, AdaptiveConfig{});
  const auto fresh = MakeAdaptiveBackstepping(bc, AdaptiveConfig{});
  // Moving, with the pressure far from the law's demand: both estimates move each sample.
  const Measurement m{p.retracted_length + 0.15, 0.05, 0.3 * p.supply_pressure, p.supply_pressure,
                      1e-5, 0.0};
  SignalSample ref{};
  ref[0] = p.retracted_length + 0.16;
  auto theta = [](const Controller& c) {
    std::vector<double> v(c.LogColumns().size());
    c.LogValues(v.data());
    return std::make_pair(v.at(4), v.at(5));  // theta1_hat, theta2_hat used by the last Step
  };
  const auto clone = original->Clone();
  for (int i = 0; i < 20; ++i) clone->Step(i * 1e-3, m, ref, 1e-3);
  clone->Step(0.02, m, ref, 1e-3);
  EXPECT_EQ(original->Step(0.0, m, ref, 1e-3), fresh->Step(0.0, m, ref, 1e-3));
  EXPECT_EQ(theta(*original), theta(*fresh));
  EXPECT_NE(theta(*clone).first, theta(*fresh).first);  // the clone did adapt
  EXPECT_NE(theta(*clone).second, theta(*fresh).second);
  // The other way: a clone taken now gives the same next command after the original adapted on.
  const auto later = original->Clone();
  const double expected = original->Clone()->Step(1e-3, m, ref, 1e-3);
  for (int i = 1; i < 20; ++i) original->Step(i * 1e-3, m, ref, 1e-3);
  EXPECT_EQ(later->Step(1e-3, m, ref, 1e-3), expected);
  EXPECT_NE(theta(*original), theta(*later));
}

}  // namespace
}  // namespace hydtune
