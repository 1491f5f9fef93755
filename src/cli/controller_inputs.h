// What `check` and `analyze` read from a controller file: the block `use`, its sample rate, and
// the plant to run on (the tune's, --plant, or the law's inline model).
#pragma once

#include <optional>

#include <CLI/CLI.hpp>
#include <string>

#include "core/controller_config.h"
#include "io/plant_config.h"
#include "io/tune_file.h"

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

// The tune a controller file was made from (its provenance.tune: file name and SHA-256), found
// beside the controller file, one folder up, or in the working directory with that content.
// InputError, naming the key, when the file records none or no such file matches.
std::string ProvenanceTune(const std::string& controller_file);

// The tune's stability options for the block `use` ("controller", "baseline", "pd_baseline"):
// that spec's; a tune without a "baseline" block gives its main controller's for "baseline".
const tune::StabilityOptions& BlockStability(const tune::TuneConfig& t, const std::string& use);

// A margin or figure for check's and analyze's tables: printf `fmt`, "-" for NaN (none: an
// unstable loop, no crossing), "inf" for infinity.
std::string Num(double v, const char* fmt);

// The options of a command that reads a controller file: the file, --use, --plant, --tune
// (`tune_help` says what the command takes from it) and --as-deployed (`verb`: "check").
void AddControllerFileOptions(CLI::App* s, std::string* controller, std::string* use,
                              std::string* plant, std::string* tune, bool* as_deployed,
                              const std::string& tune_help, const std::string& verb);

}  // namespace hydtune::cli
