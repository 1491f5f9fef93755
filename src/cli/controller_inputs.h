// What `check` and `analyze` read from a controller file: the block `use`, its sample rate, and
// the plant to run on (the tune's, --plant, or the law's inline model).
#pragma once

#include <optional>

#include <CLI/CLI.hpp>
#include <string>

#include "core/controller_config.h"
#include "io/plant_config.h"
#include "io/tune_file.h"
#include "tune/controller_inputs.h"

namespace hydtune::cli {

// The reading and the runs are the library's (tune/controller_inputs.h, which the Python
// package calls too); the CLI's pages name them here.
using tune::BlockStability;
using tune::ControllerInputs;
using tune::ProvenanceTune;
using tune::ReadControllerInputs;

// A margin or figure for check's and analyze's tables: printf `fmt`, "-" for NaN (none: an
// unstable loop, no crossing), "inf" for infinity.
std::string Num(double v, const char* fmt);

// The options of a command that reads a controller file: the file, --use, --plant, --tune
// (`tune_help` says what the command takes from it) and --as-deployed (`verb`: "check").
void AddControllerFileOptions(CLI::App* s, std::string* controller, std::string* use,
                              std::string* plant, std::string* tune, bool* as_deployed,
                              const std::string& tune_help, const std::string& verb);

}  // namespace hydtune::cli
