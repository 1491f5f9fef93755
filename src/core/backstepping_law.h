// The backstepping law of Sirouspour & Salcudean, eqs. (9), (13), (17), (21), templated on the
// scalar type, with the typo corrections of docs/paper_corrections.md.
//
// The law's flow model (FlowVariant::kExact) is eq. (3) with its two metering edges smoothed
// (SoftPlus), so that x4d, g3 and the command are C-infinity functions of the state where x4d
// crosses +-d; eq. (3)'s piecewise-linear form made u jump there (by up to millimetres for a
// millipascal of p_c). The guard clamp of p_c (2 % and 98 % of p_s) remains a kink.
//
// Its virtual-control derivatives x3d', x4d', x5d' in "analytic" mode are exact time derivatives
// along the model's vector field (and through the reference's derivatives): the same functions
// evaluated on nested forward-mode duals. Lift() seeds each state's derivative with the model's
// vector field computed at the (possibly already dual) state itself, so nesting composes: the
// chain x5d' -> x4d' -> x3d' runs on Dual<Dual<Dual<double>>> at its deepest.
//
// The model vector field is the plant's own (models/hydtune/plant.h), with the controller's
// parameter copy: for the adaptive law, beta = theta1 and c = theta2 / theta1 (certainty
// equivalence).
#pragma once

#include <algorithm>
#include <array>
#include <tuple>

#include "hydtune/dual.h"
#include "hydtune/plant.h"

namespace hydtune {

// Paper Section 4 simulation gains as defaults.
struct BacksteppingGains {
  double k1 = 400000.0;  // [N/m]
  double k2 = 4000.0;    // [N s/m]
  double k3 = 400.0;     // [1/s]
  double k4 = 800.0;     // [1/s]
  double k5 = 800.0;     // [1/s]
  double gamma3 = 1e-10; // [m^2/(N s)... weights of the Lyapunov function (23)]
  double gamma4 = 15e7;
  double gamma5 = 15e4;
};

// "paper": eq. (6)'s approximation q ~ c x_v (sqrt(p_s - p_c) + sqrt(p_c)) with the region taken
//          from the measured x_v; x4d jumps where x_v crosses +-d.
// "exact": eq. (3) with its underlap offset terms, each metering edge's max(z, 0) replaced by the
//          softplus SoftPlus(z, eps) (LawModel::flow_smoothing), less its value at eq. (3)'s
//          null spool (so both have the same null); the law's q(x_v) is C-infinity and strictly
//          increasing, x4d inverts it by Newton (SmoothSpoolForFlow) and g3 is its slope at x4d.
//          u and x3d'..x5d' are then continuous along the closed loop where x4d crosses +-d.
//          With flow_smoothing < 0: the piecewise-linear eq. (3) and its exact inverse (the law
//          before smoothing; u jumps where x4d crosses +-d).
enum class FlowVariant { kPaper, kExact };

// Default smoothing length of the law's metering edges: kFlowSmoothingFraction of the larger of
// the underlap d and kMinLapForSmoothing times the spool limit, so that eps > 0 for a
// critically lapped valve (d = 0) too; for the paper's rig, eps = d = 55.4 um.
//   Cost: the model error against eq. (3) is 0.42 % of full scale at most (near x_v = -+d),
//   and the underlap's centre gain is (1 + d/sqrt(d^2 + eps^2)) / 2 = 85 % of eq. (3)'s; the
//   null spool is eq. (3)'s (SmoothFlowAtNull). See backstepping_smooth_test.cpp.
//   Why not smaller: the command's bend where x4d crosses an edge scales as x4d'^2 / eps, and
//   at 1 kHz a d/2 bend still kicks the paper's gains into saturation bursts; at rest the
//   sampled loop's spectral radius falls with eps (2 kHz: 1.027 unsmoothed, 1.000 at d/2, 0.968
//   at d). Why not larger: the model error grows with eps (the fig. 9 rig-conditions ratio to
//   PD: 0.876 unsmoothed, 0.910 at d, 0.942 at 2d). The paper-gain experiments at 1 kHz and
//   the adaptive case 1 are chaotic in eps (0.5 d and 0.6 d lose claims, d keeps them all).
inline constexpr double kFlowSmoothingFraction = 1.0;
inline constexpr double kMinLapForSmoothing = 0.01;
// SmoothSpoolForFlow's Newton steps from the piecewise inverse: kFlowNewtonSteps on the primal in
// double (from anywhere in the guarded operating range it has converged to rounding after 6;
// backstepping_smooth_test.cpp), then kFlowNewtonDualSteps in T. From a converged primal, a
// step in the dual algebra takes derivatives correct through order k to order 2k + 1 (0, 1, 3),
// so two make the implicit function's derivatives exact through third order (D3 and below).
inline constexpr int kFlowNewtonSteps = 6;
inline constexpr int kFlowNewtonDualSteps = 2;

using D1 = Dual<double>;
using D2 = Dual<D1>;
using D3 = Dual<D2>;

// The controller's model. The nested derivatives differentiate the state, never a parameter, so
// every level reads the double parameters (no zero derivative carried through D1..D3); the
// long double copy is the finite-difference reference's (tests/unit/law_finite_differences.h).
struct LawModel {
  std::tuple<PlantParams<double>, PlantParams<long double>> params;
  BacksteppingGains g;
  FlowVariant flow = FlowVariant::kExact;
  // g3 guard: inside the flow model the pressures are clamped to
  // [p_t + guard (p_s - p_t), p_s - guard (p_s - p_t)], so g3 > 0 stays bounded away from 0 as
  // p_c -> p_t or p_s (a vanishing g3 would divide by zero in eq. (13)).
  double guard = 0.02;
  // eps [m]: smoothing length of the metering edges in the exact flow model (SoftPlus).
  // 0: the default, kFlowSmoothingFraction * max(d, kMinLapForSmoothing * spool limit);
  // < 0: off (the piecewise-linear eq. (3), whose g3 jumps at x_v = +-d).
  double flow_smoothing = 0.0;

