// The searches' convergence, written as `<out stem>_convergence.csv` (ConvergenceCsv,
// tune/optimize.h): the best feasible cost against the evaluation, from each search's record
// (TunedController::convergence, kept by RunTune's evaluation loop).
#include <cstdio>
#include <string>

#include "tune/optimize.h"

namespace hydtune::tune {
namespace {

void Rows(const std::string& label, const TunedController& t, std::string* out) {
  char buf[64];
  for (const ConvergencePoint& p : t.convergence) {
    std::snprintf(buf, sizeof buf, ",%ld,%.12g\n", p.evaluation, p.cost);
    *out += label + buf;
  }
  // The closing row: the search's last evaluation, and its own best then (none: empty).
  if (t.convergence.empty() || t.convergence.back().evaluation < t.evaluations) {
    if (!t.convergence.empty())
      std::snprintf(buf, sizeof buf, ",%ld,%.12g\n", t.evaluations, t.convergence.back().cost);
    else std::snprintf(buf, sizeof buf, ",%ld,\n", t.evaluations);
    *out += label + buf;
  }
}

}  // namespace

std::string ConvergenceCsv(const TuneResult& r) {
  std::string out = "search,evaluation,best_feasible_cost\n";
  if (r.pareto.empty()) {
    Rows(r.controller.spec.base.type, r.controller, &out);
  } else {
    for (std::size_t k = r.pareto.size(); k-- > 0;)  // strictest first, as searched
      Rows(r.pareto[k].tuned.spec.base.type + " DM " +
               DelayFloorLabel(r.pareto[k].min_delay_margin),
           r.pareto[k].tuned, &out);
  }
  Rows(r.pd.spec.base.type, r.pd, &out);
  if (r.baseline) Rows("baseline " + r.baseline->spec.base.type, *r.baseline, &out);
  return out;
}

}  // namespace hydtune::tune
