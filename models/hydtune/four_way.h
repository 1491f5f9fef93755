// The four-way configuration: a matched, symmetric four-way (4/3) valve driving both
// chambers of a differential (a < A) or double-rod (a = A) cylinder. A positive spool opens
// P -> A and B -> T. The same PlantParams as the three-way plant (configuration kFourWay); the
// valve edges, the signed root R, the cavitation floor, friction, end stops and the spool
// dynamics are plant.h's, not copies. Templated on the scalar type, stateless, SI, gauge
// pressures [Pa].
//
//   (F1) q_a = c (x_v + d)+ R(p_s - p_a) - c (d - x_v)+ R(p_a - p_t)    = Flow(p_a, x_v)
//   (F2) q_b = c (d - x_v)+ R(p_s - p_b) - c (x_v + d)+ R(p_b - p_t)    = Flow(p_b, -x_v)
//   (F3) V_a = V_a0 + A (x - L),  V_b = V_b0 + a (L + stroke - x)
//   (F4) p_a' = beta_eff(p_a) / V_a (q_a - A v - c_i (p_a - p_b))
//   (F5) p_b' = beta_eff(p_b) / V_b (q_b + a v + c_i (p_a - p_b))
//   (F6) m v' = A p_a - a p_b - f_f(v) + m g + F_stop,  and eq. (4) for the spool.
#pragma once

#include <array>
#include <cmath>
#include <cstddef>

#include "hydtune/plant.h"

