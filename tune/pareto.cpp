// The Pareto sweep in numbers: one row per delay-margin floor (ParetoRows), written as
// `<out stem>_pareto.csv` by io/tune_csv.h; the sweep itself is RunTune's (tune/search.cpp),
// its block in CONTROLLER.json the controller file writer's.
#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <string>

#include "tune/optimize.h"

namespace hydtune::tune {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// The smallest of `field` over the points; NaN if none has the loop or one is NaN (unstable).
double Smallest(const std::vector<PointReport>& pts, double PointReport::*field) {
  double m = INFINITY;
  bool any = false;
  for (const PointReport& p : pts) {
    if (!p.has_loop) continue;
    if (std::isnan(p.*field)) return kNaN;
    m = std::min(m, p.*field);
    any = true;
  }
  return any ? m : kNaN;
}

}  // namespace

void ShareAcrossFloors(TuneResult& r) {
  std::vector<std::optional<Evaluation>> own;
  for (ParetoPoint& p : r.pareto) {
    own.push_back(p.tuned.best);
    p.found_at = p.min_delay_margin;
  }
  for (ParetoPoint& p : r.pareto) {
    const double floor = p.min_delay_margin;
    for (std::size_t j = 0; j < own.size(); ++j) {
      if (!own[j] || r.pareto[j].min_delay_margin == floor) continue;
      const Evaluation& e = *own[j];
      if (!(Smallest(e.stability, &PointReport::delay_margin_s) >= floor)) continue;
      if (p.tuned.best && p.tuned.best->cost <= e.cost) continue;
      Evaluation moved = e;
      for (PointReport& q : moved.stability)
        if (q.has_loop && std::isfinite(q.delay_margin_margin))
          q.delay_margin_margin = std::min(1.0, q.delay_margin_s / floor - 1.0);
      moved.violation = CombinedViolation(moved);
      p.tuned.best = std::move(moved);
      p.found_at = r.pareto[j].min_delay_margin;
    }
  }
}

std::vector<ParetoRow> ParetoRows(const TuneResult& r) {
  std::vector<ParetoRow> rows;
  for (const ParetoPoint& p : r.pareto) {
    const TunedController& t = p.tuned;
    const Evaluation& e = t.best ? *t.best : t.least_violating;
    ParetoRow row;
    row.min_delay_margin = p.min_delay_margin;
    row.feasible = t.best.has_value();
    // As the controller block's "cost.total": the sum of the scenario costs.
    double total = 0.0;
    for (const ScenarioResult& s : e.scenarios) total += s.cost;
    row.cost = row.feasible ? total : kNaN;
    // The search's own check of these gains: with a margins criterion, every point's loop.
    row.delay_margin_s = Smallest(e.stability, &PointReport::delay_margin_s);
    row.gain_margin = Smallest(e.stability, &PointReport::gain_margin);
    row.evaluations = t.evaluations;
    row.gains = e.gains.empty() ? StartGains(t.spec) : e.gains;
    rows.push_back(std::move(row));
  }
  return rows;
}

long TotalEvaluations(const TuneResult& r) {
  long n = r.pd.evaluations + (r.baseline ? r.baseline->evaluations : 0);
  if (r.pareto.empty()) return n + r.controller.evaluations;
  for (const ParetoPoint& p : r.pareto) n += p.tuned.evaluations;
  return n;
}

}  // namespace hydtune::tune
