// Run plots as SVG, rendered by gnuplot from the run's CSV.
#pragma once

#include <optional>
#include <string>

#include "core/simulate.h"

namespace hydtune {

// Renders `svg` from `csv`: position vs reference and the error; pressure and spool. Returns a
// warning (and writes nothing) when gnuplot is missing or fails; plots never fail a run.
std::optional<std::string> PlotRun(const RunTrace& tr, const PlantParams<double>& plant,
                                   const std::string& csv, const std::string& svg,
                                   const std::string& title);

// Runs a program with arguments, no shell; returns its exit status (-1 if it cannot start).
int RunProgram(const std::vector<std::string>& argv);

}  // namespace hydtune
