// `simulate --replay`: a log and a plant file in, replay.csv and replay_metrics.json out.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "core/replay.h"
#include "io/log.h"

namespace hydtune {

// Renders `svg` from a replay's CSV (`tr`'s columns, as Replay writes them): x measured and
// simulated and their difference, p_c measured and simulated, the spool measured and simulated
// with the command. A warning (nothing written) when gnuplot is missing or fails.
std::optional<std::string> PlotReplay(const RunTrace& tr, const PlantParams<double>& plant,
                                      const std::string& csv, const std::string& svg,
                                      const std::string& title);

// The CLI's `simulate --replay`: reads both files (the log through the column map at
// `columns_path`, as identify's --columns, when it is not ""), replays, writes DIR/replay.csv
// and DIR/replay_metrics.json (and DIR/replay.svg). Returns the fit.
ReplayFit ReplayFiles(const std::string& log_path, const std::string& plant_path,
                      const IntegratorConfig& integrator, const std::string& out_dir,
                      bool plots, std::vector<std::string>* warnings,
                      const LogLimits& limits = {}, const std::string& columns_path = "");

}  // namespace hydtune