  // The smoothing length in use [m]: > 0, or 0 when smoothing is off.
  double FlowSmoothing() const {
    if (flow_smoothing < 0.0) return 0.0;
    if (flow_smoothing > 0.0) return flow_smoothing;
    const auto& p = P<double>();
    return kFlowSmoothingFraction *
           std::max(p.underlap, kMinLapForSmoothing * p.valve.spool_limit);
  }

  void SetPlant(const PlantParams<double>& p) {
    params = {p, p.Cast<long double>()};
  }
  // Adaptive estimates: theta1 = beta, theta2 = beta c.
  void SetHydraulics(double theta1, double theta2) {
    std::apply([&](auto&... p) { ((p.bulk_modulus = theta1, p.flow_coefficient = theta2 / theta1), ...); },
               params);
  }
  template <class T>
  const PlantParams<T>& P() const {
    return std::get<PlantParams<T>>(params);
  }
};

// State, reference x^d with derivatives 0..5 [m, m/s, ...], supply pressure p_s [Pa] and its
// derivatives p_s', p_s'', p_s''' [Pa/s^k] (0 unless the caller has a supply rate estimate).
// u needs p_s''': x3d contains (a/A) p_s (eq. 9), and u contains x3d''' through x5d'.
template <class T>
struct LawInput {
  State<T> x;
  std::array<T, 6> r;
  T ps;
  std::array<T, 3> dps{};
};

// d/dt seeded along the model's vector field, the reference's derivatives and p_s's (p_s'''' = 0,
// which no level reaches). x5' (the only rate that needs u) is never needed: the virtual
// controls x3d..x5d depend on x1..x4 only (strict-feedback form), so its seed is zero.
template <class T>
LawInput<Dual<T>> Lift(const LawModel& m, const LawInput<T>& in) {
  const auto& p = m.P<double>();
  const State<T>& x = in.x;
  LawInput<Dual<T>> o;
  o.x = {Dual<T>(x[kX], x[kV]), Dual<T>(x[kV], Acceleration(p, x[kX], x[kV], x[kPc], in.ps)),
         Dual<T>(x[kPc], PressureRate(p, x[kX], x[kV], x[kPc], x[kXv], in.ps)),
         Dual<T>(x[kXv], x[kXvDot]), Dual<T>(x[kXvDot], T(0.0))};
  for (int k = 0; k < 6; ++k) o.r[k] = Dual<T>(in.r[k], k < 5 ? in.r[k + 1] : T(0.0));
  o.ps = Dual<T>(in.ps, in.dps[0]);
  for (int k = 0; k < 3; ++k) o.dps[k] = Dual<T>(in.dps[k], k < 2 ? in.dps[k + 1] : T(0.0));
  return o;
}

// Eq. (9), corrected (m x2d' for m x1d', docs/paper_corrections.md#eq-9):
//   x3d = (1/A) [a p_s - m g + f_f(x2) + k1 (x1d - x1) + k2 (x2d - x2) + m x2d'].
template <class T>
T DesiredPressure(const LawModel& m, const LawInput<T>& in) {
  const auto& p = m.P<double>();
  const T e1 = in.x[kX] - in.r[0], e2 = in.x[kV] - in.r[1];
  return (p.annulus_area * in.ps - p.mass * p.gravity + FrictionForce(p, in.x[kV]) -
          m.g.k1 * e1 - m.g.k2 * e2 + p.mass * in.r[2]) /
         p.piston_area;
}

template <class T>
T Clamp(const T& v, const T& lo, const T& hi) {
  return v < lo ? lo : (v > hi ? hi : v);
}

// Spool gain dq/dx_v / c in the region of `xv_region` (eq. 3, or eq. 26 times A (x1 - L)).
template <class T, class P>
T SpoolGainPerC(const PlantParams<P>& p, const T& rs, const T& rc, const T& xv_region) {
  if (xv_region > p.underlap) return rs;
  if (xv_region < -p.underlap) return rc;
  return rs + rc;
}

// Smooth positive part of the metering-edge opening z [m]: sp(z) = (z + sqrt(z^2 + eps^2)) / 2,
// which is C-infinity, strictly positive, convex and increasing, with
// max(z, 0) < sp(z) <= max(z, 0) + eps/2 (the excess is eps/2 at z = 0 and about eps^2 / (4 |z|)
// far from it). Returns sp and r = sqrt(z^2 + eps^2), since sp'(z) = sp / r. The z <= 0 branch
// is the same function written without the cancellation.
template <class T>
struct SoftPlusValue {
  T sp, r;
};
template <class T>
SoftPlusValue<T> SoftPlus(const T& z, double eps) {
  using std::sqrt;
  const T r = sqrt(z * z + eps * eps);
  return {z > T(0.0) ? T(0.5 * (z + r)) : T(0.5 * eps * eps / (r - z)), r};
}

// The law's flow per c [m sqrt(Pa)] and its slope in x_v [sqrt(Pa)]:
//   phi(x_v) = sp(x_v + d) rs - sp(d - x_v) rc,
//   phi'(x_v) = sp'(x_v + d) rs + sp'(d - x_v) rc > 0,
// i.e. eq. (3) / c with smoothed edges, at the roots rs = R(p_s - p_c), rc = R(p_c - p_t) > 0.
template <class T>
struct SmoothFlowPerC {
  T phi, dphi;
};
template <class T, class L>
SmoothFlowPerC<T> SmoothFlow(const L& d, const T& rs, const T& rc, const T& xv, double eps) {
  const SoftPlusValue<T> s = SoftPlus(T(xv + d), eps), c = SoftPlus(T(d - xv), eps);
  return {s.sp * rs - c.sp * rc, s.sp / s.r * rs + c.sp / c.r * rc};
}

// phi at eq. (3)'s zero-flow spool x0 = d (rc - rs) / (rs + rc) (inside the underlap). The law's
// model is phi - phi(x0): without it the smoothing would move the null spool (at the static
// pressure by 0.20 um at eps = d/2, 0.70 um at d), and a law holding still would hold the load
// off target (0.92 um with the paper's gains at 5 kHz and eps = d; 7..23 um with the gains a
// 1 kHz tune found at d/2). C-infinity in the pressures, like phi.
template <class T, class L>
T SmoothFlowAtNull(const L& d, const T& rs, const T& rc, double eps) {
  return SmoothFlow(d, rs, rc, T(d * (rc - rs) / (rs + rc)), eps).phi;
}

// Exact inverse of eq. (3) / c in x_v at fixed roots: the three linear pieces (as SpoolForFlow).
template <class T, class L>
T PiecewiseSpoolForFlow(const L& d, const T& rs, const T& rc, const T& q_per_c) {
  if (q_per_c >= T(2.0) * d * rs) return q_per_c / rs - d;   // x_v > d
  if (q_per_c <= T(-2.0) * d * rc) return q_per_c / rc + d;  // x_v < -d
  return (q_per_c - d * (rs - rc)) / (rs + rc);              // underlap
}

// x_v with phi(x_v) = q_per_c [m]: Newton from the piecewise inverse, the primal in double, then
// steps in T itself, so that nested duals carry the exact derivatives of the implicit function
// (x' = (q' - phi_t) / phi', and so on). phi is strictly increasing: the root is unique.
template <class T, class L>
T SmoothSpoolForFlow(const L& d, const T& rs, const T& rc, const T& q_per_c, double eps) {
  const double dv = Value(d), rsv = Value(rs), rcv = Value(rc), qv = Value(q_per_c);
  double xv = PiecewiseSpoolForFlow(dv, rsv, rcv, qv);
  for (int i = 0; i < kFlowNewtonSteps; ++i) {
    const SmoothFlowPerC<double> f = SmoothFlow(dv, rsv, rcv, xv, eps);
    xv -= (f.phi - qv) / f.dphi;
  }
  T x(xv);
  for (int i = 0; i < kFlowNewtonDualSteps; ++i) {
    const SmoothFlowPerC<T> f = SmoothFlow(d, rs, rc, x, eps);
    x -= (f.phi - q_per_c) / f.dphi;
  }
  return x;
}

// The law's own flow model at (p_c, x_v, p_s) [m^3/s], unclamped: c (phi(x_v) - phi(x0)), eq. (3)
// with the smoothed edges and eq. (3)'s null (or eq. (3) itself when smoothing is off). For a
// regressor that must match the law's model, as the adaptive law's Y2 of eq. (24).
inline double LawFlow(const LawModel& m, double pc, double xv, double ps) {
  const auto& p = m.P<double>();
  const double eps = m.FlowSmoothing();
  if (!(eps > 0.0)) return Flow(p, pc, xv, ps);
  const double rs = SignedRoot(ps - pc, p.laminar_pressure);
  const double rc = SignedRoot(pc - p.tank_pressure, p.laminar_pressure);
  return p.flow_coefficient * (SmoothFlow(p.underlap, rs, rc, xv, eps).phi -
                               SmoothFlowAtNull(p.underlap, rs, rc, eps));
}

template <class T>
struct Stage4 {
  T x3d, dx3d, x4d, g3;  // g3 = d(p_c')/d(x_v) at x4d [Pa/(s m)]
};

// Eq. (13): x4d = (1/g3) (-f3 + x3d' - A e2 / gamma3 - k3 e3), given x3d and x3d'.
template <class T>
Stage4<T> SpoolDemand(const LawModel& m, const LawInput<T>& in, const T& x3d, const T& dx3d) {
  using std::sqrt;
  const auto& p = m.P<double>();
  const T e2 = in.x[kV] - in.r[1], e3 = in.x[kPc] - x3d;
  const T target = dx3d - p.piston_area * e2 / m.g.gamma3 - m.g.k3 * e3;  // wanted p_c'
  const T V = ControlVolume(p, in.x[kX]);
  const T beta = EffectiveBulkModulus(p, in.x[kPc]);
  const T span = in.ps - p.tank_pressure;
  const T pcg = Clamp(in.x[kPc], T(p.tank_pressure + m.guard * span), T(in.ps - m.guard * span));
  const T rs = SignedRoot(T(in.ps - pcg), p.laminar_pressure);
  const T rc = SignedRoot(T(pcg - p.tank_pressure), p.laminar_pressure);
  // f3: the pressure rate with the spool at 0 flow gain (piston motion and leakage), eq. (6).
  const T f3 = beta / V * (p.leakage * (in.ps - in.x[kPc]) - p.piston_area * in.x[kV]);
  Stage4<T> s{x3d, dx3d, T(0.0), T(0.0)};
  if (m.flow == FlowVariant::kExact) {
    const T q_req = (target - f3) * V / beta;
    const double eps = m.FlowSmoothing();
    // The metering edges see x_v + x_0 (the model's null offset): x4d is the spool position
    // that puts them at the opening the flow needs.
    const double x0 = p.valve.null_offset;
    if (eps > 0.0) {
      const T phi0 = SmoothFlowAtNull(p.underlap, rs, rc, eps);
      const T xm = SmoothSpoolForFlow(p.underlap, rs, rc, T(q_req / p.flow_coefficient + phi0), eps);
      s.g3 = beta / V * p.flow_coefficient * SmoothFlow(p.underlap, rs, rc, xm, eps).dphi;
      s.x4d = xm - x0;
    } else {
      s.x4d = SpoolForFlow(p, pcg, in.ps, q_req);
      s.g3 = beta / V * p.flow_coefficient * SpoolGainPerC(p, rs, rc, T(s.x4d + x0));
    }
  } else {
    s.g3 = beta / V * p.flow_coefficient * SpoolGainPerC(p, rs, rc, in.x[kXv]);
    s.x4d = (target - f3) / s.g3;
  }
  return s;
}

template <class T>
Stage4<T> Stage4Analytic(const LawModel& m, const LawInput<T>& in) {
  const Dual<T> x3d = DesiredPressure(m, Lift(m, in));
  return SpoolDemand(m, in, x3d.v, x3d.d);
}

template <class T>
struct Stage5 {
  Stage4<T> s4;
  T dx4d, x5d;
};

// Eq. (17): x5d = x4d' - (gamma3/gamma4) g3 e3 - k4 e4, given x4d'.
template <class T>
Stage5<T> SpoolRateDemand(const LawModel& m, const LawInput<T>& in, const Stage4<T>& s4,
                          const T& dx4d) {
  const T e3 = in.x[kPc] - s4.x3d, e4 = in.x[kXv] - s4.x4d;
  return {s4, dx4d, dx4d - (m.g.gamma3 / m.g.gamma4) * s4.g3 * e3 - m.g.k4 * e4};
}

template <class T>
Stage5<T> Stage5Analytic(const LawModel& m, const LawInput<T>& in) {
  const Stage4<Dual<T>> lifted = Stage4Analytic(m, Lift(m, in));
  const Stage4<T> s4{lifted.x3d.v, lifted.dx3d.v, lifted.x4d.v, lifted.g3.v};
  return SpoolRateDemand(m, in, s4, lifted.x4d.d);
}

struct LawOutput {
  double u;                         // eq. (21) [m]
  double x3d, x4d, x5d;             // virtual controls
  double dx3d, dx4d, dx5d;          // their time derivatives
  double g3;
};

// Eq. (21): u = (1/g5) [-f5 + x5d' - (gamma4/gamma5) e4 - k5 e5], g5 = w^2,
// f5 = -w^2 x4 - 2 z w x5, given x5d'.
inline LawOutput ControlFrom(const LawModel& m, const LawInput<double>& in, const Stage5<double>& s5,
                             double dx5d) {
  const auto& p = m.P<double>();
  const double w = p.valve.natural_frequency, z = p.valve.damping;
  const double e4 = in.x[kXv] - s5.s4.x4d, e5 = in.x[kXvDot] - s5.x5d;
  const double f5 = -w * w * in.x[kXv] - 2.0 * z * w * in.x[kXvDot];
  const double u = (-f5 + dx5d - (m.g.gamma4 / m.g.gamma5) * e4 - m.g.k5 * e5) / (w * w);
  return {u, s5.s4.x3d, s5.s4.x4d, s5.x5d, s5.s4.dx3d, s5.dx4d, dx5d, s5.s4.g3};
}

// The whole law with exact derivatives (analytic mode).
inline LawOutput AnalyticLaw(const LawModel& m, const LawInput<double>& in) {
  const Stage5<D1> lifted = Stage5Analytic(m, Lift(m, in));
  const Stage5<double> s5{{lifted.s4.x3d.v, lifted.s4.dx3d.v, lifted.s4.x4d.v, lifted.s4.g3.v},
                          lifted.dx4d.v, lifted.x5d.v};
  return ControlFrom(m, in, s5, lifted.x5d.d);
}

}  // namespace hydtune
