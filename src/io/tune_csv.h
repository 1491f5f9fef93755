// The tune run's CSV files, from its typed records (core/tune_results.h): the Pareto sweep
// (`<out stem>_pareto.csv`) and the searches' convergence (`<out stem>_convergence.csv`).
#pragma once

#include <string>
#include <vector>

#include "core/tune_results.h"

namespace hydtune::tune {

// `<out stem>_pareto.csv`: a header with units
// (min_delay_margin_s,feasible,cost,delay_margin_s,gain_margin,evaluations), one row per floor in
// the order given (ascending, as ParetoRows returns them); feasible is 1 or 0; a missing number
// (no feasible cost, no margin: NaN) is empty, an infinite one "inf". Numbers are %.12g.
std::string ParetoCsv(const std::vector<ParetoRow>& rows);

// `<out stem>_convergence.csv` (search,evaluation,best_feasible_cost): for each search in the
// order given, a row each time its best feasible cost fell, and a closing row at its last
// evaluation (its own best then; empty if it found none) unless the last fall was there.
// evaluation counts that search's evaluations from 1 (0: the incumbent a sweep's floor starts
// from).
std::string ConvergenceCsv(const std::vector<ConvergenceSeries>& searches);

}  // namespace hydtune::tune
