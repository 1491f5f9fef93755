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
#include "core/signals.h"

namespace hydtune {

struct ControllerConfig {
  std::string type = "pd";  // "open_loop" | "pd" | "backstepping" | "adaptive_backstepping"
  PdGains pd;                                // "pd"
  std::shared_ptr<const Signal> command;     // "open_loop": u(t) [m]
  BacksteppingConfig backstepping;           // both backstepping types (gains, law's model)
  AdaptiveConfig adaptive;                   // "adaptive_backstepping"
};

std::unique_ptr<Controller> MakeController(const ControllerConfig& c);

// The gains of c's type by their file name ("kp", "kd"; "k1".."k5", "gamma3".."gamma5";
// "gamma_theta1", "gamma_theta2"), in that order. GainByName: a pointer into c, or nullptr for
// a name the type does not have.
std::vector<std::string> GainNames(const std::string& type);
double* GainByName(ControllerConfig& c, std::string_view name);
inline double GainValue(const ControllerConfig& c, std::string_view name) {
  return *GainByName(const_cast<ControllerConfig&>(c), name);
}

}  // namespace hydtune
