// The tune file's reader (io/tune_file.h): a good file becomes the typed config it says, block
// by block, and each bad input is an InputError that names the file and the key path (and what
// was expected).
#include "io/tune_file.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <string>
#include <vector>

#include "core/errors.h"
#include "io/json_reader.h"
#include "test_util.h"
#include "test_paths.h"

namespace hydtune::tune {
namespace {

using ::hydtune::testing::Contains;
using ::hydtune::testing::FailureOf;

// A complete tune file; each test changes one part of it.
Json GoodTune() {
  return Json::parse(R"({
    "schema": "hydtune.tune/1", "name": "reader",
    "plant": ")" + hydtune::test::SourceDir() + R"(/models/paper_rig.json",
    "sample_rate": "2000 Hz", "seed": 7,
    "defaults": { "duration": "0.3 s", "integrator": { "type": "rk", "substeps": 4 },
                  "max_rms_error": "2 mm" },
    "controller": { "type": "backstepping", "k1": 4e5, "k2": 1e4, "k3": 100, "k4": 200,
                    "k5": 200, "gamma4": 3e10, "gamma5": 3e7,
                    "free": { "k3": [1, 1e4], "k4": [4, 400] },
                    "stability": { "min_delay_margin": "1.5 ms" } },
    "scenarios": [
      { "name": "sine", "weight": 2,
        "reference": { "type": "sine", "amplitude": "5 mm", "frequency": "4 Hz", "offset": "0.15 m" } },
      { "name": "hold", "initial": { "extension": "0.151 m" }, "max_residual_motion": "10 um",
        "plant_scale": { "mass": 1.5 },
        "reference": { "type": "constant", "value": "0.15 m" } }
    ],
    "cost": { "saturation": 2, "effort": 0.5 },
    "stability": { "criterion": "both", "min_damping": 0.05, "extensions": ["0.1 m", "0.2 m"],
                   "corners": { "bulk_modulus": [0.8, 1.2], "friction.coulomb": ["0 N", "60 N"] } },
    "ranges": { "mass": ["0 %", "+10 %"], "valve.delay": [0, "0.5 ms"] },
    "algorithm": { "global": "GRID", "global_maxeval": 12, "local": "none", "maxtime": "30 s" },
    "pareto": { "min_delay_margin": ["2 ms", "0.5 ms"], "choose": "2 ms" }
  })");
}

std::string Write(const Json& j, const std::string& name = "tune_file_test.json") {
  const std::string path = ::testing::TempDir() + "/" + name;
  WriteFileAtomic(path, DumpJson(j));
  return path;
}

TEST(TuneFile, GoodFileBecomesItsTypedConfig) {
  const std::string path = Write(GoodTune());
  const TuneConfig c = LoadTune(path);
  EXPECT_EQ(c.file, path);
  EXPECT_EQ(c.name, "reader");
  EXPECT_EQ(c.sample_rate, 2000.0);
  EXPECT_EQ(c.seed, 7u);
  EXPECT_EQ(c.plant_file, hydtune::test::Source("/models/paper_rig.json"));
  // The free gains: bounds as written, the spec's fixed value as start (k3 100, k4 200).
  ASSERT_EQ(c.controller.free.size(), 2u);
  EXPECT_EQ(c.controller.free[0].key, "k3");
  EXPECT_EQ(c.controller.free[0].lo, 1.0);
  EXPECT_EQ(c.controller.free[0].hi, 1e4);
  EXPECT_EQ(c.controller.free[0].initial, 100.0);
  EXPECT_EQ(c.controller.free[1].initial, 200.0);
  EXPECT_EQ(c.controller.base.type, "backstepping");
  EXPECT_EQ(c.controller.path, "controller");
  // The default baseline: a PD with kd and kp free (in key order, as every "free" object is
  // read) at the geometric mean of their bounds.
  EXPECT_EQ(c.pd.base.type, "pd");
  ASSERT_EQ(c.pd.free.size(), 2u);
  EXPECT_EQ(c.pd.free[0].key, "kd");
  EXPECT_EQ(c.pd.free[1].key, "kp");
  EXPECT_DOUBLE_EQ(c.pd.free[0].initial, std::sqrt(1e-6 * 0.1));
  EXPECT_DOUBLE_EQ(c.pd.free[1].initial, std::sqrt(0.01 * 10.0));
  // Scenarios: weights, the defaults' limit, the scenario's own plant and residual limit.
  ASSERT_EQ(c.scenarios.size(), 2u);
  EXPECT_EQ(c.scenarios[0].name, "sine");
  EXPECT_EQ(c.scenarios[0].weight, 2.0);
  EXPECT_EQ(c.scenarios[0].max_rms_error, 2e-3);
  EXPECT_FALSE(c.scenarios[0].max_residual_motion.has_value());
  EXPECT_EQ(c.scenarios[0].settings.sample_rate, 2000.0);
  EXPECT_EQ(c.scenarios[0].settings.wall_budget_s, c.scenario_wall_budget);
  EXPECT_EQ(c.scenarios[1].plant.mass, 1.5 * c.plant.params.mass);
  ASSERT_TRUE(c.scenarios[1].max_residual_motion.has_value());
  EXPECT_DOUBLE_EQ(*c.scenarios[1].max_residual_motion, 10e-6);
  EXPECT_EQ(c.cost.saturation, 2.0);
  EXPECT_EQ(c.cost.effort, 0.5);
  EXPECT_EQ(c.cost.force, 0.0);
  // Stability: the tune's block, and the controller's own floor over it (the baseline has none).
  EXPECT_EQ(c.stability.criterion, Criterion::kBoth);
  EXPECT_EQ(c.stability.min_damping, 0.05);
  EXPECT_EQ(c.controller.stability.criterion, Criterion::kBoth);
  EXPECT_DOUBLE_EQ(c.controller.stability.min_delay_margin, 1.5e-3);
  EXPECT_EQ(c.pd.stability.min_delay_margin, c.stability.min_delay_margin);
  EXPECT_EQ(c.extensions, (std::vector<double>{0.1, 0.2}));
  // The nominal plant first, then 2^2 corners.
  ASSERT_EQ(c.corners.size(), 5u);
  EXPECT_EQ(c.corners[0].first, "nominal");
  EXPECT_TRUE(Contains(c.corners[4].first, "friction.coulomb")) << c.corners[4].first;
  ASSERT_EQ(c.ranges.size(), 2u);
  EXPECT_EQ(c.ranges[0].name, "mass");
  EXPECT_TRUE(c.ranges[0].high.relative);
  EXPECT_DOUBLE_EQ(c.ranges[0].high.value, 0.1);
  EXPECT_FALSE(c.ranges[1].high.relative);
  EXPECT_DOUBLE_EQ(c.ranges[1].high.value, 0.5e-3);
  EXPECT_EQ(c.global.algorithm, "GRID");
  EXPECT_EQ(c.global.maxeval, 12);
  EXPECT_EQ(c.local.algorithm, "");  // "none": the stage is skipped
  EXPECT_EQ(c.maxtime, 30.0);
  // Floors sorted ascending; "choose" indexes the sorted list.
  ASSERT_TRUE(c.pareto.has_value());
  EXPECT_EQ(c.pareto->floors, (std::vector<double>{0.5e-3, 2e-3}));
  ASSERT_TRUE(c.pareto->choose.has_value());
  EXPECT_EQ(*c.pareto->choose, 1u);
}

TEST(TuneFile, DefaultsWithoutOptionalBlocks) {
  Json j = GoodTune();
  for (const char* k : {"defaults", "cost", "stability", "ranges", "algorithm", "pareto"})
    j.erase(k);
  j["scenarios"][0]["duration"] = "0.3 s";
  j["scenarios"][1]["duration"] = "0.3 s";
  const TuneConfig c = LoadTune(Write(j));
  EXPECT_EQ(c.global.algorithm, "GN_ISRES");
  EXPECT_EQ(c.global.maxeval, 200);
  EXPECT_EQ(c.local.algorithm, "LN_COBYLA");
  EXPECT_EQ(c.local.maxeval, 100);
  EXPECT_EQ(c.extensions, DefaultRestPoints(c.plant.params));
  ASSERT_EQ(c.corners.size(), 1u);
  EXPECT_TRUE(c.ranges.empty());
  EXPECT_FALSE(c.pareto.has_value());
  EXPECT_EQ(c.scenarios[0].max_rms_error, 5e-3);  // Scenario's default
  EXPECT_EQ(c.stability.criterion, StabilityOptions{}.criterion);
  EXPECT_FALSE(c.monte_carlo.enabled);  // no ranges: no Monte Carlo stage, and why
  EXPECT_EQ(c.monte_carlo.skipped, "the tune has no \"ranges\"");
}

// "monte_carlo": on by default with ranges (all of 200 plants, the tune's seed, 1000 fresh
// ones with the next seed), every key read, "none" switches it off.
TEST(TuneFile, MonteCarloStageDefaultsKeysAndNone) {
  Json j = GoodTune();
  TuneConfig c = LoadTune(Write(j));
  EXPECT_TRUE(c.monte_carlo.enabled);
  EXPECT_EQ(c.monte_carlo.samples, 200);
  EXPECT_EQ(c.monte_carlo.pass_fraction, 1.0);
  EXPECT_EQ(c.monte_carlo.seed, 7u);
  EXPECT_EQ(c.monte_carlo.verify_samples, 1000);
  EXPECT_EQ(c.monte_carlo.verify_seed, 8u);
  EXPECT_EQ(c.monte_carlo.rounds, 3);
  EXPECT_EQ(c.monte_carlo.candidates, 1);
  EXPECT_EQ(c.monte_carlo.cuts, 4);
  EXPECT_EQ(c.monte_carlo.round_maxeval, 100);  // local "none": 100
  j["monte_carlo"] = Json::parse(R"({"samples": 50, "pass_fraction": "99.5 %", "seed": 11,
      "verify_samples": 0, "rounds": 2, "candidates": 3, "cuts": 5, "round_maxeval": 40})");
  c = LoadTune(Write(j));
  EXPECT_EQ(c.monte_carlo.samples, 50);
  EXPECT_DOUBLE_EQ(c.monte_carlo.pass_fraction, 0.995);
  EXPECT_EQ(c.monte_carlo.seed, 11u);
  EXPECT_EQ(c.monte_carlo.verify_samples, 0);
  EXPECT_EQ(c.monte_carlo.verify_seed, 12u);
  EXPECT_EQ(c.monte_carlo.rounds, 2);
  EXPECT_EQ(c.monte_carlo.candidates, 3);
  EXPECT_EQ(c.monte_carlo.cuts, 5);
  EXPECT_EQ(c.monte_carlo.round_maxeval, 40);
  j["monte_carlo"] = {{"pass_fraction", 0.9}};
  EXPECT_DOUBLE_EQ(LoadTune(Write(j)).monte_carlo.pass_fraction, 0.9);
  j["monte_carlo"] = "none";
  c = LoadTune(Write(j));
  EXPECT_FALSE(c.monte_carlo.enabled);
  EXPECT_NE(c.monte_carlo.skipped.find("switched off"), std::string::npos);
  EXPECT_EQ(RequiredPasses(1.0, 200), 200u);
  EXPECT_EQ(RequiredPasses(0.995, 200), 199u);
  EXPECT_EQ(RequiredPasses(0.9, 25), 23u);  // 22.5 rounds up
}

