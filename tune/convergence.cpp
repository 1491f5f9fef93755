// The searches' convergence, for `<out stem>_convergence.csv` (io/tune_csv.h): the best
// feasible cost against the evaluation, from each search's record (TunedController::convergence,
// kept by RunTune's evaluation loop).
#include <string>

#include "tune/optimize.h"

namespace hydtune::tune {
namespace {

ConvergenceSeries Series(const std::string& label, const TunedController& t) {
  return {label, t.convergence, t.evaluations};
}

}  // namespace

std::vector<ConvergenceSeries> ConvergenceSearches(const TuneResult& r) {
  std::vector<ConvergenceSeries> out;
  if (r.pareto.empty()) {
    out.push_back(Series(r.controller.spec.base.type, r.controller));
  } else {
    for (std::size_t k = r.pareto.size(); k-- > 0;)  // strictest first, as searched
      out.push_back(Series(
          r.pareto[k].tuned.spec.base.type + " DM " + DelayFloorLabel(r.pareto[k].min_delay_margin),
          r.pareto[k].tuned));
  }
  out.push_back(Series(r.pd.spec.base.type, r.pd));
  if (r.baseline) out.push_back(Series("baseline " + r.baseline->spec.base.type, *r.baseline));
  return out;
}

}  // namespace hydtune::tune
