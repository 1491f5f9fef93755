// Compensation of the valve's command deadband and backlash, as a valve amplifier's overlap
// compensation does. The command the law computes, u, is what the spool's input should be; the
// command that leaves, u_out, is chosen so that the valve's input maps, deadband (eq. V1) then
// backlash (eq. V2) in models/hydtune/plant.h, give u back:
//   backlash b:   v = u + b/2 (u > y),  u - b/2 (u < y),  the previous v (u = y)      eq. (C2)
//                 with y the play's output (the previous u), which then becomes u;
//   deadband d±:  u_out = v + d_+ (v > 0),  v - d_- (v < 0),  0 (v = 0)               eq. (C1)
// A compensation larger than the valve's jumps the spool's input by the difference at each
// sign change (deadband) or reversal (backlash) of u; a smaller one leaves the difference.
//
// It wraps any controller: the inner one computes u as for a valve without deadband or play and
// is told (CommandApplied) the spool input the applied command gives under the compensated maps.
// For the sampled-data check (FreezeForLinearization) the wrapper passes u through: the check
// linearises the compensated loop as the loop without deadband and play, which it is when the
// compensation matches the valve (neither map is smooth, and neither is linearised).
#pragma once

#include <memory>

#include "core/controller.h"

namespace hydtune {

struct ValveCompensation {
  double deadband_positive = 0.0;  // d_+ [m], >= 0
  double deadband_negative = 0.0;  // d_- [m], >= 0
  double backlash = 0.0;           // b [m], >= 0 (the play's total width)
  bool on() const { return deadband_positive > 0.0 || deadband_negative > 0.0 || backlash > 0.0; }
};

// eq. (C1).
inline double CompensateDeadband(const ValveCompensation& d, double v) {
  if (v > 0.0) return v + d.deadband_positive;
  if (v < 0.0) return v - d.deadband_negative;
  return 0.0;
}

// The controller `inner` with its command compensated (eqs. C2, C1); `inner` itself when off.
std::unique_ptr<Controller> MakeValveCompensated(std::unique_ptr<Controller> inner,
                                                 const ValveCompensation& d);

}  // namespace hydtune
