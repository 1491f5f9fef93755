// Records of a tune run as plain values, below io, so that the run (tune/optimize.h) fills them
// and the file writers (io/tune_csv.h) format them: a search's convergence, and the Pareto
// sweep's rows.
#pragma once

#include <string>
#include <vector>

namespace hydtune::tune {

// The best feasible cost as the search went: one entry each time it fell.
struct ConvergencePoint {
  long evaluation = 0;  // the search's evaluations so far (0: a Pareto incumbent carried over)
  double cost = 0.0;    // the new best feasible cost
};

// One search's convergence, labelled as in the progress line ("backstepping",
// "backstepping DM 0.8 ms", "pd").
struct ConvergenceSeries {
  std::string search;
  std::vector<ConvergencePoint> points;  // ascending evaluation
  long evaluations = 0;                  // the search's total
};

// A sweep point in numbers: the floor, whether it has feasible gains, their cost, and the
// smallest delay and gain margins over the stability points of its best gains (feasible) or
// least-violating gains (NaN: not computed or an unstable point; inf: no crossing).
struct ParetoRow {
  double min_delay_margin = 0.0;  // [s]
  bool feasible = false;
  double cost = 0.0;  // NaN if not feasible
  double delay_margin_s = 0.0, gain_margin = 0.0;
  long evaluations = 0;
  std::vector<double> gains;  // in the order of the spec's free gains
};

}  // namespace hydtune::tune