// `plant_file` replaces the tune's plant and is recorded as its source.
TEST(TuneFile, PlantFileReplacesTheTunesPlant) {
  const std::string plant = hydtune::test::Source("/models/paper_rig.json");
  Json j = GoodTune();
  j["plant"] = "no_such_plant.json";
  const TuneConfig c = LoadTune(Write(j), plant);
  EXPECT_EQ(c.plant_file, plant);
}

struct BadCase {
  const char* what;
  std::function<void(Json&)> change;
  const char* key;       // the key path the message must name
  const char* expected;  // a part of what it says was expected
};

TEST(TuneFile, EachBadInputNamesTheFileAndKey) {
  const BadCase cases[] = {
      {"schema", [](Json& j) { j["schema"] = "hydtune.tune/0"; }, "key 'schema'", "hydtune.tune/1"},
      {"no name", [](Json& j) { j.erase("name"); }, "'name'", "missing"},
      {"unknown top key", [](Json& j) { j["scenario"] = Json::array(); }, "unknown key 'scenario'",
       "did you mean 'scenarios'"},
      {"sample rate", [](Json& j) { j["sample_rate"] = "-1 Hz"; }, "key 'sample_rate'", ""},
      {"type", [](Json& j) { j["controller"]["type"] = "lqr"; }, "key 'controller.type'",
       "backstepping"},
      {"free bounds",
       [](Json& j) {
         j["controller"]["free"]["k3"] = {10, 1};
       },
       "key 'controller.free.k3'", "min < max"},
      {"free shape", [](Json& j) { j["controller"]["free"]["k3"] = 5; }, "key 'controller.free.k3'",
       "[min, max]"},
      {"free gain unknown",
       [](Json& j) {
         j["controller"]["free"]["k33"] = {1, 2};
       },
       "key 'controller.free.k33'", "did you mean 'k3'"},
      {"start outside", [](Json& j) { j["controller"]["k3"] = 1e5; }, "key 'controller.k3'",
       "outside its free bounds"},
      {"start in a unit of another dimension", [](Json& j) { j["controller"]["k4"] = "200 ms"; },
       "key 'controller.k4'", "expected a dimensionless"},
      {"start neither number nor quantity", [](Json& j) { j["controller"]["k4"] = Json::array(); },
       "key 'controller.k4'", "a number or a quantity with its unit"},
      {"no free", [](Json& j) { j["controller"].erase("free"); }, "key 'controller.free'",
       "at least one free gain"},
      {"baseline type",
       [](Json& j) {
         j["pd_baseline"] = {{"type", "backstepping"}, {"free", {{"k3", {1, 2}}}}};
       },
       "pd_baseline", "type pd"},
      {"scenarios empty", [](Json& j) { j["scenarios"] = Json::array(); }, "key 'scenarios'",
       "non-empty array"},
      {"duplicate name", [](Json& j) { j["scenarios"][1]["name"] = "sine"; },
       "key 'scenarios[1].name'", "duplicate run name"},
      {"unsafe name", [](Json& j) { j["scenarios"][0]["name"] = "../x"; },
       "key 'scenarios[0].name'", "file-name-safe"},
      {"default unknown", [](Json& j) { j["defaults"]["durration"] = "1 s"; }, "key 'defaults'",
       "unknown run setting 'durration'"},
      {"scenario sample rate", [](Json& j) { j["scenarios"][0]["sample_rate"] = "1000 Hz"; },
       "key 'scenarios[0].sample_rate'", "controller's sample_rate"},
      {"weight", [](Json& j) { j["scenarios"][0]["weight"] = 0; }, "key 'scenarios[0].weight'", ""},
      {"plant scale",
       [](Json& j) {
         j["scenarios"][1]["plant_scale"] = {{"mas", 1.1}};
       },
       "key 'scenarios[1].plant_scale.mas'", "did you mean 'mass'"},
      {"on_samples and scale", [](Json& j) { j["scenarios"][1]["on_samples"] = true; },
       "key 'scenarios[1].on_samples'", "either plant_scale"},
      {"cost", [](Json& j) { j["cost"]["effort"] = -1; }, "key 'cost.effort'", ""},
      {"criterion", [](Json& j) { j["stability"]["criterion"] = "radius"; },
       "key 'stability.criterion'", "margins"},
      {"old margin", [](Json& j) { j["stability"]["margin"] = 0.01; }, "key 'stability.margin'",
       "min_decay_rate"},
      {"damping", [](Json& j) { j["stability"]["min_damping"] = 1.5; },
       "key 'stability.min_damping'", "min_damping < 1"},
      {"gain margin", [](Json& j) { j["stability"]["min_gain_margin"] = 0.5; },
       "key 'stability.min_gain_margin'", "factor > 1"},
      {"extension", [](Json& j) { j["stability"]["extensions"] = {"0.5 m"}; },
       "key 'stability.extensions'", "outside the cushions"},
      {"spec stability", [](Json& j) { j["controller"]["stability"]["substeps"] = 0; },
       "key 'controller.stability.substeps'", ""},
      {"corner",
       [](Json& j) {
         j["stability"]["corners"]["mass"] = {0.5, -1};
       },
       "key 'stability.corners.mass'", "positive"},
      {"range",
       [](Json& j) {
         j["ranges"]["mass"] = {"+10 %", "0 %"};
       },
       "ranges.mass", ""},
      {"range key",
       [](Json& j) {
         j["ranges"]["valve.dleay"] = {0, 1};
       },
       "key 'ranges.valve.dleay'", "did you mean 'valve.delay'"},
      {"algorithm", [](Json& j) { j["algorithm"]["global"] = "GN_DIRECT"; },
       "key 'algorithm.global'", "GN_ISRES"},
      {"algorithm key", [](Json& j) { j["algorithm"]["local_max_eval"] = 3; },
       "unknown key 'algorithm.local_max_eval'", "did you mean 'local_maxeval'"},
      {"floor", [](Json& j) { j["pareto"]["min_delay_margin"] = {"0 ms"}; },
       "key 'pareto.min_delay_margin'", "positive time"},
      {"duplicate floor",
       [](Json& j) {
         j["pareto"]["min_delay_margin"] = {"1 ms", "1 ms"};
       },
       "key 'pareto.min_delay_margin'", "duplicate floor 1 ms"},
      {"choose", [](Json& j) { j["pareto"]["choose"] = "1 ms"; }, "key 'pareto.choose'",
       "one of the floors in min_delay_margin: 0.5 ms, 2 ms"},
      {"pareto under damping",
       [](Json& j) { j["controller"]["stability"]["criterion"] = "damping"; }, "key 'pareto'",
       "damping criterion of controller"},
      {"monte carlo key",
       [](Json& j) {
         j["monte_carlo"] = {{"sample", 20}};
       },
       "unknown key 'monte_carlo.sample'", "did you mean 'samples'"},
      {"monte carlo samples", [](Json& j) { j["monte_carlo"] = {{"samples", 0}}; },
       "key 'monte_carlo.samples'", ""},
      {"monte carlo fraction", [](Json& j) { j["monte_carlo"] = {{"pass_fraction", "150 %"}}; },
       "key 'monte_carlo.pass_fraction'", "percentage"},
      {"monte carlo fraction unit",
       [](Json& j) {
         j["monte_carlo"] = {{"pass_fraction", "99 percent"}};
       },
       "key 'monte_carlo.pass_fraction'", "(0, 1]"},
      {"monte carlo verify seed",
       [](Json& j) {
         j["monte_carlo"] = {{"seed", 3}, {"verify_seed", 3}};
       },
       "key 'monte_carlo.verify_seed'", "fresh plants"},
      {"monte carlo not an object", [](Json& j) { j["monte_carlo"] = true; }, "key 'monte_carlo'",
       "\"none\""},
      {"monte carlo without ranges",
       [](Json& j) {
         j.erase("ranges");
         j["monte_carlo"] = {{"samples", 20}};
       },
       "key 'monte_carlo'", "needs a \"ranges\" block"},
      {"samples without covariance",
       [](Json& j) {
         j["parameter_samples"] = {{"count", 3}};
       },
       "key 'parameter_samples'", "identification covariance"},
  };
  for (const BadCase& b : cases) {
    Json j = GoodTune();
    b.change(j);
    const std::string path = Write(j, "tune_file_bad.json");
    const std::string msg = FailureOf([&] { LoadTune(path); });
    EXPECT_TRUE(Contains(msg, path + ": ")) << b.what << ": " << msg;
    EXPECT_TRUE(Contains(msg, b.key)) << b.what << ": " << msg;
    EXPECT_TRUE(Contains(msg, b.expected)) << b.what << ": " << msg;
  }
}

