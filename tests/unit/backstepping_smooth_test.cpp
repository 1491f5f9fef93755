// The smooth backstepping law (backstepping_law.h: SoftPlus, SmoothFlow, SmoothFlowAtNull,
// SmoothSpoolForFlow, LawFlow):
// its flow model against eq. (3), the Newton inverse, and continuity of u, g3 and x3d'..x5d'
// where x4d crosses the underlap edges +-d, against the piecewise law it replaces.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>

#include "core/backstepping.h"
#include "io/plant_config.h"
#include "test_paths.h"

namespace hydtune {
namespace {

PlantParams<double> Paper() {
  return LoadPlantFile(hydtune::test::Source("/models/paper_rig.json")).params;
}

LawModel Model(const PlantParams<double>& p, double flow_smoothing) {
  LawModel m;
  m.SetPlant(p);
  m.flow_smoothing = flow_smoothing;
  return m;
}

struct Roots {
  double rs, rc;
};
Roots RootsAt(const PlantParams<double>& p, double pc, double ps) {
  return {SignedRoot(ps - pc, p.laminar_pressure), SignedRoot(pc - p.tank_pressure, p.laminar_pressure)};
}

TEST(BacksteppingSmooth, DefaultSmoothingLengthIsTheUnderlapAndPositiveWhenCriticallyLapped) {
  auto p = Paper();
  EXPECT_DOUBLE_EQ(Model(p, 0.0).FlowSmoothing(), p.underlap);
  EXPECT_DOUBLE_EQ(Model(p, 10e-6).FlowSmoothing(), 10e-6);
  EXPECT_EQ(Model(p, -1.0).FlowSmoothing(), 0.0);
  p.underlap = 0.0;
  EXPECT_DOUBLE_EQ(Model(p, 0.0).FlowSmoothing(), 0.01 * p.valve.spool_limit);
}

TEST(BacksteppingSmooth, SoftPlusIsPositiveConvexAndWithinHalfEpsOfMax) {
  const double eps = 2e-5;
  double prev_slope = 0.0;
  for (double z = -1e-3; z <= 1e-3; z += 1e-7) {
    const auto s = SoftPlus(z, eps);
    const double slope = s.sp / s.r;
    EXPECT_GT(s.sp, 0.0) << z;
    EXPECT_GT(s.sp, std::max(z, 0.0)) << z;
    EXPECT_LE(s.sp, std::max(z, 0.0) + 0.5 * eps * (1 + 1e-15)) << z;
    EXPECT_GT(slope, prev_slope) << z;  // strictly convex
    prev_slope = slope;
  }
  EXPECT_DOUBLE_EQ(SoftPlus(0.0, eps).sp, 0.5 * eps);
  // Far from the edge both branches are the exact function (no cancellation in the z < 0 one).
  EXPECT_NEAR(SoftPlus(-1.0, eps).sp / (eps * eps / 4.0), 1.0, 1e-9);
}

// The model error of the law's flow (LawFlow: smoothed edges, eq. (3)'s null) against eq. (3),
// over the operating range: |x_v| up to the spool limit, p_c across the guard band [2 %, 98 %]
// of p_s. Each edge adds at most eps/2 of opening and the two edges' excesses have opposite
// signs, so the smoothing alone errs by at most c eps/2 max(rs, rc); subtracting its value at
// the null adds at most as much again.
TEST(BacksteppingSmooth, LawFlowModelErrorAgainstEq3) {
  const auto p = Paper();
  const LawModel m = Model(p, 0.0);
  const double eps = m.FlowSmoothing(), d = p.underlap, c = p.flow_coefficient;
  const double ps = p.supply_pressure, xmax = p.valve.spool_limit;
  double worst_bound = 0.0, worst_fullscale = 0.0, worst_edge_flow = 0.0, worst_outside = 0.0,
         worst_outside_mid = 0.0, worst_fullscale_mid = 0.0;
  for (double g = m.guard; g <= 1.0 - m.guard + 1e-12; g += 0.005) {
    const double pc = g * ps;
    const Roots r = RootsAt(p, pc, ps);
    double prev = -1e300;
    for (double xv = -xmax; xv <= xmax; xv += 2e-7) {
      const double q = LawFlow(m, pc, xv, ps);
      const double q3 = Flow(p, pc, xv, ps);
      const double err = std::abs(q - q3);
      EXPECT_GT(q, prev);  // strictly increasing
      prev = q;
      const bool mid = g >= 0.25 && g <= 0.75;
      worst_bound = std::max(worst_bound, err / (c * 0.5 * eps * std::max(r.rs, r.rc)));
      worst_fullscale = std::max(worst_fullscale, err / (c * xmax * std::max(r.rs, r.rc)));
      if (mid) worst_fullscale_mid = std::max(worst_fullscale_mid, err / (c * xmax * std::max(r.rs, r.rc)));
      worst_edge_flow = std::max(worst_edge_flow, err / (c * d * (r.rs + r.rc)));
      if (std::abs(xv) >= 4 * d) {
        worst_outside = std::max(worst_outside, err / std::abs(q3));
        if (mid) worst_outside_mid = std::max(worst_outside_mid, err / std::abs(q3));
      }
    }
  }
  std::printf("law flow vs eq. (3), eps = %.3g um: max |dq| = %.3f of c eps/2 max(rs, rc); of full "
              "scale c x_max max(rs, rc): %.2e (p_c in 2..98 %% of p_s), %.2e (25..75 %%); of the "
              "underlap flow c d (rs + rc): %.3f; relative to q at |x_v| >= 4d: %.2e (2..98 %%), "
              "%.2e (25..75 %%)\n",
              eps * 1e6, worst_bound, worst_fullscale, worst_fullscale_mid, worst_edge_flow,
              worst_outside, worst_outside_mid);
  EXPECT_LE(worst_bound, 2.0);
  EXPECT_GT(worst_bound, 0.5);
  // The default eps = d (numbers printed above): 0.42 % of full scale. 4d from the edges the
  // constant phi(x0) dominates: 3.5 % of the flow between 25 and 75 % of p_s, but 42 % on the
  // small-flow side at the guard band's ends (x_v < -4d at p_c = 2 % of p_s, where rc is 1/7 of
  // rs and x0 = -0.75 d).
  EXPECT_LT(worst_fullscale, 6e-3);
  EXPECT_LT(worst_outside, 0.5);
  EXPECT_LT(worst_outside_mid, 0.05);
}

// Holding still. The smoothing alone would move the null spool (linearised about eq. (3)'s null
// x0 = d (rc - rs) / (rs + rc), with each edge's excess e(z) = (sqrt(z^2 + eps^2) - |z|) / 2 over
// its opening z = d +- x0:
//   shift = -(e(d) (rs - rc) + e'(d) x0 (rs + rc)) / (sp'(d) (rs + rc)),
// second order in eps, and proportional to rs - rc, small at the static pressure, 0.53 p_s);
// the law subtracts phi(x0), so its null spool is eq. (3)'s.
TEST(BacksteppingSmooth, HoldingStillNullSpool) {
  const auto p = Paper();
  const double ps = p.supply_pressure, pc = StaticPressure(p, ps), d = p.underlap;
  const Roots r = RootsAt(p, pc, ps);
  const double exact = NullSpool(p, pc, ps);
  for (double frac : {0.25, 0.5, 1.0, 2.0}) {
    const double eps = frac * d;
    const double q0 = -p.leakage * (ps - pc) / p.flow_coefficient;
    const double unanchored = SmoothSpoolForFlow(d, r.rs, r.rc, q0, eps);
    const double law =
        SmoothSpoolForFlow(d, r.rs, r.rc, q0 + SmoothFlowAtNull(d, r.rs, r.rc, eps), eps);
    const double rd = std::hypot(d, eps);
    const double e = 0.5 * (rd - d), de = 0.5 * (d / rd - 1.0), dsp = 0.5 * (1.0 + d / rd);
    const double predicted = -(e * (r.rs - r.rc) + de * exact * (r.rs + r.rc)) / (dsp * (r.rs + r.rc));
    std::printf("null spool at p_c = %.3f MPa: eq. (3) %.4f um; smoothed edges alone (eps = %.2f d) "
                "%.4f um, shift %+.4f um (linearised %+.4f um); the law's %.4f um\n",
                pc * 1e-6, exact * 1e6, frac, unanchored * 1e6, (unanchored - exact) * 1e6,
                predicted * 1e6, law * 1e6);
    EXPECT_NEAR(unanchored - exact, predicted, 0.02 * std::abs(predicted)) << frac;
    EXPECT_NEAR(law, exact, 1e-15) << frac;
  }
}

// Newton from the piecewise inverse converges to rounding over the operating range (|x_v| up to
// 1.5 spool limits, p_c across the guard band; d as shipped and d = 0): the residual of phi is
// <= 1e-12 relative, x_v matches a long-double root to 4 ulp of max(|x_v|, d, eps), and the
// derivative in q that a dual carries is the implicit function's, 1 / phi'.
TEST(BacksteppingSmooth, NewtonInverseConvergesToMachinePrecision) {
  for (double d_over : {1.0, 0.0}) {
    auto p = Paper();
    p.underlap *= d_over;
    const LawModel m = Model(p, 0.0);
    const double eps = m.FlowSmoothing(), d = p.underlap, ps = p.supply_pressure;
    double worst_res = 0.0, worst_x = 0.0, worst_dx = 0.0;
    for (double g = m.guard; g <= 1.0 - m.guard + 1e-12; g += 0.024) {
      const Roots r = RootsAt(p, g * ps, ps);
      for (double xv = -1.5 * p.valve.spool_limit; xv <= 1.5 * p.valve.spool_limit; xv += 3.7e-6) {
        const double q = SmoothFlow(d, r.rs, r.rc, xv, eps).phi;
        const double x = SmoothSpoolForFlow(d, r.rs, r.rc, q, eps);
        const auto f = SmoothFlow(d, r.rs, r.rc, x, eps);
        const double scale = std::abs(q) + eps * (r.rs + r.rc);
        worst_res = std::max(worst_res, std::abs(f.phi - q) / scale);
        long double xl = xv;
        for (int i = 0; i < 12; ++i) {
          const auto fl = SmoothFlow<long double>(d, r.rs, r.rc, xl, eps);
          xl -= (fl.phi - q) / fl.dphi;
        }
        const double x_scale = std::max({std::abs(x), d, eps});
        worst_x = std::max(worst_x, static_cast<double>(std::abs(x - xl) / x_scale));
        const D1 xd = SmoothSpoolForFlow(D1(d), D1(r.rs), D1(r.rc), D1(q, 1.0), eps);
        worst_dx = std::max(worst_dx, std::abs(xd.d * f.dphi - 1.0));
      }
    }
    std::printf("Newton (d = %.1f um, eps = %.1f um): residual %.2e, |x - x_ld| %.2e, "
                "|dx/dq phi' - 1| %.2e\n", d * 1e6, eps * 1e6, worst_res, worst_x, worst_dx);
    EXPECT_LE(worst_res, 1e-12);
    EXPECT_LE(worst_x, 8.9e-16);  // 4 ulp
    EXPECT_LE(worst_dx, 1e-13);
  }
}

// Continuity. A one-parameter family of law inputs in which x4d crosses an edge; the largest
// jump of each output between neighbouring points of an n-point sweep over [s0 - w, s0 + w].
struct Jumps {
  double u, g3, dx3d, dx4d, dx5d;
};
using Family = std::function<LawInput<double>(double)>;

Jumps MaxJumps(const LawModel& m, const Family& at, double s0, double w, int n) {
  Jumps j{0, 0, 0, 0, 0};
  LawOutput prev = AnalyticLaw(m, at(s0 - w));
  for (int i = 1; i <= n; ++i) {
    const LawOutput o = AnalyticLaw(m, at(s0 - w + 2 * w * i / n));
    j.u = std::max(j.u, std::abs(o.u - prev.u));
    j.g3 = std::max(j.g3, std::abs(o.g3 - prev.g3));
    j.dx3d = std::max(j.dx3d, std::abs(o.dx3d - prev.dx3d));
    j.dx4d = std::max(j.dx4d, std::abs(o.dx4d - prev.dx4d));
    j.dx5d = std::max(j.dx5d, std::abs(o.dx5d - prev.dx5d));
    prev = o;
  }
  return j;
}

// s with x4d(s) = target, by bisection on a bracket where x4d - target changes sign.
double Crossing(const LawModel& m, const Family& at, double lo, double hi, double target) {
  auto f = [&](double s) { return AnalyticLaw(m, at(s)).x4d - target; };
  const double flo = f(lo);
  EXPECT_LT(flo * f(hi), 0.0) << "no crossing of " << target << " in [" << lo << ", " << hi << "]";
  for (int i = 0; i < 200 && hi - lo > 1e-12 * std::abs(hi); ++i) {
    const double mid = 0.5 * (lo + hi);
    ((f(mid) < 0.0) == (flo < 0.0) ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

// The base of the sweeps: moving at 5 cm/s at mid-stroke, the spool at rest at 0.
LawInput<double> Base(const PlantParams<double>& p) {
  LawInput<double> in;
  const double x = p.retracted_length + 0.15;
  in.x = {x, 0.05, StaticPressure(p, p.supply_pressure), 0.0, 0.0};
  in.r = {x + 1e-4, 0.05, 0.0, 0.0, 0.0, 0.0};
  in.ps = p.supply_pressure;
  return in;
}

// Refining the sweep tenfold shrinks the largest neighbour jump of a continuous output about
// tenfold (linearly with the step); a jump of the output itself does not shrink at all.
void CheckContinuity(const char* name, const Family& at, double lo, double hi, double w) {
  const auto p = Paper();
  for (double target : {-p.underlap, p.underlap}) {
    const LawModel smooth = Model(p, 0.0), old = Model(p, -1.0);
    for (const LawModel* m : {&smooth, &old}) {
      const double s0 = Crossing(*m, at, lo, hi, target);
      const Jumps a = MaxJumps(*m, at, s0, w, 200), b = MaxJumps(*m, at, s0, w, 2000);
      const Jumps ratio{b.u / a.u, b.g3 / a.g3, b.dx3d / a.dx3d, b.dx4d / a.dx4d, b.dx5d / a.dx5d};
      const bool is_smooth = m == &smooth;
      std::printf("%s sweep, x4d = %+.0f um, %s law: max jump at 2000 / at 200 points: u %.3f "
                  "(%.3g mm), g3 %.3f, x3d' %.3f, x4d' %.3f, x5d' %.3f\n",
                  name, target * 1e6, is_smooth ? "smooth" : "unsmoothed", ratio.u, b.u * 1e3,
                  ratio.g3, ratio.dx3d, ratio.dx4d, ratio.dx5d);
      // x3d' does not involve the flow model: continuous in both laws.
      EXPECT_LT(ratio.dx3d, 0.15) << name << " " << target;
      if (is_smooth) {
        EXPECT_LT(ratio.u, 0.15) << name << " " << target;
        EXPECT_LT(ratio.g3, 0.15) << name << " " << target;
        EXPECT_LT(ratio.dx4d, 0.15) << name << " " << target;
        EXPECT_LT(ratio.dx5d, 0.15) << name << " " << target;
      } else {  // the piecewise law fails the same test
        EXPECT_GT(ratio.u, 0.5) << name << " " << target;
        EXPECT_GT(ratio.g3, 0.5) << name << " " << target;
        EXPECT_GT(ratio.dx4d, 0.5) << name << " " << target;
        EXPECT_GT(ratio.dx5d, 0.5) << name << " " << target;
      }
    }
  }
}

// p_c from 3 to 8 MPa takes x4d from above +d to below -d at this state; +-0.5 MPa about each
// crossing moves x4d by about +-3 eps.
TEST(BacksteppingSmooth, LawIsContinuousWhereX4dCrossesTheEdgesSweepingPc) {
  const auto p = Paper();
  const Family at = [&](double pc) {
    LawInput<double> in = Base(p);
    in.x[kPc] = pc;
    return in;
  };
  CheckContinuity("p_c", at, 3e6, 8e6, 5e5);
}

// The reference's third derivative enters x3d' (m x1d''' / A) and so the wanted flow, linearly.
TEST(BacksteppingSmooth, LawIsContinuousWhereX4dCrossesTheEdgesSweepingTheReference) {
  const auto p = Paper();
  const Family at = [&](double jerk) {
    LawInput<double> in = Base(p);
    in.r[3] = jerk;
    return in;
  };
  CheckContinuity("x1d'''", at, -6e4, 2e4, 9e3);
}

// The size of the old law's jump, as measured on it: u across a 2 mPa step of p_c at
// x4d = +-d, before and after smoothing.
TEST(BacksteppingSmooth, SmoothingRemovesTheCommandJumpAtTheEdges) {
  const auto p = Paper();
  const Family at = [&](double pc) {
    LawInput<double> in = Base(p);
    in.x[kPc] = pc;
    return in;
  };
  for (double target : {-p.underlap, p.underlap}) {
    double jump[2];
    for (int k = 0; k < 2; ++k) {
      const LawModel m = Model(p, k == 0 ? -1.0 : 0.0);
      const double s0 = Crossing(m, at, 3e6, 8e6, target);
      jump[k] = AnalyticLaw(m, at(s0 + 1e-3)).u - AnalyticLaw(m, at(s0 - 1e-3)).u;
    }
    std::printf("u across 2 mPa of p_c at x4d = %+.1f um: unsmoothed %+.4g mm, smooth %+.3g mm\n",
                target * 1e6, jump[0] * 1e3, jump[1] * 1e3);
    EXPECT_GT(std::abs(jump[0]), 1e-4);  // the old law jumps by a tenth of a millimetre or more
    EXPECT_LT(std::abs(jump[1]), 1e-9);
  }
}

// LawFlow is the model the law inverts (for the adaptive law's regressor): the spool the law
// asks for a flow gives that flow back; with smoothing off it is the plant's eq. (3).
TEST(BacksteppingSmooth, LawFlowIsTheModelTheLawInverts) {
  const auto p = Paper();
  const double ps = p.supply_pressure;
  const LawModel smooth = Model(p, 0.0), off = Model(p, -1.0);
  for (double g : {0.1, 0.53, 0.9}) {
    const Roots r = RootsAt(p, g * ps, ps);
    for (double xv = -4 * p.underlap; xv <= 4 * p.underlap; xv += 0.37 * p.underlap) {
      const double q = LawFlow(smooth, g * ps, xv, ps), eps = smooth.FlowSmoothing();
      const double phi0 = SmoothFlowAtNull(p.underlap, r.rs, r.rc, eps);
      EXPECT_NEAR(SmoothSpoolForFlow(p.underlap, r.rs, r.rc, q / p.flow_coefficient + phi0, eps),
                  xv, 1e-15) << g << " " << xv;
      EXPECT_EQ(LawFlow(off, g * ps, xv, ps), Flow(p, g * ps, xv, ps));
    }
  }
}

// A critically lapped valve (d = 0) has one edge, at x_v = 0; eps stays > 0 and the law is
// continuous across it.
TEST(BacksteppingSmooth, CriticallyLappedValveIsSmoothToo) {
  auto p = Paper();
  p.underlap = 0.0;
  const LawModel m = Model(p, 0.0);
  ASSERT_GT(m.FlowSmoothing(), 0.0);
  const Family at = [&](double pc) {
    LawInput<double> in = Base(p);
    in.x[kPc] = pc;
    return in;
  };
  const double s0 = Crossing(m, at, 3e6, 8e6, 0.0);
  const Jumps a = MaxJumps(m, at, s0, 5e5, 200), b = MaxJumps(m, at, s0, 5e5, 2000);
  EXPECT_LT(b.u / a.u, 0.15);
  EXPECT_LT(b.g3 / a.g3, 0.15);
  EXPECT_LT(b.dx5d / a.dx5d, 0.15);
  const LawOutput o = AnalyticLaw(m, at(s0));
  EXPECT_TRUE(std::isfinite(o.u) && std::isfinite(o.dx5d));
  EXPECT_GT(o.g3, 0.0);
}

}  // namespace
}  // namespace hydtune
