// `simulate`'s DIR/report.html: the run table, each run's plot and the claims table, read back
// from DIR/metrics.json and the run SVGs written in the same run (io/report.h).
#pragma once

#include <string>

#include "io/experiment.h"

namespace hydtune {

// Writes DIR/report.html for the experiment `e` whose outputs `o` were just written to
// `out_dir`; `plots` as SimulateOptions::plots. Returns the report's path.
std::string WriteSimulateReport(const std::string& out_dir, const ExperimentConfig& e,
                                const ExperimentOutcome& o, bool plots);

}  // namespace hydtune
