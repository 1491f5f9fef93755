// The plant of Sirouspour & Salcudean, eqs. (1)-(6): a single-rod cylinder in a three-way valve
// configuration (rod side at supply pressure), a second-order servo valve, and a mass load.
//
// Written once, templated on the scalar type T, as stateless free functions over a parameter
// struct. The same code runs in double (simulate), in ceres::Jet (identify) and in nested
// hydtune::Dual (the backstepping law's exact derivatives). Write `using std::sqrt;` and call
// unqualified so that argument-dependent lookup finds the Jet and Dual overloads. The vector
// field (Derivatives and its terms) takes the parameters' scalar P apart from the state's T:
// P = T when the parameters are differentiated (identify), P = double when only the state is
// (the observer's Jacobian), so that no derivative of a constant is carried.
//
// All quantities are SI. Pressures are gauge pressures [Pa].
#pragma once

#include <array>
#include <cmath>
#include <cstddef>
#include <type_traits>

#include "hydtune/plant_fields.h"
#include "hydtune/scalar.h"

namespace hydtune {

// Friction, eq. (5)'s f_f(x2):
//   f_f(v) = b v + (F_c + F_s exp(-(v/v_s)^2)) tanh(v / v_eps).
// Linear in b, F_c and F_s, which the equation-error stage of identification relies on.
template <class T>
struct FrictionParams {
  T viscous{0.0};              // b     [N s/m]
  T coulomb{0.0};              // F_c   [N]
  T stribeck{0.0};             // F_s   [N], breakaway force in excess of F_c
  T stribeck_velocity{0.01};   // v_s   [m/s]
  T smoothing_velocity{1e-3};  // v_eps [m/s], tanh width that replaces sgn(v) (smooth for Ceres)
};

// Servo valve, eq. (4): x_v'' = -w_e^2 x_v - 2 z_e w_e x_v' + w_e^2 sat(u).
template <class T>
struct ValveParams {
  T natural_frequency{255.0};  // w_e [rad/s]
  T damping{0.6};              // z_e [-]
  T spool_limit{5e-3};         // |u| limit [m]; the one place the command saturation lives
  T delay{0.0};                // pure command delay (computation + transport) [s]
  // Null offset x_0 [m]: the metering edges see x_v + x_0 (Flow), so with x_0 != 0 the spool
  // passes no net flow away from x_v = 0 (a worn or mis-set valve null). A spool-position sensor
  // reads x_v itself. Written to a plant file only when nonzero (FieldInfo::WrittenIfNonzero).
  T null_offset{0.0};
  // Command deadband [m of command] on each side of null and total backlash (play) [m] between
  // the command and the spool's input: ValveDeadband, ValveBacklash. 0: none (the simulator
  // skips them). Written to a plant file only when nonzero.
  T deadband_positive{0.0};
  T deadband_negative{0.0};
  T backlash{0.0};
  // The electrical side: the signal (a current or a voltage, rated_signal in A or V, SI) that
  // opens the spool by rated_opening [m]; a command u [m] is the signal u / rated_opening *
  // rated_signal. 0 (and kNone): not given. Only the deploy runtime reads them (the command in
  // signal units); written to a plant file only when given.
  T rated_signal{0.0};
  T rated_opening{0.0};
  SignalUnit signal_unit{SignalUnit::kNone};  // what rated_signal is: not a field (a choice)
};

// End stops. The control-side chamber keeps `cushion` of length at full retraction, so the
// retracted stop sits at x - L = cushion and the extended stop at x - L = stroke.
// Not modelled: reaching a stop ends a simulation with a named error (exit 3).
// Modelled: a stiff one-sided spring-damper acts past each stop.
template <class T>
struct EndStopParams {
  bool modelled{false};
  T stiffness{1e9};  // [N/m]
  T damping{1e5};    // [N s/m]
  T cushion{5e-3};   // [m]
};

// Each field's plant-file key, dimension, bound and default-or-required status: plant_fields.h.
// Fields marked [3] belong to the three-way configuration only, [4] to the four-way one
// (four_way.h); the others mean the same in both.
template <class T>
struct PlantParams {
  Configuration configuration{Configuration::kThreeWay};  // "configuration" in a plant file
  T piston_area{1.14e-3};         // A     [m^2]  (four-way: chamber A, the cap side)
  T annulus_area{6.33e-4};        // a     [m^2]  (four-way: chamber B, the rod side; a <= A)
  T retracted_length{1.37};       // L     [m]  (eq. 2: V = A (x - L))
  T stroke{0.3};                  // [m], usable x - L range
  T dead_volume{0.0};             // V0    [m^3] [3], hoses and valve block: V = V0 + A (x - L)
  T dead_volume_a{0.0};           // V_a0  [m^3] [4], chamber A's hoses and valve block
  T dead_volume_b{0.0};           // V_b0  [m^3] [4], chamber B's
  T supply_pressure{10.342e6};    // p_s   [Pa], nominal (a run may drive p_s(t) instead)
  T tank_pressure{0.0};           // p_t   [Pa]
  T bulk_modulus{700e6};          // beta  [Pa]
  T flow_coefficient{1.5e-4};     // c = c_d w sqrt(2/rho) [m^2 / (s sqrt(Pa))], eq. (3)
  T underlap{55.4e-6};            // d     [m]
  T leakage{0.0};                 // c_l   [m^3 / (s Pa)] [3], eq. (1)
  T leakage_internal{0.0};        // c_i   [m^3 / (s Pa)] [4], laminar, across the piston A -> B
  T mass{30.0};                   // m     [kg]
  T gravity{9.81};                // g     [m/s^2], enters eq. (6) as +g (x along gravity)
  // Regularisation, documented in docs/model.md:
  T laminar_pressure{1e4};        // p_lam [Pa]: sgn(dp) sqrt|dp| -> dp (dp^2 + p_lam^2)^(-1/4)
  T cavitation_pressure{-1e5};    // p_cav [Pa] gauge: effective beta falls to 0 below p_cav
  T cavitation_width{5e4};        // [Pa]: beta_eff = beta (1 + tanh((p_c - p_cav) / width)) / 2
  // Rig effects (docs/model.md#rig-effects), each 0 by default (none), written only when nonzero:
  T air_fraction{0.0};            // eps [-]: free air by volume at atmospheric pressure
  T supply_droop{0.0};            // R [Pa s/m^3]: the supply's pressure drop per delivered flow
  T supply_time_constant{0.0};    // tau [s]: how fast the sag follows the flow
  ValveParams<T> valve;
  FrictionParams<T> friction;
  EndStopParams<T> end_stops;

