// Deadband compensation of the valve command, as a valve amplifier's overlap compensation does:
// the command leaves the controller shifted by the deadband of the side it points to,
//   u_out = u + d_+  (u > 0),   u_out = u - d_-  (u < 0),   u_out = 0  (u = 0),   eq. (C1)
// so that the valve's deadband, eq. (V1) (models/hydtune/plant.h ValveDeadband), gives back
// DB(u_out) = u when the compensated deadband is the valve's. A compensation larger than the
// valve's deadband jumps the spool by the difference at every sign change of u; a smaller one
// leaves the difference as a deadband.
//
// It wraps any controller: the inner one computes u as for a valve without deadband and is
// told (CommandApplied) the spool input DB_c(u_applied) under the compensated deadband. For the
// sampled-data check (FreezeForLinearization) the wrapper passes u through: the check
// linearises the compensated loop as the loop without deadband, which it is when the
// compensation matches the valve (the deadband itself is not smooth and is not linearised).
#pragma once

#include <memory>

#include "core/controller.h"

namespace hydtune {

struct DeadbandCompensation {
  double positive = 0.0;  // d_+ [m], >= 0
  double negative = 0.0;  // d_- [m], >= 0
  bool on() const { return positive > 0.0 || negative > 0.0; }
};

// eq. (C1).
inline double CompensateDeadband(const DeadbandCompensation& d, double u) {
  if (u > 0.0) return u + d.positive;
  if (u < 0.0) return u - d.negative;
  return 0.0;
}

// The controller `inner` with its command compensated (eq. C1).
std::unique_ptr<Controller> MakeDeadbandCompensated(std::unique_ptr<Controller> inner,
                                                    const DeadbandCompensation& d);

}  // namespace hydtune