TEST(TuneFile, MissingOrMalformedFileNamesIt) {
  const std::string missing = ::testing::TempDir() + "/no_such_tune.json";
  EXPECT_TRUE(Contains(FailureOf([&] { LoadTune(missing); }), missing));
  const std::string path = ::testing::TempDir() + "/tune_file_malformed.json";
  WriteFileAtomic(path, "{\"schema\": \"hydtune.tune/1\", ");
  EXPECT_TRUE(Contains(FailureOf([&] { LoadTune(path); }), path));
  WriteFileAtomic(path, "[1, 2]");
  EXPECT_TRUE(Contains(FailureOf([&] { LoadTune(path); }), path));
}

TEST(TuneFile, DelayFloorLabelAndRestPoints) {
  EXPECT_EQ(DelayFloorLabel(0.5e-3), "0.5 ms");
  EXPECT_EQ(DelayFloorLabel(2e-3), "2 ms");
  PlantParams<double> p;
  p.stroke = 0.3;
  p.end_stops.cushion = 0.005;
  const std::vector<double> r = DefaultRestPoints(p);
  ASSERT_EQ(r.size(), 3u);
  EXPECT_DOUBLE_EQ(r[0], 0.005 + 0.003);
  EXPECT_DOUBLE_EQ(r[1], 0.15);
  EXPECT_DOUBLE_EQ(r[2], 0.3 - 0.005 - 0.003);
}

