// An independent reference for the backstepping law's exact derivatives: Richardson-extrapolated
// central differences along the model's flow, in long double, nested level by level. Shared by
// backstepping_test.cpp and backstepping_smooth_test.cpp.
#pragma once

#include <cstddef>
#include <functional>

#include "core/backstepping_law.h"
#include "core/four_way_law.h"

namespace hydtune::law_fd {

using LD = long double;

inline LawInput<LD> ToLongDouble(const LawInput<double>& in) {
  LawInput<LD> o;
  for (std::size_t i = 0; i < kStateSize; ++i) o.x[i] = in.x[i];
  for (int k = 0; k < 6; ++k) o.r[k] = in.r[k];
  o.ps = in.ps;
  for (int k = 0; k < 3; ++k) o.dps[k] = in.dps[k];
  return o;
}

inline FourWayLawInput<LD> ToLongDouble(const FourWayLawInput<double>& in) {
  FourWayLawInput<LD> o;
  for (std::size_t i = 0; i < kFourWayStateSize; ++i) o.x[i] = in.x[i];
  for (int k = 0; k < 6; ++k) o.r[k] = in.r[k];
  o.ps = in.ps;
  for (int k = 0; k < 3; ++k) o.dps[k] = in.dps[k];
  return o;
}

// The input moved by s seconds along the tangent of the model's flow (and the reference and
// p_s along their derivatives). Only the first derivative at s = 0 is used, which the tangent
// gives exactly.
inline LawInput<LD> Along(const LawModel& m, const LawInput<LD>& in, LD s) {
  const auto& p = m.P<LD>();
  const State<LD>& x = in.x;
  LawInput<LD> o = in;
  o.x[kX] += s * x[kV];
  o.x[kV] += s * Acceleration(p, x[kX], x[kV], x[kPc], in.ps);
  o.x[kPc] += s * PressureRate(p, x[kX], x[kV], x[kPc], x[kXv], in.ps);
  o.x[kXv] += s * x[kXvDot];
  for (int k = 0; k < 5; ++k) o.r[k] += s * in.r[k + 1];
  o.ps += s * in.dps[0];
  for (int k = 0; k < 2; ++k) o.dps[k] += s * in.dps[k + 1];
  return o;
}

// The four-way input moved along the four-way model's flow (four_way_law_test.cpp).
inline FourWayLawInput<LD> Along(const LawModel& m, const FourWayLawInput<LD>& in, LD s) {
  const auto& p = m.P<LD>();
  const FourWayState<LD>& x = in.x;
  FourWayLawInput<LD> o = in;
  o.x[kFwX] += s * x[kFwV];
  o.x[kFwV] += s * LoadAcceleration(p, x[kFwX], x[kFwV], FourWayForce(p, x[kPa], x[kPb]));
  o.x[kPa] += s * PressureRateA(p, x[kFwX], x[kFwV], x[kPa], x[kPb], x[kFwXv], in.ps);
  o.x[kPb] += s * PressureRateB(p, x[kFwX], x[kFwV], x[kPa], x[kPb], x[kFwXv], in.ps);
  o.x[kFwXv] += s * x[kFwXvDot];
  for (int k = 0; k < 5; ++k) o.r[k] += s * in.r[k + 1];
  o.ps += s * in.dps[0];
  for (int k = 0; k < 2; ++k) o.dps[k] += s * in.dps[k + 1];
  return o;
}

using Fn = std::function<LD(const LawInput<LD>&)>;
using FourWayFn = std::function<LD(const FourWayLawInput<LD>&)>;

// d/dt g along the flow. order 4: Richardson on central differences at h and h/2 (error
// O(h^4)); order 6: at h, h/2 and h/4 (O(h^6)), for the smooth law near its edges, where x4d
// crosses the smoothing length eps in a few tens of microseconds.
template <class In>
LD Rate(const LawModel& m, const std::function<LD(const In&)>& g, const In& in, LD h, int order) {
  auto central = [&](LD hh) { return (g(Along(m, in, hh)) - g(Along(m, in, -hh))) / (2 * hh); };
  if (order == 6) return (64 * central(h / 4) - 20 * central(h / 2) + central(h)) / 45;
  return (4 * central(h / 2) - central(h)) / 3;
}

struct Reference {
  LD dx3d, dx4d, dx5d;
};

inline Reference FiniteDifferences(const LawModel& m, const LawInput<LD>& in, LD h, int order = 4) {
  const Fn x3d = [&](const LawInput<LD>& i) { return DesiredPressure(m, i); };
  const Fn x4d = [&](const LawInput<LD>& i) {
    return SpoolDemand(m, i, DesiredPressure(m, i), Rate(m, x3d, i, h, order)).x4d;
  };
  const Fn x5d = [&](const LawInput<LD>& i) {
    const Stage4<LD> s4 = SpoolDemand(m, i, DesiredPressure(m, i), Rate(m, x3d, i, h, order));
    return SpoolRateDemand(m, i, s4, Rate(m, x4d, i, h, order)).x5d;
  };
  return {Rate(m, x3d, in, h, order), Rate(m, x4d, in, h, order), Rate(m, x5d, in, h, order)};
}

// The four-way law's F^d', x4d', x5d' (in Reference's dx3d, dx4d, dx5d).
inline Reference FiniteDifferences(const LawModel& m, const FourWayLawInput<LD>& in, LD h,
                                   int order = 4) {
  const FourWayFn fd = [&](const FourWayLawInput<LD>& i) { return DesiredForce(m, i); };
  const FourWayFn x4d = [&](const FourWayLawInput<LD>& i) {
    return FourWaySpoolDemand(m, i, DesiredForce(m, i), Rate(m, fd, i, h, order)).x4d;
  };
  const FourWayFn x5d = [&](const FourWayLawInput<LD>& i) {
    const Stage4<LD> s4 = FourWaySpoolDemand(m, i, DesiredForce(m, i), Rate(m, fd, i, h, order));
    return SpoolRateDemand(m, ValveStageInput(m, i), s4, Rate(m, x4d, i, h, order)).x5d;
  };
  return {Rate(m, fd, in, h, order), Rate(m, x4d, in, h, order), Rate(m, x5d, in, h, order)};
}

}  // namespace hydtune::law_fd
