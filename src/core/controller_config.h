// A controller as a typed config: what a controller file's block or an experiment run's
// "controller" object says, read once by io, then built here. The tuner writes gains into it
// directly (GainByName) and builds a controller per candidate, with no JSON in between.
#pragma once

#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "core/backstepping.h"
#include "core/controller.h"
#include "core/valve_compensation.h"
#include "core/pd_ff.h"
#include "core/signals.h"

namespace hydtune {

struct ControllerConfig {
  // "open_loop" | "pd" | "pd_ff" | "backstepping" | "adaptive_backstepping"
  std::string type = "pd";
  PdGains pd;                                // "pd"
  std::shared_ptr<const Signal> command;     // "open_loop": u(t) [m]
  BacksteppingConfig backstepping;           // both backstepping types (gains, law's model)
  AdaptiveConfig adaptive;                   // "adaptive_backstepping"
  // Samples between the measurements a command is computed from and its application: 0 or 1
  // (every type; CommandHold in controller.h).
  int computation_delay = 0;
  PdFfConfig pd_ff;  // "pd_ff" (gains, the law's model); last, so positional initialisers hold
  // The valve's command deadband and backlash compensated on the way out (every type; eqs. C1,
  // C2 in core/valve_compensation.h); off by default.
  ValveCompensation valve_compensation;
};

std::unique_ptr<Controller> MakeController(const ControllerConfig& c);

// The gains every controller of a type has, by their file name ("kp", "kd"; "k1".."k5",
// "gamma3".."gamma5"; "gamma_theta1", "gamma_theta2"), in that order: the field list's
// (core/controller_fields.h) for `type` with its options off.
std::vector<std::string> GainNames(const std::string& type);
// The gains of c as configured, in the field list's order: GainNames(c.type), then the
// option-dependent ones:
//   pd with "velocity": "filter": "velocity_filter" [s];
//   backstepping types with an observer: its process intensities "observer.x_process",
//   "observer.v_process", "observer.pc_process", "observer.xv_process",
//   "observer.xv_dot_process", "observer.disturbance_process" (units in core/observer.h).
std::vector<std::string> GainNames(const ControllerConfig& c);
// A pointer into c for one of GainNames(c), or nullptr for a name c does not have (including
// an option-dependent gain whose option is off).
double* GainByName(ControllerConfig& c, std::string_view name);
const double* GainByName(const ControllerConfig& c, std::string_view name);
// The value of one of GainNames(c); InternalError for a name c does not have (a caller's bug).
double GainValue(const ControllerConfig& c, std::string_view name);

}  // namespace hydtune
