// Backstepping for the four-way plant (models/hydtune/four_way.h), designed on the load
// force F = A p_a - a p_b [N] in place of eq. (6)'s p_c. The stages are the three-way law's
// (backstepping_law.h), with its Dual machinery, smoothed edges and Newton inverse reused:
//
//   (W9)  F^d = -m g + f_f(v) - k1 e1 - k2 e2 + m x^d''           (eq. 9's analogue, (F6))
//   (W13) F' = f3 + G(x_v): f3 the force rate with no metering flow (piston motion, c_i), and
//         G(x_v) = (A beta_a / V_a) q_a(x_v) - (a beta_b / V_b) q_b(x_v), increasing in x_v.
//         x4d solves G(x4d) = F^d' - e2 / gamma3 - k3 e3 - f3, e3 = F - F^d; g3 = G'(x4d).
//   (W17) x5d = x4d' - (gamma3 / gamma4) g3 e3 - k4 e4             (eq. 17, unchanged)
//   (W21) u = (1/w^2) [w^2 x4 + 2 z w x5 + x5d' - (gamma4 / gamma5) e4 - k5 e5]   (eq. 21)
//
// V = k1 e1^2 / 2 + m e2^2 / 2 + gamma3 e3^2 / 2 + gamma4 e4^2 / 2 + gamma5 e5^2 / 2 then has
// V' = -k2 e2^2 - gamma3 k3 e3^2 - gamma4 k4 e4^2 - gamma5 k5 e5^2 (eq. 22's analogue) when the
// plant is the law's model (plus, with smoothed edges, gamma3 e3 c (phi(x4) - phi(x4d) -
// phi'(x4d) e4), as in the three-way law). gamma3 weighs a force error here: [m/N].
//
// Why G is eq. (3)'s form: with k_a = A beta_a / V_a, k_b = a beta_b / V_b and the roots
// rs_a = R(p_s - p_a), rc_a = R(p_a - p_t), rs_b = R(p_s - p_b), rc_b = R(p_b - p_t), (F1)-(F2)
// give, edge by edge (B's edges open with -x_v),
//   G / c = (x_v + d)+ (k_a rs_a + k_b rc_b) - (d - x_v)+ (k_a rc_a + k_b rs_b),
// which is eq. (3) / c with the roots RS = k_a rs_a + k_b rc_b and RC = k_a rc_a + k_b rs_b.
// So SmoothFlow / SmoothSpoolForFlow invert it unchanged (each edge's max(z, 0) a SoftPlus).
// The null is kept per chamber: each chamber's smoothed flow is less its value at that
// chamber's eq. (3) zero-flow spool (SmoothFlowAtNull), so both flows vanish where (F1), (F2)
// do; at rest (p_a + p_b = p_s + p_t) the two nulls coincide (four_way.h).
//
// Pressure guard: inside the flow model each chamber pressure is clamped to
// [p_t + guard (p_s - p_t), p_s - guard (p_s - p_t)] (as the three-way law's p_c), so RS, RC
// stay bounded away from 0. beta_eff, V and f3 use the unclamped pressures.
//
// Internal dynamics. The law steers x, v, F, x_v, x_v'; one pressure combination is left, e.g.
// the sum S = p_a + p_b. Linearised at rest with F held (so A dp_a = a dp_b), chamber
// capacitances C_a = V_a / beta_a, C_b = V_b / beta_b and pressure conductances
// K_ca = -dq_a/dp_a, K_cb = -dq_b/dp_b (> 0 for an underlapped valve, each
// c [(x_v + d)+ R'(p_s - p) + (d - x_v)+ R'(p - p_t)]), eliminating the spool from F' = 0 gives
//   dp_b' = -lambda dp_b,   lambda = (a K_ca + A K_cb) / (A C_b + a C_a) > 0,
// for any a <= A: the uncontrolled pressure decays to the rest value S = p_s + p_t (four_way.h)
// through the valve's conductances (example plant at mid-stroke: lambda = 6.405 1/s; the closed
// loop decays at 6.419 1/s). A
// critically lapped valve (d = 0, c_i = 0) has K_c = 0 at null: S is then only marginally
// stable at rest. Along motion with a = A the mirror identity q_b(x_v, p) = -q_a(x_v, p_s +
// p_t - p) keeps S = p_s + p_t a solution (q_a = A v = -q_b); with a < A the chambers need
// unequal flows A v and a v, so S moves with the velocity: in steady extension past the
// underlap p_b / (p_s - p_a) = (a/A)^2, in retraction (p_s - p_b) / p_a = (a/A)^2, and
// returns at the rate lambda when the motion stops (example, 2 Hz 20 mm sine: S falls by 140.5
// bar in extension, the formula's value; four_way_law_test.cpp measures both).
#pragma once