  // Every field converted to the scalar U (the flag copied), through the field list.
  template <class U>
  PlantParams<U> Cast() const {
    PlantParams<U> o;
    o.configuration = configuration;
    o.valve.signal_unit = valve.signal_unit;
    VisitFields(*this, o, [](const FieldInfo&, const auto& from, auto& to) {
      to = static_cast<std::remove_reference_t<decltype(to)>>(from);
    });
    return o;
  }
};

// State of eq. (6): x1 = x [m], x2 = x' [m/s], x3 = p_c [Pa], x4 = x_v [m], x5 = x_v' [m/s].
inline constexpr std::size_t kStateSize = 5;
enum StateIndex : std::size_t { kX = 0, kV = 1, kPc = 2, kXv = 3, kXvDot = 4 };
template <class T>
using State = std::array<T, kStateSize>;

// sgn(dp) sqrt(|dp|) with a laminar zone of width p_lam around dp = 0: smooth (C-infinity), with
// slope 1/sqrt(p_lam) at 0, so Jets, duals and CVODE's Newton iteration stay finite. The relative
// deviation from the turbulent root is (p_lam/dp)^2 / 4 for |dp| >> p_lam (2.5e-5 at 1 MPa).
template <class T, class P>
T SignedRoot(const T& dp, const P& p_lam) {
  using std::sqrt;
  return dp / sqrt(sqrt(dp * dp + p_lam * p_lam));
}

template <class T>
T PositivePart(const T& z) {
  return z > T(0.0) ? z : T(0.0);
}

// One metering edge of eq. (3), c max(z, 0) R(dp) [m^3/s], evaluated as (c max(z, 0)) R(dp).
// In floating point a shut edge (c max(z, 0) = +-0) skips R's two square roots: the product is
// then the signed zero (c max(z, 0)) sgn(dp), which is what R(dp) gives whenever it is finite
// (dp finite and p_lam^2 > 0, so the root's radicand is positive), so the bits are the same.
template <class T, class P>
T EdgeFlow(const P& c, const T& z, const T& dp, const P& p_lam) {
  const T open = c * PositivePart(z);
  if constexpr (std::is_floating_point_v<T>) {
    using std::copysign;
    using std::isfinite;
    if (open == T(0.0) && isfinite(dp) && p_lam * p_lam > P(0.0))
      return open * copysign(T(1.0), dp);
  }
  return open * SignedRoot(dp, p_lam);
}

// Load flow into the control chamber, eq. (3) in all three regions [m^3/s]:
//   q_l = c max(x + d, 0) R(p_s - p_c) - c max(d - x, 0) R(p_c - p_t),  R = SignedRoot,
// at the metering position x = x_v + x_0 (x_0: the valve's null offset, 0 unless set).
// For 0 <= p_c <= p_s and p_t = 0 this is exactly eq. (3); outside that range the signed root
// lets p_c rise above p_s when a motion is braked (back-flow into supply). With x_0 = 0 the
// sum x_v + x_0 is x_v exactly (bit for bit once d is added), so plants without one are
// unchanged.
template <class T, class P>
T MeteringFlow(const PlantParams<P>& p, const T& pc, const T& x, const T& ps) {
  const P& c = p.flow_coefficient;
  const P& d = p.underlap;
  return EdgeFlow(c, T(x + d), T(ps - pc), p.laminar_pressure) -
         EdgeFlow(c, T(d - x), T(pc - p.tank_pressure), p.laminar_pressure);
}
template <class T, class P>
T Flow(const PlantParams<P>& p, const T& pc, const T& xv, const T& ps) {
  return MeteringFlow(p, pc, T(xv + p.valve.null_offset), ps);
}

// Inverse of eq. (3) in x_v for a required flow q [m^3/s] at given pressures. Eq. (3) is
// continuous and monotone in x_v when p_t < p_c < p_s; the caller guarantees that range (the
// controller clamps its pressure arguments, see backstepping.h).
template <class T, class P>
T SpoolForFlow(const PlantParams<P>& p, const T& pc, const T& ps, const T& q) {
  const P& c = p.flow_coefficient;
  const P& d = p.underlap;
  const T rs = SignedRoot(T(ps - pc), p.laminar_pressure);
  const T rc = SignedRoot(T(pc - p.tank_pressure), p.laminar_pressure);
  const P& x0 = p.valve.null_offset;
  if (q >= T(2.0) * c * d * rs) return q / (c * rs) - d - x0;   // x_v + x_0 > d
  if (q <= T(-2.0) * c * d * rc) return q / (c * rc) + d - x0;  // x_v + x_0 < -d
  return (q / c - d * (rs - rc)) / (rs + rc) - x0;              // underlap
}

// Control-side volume, eq. (2) with a dead volume: V = V0 + A (x - L) [m^3].
template <class T, class P>
T ControlVolume(const PlantParams<P>& p, const T& x) {
  return p.dead_volume + p.piston_area * (x - p.retracted_length);
}

// Atmospheric pressure [Pa]: gauge pressures p are absolute p + kAtmosphericPressure.
inline constexpr double kAtmosphericPressure = 101325.0;
// The absolute pressure below which the entrained-air term stops growing (EffectiveBulkModulus):
// p_abs^2 is replaced by p_abs^2 + kAirPressureFloor^2, a relative change of the air term of
// (kAirPressureFloor / p_abs)^2 (8e-5 at 1 MPa gauge), so that beta_eff stays finite and smooth
// through absolute vacuum, where the cavitation floor takes over anyway.
inline constexpr double kAirPressureFloor = 1e4;

// Entrained air, eq. (A1): 1 / beta_eff = 1 / beta + eps p_atm / p_abs^2 (free air of volume
// fraction eps at atmospheric pressure, compressed isothermally), as the divisor
// 1 + eps beta p_atm / (p_abs^2 + p_floor^2) of beta [-]. Exactly 1 for eps = 0.
template <class T, class P>
T AirDivisor(const PlantParams<P>& p, const T& pc) {
  const T pabs = pc + kAtmosphericPressure;
  return 1.0 + p.air_fraction * p.bulk_modulus * kAtmosphericPressure /
                   (pabs * pabs + kAirPressureFloor * kAirPressureFloor);
}

// Effective bulk modulus [Pa]: beta away from cavitation, beta/2 at p_cav, and exponentially
// small below it, so that a chamber being emptied holds its pressure near the cavitation floor
// (the fluid outgasses instead of carrying tension). It stays positive, so an inflow always
// raises p_c. Deviation from beta: 1e-10 relative at 12 widths above p_cav (0.5 MPa).
// With entrained air (air_fraction > 0) that is divided by AirDivisor, eq. (A1): beta falls at
// low pressure. Without, the division is skipped (the same bits).
template <class T, class P>
T EffectiveBulkModulus(const PlantParams<P>& p, const T& pc) {
  using std::tanh;
  const T z = (pc - p.cavitation_pressure) / p.cavitation_width;
  // 1 - tanh(20) < 1e-17: exact in double (fast path)
  const T beta = z > T(20.0) ? T(p.bulk_modulus) : T(p.bulk_modulus * (0.5 + 0.5 * tanh(z)));
  if (IsStructurallyZero(p.air_fraction)) return beta;
  return beta / AirDivisor(p, pc);
}

// Friction force f_f(v) [N], opposing motion (eq. 5).
template <class T, class P>
T FrictionForce(const PlantParams<P>& p, const T& v) {
  using std::exp;
  using std::tanh;
  const auto& f = p.friction;
  if (IsStructurallyZero(f.coulomb) && IsStructurallyZero(f.stribeck)) return f.viscous * v;
  const T r = v / f.stribeck_velocity;
  if constexpr (std::is_floating_point_v<T>) {
    // No Stribeck term: F_s exp(-r^2) is F_s itself (a signed zero times a value in [0, 1]),
    // so the exp is skipped, which for |v| > 27 v_s underflows through glibc's slow errno path.
    if (f.stribeck == T(0.0) && !std::isnan(r))
      return f.viscous * v + (f.coulomb + f.stribeck) * tanh(v / f.smoothing_velocity);
  }
  return f.viscous * v + (f.coulomb + f.stribeck * exp(-r * r)) * tanh(v / f.smoothing_velocity);
}

// p with the friction's tanh width v_eps replaced by `smoothing` [m/s] when it is > 0: a law's or
// an observer's own width (backstepping.h, observer.h), wider than the plant's so that a Coulomb
// term is not a steep damping at rest; p unchanged otherwise.
inline PlantParams<double> WithFrictionSmoothing(PlantParams<double> p, double smoothing) {
  if (smoothing > 0.0) p.friction.smoothing_velocity = smoothing;
  return p;
}

// End-stop contact force [N] along +x; zero unless the stops are modelled.
template <class T, class P>
T EndStopForce(const PlantParams<P>& p, const T& x, const T& v) {
  const auto& s = p.end_stops;
  if (!s.modelled) return T(0.0);
  const T ext = x - p.retracted_length;
  if (ext < s.cushion) {
    const T pen = s.cushion - ext;
    return PositivePart(T(s.stiffness * pen - s.damping * v));
  }
  if (ext > p.stroke) {
    const T pen = ext - p.stroke;
    return -PositivePart(T(s.stiffness * pen + s.damping * v));
  }
  return T(0.0);
}

// Net hydraulic force on the load, eq. (5) left side: p_c A - p_s a [N].
template <class T, class P>
T HydraulicForce(const PlantParams<P>& p, const T& pc, const T& ps) {
  return pc * p.piston_area - ps * p.annulus_area;
}

template <class T, class P>
T SaturateCommand(const PlantParams<P>& p, const T& u) {
  if (u > p.valve.spool_limit) return p.valve.spool_limit;
  if (u < -p.valve.spool_limit) return -p.valve.spool_limit;
  return u;
}

// Valve command deadband, eq. (V1) [m]: u - db+ for u > db+, u + db- for u < -db-, else 0.
template <class T, class P>
T ValveDeadband(const ValveParams<P>& v, const T& u) {
  if (u > v.deadband_positive) return u - v.deadband_positive;
  if (u < -v.deadband_negative) return u + v.deadband_negative;
  return T(0.0);
}

// Valve backlash, eq. (V2), the play operator of total width b [m]: the output stays at
// `previous` until the input moves more than b / 2 from it, then follows at that distance.
// Exact for a piecewise-constant input applied piece by piece (the held command).
template <class T, class P>
T ValveBacklash(const ValveParams<P>& v, const T& u, const T& previous) {
  const T half = 0.5 * v.backlash;
  if (u > previous + half) return u - half;
  if (u < previous - half) return u + half;
  return previous;
}

// Load acceleration for a hydraulic force F [N] on the piston (either configuration):
//   v' = (F - f_f(v) + m g + F_stop) / m.
template <class T, class P>
T LoadAcceleration(const PlantParams<P>& p, const T& x, const T& v, const T& force) {
  return (force - FrictionForce(p, v) + p.mass * p.gravity + EndStopForce(p, x, v)) / p.mass;
}

// Load acceleration, eq. (6) second line: x2' = (A p_c - a p_s - f_f(x2) + m g + F_stop) / m.
template <class T, class P>
T Acceleration(const PlantParams<P>& p, const T& x, const T& v, const T& pc, const T& ps) {
  return LoadAcceleration(p, x, v, HydraulicForce(p, pc, ps));
}

// Control pressure rate, eqs. (1)-(3):
//   p_c' = beta_eff / V (q_l + c_l (p_s - p_c) - A x').
template <class T, class P>
T PressureRate(const PlantParams<P>& p, const T& x, const T& v, const T& pc, const T& xv,
               const T& ps) {
  return EffectiveBulkModulus(p, pc) / ControlVolume(p, x) *
         (Flow(p, pc, xv, ps) + p.leakage * (ps - pc) - p.piston_area * v);
}

// Valve acceleration, eq. (4), with the command saturated here.
template <class T, class P>
T SpoolAcceleration(const PlantParams<P>& p, const T& xv, const T& xv_dot, const T& u) {
  const P& w = p.valve.natural_frequency;
  return w * w * (SaturateCommand(p, u) - xv) - T(2.0) * p.valve.damping * w * xv_dot;
}

// The fifth-order vector field of eq. (6) (with c_l, V0, friction and end stops) for command u
// [m] and supply pressure p_s [Pa].
template <class T, class P>
State<T> Derivatives(const PlantParams<P>& p, const State<T>& s, const T& u, const T& ps) {
  return {s[kV], Acceleration(p, s[kX], s[kV], s[kPc], ps),
          PressureRate(p, s[kX], s[kV], s[kPc], s[kXv], ps), s[kXvDot],
          SpoolAcceleration(p, s[kXv], s[kXvDot], u)};
}

// Flow the supply delivers to a three-way plant, eq. (S1) [m^3/s]: the P -> control edge of
// eq. (3), the rod side's -a v (it is at supply and gives back a v when extending), and the
// leakage c_l (p_s - p_c) to the control side.
template <class T, class P>
T SupplyFlow(const PlantParams<P>& p, const State<T>& s, const T& ps) {
  const T open = s[kXv] + p.valve.null_offset + p.underlap;
  return EdgeFlow(p.flow_coefficient, open, T(ps - s[kPc]), p.laminar_pressure) -
         p.annulus_area * s[kV] + p.leakage * (ps - s[kPc]);
}

// Supply sag, eq. (S2): tau s' = R q_s - s, over one sample of length h with q_s held, exactly:
// s(h) = e^(-h/tau) s(0) + (1 - e^(-h/tau)) R q_s [Pa]. tau = 0: s = R q_s at once.
template <class T, class P>
T SupplySagStep(const PlantParams<P>& p, const T& sag, const T& q_s, double h) {
  using std::exp;
  const T target = p.supply_droop * q_s;
  if (!(p.supply_time_constant > P(0.0))) return target;
  const T decay = exp(-h / p.supply_time_constant);
  return decay * sag + (1.0 - decay) * target;
}

// kExtended: the four-way plant's rod-side volume vanished (four_way.h).
enum class DomainStatus {
  kOk,
  kNotFinite,
  kRetracted,
  kRetractedStop,
  kExtendedStop,
  kExtended
};

// Where a state sits with respect to the model's domain. x <= L (V <= V0) is outside eq. (6);
// with unmodelled end stops, passing a stop is too.
template <class T>
DomainStatus CheckDomain(const PlantParams<T>& p, const State<T>& s) {
  using std::isfinite;
  for (const auto& v : s)
    if (!isfinite(v)) return DomainStatus::kNotFinite;
  const T ext = s[kX] - p.retracted_length;
  if (!(ext > T(0.0))) return DomainStatus::kRetracted;
  if (!p.end_stops.modelled) {
    if (ext < p.end_stops.cushion) return DomainStatus::kRetractedStop;
    if (ext > p.stroke) return DomainStatus::kExtendedStop;
  }
  return DomainStatus::kOk;
}

inline const char* DomainStatusName(DomainStatus d) {
  switch (d) {
    case DomainStatus::kOk: return "ok";
    case DomainStatus::kNotFinite: return "state is not finite";
    case DomainStatus::kRetracted: return "x <= L (control volume vanished, outside eq. (6))";
    case DomainStatus::kRetractedStop: return "retracted end stop reached (end stops not modelled)";
    case DomainStatus::kExtendedStop: return "extended end stop reached (end stops not modelled)";
    case DomainStatus::kExtended:
      return "x >= L + stroke + V_b0 / a (rod-side volume vanished, outside the four-way model)";
  }
  return "?";
}

// Static balance of eq. (5) at rest: p_c = (a p_s - m g) / A [Pa], about 0.53 p_s with the
// paper's values (docs/paper_corrections.md#conventions).
template <class T>
T StaticPressure(const PlantParams<T>& p, const T& ps) {
  return (ps * p.annulus_area - p.mass * p.gravity) / p.piston_area;
}

// Spool position that holds p_c constant at rest: q_l = -c_l (p_s - p_c). Without leakage this is
// the null spool x_v0 = d (sqrt(p_c) - sqrt(p_s - p_c)) / (sqrt(p_c) + sqrt(p_s - p_c)).
template <class T>
T NullSpool(const PlantParams<T>& p, const T& pc, const T& ps) {
  return SpoolForFlow(p, pc, ps, T(-p.leakage * (ps - pc)));
}

// The equilibrium at rest at position x: p_c from static balance, x_v at the null spool.
template <class T>
State<T> Equilibrium(const PlantParams<T>& p, const T& x, const T& ps) {
  const T pc = StaticPressure(p, ps);
  const T xv = NullSpool(p, pc, ps);
  return {x, T(0.0), pc, xv, T(0.0)};
}

// Undamped hydraulic natural frequency sqrt(beta A^2 / (m V)) [rad/s] at position x.
template <class T>
T HydraulicNaturalFrequency(const PlantParams<T>& p, const T& x) {
  using std::sqrt;
  return sqrt(p.bulk_modulus * p.piston_area * p.piston_area / (p.mass * ControlVolume(p, x)));
}

}  // namespace hydtune
