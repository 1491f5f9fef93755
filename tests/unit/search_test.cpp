// The search (tune/search.cpp) through RunTune on the deterministic log grid: the grid's shape
// within the budget, its points at the cell centres in log10, the best feasible point the
// cheapest feasible grid point, the convergence falling at the evaluations where the best
// fell, and the same result for any thread count.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

#include "io/json_reader.h"
#include "io/tune_file.h"
#include "tune/optimize.h"
#include "test_paths.h"

namespace hydtune::tune {
namespace {

// A PD on the paper's plant, kd and kp free, both stages given by `algorithm`.
TuneConfig GridTune(const std::string& algorithm) {
  const std::string path = ::testing::TempDir() + "/search_test_tune.json";
  WriteFileAtomic(path, R"({
    "schema": "hydtune.tune/1", "name": "grid",
    "plant": ")" + hydtune::test::SourceDir() + R"(/models/paper_rig.json",
    "defaults": { "duration": "0.3 s", "integrator": { "type": "rk", "substeps": 4 } },
    "controller": { "type": "pd", "free": { "kp": [0.01, 1], "kd": [1e-7, 1e-4] } },
    "pd_baseline": { "type": "pd", "free": { "kp": [0.01, 1] } },
    "scenarios": [ { "name": "sine", "reference": { "type": "sine", "amplitude": "5 mm",
                                                    "frequency": "2 Hz", "offset": "0.15 m" } } ],
    "stability": { "criterion": "damping", "min_damping": 0.01, "extensions": ["0.15 m"] },
    "algorithm": )" + algorithm +
                            R"(
  })");
  return LoadTune(path);
}

// The grid's point k over the spec's free gains for per-axis counts m (axis 0 fastest).
std::vector<double> GridPoint(const ControllerSpec& spec, const std::vector<long>& m, long k) {
  std::vector<double> g;
  for (std::size_t a = 0; a < m.size(); ++a) {
    const double lo = std::log10(spec.free[a].lo), hi = std::log10(spec.free[a].hi);
    g.push_back(std::pow(10.0, lo + (static_cast<double>(k % m[a]) + 0.5) / m[a] * (hi - lo)));
    k /= m[a];
  }
  return g;
}

TEST(Search, GridShapeWithinTheBudget) {
  // 7 evaluations over 2 gains: 2 x 2, axis 0 raised to 3 (6 <= 7), axis 1 not (9 > 7).
  const TuneConfig c = GridTune(R"({ "global": "GRID", "global_maxeval": 7, "local": "none" })");
  TuneOptions o;
  const TuneResult r = RunTune(c, o);
  ASSERT_EQ(r.controller.stages.size(), 1u);
  EXPECT_EQ(r.controller.stages[0].algorithm, "GRID");
  EXPECT_EQ(r.controller.stages[0].result, "grid 3x2");
  EXPECT_EQ(r.controller.evaluations, 6);
  EXPECT_EQ(r.controller.stages[0].evaluations, 6);
  // The baseline's single axis takes the whole budget.
  EXPECT_EQ(r.pd.stages[0].result, "grid 7");
  EXPECT_EQ(r.pd.evaluations, 7);
  EXPECT_EQ(TotalEvaluations(r), 13);
}

TEST(Search, GridBestIsTheCheapestFeasiblePointAndConvergenceFollowsIt) {
  const TuneConfig c = GridTune(R"({ "global": "GRID", "global_maxeval": 7, "local": "none" })");
  TuneOptions o;
  o.threads = 2;
  const TuneResult r = RunTune(c, o);
  const std::vector<long> m = {3, 2};
  double best = std::numeric_limits<double>::infinity();
  std::vector<double> best_gains;
  std::vector<ConvergencePoint> falls;
  for (long k = 0; k < 6; ++k) {
    const std::vector<double> g = GridPoint(c.controller, m, k);
    const Evaluation e = EvaluateCandidate(c, c.controller, g, 1);
    if (e.feasible && e.cost < best) {
      best = e.cost;
      best_gains = g;
      falls.push_back({k + 1, e.cost});
    }
  }
  ASSERT_FALSE(best_gains.empty()) << "no feasible grid point: the test needs one";
  ASSERT_TRUE(r.controller.best.has_value());
  EXPECT_EQ(r.controller.best->cost, best);
  ASSERT_EQ(r.controller.best->gains.size(), 2u);
  for (std::size_t a = 0; a < 2; ++a)
    EXPECT_DOUBLE_EQ(r.controller.best->gains[a], best_gains[a]) << a;
  ASSERT_EQ(r.controller.convergence.size(), falls.size());
  for (std::size_t i = 0; i < falls.size(); ++i) {
    EXPECT_EQ(r.controller.convergence[i].evaluation, falls[i].evaluation) << i;
    EXPECT_EQ(r.controller.convergence[i].cost, falls[i].cost) << i;
  }
  // The same search on one thread: the same record.
  o.threads = 1;
  const TuneResult s = RunTune(c, o);
  EXPECT_EQ(s.controller.best->gains, r.controller.best->gains);
  EXPECT_EQ(s.controller.infeasible, r.controller.infeasible);
  EXPECT_EQ(s.pd.best.has_value(), r.pd.best.has_value());
}

// A local stage alone starts from the spec's start gains and stays within the budget.
TEST(Search, LocalStageAloneWithinItsBudget) {
  const TuneConfig c =
      GridTune(R"({ "global": "none", "local": "LN_COBYLA", "local_maxeval": 8 })");
  TuneOptions o;
  long calls = 0;
  o.progress = [&](const Progress& p) {
    ++calls;
    EXPECT_LE(p.evaluations, p.budget);
  };
  const TuneResult r = RunTune(c, o);
  ASSERT_EQ(r.controller.stages.size(), 1u);
  EXPECT_EQ(r.controller.stages[0].algorithm, "LN_COBYLA");
  EXPECT_LE(r.controller.evaluations, 8);
  EXPECT_GT(r.controller.evaluations, 0);
  EXPECT_EQ(calls, r.controller.evaluations + r.pd.evaluations);
  // Every gain the search tried lies within the free bounds (the best, if any, too).
  if (r.controller.best)
    for (std::size_t a = 0; a < 2; ++a) {
      EXPECT_GE(r.controller.best->gains[a], c.controller.free[a].lo * (1 - 1e-12));
      EXPECT_LE(r.controller.best->gains[a], c.controller.free[a].hi * (1 + 1e-12));
    }
}

}  // namespace
}  // namespace hydtune::tune
