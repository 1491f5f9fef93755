// One function per subcommand: each registers its flags and returns the action to run.
#pragma once

#include <functional>

#include <CLI/CLI.hpp>

namespace hydtune::cli {

using Action = std::function<int()>;
Action AddSimulate(CLI::App& app);
Action AddOptimize(CLI::App& app);
Action AddIdentify(CLI::App& app);
// identify's and optimize's lines in --help, in their own executables' pages and in hydtune's
// launchers (cli/app.h).
inline constexpr const char* kIdentifyDescription = "Fit plant parameters to rig logs (Ceres)";
inline constexpr const char* kOptimizeDescription =
    "Tune controller gains under a stability check";
// excite designs with NLopt, so it runs in hydtune-optimize beside optimize (cli/app.h).
Action AddExcite(CLI::App& app);
inline constexpr const char* kExciteDescription =
    "Design a closed-loop identification experiment (reference and spool dither)";
Action AddCheck(CLI::App& app);
Action AddAnalyze(CLI::App& app);

// --columns MAP.json, the one column/unit map option of identify and simulate --replay: the
// file is read by LoadColumnMap (io/log.h), {"t": {"column": "time_ms", "unit": "ms"}, ...}.
inline CLI::Option* AddColumnsOption(CLI::App* s, std::string* path) {
  return s->add_option("--columns", *path,
                       "column/unit map (JSON) for the logs: {\"t\": {\"column\": \"time_ms\", "
                       "\"unit\": \"ms\"}, \"pc\": {\"column\": \"p_A\", \"unit\": \"bar\"}}; "
                       "unmapped signals are read by their own name in SI units");
}

}  // namespace hydtune::cli
