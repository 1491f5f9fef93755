// Deploy runtime: runs a tuned controller (CONTROLLER.json, "hydtune.controller/1") on a rig.
// JSON is read once, in Load; Step has no heap allocation and throws nothing. It shares the
// controller code with `simulate` (the same Controller objects).
#pragma once

#include <memory>
#include <string>

#include "core/controller.h"
#include "core/signals.h"

namespace hydtune::deploy {

enum Fault : unsigned {
  kFaultNone = 0,
  kFaultNonFinite = 1u << 0,    // a NaN/inf measurement or reference
  kFaultOutOfRange = 1u << 1,   // x outside the stroke, p_c or p_s outside [p_cav, 2 p_s]
  kFaultBadCommand = 1u << 2,   // the law returned a non-finite command
};

struct Command {
  double u = 0.0;          // spool command [m], saturated at the spool limit, rate-limited
  unsigned faults = kFaultNone;
};

struct RuntimeOptions {
  double rate_limit = 0.0;  // |du/dt| bound [m/s], starting from the safe null; 0 = none
};

class Runtime {
 public:
  // InputError (naming the file and key) on a bad file. `use`: "controller" | "pd_baseline".
  static Runtime Load(const std::string& controller_file, const std::string& use = "controller",
                      const RuntimeOptions& options = {});
  // One sample. On a fault the command is the safe spool null (the spool position that holds
  // the load at rest under the model's static pressure) and the law's state is not advanced.
  Command Step(double t, const Measurement& m, const SignalSample& reference) noexcept;
  void Reset() noexcept;
  double sample_period() const { return dt_; }
  double safe_command() const { return null_; }

 private:
  std::unique_ptr<Controller> law_;
  PlantParams<double> model_;
  RuntimeOptions o_;
  double dt_ = 1e-3, null_ = 0.0, last_u_ = 0.0;
};

}  // namespace hydtune::deploy
