// What `check` and `analyze` read from a controller file: the block `use`, its sample rate, and
// the plant to run on (the tune's, --plant, or the law's inline model).
#pragma once

#include <optional>
#include <string>

#include "core/controller_config.h"
#include "io/plant_config.h"
#include "tune/tune_config.h"

namespace hydtune::cli {

struct ControllerInputs {
  ControllerConfig controller;
  double sample_rate = 0.0;  // [Hz], the file's
  std::optional<tune::TuneConfig> tune;
  PlantConfig plant;
};

// The plant is the tune's (LoadTune, with `plant` over it) when `tune` is given, else `plant`,
// else the "controller" block's inline law model (the plant the law was designed for). With
// as_deployed, a file tuned on true velocities is run as a rig runs it: a backstepping law on
// the default observer, a PD that differentiates x. InputError (exit 2) on bad input, naming
// the file and key; a tune at another sample rate than the file is refused.
ControllerInputs ReadControllerInputs(const std::string& controller_file, const std::string& use,
                                      const std::string& tune_file, const std::string& plant_file,
                                      bool as_deployed);

}  // namespace hydtune::cli
