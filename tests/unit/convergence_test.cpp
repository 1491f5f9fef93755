// <out stem>_convergence.csv (ConvergenceCsv of ConvergenceSearches): each search's best
// feasible cost as it fell, in the order the searches ran, with a closing row at each search's
// last evaluation.
#include <gtest/gtest.h>

#include <string>

#include "io/tune_csv.h"
#include "tune/optimize.h"

namespace hydtune::tune {
namespace {

TunedController Search(const std::string& type, long evaluations,
                       std::vector<ConvergencePoint> c) {
  TunedController t;
  t.spec.base.type = type;
  t.evaluations = evaluations;
  t.convergence = std::move(c);
  return t;
}

TEST(Convergence, OneRowPerImprovementAndAClosingRow) {
  TuneResult r;
  r.controller = Search("backstepping", 10, {{1, 0.5}, {4, 0.25}});
  r.pd = Search("pd", 6, {{2, 3.0}, {6, 2.0}});  // improved at its last evaluation: no extra row
  EXPECT_EQ(ConvergenceCsv(ConvergenceSearches(r)),
            "search,evaluation,best_feasible_cost\n"
            "backstepping,1,0.5\nbackstepping,4,0.25\nbackstepping,10,0.25\n"
            "pd,2,3\npd,6,2\n");
}

TEST(Convergence, SweepFloorsStrictestFirstWithTheirIncumbentsAndNoneFeasible) {
  TuneResult r;
  r.pareto.resize(2);
  r.pareto[0].min_delay_margin = 0.0005;
  r.pareto[0].tuned = Search("backstepping", 5, {{0, 0.2}, {3, 0.1}});
  r.pareto[1].min_delay_margin = 0.002;
  r.pareto[1].tuned = Search("backstepping", 5, {});  // nothing feasible: an empty cost
  r.pd = Search("pd", 4, {{1, 7.0}});
  EXPECT_EQ(ConvergenceCsv(ConvergenceSearches(r)),
            "search,evaluation,best_feasible_cost\n"
            "backstepping DM 2 ms,5,\n"
            "backstepping DM 0.5 ms,0,0.2\nbackstepping DM 0.5 ms,3,0.1\n"
            "backstepping DM 0.5 ms,5,0.1\n"
            "pd,1,7\npd,4,7\n");
}

}  // namespace
}  // namespace hydtune::tune
