// One candidate of the search (tune/evaluation.h): the constraint value is the largest violation
// over points and scenarios, clamped, with a non-finite one the maximum; the failure text names
// the most violated point and scenario limit; a candidate's config differs from the spec's only
// in its free gains; stability gates the simulations unless asked to simulate anyway.
#include "tune/evaluation.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "io/controller_reader.h"
#include "io/json_reader.h"
#include "io/tune_file.h"
#include "test_util.h"
#include "test_paths.h"

namespace hydtune::tune {
namespace {

using ::hydtune::testing::Contains;

PointReport Point(const std::string& name, double radius_margin) {
  PointReport p;
  p.name = name;
  p.spectral_radius = 0.9;
  p.decay_rate = 100.0;
  p.radius_margin = radius_margin;
  p.damping_margin = 1.0;
  p.criterion = Criterion::kDamping;
  return p;
}

ScenarioResult Scenario(const std::string& name, double violation) {
  ScenarioResult s;
  s.name = name;
  s.simulated = true;
  s.violation = violation;
  return s;
}

TEST(Evaluation, CombinedViolationIsTheLargestClamped) {
  Evaluation e;
  EXPECT_EQ(CombinedViolation(e), -1.0);  // nothing to violate
  e.stability = {Point("a", 0.5), Point("b", 0.2)};
  EXPECT_EQ(CombinedViolation(e), -0.2);  // the point closest to its floor
  e.scenarios = {Scenario("s", -0.1)};
  EXPECT_EQ(CombinedViolation(e), -0.1);
  e.scenarios.push_back(Scenario("t", 0.3));
  EXPECT_EQ(CombinedViolation(e), 0.3);
  e.scenarios.push_back(Scenario("u", 50.0));
  EXPECT_EQ(CombinedViolation(e), kMaxViolation);
  e.scenarios.back().violation = INFINITY;
  EXPECT_EQ(CombinedViolation(e), kMaxViolation);
  e.scenarios = {};
  e.stability = {Point("far", 3.0), Point("farther", 5.0)};
  EXPECT_EQ(CombinedViolation(e), -1.0);  // clamped below too
}

TEST(Evaluation, DescribeViolationNamesTheWorstPointAndScenario) {
  const StabilityOptions o;
  Evaluation e;
  e.stability = {Point("rest 0.15 m", 0.1)};
  e.scenarios = {Scenario("sine", -0.5)};
  EXPECT_EQ(DescribeViolation(e, o, 1000.0), "");  // nothing violated
  e.stability.push_back(Point("rest 0.05 m", -0.2));
  e.stability.push_back(Point("rest 0.25 m", -0.05));
  const std::string why = DescribeViolation(e, o, 1000.0);
  EXPECT_TRUE(Contains(why, "stability point 'rest 0.05 m'")) << why;
  EXPECT_TRUE(Contains(why, "decay rate")) << why;
  EXPECT_FALSE(Contains(why, "rest 0.25 m")) << why;
  e.stability[1].error = "no equilibrium found near rest";
  EXPECT_TRUE(Contains(DescribeViolation(e, o, 1000.0), "no equilibrium found near rest"));
}

// A PD tune: the spec's start gains, and candidates that change only the free gains.
TuneConfig PdTune() {
  const std::string path = ::testing::TempDir() + "/evaluation_test_tune.json";
  WriteFileAtomic(path, R"({
    "schema": "hydtune.tune/1", "name": "e",
    "plant": ")" + hydtune::test::SourceDir() + R"(/models/paper_rig.json",
    "defaults": { "duration": "0.3 s", "integrator": { "type": "rk", "substeps": 4 } },
    "controller": { "type": "pd", "kp": 0.08, "kd": 1e-5,
                    "free": { "kp": [0.01, 1], "kd": [1e-7, 1e-3] } },
    "scenarios": [ { "name": "hold", "initial": { "extension": "0.151 m" },
                     "reference": { "type": "constant", "value": "0.15 m" } } ],
    "stability": { "criterion": "damping", "min_damping": 0.01, "extensions": ["0.15 m"] }
  })");
  return LoadTune(path);
}

TEST(Evaluation, CandidateConfigChangesOnlyTheFreeGains) {
  const TuneConfig c = PdTune();
  const ControllerSpec& spec = c.controller;
  ASSERT_EQ(spec.free.size(), 2u);  // kd, kp (key order)
  EXPECT_EQ(StartGains(spec), (std::vector<double>{1e-5, 0.08}));
  const Json base = ControllerConfigToJson(spec.base, spec.model);
  EXPECT_EQ(ControllerConfigToJson(CandidateConfig(spec, StartGains(spec)), spec.model), base);
  Json expected = base;
  expected["kp"] = 0.2;
  EXPECT_EQ(ControllerConfigToJson(CandidateConfig(spec, {1e-5, 0.2}), spec.model), expected);
}

TEST(Evaluation, StabilityGatesTheSimulationsUnlessAskedToSimulate) {
  const TuneConfig c = PdTune();
  const Evaluation good = EvaluateCandidate(c, c.controller, {1e-5, 0.08}, 1);
  ASSERT_EQ(good.stability.size(), 2u);  // "rest 0.15 m" and "along hold"
  EXPECT_TRUE(Contains(good.stability[0].name, "rest"));
  EXPECT_TRUE(Contains(good.stability[1].name, "along hold"));
  ASSERT_TRUE(good.feasible) << DescribeViolation(good, c.controller.stability, c.sample_rate);
  ASSERT_EQ(good.scenarios.size(), 1u);
  EXPECT_TRUE(good.scenarios[0].simulated);
  EXPECT_EQ(good.violation, CombinedViolation(good));
  EXPECT_LE(good.violation, 0.0);
  // A gain two orders of magnitude up is unstable at 1 kHz: not simulated, penalised.
  const Evaluation bad = EvaluateCandidate(c, c.controller, {1e-5, 1.0}, 1);
  EXPECT_FALSE(bad.feasible);
  EXPECT_GT(bad.violation, 0.0);
  EXPECT_TRUE(bad.scenarios.empty());
  EXPECT_EQ(bad.cost, kPenalty);
  const Evaluation forced = EvaluateCandidate(c, c.controller, {1e-5, 1.0}, 1, true);
  EXPECT_FALSE(forced.feasible);
  EXPECT_EQ(forced.scenarios.size(), 1u);
  EXPECT_TRUE(std::isfinite(forced.cost));
}

}  // namespace
}  // namespace hydtune::tune
