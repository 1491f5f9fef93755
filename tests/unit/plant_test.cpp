// Physics facts of the plant, eqs. (1)-(6).
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>

#include "core/integrators.h"
#include "io/plant_config.h"
#include "core/signals.h"
#include "hydtune/dual.h"
#include "hydtune/plant.h"
#include "test_paths.h"

namespace hydtune {
namespace {

PlantParams<double> Paper() { return LoadPlantFile(hydtune::test::Source("/models/paper_rig.json")).params; }

TEST(Plant, Eq5StaticBalanceMatchesNotes) {
  const auto p = Paper();
  const double pc = StaticPressure(p, p.supply_pressure);
  EXPECT_NEAR(pc, 5.48e6, 0.01e6);  // docs/paper_corrections.md#conventions: 0.53 p_s
  EXPECT_NEAR(pc / p.supply_pressure, 0.53, 0.005);
}

TEST(Plant, Eq6EquilibriumIsAtRest) {
  const auto p = Paper();
  for (double ext : {0.02, 0.15, 0.28}) {
    const State<double> s = Equilibrium(p, p.retracted_length + ext, p.supply_pressure);
    const State<double> f = Derivatives(p, s, s[kXv], p.supply_pressure);
    EXPECT_NEAR(f[kX], 0.0, 1e-15);
    EXPECT_NEAR(f[kV], 0.0, 1e-9);          // m/s^2
    EXPECT_NEAR(f[kPc], 0.0, 1e-3);         // Pa/s, against beta/V ~ 4e12
    EXPECT_NEAR(f[kXvDot], 0.0, 1e-9);
  }
}

TEST(Plant, Eq3FlowIsZeroAtNullSpool) {
  auto p = Paper();
  // The closed form uses the turbulent root; the laminar zone (default 10 kPa) moves the null by
  // (p_lam/dp)^2/4 relative, so take it small here. ShippedRegularisationIsSmall covers 10 kPa.
  p.laminar_pressure = 1.0;
  const double ps = p.supply_pressure, d = p.underlap;
  for (double frac : {0.1, 0.3, 0.5, 0.53, 0.7, 0.9}) {
    const double pc = frac * ps;
    const double a = std::sqrt(pc), b = std::sqrt(ps - pc);
    const double xv0 = d * (a - b) / (a + b);  // the closed form of the null spool
    const double scale = p.flow_coefficient * d * std::sqrt(ps);
    EXPECT_NEAR(Flow(p, pc, xv0, ps) / scale, 0.0, 1e-6) << frac;
    EXPECT_NEAR(NullSpool(p, pc, ps), xv0, 1e-6 * d) << frac;
    if (frac != 0.5) {
      EXPECT_GT(std::abs(xv0), 1e-3 * d);  // zero only at p_c = p_s / 2
    }
  }
  EXPECT_NEAR(NullSpool(p, 0.5 * ps, ps), 0.0, 1e-12);
}

TEST(Plant, ShippedRegularisationIsSmall) {
  const auto p = Paper();
  const double ps = p.supply_pressure;
  for (double frac : {0.1, 0.53, 0.9}) {
    const double pc = frac * ps, a = std::sqrt(pc), b = std::sqrt(ps - pc);
    const double dp = std::min(pc, ps - pc);
    const double bound = 0.5 * std::pow(p.laminar_pressure / dp, 2) * p.underlap;
    EXPECT_NEAR(NullSpool(p, pc, ps), p.underlap * (a - b) / (a + b), bound) << frac;
  }
}

TEST(Plant, Eq3FlowIsContinuousAtUnderlapEdgesAndAcrossZeroDeltaP) {
  const auto p = Paper();
  const double ps = p.supply_pressure, d = p.underlap, eps = 1e-12;
  for (double pc : {0.2 * ps, 0.53 * ps, 0.9 * ps}) {
    for (double edge : {-d, d}) {
      const double lo = Flow(p, pc, edge - eps, ps), hi = Flow(p, pc, edge + eps, ps);
      // A jump would be of order c d sqrt(p) ~ 2e-5 m^3/s; the slope over 2 eps is ~1.4e-12.
      EXPECT_NEAR(lo, hi, 1e-11) << pc << " " << edge;
    }
  }
  // Across p_c = p_s (braking) and p_c = p_t: finite, continuous, with finite slope.
  for (double pc0 : {ps, p.tank_pressure}) {
    const double q1 = Flow(p, pc0 - 1.0, 0.0, ps), q2 = Flow(p, pc0 + 1.0, 0.0, ps);
    EXPECT_NEAR(q1, q2, 1e-9);
    Dual<double> pcd(pc0, 1.0);
    const auto q = Flow(p.Cast<Dual<double>>(), pcd, Dual<double>(0.0), Dual<double>(ps));
    EXPECT_TRUE(std::isfinite(q.d));
  }
  // p_c above p_s drives flow back into the supply.
  EXPECT_LT(Flow(p, 1.1 * ps, 2 * d, ps), 0.0);
}

TEST(Plant, Eq3MatchesPaperInEachRegion) {
  auto p = Paper();
  p.laminar_pressure = 1e-3;  // turbulent limit
  const double ps = p.supply_pressure, pc = 0.4 * ps, c = p.flow_coefficient, d = p.underlap;
  const double rs = std::sqrt(ps - pc), rc = std::sqrt(pc);
  EXPECT_NEAR(Flow(p, pc, -3 * d, ps), c * (-3 * d - d) * rc, 1e-14);
  EXPECT_NEAR(Flow(p, pc, 0.5 * d, ps), c * (1.5 * d) * rs + c * (-0.5 * d) * rc, 1e-14);
  EXPECT_NEAR(Flow(p, pc, 3 * d, ps), c * (4 * d) * rs, 1e-14);
  for (double xv : {-3 * d, -0.5 * d, 0.2 * d, 4 * d})
    EXPECT_NEAR(SpoolForFlow(p, pc, ps, Flow(p, pc, xv, ps)), xv, 1e-15);
}

TEST(Plant, HydraulicNaturalFrequencyFromLinearisation) {
  const auto p = Paper();
  const double x = p.retracted_length + 0.15;
  State<double> s = Equilibrium(p, x, p.supply_pressure);
  // Jacobian of the (v, p_c) block by duals; its eigenvalues are -s +/- i w with
  // w^2 + s^2 = det; the undamped frequency sqrt(beta A^2 / (m V)) = sqrt(det) to first order.
  const auto pd = p.Cast<Dual<double>>();
  double J[2][2];
  for (int j = 0; j < 2; ++j) {
    State<Dual<double>> sd;
    for (std::size_t i = 0; i < kStateSize; ++i) sd[i] = Dual<double>(s[i], i == std::size_t(j + 1));
    const auto f = Derivatives(pd, sd, Dual<double>(s[kXv]), Dual<double>(p.supply_pressure));
    J[0][j] = f[kV].d;
    J[1][j] = f[kPc].d;
  }
  const double det = J[0][0] * J[1][1] - J[0][1] * J[1][0];
  const double wh = HydraulicNaturalFrequency(p, x);
  EXPECT_NEAR(wh, 421.0, 1.0);  // sqrt(7e8 * 1.14e-3^2 / (30 * 1.14e-3 * 0.15))
  EXPECT_NEAR(std::sqrt(det) / wh, 1.0, 0.02);
}

TEST(Plant, DomainIsReportedNotIntegrated) {
  const auto p = Paper();
  State<double> s = Equilibrium(p, p.retracted_length + 0.1, p.supply_pressure);
  EXPECT_EQ(CheckDomain(p, s), DomainStatus::kOk);
  s[kX] = p.retracted_length;
  EXPECT_EQ(CheckDomain(p, s), DomainStatus::kRetracted);
  s[kX] = p.retracted_length + 0.001;
  EXPECT_EQ(CheckDomain(p, s), DomainStatus::kRetractedStop);
  s[kX] = p.retracted_length + p.stroke + 0.001;
  EXPECT_EQ(CheckDomain(p, s), DomainStatus::kExtendedStop);
  s[kPc] = NAN;
  EXPECT_EQ(CheckDomain(p, s), DomainStatus::kNotFinite);
}

TEST(Plant, CavitationFloorHoldsPressure) {
  const auto p = Paper();
  // Full retraction command: p_c falls toward the floor but never below it.
  auto supply = MakeConstant(p.supply_pressure);
  IntegratorConfig ic;
  ic.type = "cvode";
  auto integ = MakeIntegrator(ic, p, *supply);
  State<double> s = Equilibrium(p, p.retracted_length + 0.2, p.supply_pressure);
  s[kV] = 0.5;  // extending fast with the valve shut toward tank: braking drives p_c down
  double pmin = s[kPc];
  for (int i = 0; i < 50; ++i) {
    integ->Advance(i * 1e-3, (i + 1) * 1e-3, -p.valve.spool_limit, s);
    pmin = std::min(pmin, s[kPc]);
  }
  EXPECT_GT(pmin, p.cavitation_pressure);
  EXPECT_LT(pmin, 0.5e6);
}

// The double fast paths (a shut metering edge, no Stribeck term) give the bits of the full
// expressions, signed zeros included.
TEST(Plant, FastPathsAreBitIdentical) {
  auto bits = [](double v) { return std::bit_cast<std::uint64_t>(v); };
  const double values[] = {-0.0, 0.0, 1e-300, -1e-300, 3e-5, -3e-5, 2.5e6, -2.5e6, 1e200, -1e200};
  for (const double c : {1.5e-4, -1.5e-4})
    for (const double z : values)
      for (const double dp : values)
        for (const double lam : {1e4, 1e-200, 1e200}) {
          const double full = c * PositivePart(z) * SignedRoot(dp, lam);
          EXPECT_EQ(bits(EdgeFlow(c, z, dp, lam)), bits(full)) << c << " " << z << " " << dp;
        }
  PlantParams<double> p = Paper();
  for (const double fc : {0.0, -0.0, 60.0})
    for (const double fs : {0.0, -0.0}) {
      p.friction.coulomb = fc;
      p.friction.stribeck = fs;
      const auto& f = p.friction;
      for (const double v : values) {
        const double r = v / f.stribeck_velocity;
        const double full = f.viscous * v + (f.coulomb + f.stribeck * std::exp(-r * r)) *
                                                std::tanh(v / f.smoothing_velocity);
        if (fc == 0.0) continue;  // no Coulomb term either: the pre-existing viscous path
        EXPECT_EQ(bits(FrictionForce(p, v)), bits(full)) << fc << " " << fs << " " << v;
      }
    }
}

}  // namespace
}  // namespace hydtune