#include <array>

#include "core/backstepping_law.h"
#include "hydtune/four_way.h"

namespace hydtune {

// Gains for the example plant (models/four_way_example.json) sampled at 1 kHz, chosen by a grid
// over k1, k2, k3, gamma4 (sines of experiments/examples/four_way_backstepping.json, holds at
// 0.05, 0.15, 0.25 m from 0.5 mm off). gamma3 is the paper's 1e-10 per A^2 of the paper's rig
// (the same weight on a force error). The paper's gamma4 = 15e7 is wrong here: the e3-e4
// coupling has the frequency sqrt(k3 k4 + gamma3 g3^2 / gamma4), and this plant's g3 (3.3e10
// N/(s m) at rest) makes it 2.3e4 rad/s; gamma4 = 1e11 brings it to 300 rad/s (gamma5 keeps
// the paper's gamma4 / gamma5 = 1000). The paper's k1, k2 track the sines to 133 um RMS (the
// edges' smoothing offset, about c phi0 / (k3 k1)); k1 = 6.4e6 to 10 um. Neighbours are worse:
// k2 6000 or 12000, k3 300 or gamma4 2e11 limit-cycle (20-200 um) holding at 0.05 m.
inline BacksteppingGains FourWayDefaultGains() {
  BacksteppingGains g;
  g.k1 = 6.4e6;   // [N/m]
  g.k2 = 8000.0;  // [N s/m]
  g.k3 = 200.0;   // [1/s]
  g.k4 = 800.0;
  g.k5 = 800.0;
  g.gamma3 = 1e-10 / (1.14e-3 * 1.14e-3);  // [m/N]
  g.gamma4 = 1e11;
  g.gamma5 = 1e8;
  return g;
}

// State, reference x^d and derivatives 0..5, supply p_s and its rates, as LawInput.
template <class T>
struct FourWayLawInput {
  FourWayState<T> x;
  std::array<T, 6> r;
  T ps;
  std::array<T, 3> dps{};
};

// d/dt seeded along the model's four-way vector field (FourWayDerivatives' parts), the
// reference's and p_s's derivatives; x_v'' (the only rate that needs u) is not needed.
template <class T>
FourWayLawInput<Dual<T>> Lift(const LawModel& m, const FourWayLawInput<T>& in) {
  const auto& p = m.P<double>();
  const FourWayState<T>& x = in.x;
  FourWayLawInput<Dual<T>> o;
  o.x = {Dual<T>(x[kFwX], x[kFwV]),
         Dual<T>(x[kFwV], LoadAcceleration(p, x[kFwX], x[kFwV], FourWayForce(p, x[kPa], x[kPb]))),
         Dual<T>(x[kPa], PressureRateA(p, x[kFwX], x[kFwV], x[kPa], x[kPb], x[kFwXv], in.ps)),
         Dual<T>(x[kPb], PressureRateB(p, x[kFwX], x[kFwV], x[kPa], x[kPb], x[kFwXv], in.ps)),
         Dual<T>(x[kFwXv], x[kFwXvDot]), Dual<T>(x[kFwXvDot], T(0.0))};
  for (int k = 0; k < 6; ++k) o.r[k] = Dual<T>(in.r[k], k < 5 ? in.r[k + 1] : T(0.0));
  o.ps = Dual<T>(in.ps, in.dps[0]);
  for (int k = 0; k < 3; ++k) o.dps[k] = Dual<T>(in.dps[k], k < 2 ? in.dps[k + 1] : T(0.0));
  return o;
}

// (W9) [N].
template <class T>
T DesiredForce(const LawModel& m, const FourWayLawInput<T>& in) {
  const auto& p = m.P<double>();
  const T e1 = in.x[kFwX] - in.r[0], e2 = in.x[kFwV] - in.r[1];
  return -p.mass * p.gravity + FrictionForce(p, in.x[kFwV]) - m.g.k1 * e1 - m.g.k2 * e2 +
         p.mass * in.r[2];
}

// The parts of (W13) at a state: F' = f3 + c (phi(x_v; RS, RC) - phi0), phi SmoothFlow's.
template <class T>
struct FourWayForceRate {
  T f3;      // [N/s], F' with no metering flow
  T rs, rc;  // RS, RC [N sqrt(Pa) / m^3]
  T phi0;    // the per-chamber nulls k_a phi_a(x0_a) - k_b phi_b(x0_b) (0 unsmoothed)
};
template <class T>
FourWayForceRate<T> ForceRateParts(const LawModel& m, const FourWayLawInput<T>& in,
                                   double eps) {
  const auto& p = m.P<double>();
  const T &x = in.x[kFwX], &v = in.x[kFwV], &pa = in.x[kPa], &pb = in.x[kPb];
  const T ka = p.piston_area * EffectiveBulkModulus(p, pa) / VolumeA(p, x);
  const T kb = p.annulus_area * EffectiveBulkModulus(p, pb) / VolumeB(p, x);
  const T span = in.ps - p.tank_pressure;
  const T lo(p.tank_pressure + m.guard * span), hi(in.ps - m.guard * span);
  const T pag = Clamp(pa, lo, hi), pbg = Clamp(pb, lo, hi);
  const T rsa = SignedRoot(T(in.ps - pag), p.laminar_pressure);
  const T rca = SignedRoot(T(pag - p.tank_pressure), p.laminar_pressure);
  const T rsb = SignedRoot(T(in.ps - pbg), p.laminar_pressure);
  const T rcb = SignedRoot(T(pbg - p.tank_pressure), p.laminar_pressure);
  const T leak = p.leakage_internal * (pa - pb);
  FourWayForceRate<T> f{ka * (-p.piston_area * v - leak) - kb * (p.annulus_area * v + leak),
                        ka * rsa + kb * rcb, ka * rca + kb * rsb, T(0.0)};
  // B's flow in its own spool -x_v has the null SmoothFlowAtNull(d, rs_b, rc_b); as a function
  // of x_v it enters G with the sign -k_b.
  if (eps > 0.0)
    f.phi0 = ka * SmoothFlowAtNull(p.underlap, rsa, rca, eps) -
             kb * SmoothFlowAtNull(p.underlap, rsb, rcb, eps);
  return f;
}

// The law's force rate model at x_v [N/s] (the plant's (F4)-(F5) with the law's smoothed edges
// and guard): for the Lyapunov identity and the adaptive regressor's analogue.
template <class T>
T LawForceRate(const LawModel& m, const FourWayLawInput<T>& in, const T& xv) {
  const auto& p = m.P<double>();
  const double eps = m.FlowSmoothing();
  const FourWayForceRate<T> f = ForceRateParts(m, in, eps);
  if (eps > 0.0)
    return f.f3 + p.flow_coefficient * (SmoothFlow(p.underlap, f.rs, f.rc, xv, eps).phi - f.phi0);
  const T d = p.underlap;
  const T open = PositivePart(T(xv + d)) * f.rs - PositivePart(T(d - xv)) * f.rc;
  return f.f3 + p.flow_coefficient * open;
}

// (W13), given F^d and F^d'. Stage4's x3d, dx3d hold F^d [N], F^d' [N/s]; g3 [N/(s m)].
template <class T>
Stage4<T> FourWaySpoolDemand(const LawModel& m, const FourWayLawInput<T>& in, const T& fd,
                             const T& dfd) {
  const auto& p = m.P<double>();
  const T e2 = in.x[kFwV] - in.r[1];
  const T e3 = FourWayForce(p, in.x[kPa], in.x[kPb]) - fd;
  const T target = dfd - e2 / m.g.gamma3 - m.g.k3 * e3;  // wanted F'
  const double eps = m.FlowSmoothing();
  const FourWayForceRate<T> f = ForceRateParts(m, in, eps);
  const T q = (target - f.f3) / p.flow_coefficient;  // wanted G / c
  Stage4<T> s{fd, dfd, T(0.0), T(0.0)};
  // The metering edges see x_v + x_0 (the model's null offset, with the observer's flow offset).
  T xm;
  if (eps > 0.0) {
    xm = SmoothSpoolForFlow(p.underlap, f.rs, f.rc, T(q + f.phi0), eps);
    s.g3 = p.flow_coefficient * SmoothFlow(p.underlap, f.rs, f.rc, xm, eps).dphi;
  } else {
    xm = PiecewiseSpoolForFlow(p.underlap, f.rs, f.rc, q);
    s.g3 = p.flow_coefficient * SpoolGainPerC(p, f.rs, f.rc, xm);
  }
  s.x4d = xm - p.valve.null_offset;
  return s;
}

template <class T>
Stage4<T> FourWayStage4Analytic(const LawModel& m, const FourWayLawInput<T>& in) {
  const Dual<T> fd = DesiredForce(m, Lift(m, in));
  return FourWaySpoolDemand(m, in, fd.v, fd.d);
}

// The valve stages (W17), (W21) are eq. (17), (21) themselves (SpoolRateDemand, ControlFrom):
// they read e3 = x[kPc] - x3d, x_v and x_v' only, so they run on the three-way input with the
// force F in p_c's place (and F^d in x3d's).
template <class T>
LawInput<T> ValveStageInput(const LawModel& m, const FourWayLawInput<T>& in) {
  LawInput<T> o;
  o.x = {in.x[kFwX], in.x[kFwV], FourWayForce(m.P<double>(), in.x[kPa], in.x[kPb]), in.x[kFwXv],
         in.x[kFwXvDot]};
  o.r = in.r;
  o.ps = in.ps;
  o.dps = in.dps;
  return o;
}

template <class T>
Stage5<T> FourWayStage5Analytic(const LawModel& m, const FourWayLawInput<T>& in) {
  const Stage4<Dual<T>> lifted = FourWayStage4Analytic(m, Lift(m, in));
  const Stage4<T> s4{lifted.x3d.v, lifted.dx3d.v, lifted.x4d.v, lifted.g3.v};
  return SpoolRateDemand(m, ValveStageInput(m, in), s4, lifted.x4d.d);
}

// The whole four-way law with exact derivatives (Dual<Dual<Dual<double>>> at its deepest).
inline LawOutput FourWayAnalyticLaw(const LawModel& m, const FourWayLawInput<double>& in) {
  const Stage5<D1> lifted = FourWayStage5Analytic(m, Lift(m, in));
  const Stage5<double> s5{{lifted.s4.x3d.v, lifted.s4.dx3d.v, lifted.s4.x4d.v, lifted.s4.g3.v},
                          lifted.dx4d.v, lifted.x5d.v};
  return ControlFrom(m, ValveStageInput(m, in), s5, lifted.x5d.d);
}

}  // namespace hydtune
