// `simulate --replay`: a log and a plant file in, replay.csv and replay_metrics.json out.
#pragma once

#include <string>
#include <vector>

#include "core/replay.h"
#include "io/log.h"

namespace hydtune {

// The CLI's `simulate --replay`: reads both files, replays, writes DIR/replay.csv and
// DIR/replay_metrics.json (and DIR/replay.svg). Returns the fit.
ReplayFit ReplayFiles(const std::string& log_path, const std::string& plant_path,
                      const IntegratorConfig& integrator, const std::string& out_dir,
                      bool plots, std::vector<std::string>* warnings,
                      const LogLimits& limits = {});

}  // namespace hydtune