namespace hydtune {

// State of (F4)-(F6): x [m], v [m/s], p_a [Pa], p_b [Pa], x_v [m], x_v' [m/s].
inline constexpr std::size_t kFourWayStateSize = 6;
enum FourWayIndex : std::size_t { kFwX = 0, kFwV = 1, kPa = 2, kPb = 3, kFwXv = 4, kFwXvDot = 5 };
template <class T>
using FourWayState = std::array<T, kFourWayStateSize>;

// (F1): flow into chamber A [m^3/s].
template <class T, class P>
T FlowA(const PlantParams<P>& p, const T& pa, const T& xv, const T& ps) {
  return Flow(p, pa, xv, ps);
}

// (F2): flow into chamber B [m^3/s]. Its edges are A's with the spool mirrored, so (F1) holds
// for B with x_v -> -x_v; hence q_b(x_v, p) = -q_a(x_v, p_s + p_t - p) for the odd root R.
// A null offset x_0 moves the spool itself, so B's edges see -(x_v + x_0).
template <class T, class P>
T FlowB(const PlantParams<P>& p, const T& pb, const T& xv, const T& ps) {
  return MeteringFlow(p, pb, T(-(xv + p.valve.null_offset)), ps);
}

// (F3) [m^3].
template <class T, class P>
T VolumeA(const PlantParams<P>& p, const T& x) {
  return p.dead_volume_a + p.piston_area * (x - p.retracted_length);
}
template <class T, class P>
T VolumeB(const PlantParams<P>& p, const T& x) {
  return p.dead_volume_b + p.annulus_area * (p.retracted_length + p.stroke - x);
}

// Load force A p_a - a p_b [N], the left side of (F6).
template <class T, class P>
T FourWayForce(const PlantParams<P>& p, const T& pa, const T& pb) {
  return pa * p.piston_area - pb * p.annulus_area;
}

// (F4) and (F5) [Pa/s]. EffectiveBulkModulus is plant.h's floor (and entrained air, eq. (A1)),
// applied to each chamber.
template <class T, class P>
T PressureRateA(const PlantParams<P>& p, const T& x, const T& v, const T& pa, const T& pb,
                const T& xv, const T& ps) {
  return EffectiveBulkModulus(p, pa) / VolumeA(p, x) *
         (FlowA(p, pa, xv, ps) - p.piston_area * v - p.leakage_internal * (pa - pb));
}
template <class T, class P>
T PressureRateB(const PlantParams<P>& p, const T& x, const T& v, const T& pa, const T& pb,
                const T& xv, const T& ps) {
  return EffectiveBulkModulus(p, pb) / VolumeB(p, x) *
         (FlowB(p, pb, xv, ps) + p.annulus_area * v + p.leakage_internal * (pa - pb));
}

// The sixth-order vector field (F4)-(F6) with eq. (4), for command u [m] and supply p_s [Pa].
template <class T, class P>
FourWayState<T> FourWayDerivatives(const PlantParams<P>& p, const FourWayState<T>& s, const T& u,
                                   const T& ps) {
  return {s[kFwV], LoadAcceleration(p, s[kFwX], s[kFwV], FourWayForce(p, s[kPa], s[kPb])),
          PressureRateA(p, s[kFwX], s[kFwV], s[kPa], s[kPb], s[kFwXv], ps),
          PressureRateB(p, s[kFwX], s[kFwV], s[kPa], s[kPb], s[kFwXv], ps), s[kFwXvDot],
          SpoolAcceleration(p, s[kFwXv], s[kFwXvDot], u)};
}

// Flow the supply delivers to a four-way plant, eq. (S1) [m^3/s]: its two P edges, P -> A
// (open by x_v + x_0 + d) and P -> B (open by d - x_v - x_0).
template <class T, class P>
T FourWaySupplyFlow(const PlantParams<P>& p, const FourWayState<T>& s, const T& ps) {
  const T x = s[kFwXv] + p.valve.null_offset;
  return EdgeFlow(p.flow_coefficient, T(x + p.underlap), T(ps - s[kPa]), p.laminar_pressure) +
         EdgeFlow(p.flow_coefficient, T(p.underlap - x), T(ps - s[kPb]), p.laminar_pressure);
}

// As CheckDomain (plant.h), and also x < L + stroke + V_b0 / a, beyond which the rod-side
// volume (F3) vanishes (reachable only with modelled end stops).
template <class T>
DomainStatus CheckFourWayDomain(const PlantParams<T>& p, const FourWayState<T>& s) {
  using std::isfinite;
  for (const auto& v : s)
    if (!isfinite(v)) return DomainStatus::kNotFinite;
  const T ext = s[kFwX] - p.retracted_length;
  if (!(ext > T(0.0))) return DomainStatus::kRetracted;
  if (!(ext < p.stroke + p.dead_volume_b / p.annulus_area)) return DomainStatus::kExtended;
  if (!p.end_stops.modelled) {
    if (ext < p.end_stops.cushion) return DomainStatus::kRetractedStop;
    if (ext > p.stroke) return DomainStatus::kExtendedStop;
  }
  return DomainStatus::kOk;
}

// Undamped hydraulic natural frequency sqrt(beta (A^2 / V_a + a^2 / V_b) / m) [rad/s] at x.
template <class T>
T FourWayHydraulicNaturalFrequency(const PlantParams<T>& p, const T& x) {
  using std::sqrt;
  const T A = p.piston_area, a = p.annulus_area;
  return sqrt(p.bulk_modulus * (A * A / VolumeA(p, x) + a * a / VolumeB(p, x)) / p.mass);
}

// Chamber pressures at rest [Pa]. (F6) at rest: A p_a - a p_b = -m g; (F4), (F5) at rest need
// q_a = c_i (p_a - p_b) = -q_b at one spool, which the mirror identity of FlowB meets with
// p_a + p_b = p_s + p_t. Hence p_a = (a (p_s + p_t) - m g) / (A + a), p_b = p_s + p_t - p_a.
template <class T>
std::array<T, 2> FourWayStaticPressures(const PlantParams<T>& p, const T& ps) {
  const T sum = ps + p.tank_pressure;
  const T pa = (p.annulus_area * sum - p.mass * p.gravity) / (p.piston_area + p.annulus_area);
  return {pa, T(sum - pa)};
}

// The spool that holds both chambers at rest at p_a (with p_b = p_s + p_t - p_a): (F1) solved
// for q_a = c_i (p_a - p_b) by plant.h's SpoolForFlow. Needs p_t < p_a < p_s. Without internal
// leakage: d (R(p_a - p_t) - R(p_s - p_a)) / (R(p_a - p_t) + R(p_s - p_a)).
template <class T>
T FourWayNullSpool(const PlantParams<T>& p, const T& pa, const T& ps) {
  const T pb = ps + p.tank_pressure - pa;
  return SpoolForFlow(p, pa, ps, T(p.leakage_internal * (pa - pb)));
}

// The equilibrium at rest at position x.
template <class T>
FourWayState<T> FourWayEquilibrium(const PlantParams<T>& p, const T& x, const T& ps) {
  const auto [pa, pb] = FourWayStaticPressures(p, ps);
  return {x, T(0.0), pa, pb, FourWayNullSpool(p, pa, ps), T(0.0)};
}

}  // namespace hydtune
