// The tune run's CSV writers (io/tune_csv.h) on typed rows: the header, one line per row in the
// order given, numbers at %.12g, a missing number (NaN) empty and an infinite one "inf", and the
// convergence's closing row at each search's last evaluation.
#include "io/tune_csv.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

namespace hydtune::tune {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

TEST(TuneCsv, ParetoRowsInOrderWithMissingAndInfiniteNumbers) {
  ParetoRow feasible;
  feasible.min_delay_margin = 0.0005;
  feasible.feasible = true;
  feasible.cost = 0.123456789012345;
  feasible.delay_margin_s = 0.000791;
  feasible.gain_margin = INFINITY;  // no phase crossing
  feasible.evaluations = 70;
  ParetoRow none;
  none.min_delay_margin = 0.002;
  none.cost = kNaN;
  none.delay_margin_s = kNaN;  // unstable: no margins
  none.gain_margin = 1.26;
  none.evaluations = 3;
  EXPECT_EQ(ParetoCsv({feasible, none}),
            "min_delay_margin_s,feasible,cost,delay_margin_s,gain_margin,evaluations\n"
            "0.0005,1,0.123456789012,0.000791,inf,70\n"
            "0.002,0,,,1.26,3\n");
  EXPECT_EQ(ParetoCsv({}),
            "min_delay_margin_s,feasible,cost,delay_margin_s,gain_margin,evaluations\n");
}

TEST(TuneCsv, ConvergenceRowsWithClosingRows) {
  const std::vector<ConvergenceSeries> searches = {
      {"backstepping DM 2 ms", {}, 5},                      // none feasible: an empty cost
      {"backstepping DM 0.5 ms", {{0, 0.2}, {3, 0.1}}, 5},  // incumbent at 0, closing at 5
      {"pd", {{2, 3.0}, {6, 2.0}}, 6},                      // fell at its last: no closing row
  };
  EXPECT_EQ(ConvergenceCsv(searches),
            "search,evaluation,best_feasible_cost\n"
            "backstepping DM 2 ms,5,\n"
            "backstepping DM 0.5 ms,0,0.2\nbackstepping DM 0.5 ms,3,0.1\n"
            "backstepping DM 0.5 ms,5,0.1\n"
            "pd,2,3\npd,6,2\n");
  EXPECT_EQ(ConvergenceCsv({{"pd", {{1, 1.0 / 3.0}}, 1}}),
            "search,evaluation,best_feasible_cost\npd,1,0.333333333333\n");
}

}  // namespace
}  // namespace hydtune::tune
