// The optimizer's evaluation: identical for any thread count, never non-finite, a failing
// simulation is infeasible (not an abort), and stability gates the simulations.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "core/errors.h"
#include "core/json_reader.h"
#include "tune/optimize.h"

namespace hydtune::tune {
namespace {

// A tune config in memory, written where LoadTune can resolve the plant.
TuneConfig SmallTune(const std::string& extra_scenario = "") {
  const std::string path = ::testing::TempDir() + "/optimize_test_tune.json";
  std::string text = R"({
    "schema": "hydtune.tune/1", "name": "t",
    "plant": ")" HYDTUNE_SOURCE_DIR R"(/models/paper_rig.json",
    "defaults": { "duration": "0.4 s", "integrator": { "type": "rk", "substeps": 4 } },
    "controller": { "type": "backstepping", "k1": 4e5, "k2": 1e4, "k3": 100, "k4": 200,
                    "k5": 200, "gamma4": 3e10, "gamma5": 3e7,
                    "free": { "k3": [1, 1e4], "gamma4": [1e5, 1e13] } },
    "scenarios": [
      { "name": "sine", "reference": { "type": "sine", "amplitude": "5 mm", "frequency": "4 Hz", "offset": "0.15 m" } },
      { "name": "hold", "initial": { "extension": "0.151 m" }, "reference": { "type": "constant", "value": "0.15 m" } })" +
                     extra_scenario + R"(
    ],
    "algorithm": { "global": "GN_ISRES", "global_maxeval": 6, "local": "LN_COBYLA", "local_maxeval": 6 }
  })";
  WriteFileAtomic(path, text);
  return LoadTune(path);
}

TEST(Optimize, EvaluationIsIdenticalForAnyThreadCount) {
  const TuneConfig c = SmallTune();
  ASSERT_EQ(c.controller.free[0].key, "gamma4");
  const std::vector<double> gains = {3e10, 100.0};
  const Evaluation a = EvaluateCandidate(c, c.controller, gains, 1);
  const Evaluation b = EvaluateCandidate(c, c.controller, gains, 3);
  ASSERT_TRUE(a.feasible);
  EXPECT_EQ(a.cost, b.cost);
  EXPECT_EQ(a.violation, b.violation);
  ASSERT_EQ(a.scenarios.size(), b.scenarios.size());
  for (std::size_t i = 0; i < a.scenarios.size(); ++i)
    EXPECT_EQ(a.scenarios[i].metrics.rms_error_m, b.scenarios[i].metrics.rms_error_m);
}

TEST(Optimize, UnstableGainsAreInfeasibleWithFiniteValues) {
  const TuneConfig c = SmallTune();
  // The paper's simulation gamma4 with a high k3: unstable at 1 kHz.
  const Evaluation e = EvaluateCandidate(c, c.controller, {15e7, 400.0}, 2);
  EXPECT_FALSE(e.feasible);
  EXPECT_GT(e.violation, 0.0);
  EXPECT_TRUE(std::isfinite(e.cost));
  EXPECT_TRUE(std::isfinite(e.violation));
  EXPECT_TRUE(e.scenarios.empty());  // not simulated: the stability check failed first
  const Evaluation f = EvaluateCandidate(c, c.controller, {15e7, 400.0}, 2, true);
  EXPECT_EQ(f.scenarios.size(), 2u);
  EXPECT_FALSE(f.feasible);
}

TEST(Optimize, FailingSimulationIsInfeasibleNotAnAbort) {
  // Starting next to the retracted end stop with a step away from it: the PD baseline's
  // start gains run into the stop (NumericalError inside the scenario).
  const TuneConfig c = SmallTune(R"(,
      { "name": "crash", "initial": { "extension": "0.006 m", "v": "-2 m/s" },
        "reference": { "type": "constant", "value": "0.15 m" } })");
  const Evaluation e = EvaluateCandidate(c, c.pd, {0.2, 1e-5}, 2, true);
  ASSERT_EQ(e.scenarios.size(), 3u);
  EXPECT_FALSE(e.scenarios[2].simulated);
  EXPECT_NE(e.scenarios[2].error.find("end stop"), std::string::npos) << e.scenarios[2].error;
  EXPECT_FALSE(e.feasible);
  EXPECT_TRUE(std::isfinite(e.cost));
}

TEST(Optimize, RunIsDeterministicAndFindsFeasibleGains) {
  const TuneConfig c = SmallTune();
  TuneOptions o;
  o.threads = 2;
  long calls = 0;
  o.progress = [&](const Progress& p) {
    ++calls;
    EXPECT_LE(p.evaluations, p.budget);
  };
  const TuneResult a = RunTune(c, o);
  o.threads = 1;
  const TuneResult b = RunTune(c, o);
  ASSERT_TRUE(a.controller.best.has_value());
  EXPECT_EQ(a.controller.best->gains, b.controller.best->gains);
  EXPECT_EQ(a.controller.best->cost, b.controller.best->cost);
  EXPECT_EQ(DumpJson(ControllerFileJson(c, a)), DumpJson(ControllerFileJson(c, b)));
  EXPECT_EQ(calls, a.controller.evaluations + a.pd.evaluations + b.controller.evaluations +
                       b.pd.evaluations);
}

TEST(Optimize, BadBoundsAreInputErrors) {
  const std::string path = ::testing::TempDir() + "/optimize_test_bad.json";
  WriteFileAtomic(path, R"({"schema": "hydtune.tune/1", "name": "t",
    "plant": ")" HYDTUNE_SOURCE_DIR R"(/models/paper_rig.json",
    "controller": {"type": "pd", "free": {"kp": [10, 1]}},
    "scenarios": [{"name": "s", "reference": {"type": "constant", "value": "0.15 m"}}]})");
  try {
    LoadTune(path);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("controller.free.kp"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace hydtune::tune