// The observer's measurement noise comes from the scenarios' sensors where the tune does not
// give it: noise and quantisation per channel, and for x the jitter times the reference's peak
// speed (the sine's 5 mm at 4 Hz: 0.126 m/s).
TEST(TuneFile, ObserverNoiseFromTheScenariosSensors) {
  Json j = GoodTune();
  j["controller"]["observer"] = Json::object();
  j["defaults"]["sensors"] = {{"x", {{"noise", "2 um"}, {"quantization", "1 um"}}},
                              {"pc", {{"noise", "30 kPa"}}}};
  j["defaults"]["jitter"] = {{"amplitude", "50 us"}};
  const TuneConfig c = LoadTune(Write(j));
  const ObserverConfig& o = *c.controller.base.backstepping.observer;
  const double v = 2.0 * M_PI * 4.0 * 5e-3, a = 50e-6;
  EXPECT_NEAR(o.x_noise, std::sqrt(4e-12 + 1e-12 / 12.0 + v * v * a * a / 3.0), 1e-9);
  EXPECT_NEAR(o.pc_noise, 3e4, 1e-6);
  EXPECT_EQ(o.xv_noise, ObserverConfig{}.xv_noise);  // no scenario says: the default
  // A value the tune gives is kept.
  j["controller"]["observer"]["x_noise"] = "5 um";
  EXPECT_NEAR(LoadTune(Write(j)).controller.base.backstepping.observer->x_noise, 5e-6, 1e-15);
}

}  // namespace
}  // namespace hydtune::tune
