// The optimizer's evaluation: identical for any thread count, never non-finite, a failing
// simulation is infeasible (not an abort), and stability gates the simulations.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "core/errors.h"
#include "io/controller_reader.h"
#include "io/experiment.h"
#include "io/json_reader.h"
#include "io/plant_config.h"
#include "tune/optimize.h"
#include "test_paths.h"

namespace hydtune::tune {
namespace {

// A tune config in memory, written where LoadTune can resolve the plant. These tests are about
// the search's mechanics, on gains near the paper's: the damping criterion at mid-stroke, which
// those gains pass (the default margins fail them on the delay margin: stability_test.cpp).
TuneConfig SmallTune(const std::string& extra_scenario = "") {
  const std::string path = ::testing::TempDir() + "/optimize_test_tune.json";
  std::string text = R"({
    "schema": "hydtune.tune/1", "name": "t",
    "plant": ")" + hydtune::test::SourceDir() + R"(/models/paper_rig.json",
    "defaults": { "duration": "0.4 s", "integrator": { "type": "rk", "substeps": 4 } },
    "controller": { "type": "backstepping", "k1": 4e5, "k2": 1e4, "k3": 100, "k4": 200,
                    "k5": 200, "gamma4": 3e10, "gamma5": 3e7,
                    "free": { "k3": [1, 1e4], "gamma4": [1e5, 1e13] } },
    "scenarios": [
      { "name": "sine", "reference": { "type": "sine", "amplitude": "5 mm", "frequency": "4 Hz", "offset": "0.15 m" } },
      { "name": "hold", "initial": { "extension": "0.151 m" }, "reference": { "type": "constant", "value": "0.15 m" } })" +
                     extra_scenario + R"(
    ],
    "stability": { "criterion": "damping", "extensions": ["0.15 m"] },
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

// A scenario past its wall-time budget is infeasible, with the reason, and never waited on.
TEST(Optimize, ScenarioOverItsWallBudgetIsInfeasible) {
  TuneConfig c = SmallTune();
  EXPECT_EQ(c.scenarios[0].settings.wall_budget_s, c.scenario_wall_budget);
  const std::vector<double> gains = {3e10, 100.0};
  ASSERT_TRUE(EvaluateCandidate(c, c.controller, gains, 1).feasible);
  c.scenarios[0].settings.wall_budget_s = 1e-7;  // < the time of 256 samples
  const Evaluation e = EvaluateCandidate(c, c.controller, gains, 1);
  EXPECT_FALSE(e.feasible);
  EXPECT_FALSE(e.scenarios[0].simulated);
  EXPECT_NE(e.scenarios[0].error.find("wall-time budget"), std::string::npos) << e.scenarios[0].error;
  EXPECT_TRUE(std::isfinite(e.cost));
  EXPECT_TRUE(e.scenarios[1].simulated);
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
    "plant": ")" + hydtune::test::SourceDir() + R"(/models/paper_rig.json",
    "controller": {"type": "pd", "free": {"kp": [10, 1]}},
    "scenarios": [{"name": "s", "reference": {"type": "constant", "value": "0.15 m"}}]})");
  try {
    LoadTune(path);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("controller.free.kp"), std::string::npos) << e.what();
  }
}

// The candidate's controller as the tuner built it before typed configs (test-only): the
// spec's object in the tune file without "free" and "stability", the free gains written into it,
// read by the controller reader. `key` absent: the default baseline {"type": "pd"}.
std::unique_ptr<Controller> ControllerThroughJson(const TuneConfig& c, const std::string& key,
                                                  const ControllerSpec& spec,
                                                  const std::vector<double>& gains) {
  const Json file = LoadJsonFile(c.file);
  Json k = file.contains(key) ? file[key] : Json{{"type", "pd"}};
  k.erase("free");
  k.erase("stability");
  for (std::size_t i = 0; i < spec.free.size(); ++i) k[spec.free[i].key] = gains[i];
  return ControllerFromJson(ObjectReader(k, c.file, key), c.plant.params, DirName(c.file));
}

void ExpectSameEvaluation(const Evaluation& a, const Evaluation& b) {
  EXPECT_EQ(a.cost, b.cost);
  EXPECT_EQ(a.violation, b.violation);
  EXPECT_EQ(a.feasible, b.feasible);
  ASSERT_EQ(a.scenarios.size(), b.scenarios.size());
  for (std::size_t i = 0; i < a.scenarios.size(); ++i) {
    EXPECT_EQ(a.scenarios[i].cost, b.scenarios[i].cost) << a.scenarios[i].name;
    EXPECT_EQ(a.scenarios[i].metrics.rms_error_m, b.scenarios[i].metrics.rms_error_m);
    EXPECT_EQ(a.scenarios[i].error, b.scenarios[i].error);
  }
  ASSERT_EQ(a.stability.size(), b.stability.size());
  for (std::size_t i = 0; i < a.stability.size(); ++i) {
    EXPECT_EQ(a.stability[i].spectral_radius, b.stability[i].spectral_radius)
        << a.stability[i].name;
    EXPECT_EQ(a.stability[i].min_damping, b.stability[i].min_damping);
  }
}

// Gains written into the typed config give, bit for bit, what the gains written into the
// controller's JSON object gave (the evaluation before typed configs): backstepping, PD, and
// adaptive backstepping with an adaptation gain free and fixed options given with units.
TEST(Optimize, TypedGainsEvaluateAsTheJsonPathBitForBit) {
  const TuneConfig c = SmallTune();
  ASSERT_EQ(c.controller.free[0].key, "gamma4");
  for (const std::vector<double>& g : {std::vector<double>{3e10, 100.0}, {15e7, 400.0},
                                       {1e9, 50.0}, {2.5e11, 170.0}}) {
    const auto json_law = ControllerThroughJson(c, "controller", c.controller, g);
    ExpectSameEvaluation(EvaluateCandidate(c, c.controller, g, 1, true),
                         EvaluateController(c, *json_law, c.controller.stability, g, 1, true));
  }
  ASSERT_EQ(c.pd.free[0].key, "kd");
  for (const std::vector<double>& g : {std::vector<double>{1e-5, 0.2}, {3e-3, 1.5}}) {
    const auto json_law = ControllerThroughJson(c, "pd_baseline", c.pd, g);
    ExpectSameEvaluation(EvaluateCandidate(c, c.pd, g, 1, true),
                         EvaluateController(c, *json_law, c.pd.stability, g, 1, true));
  }

  const std::string path = ::testing::TempDir() + "/optimize_test_adaptive.json";
  WriteFileAtomic(path, R"({
    "schema": "hydtune.tune/1", "name": "t",
    "plant": ")" + hydtune::test::SourceDir() + R"(/models/paper_rig.json",
    "defaults": { "duration": "0.2 s", "integrator": { "type": "rk", "substeps": 4 } },
    "controller": { "type": "adaptive_backstepping", "k1": 4e5, "k2": 1e4, "k4": 200,
                    "k5": 200, "gamma4": 3e10, "gamma5": 3e7, "theta1_initial": "650 MPa",
                    "adapt_theta1": false, "free": { "k3": [1, 1e4], "gamma_theta2": [1e-8, 1e-4] } },
    "scenarios": [
      { "name": "sine", "reference": { "type": "sine", "amplitude": "5 mm", "frequency": "5 Hz", "offset": "0.15 m" } } ]
  })");
  const TuneConfig a = LoadTune(path);
  ASSERT_EQ(a.controller.free[1].key, "k3");
  for (const std::vector<double>& g : {std::vector<double>{2.5e-7, 100.0}, {1e-5, 60.0}}) {
    const auto json_law = ControllerThroughJson(a, "controller", a.controller, g);
    const Evaluation e = EvaluateCandidate(a, a.controller, g, 1, true);
    ExpectSameEvaluation(e, EvaluateController(a, *json_law, a.controller.stability, g, 1, true));
    EXPECT_TRUE(e.scenarios.at(0).simulated) << e.scenarios[0].error;
  }
  // The gains reach the law: another adaptation gain, another cost.
  EXPECT_NE(EvaluateCandidate(a, a.controller, {2.5e-7, 100.0}, 1, true).scenarios[0].cost,
            EvaluateCandidate(a, a.controller, {1e-5, 100.0}, 1, true).scenarios[0].cost);
}

void ExpectInputError(const std::string& tune_text, const std::vector<std::string>& parts) {
  const std::string path = ::testing::TempDir() + "/optimize_test_refused.json";
  WriteFileAtomic(path, tune_text);
  try {
    LoadTune(path);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    for (const auto& p : parts)
      EXPECT_NE(std::string(e.what()).find(p), std::string::npos) << e.what();
  }
}

// A free gain the controller type does not have is refused, naming the file and key.
TEST(Optimize, UnknownFreeGainIsRefusedNamingTheKey) {
  const std::string head = R"({"schema": "hydtune.tune/1", "name": "t",
    "plant": ")" + hydtune::test::SourceDir() + R"(/models/paper_rig.json",
    "scenarios": [{"name": "s", "reference": {"type": "constant", "value": "0.15 m"}}],)";
  ExpectInputError(head + R"("controller": {"type": "backstepping",
                                 "free": {"k3": [1, 10], "gamma_theta1": [1e-15, 1e-13]}}})",
                   {"optimize_test_refused.json", "controller.free.gamma_theta1",
                    "not a gain of backstepping"});
  ExpectInputError(head + R"("controller": {"type": "backstepping", "free": {"k33": [1, 10]}}})",
                   {"controller.free.k33", "did you mean 'k3'"});
  ExpectInputError(head + R"("controller": {"type": "backstepping", "free": {"k3": [1, 10]}},
                             "pd_baseline": {"type": "pd", "free": {"k1": [1, 10]}}})",
                   {"pd_baseline.free.k1", "not a gain of pd"});
}

// Options add gains a tune can free: an observer's process noises, the PD's velocity filter.
// The start value is the spec's (inside "observer" for an observer gain), and a candidate's
// value lands in the typed config; without the option the key is refused.
TEST(Optimize, ObserverAndVelocityFilterGainsCanBeFree) {
  const std::string path = ::testing::TempDir() + "/optimize_test_observer_free.json";
  WriteFileAtomic(path, R"({"schema": "hydtune.tune/1", "name": "t",
    "plant": ")" + hydtune::test::SourceDir() + R"(/models/paper_rig.json",
    "scenarios": [{"name": "s", "reference": {"type": "constant", "value": "0.15 m"}}],
    "controller": {"type": "backstepping", "observer": {"disturbance_process": 50},
                   "free": {"k3": [1, 1000], "observer.disturbance_process": [1, 1e4]}},
    "pd_baseline": {"type": "pd", "velocity": "filter", "velocity_filter": 0.004,
                    "free": {"kp": [0.01, 1], "velocity_filter": [1e-4, 1e-2]}}})");
  const TuneConfig c = LoadTune(path);
  ASSERT_EQ(c.controller.free.size(), 2u);
  const FreeGain& d = c.controller.free[1];
  EXPECT_EQ(d.key, "observer.disturbance_process");
  EXPECT_EQ(d.initial, 50.0);
  const ControllerConfig k = CandidateConfig(c.controller, {10.0, 777.0});
  ASSERT_TRUE(k.backstepping.observer.has_value());
  EXPECT_EQ(k.backstepping.observer->disturbance_process, 777.0);
  EXPECT_EQ(k.backstepping.gains.k3, 10.0);
  EXPECT_EQ(c.pd.free[1].initial, 0.004);
  EXPECT_EQ(CandidateConfig(c.pd, {0.1, 2e-3}).pd.velocity_filter, 2e-3);
  const std::string head = R"({"schema": "hydtune.tune/1", "name": "t",
    "plant": ")" + hydtune::test::SourceDir() + R"(/models/paper_rig.json",
    "scenarios": [{"name": "s", "reference": {"type": "constant", "value": "0.15 m"}}],)";
  ExpectInputError(head + R"("controller": {"type": "backstepping",
                                 "free": {"observer.v_process": [1e-4, 1]}}})",
                   {"controller.free.observer.v_process", "not a gain of backstepping"});
}

// The typed writer's controller objects read back to the same config, and reproduce the
// committed controller files' blocks exactly (keys, values, the inline model).
TEST(Optimize, ControllerBlocksRoundTripThroughTheTypedWriter) {
  for (const char* name : {"tune_backstepping", "tune_backstepping_ideal", "tune_identified", "tune_identified_ideal"}) {
    const std::string file =
        std::string(hydtune::test::Source("/experiments/tuned/")) + name + ".controller.json";
    const Json j = LoadJsonFile(file);
    const Json& block = j["controller"];
    const PlantConfig model = PlantFromJson(block["model"], file, "controller.model");
    // Another plant as the reader's default: the block's inline model must win.
    PlantParams<double> other = model.params;
    other.bulk_modulus *= 2.0;
    const ControllerConfig k =
        ControllerConfigFromJson(ObjectReader(block, file, "controller"), other, ".");
    EXPECT_EQ(k.backstepping.model.bulk_modulus, model.params.bulk_modulus);
    EXPECT_EQ(ControllerConfigToJson(k, model), block) << name;
    const Json& pd = j["pd_baseline"]["controller"];
    EXPECT_EQ(ControllerConfigToJson(
                  ControllerConfigFromJson(ObjectReader(pd, file, "pd_baseline.controller"),
                                           other, "."),
                  model),
              pd);
  }
  // Adaptive: every option explicit, so the block reads back to the same controller.
  const TuneConfig c = SmallTune();
  ControllerConfig a = CandidateConfig(c.controller, {3e10, 100.0});
  a.type = "adaptive_backstepping";
  a.adaptive.gamma_theta2 = 1e-6;
  a.adaptive.adapt_theta1 = false;
  const Json aj = ControllerConfigToJson(a, c.controller.model);
  EXPECT_EQ(aj["theta1_max"].get<double>(), 10.0 * c.plant.params.bulk_modulus);
  const ControllerConfig b =
      ControllerConfigFromJson(ObjectReader(aj, "ctl.json", "controller"), PlantParams<double>{}, ".");
  EXPECT_EQ(ControllerConfigToJson(b, c.controller.model), aj);
  const auto la = MakeController(a), lb = MakeController(b);
  const PlantParams<double>& p = c.plant.params;
  const Measurement m{p.retracted_length + 0.15, 0.05, 0.4 * p.supply_pressure, p.supply_pressure,
                      1e-5, 0.0};
  SignalSample ref{};
  ref[0] = p.retracted_length + 0.151;
  for (int i = 0; i < 5; ++i) EXPECT_EQ(la->Step(i * 1e-3, m, ref, 1e-3), lb->Step(i * 1e-3, m, ref, 1e-3));
}

}  // namespace
}  // namespace hydtune::tune

namespace hydtune::tune {
namespace {

// An identified plant as `hydtune identify` writes it: beta and c with their sigma and a
// correlation of -0.6 between them.
PlantConfig IdentifiedPlant(double rho, bool with_correlation = true) {
  PlantConfig p = LoadPlantFile(hydtune::test::Source("/models/paper_rig.json"));
  Json id;
  id["parameters"] = {{"bulk_modulus", {{"value", 7e8}, {"std", 2e7}, {"free", true}}},
                      {"flow_coefficient", {{"value", 1.5e-4}, {"std", 3e-6}, {"free", true}}}};
  if (with_correlation)
    id["correlation"] = {{"parameters", {"bulk_modulus", "flow_coefficient"}},
                         {"matrix", {{1.0, rho}, {rho, 1.0}}}};
  SetIdentification(id, &p);
  return p;
}

// The covariance as the tune reader takes it (RequireCovariance), then the draws.
std::vector<PlantParams<double>> Draw(const PlantConfig& p, int count, std::uint64_t seed,
                                      const std::string& file, const std::string& key) {
  return DrawParameterSamples(RequireCovariance(p, file, key), p.params, count, seed, 1.0, file,
                              key);
}

// Sample mean, sigma and correlation match the identification's within sampling error; the
// same seed gives the same draws, another seed others.
TEST(Optimize, ParameterSamplesFollowTheIdentificationCovariance) {
  const PlantConfig p = IdentifiedPlant(-0.6);
  const int n = 4000;
  const auto s = Draw(p, n, 7, "id.json", "parameter_samples");
  ASSERT_EQ(s.size(), static_cast<std::size_t>(n));
  double mb = 0, mc = 0;
  for (const auto& q : s) {
    mb += q.bulk_modulus / n;
    mc += q.flow_coefficient / n;
  }
  double vb = 0, vc = 0, cbc = 0;
  for (const auto& q : s) {
    vb += (q.bulk_modulus - mb) * (q.bulk_modulus - mb) / (n - 1);
    vc += (q.flow_coefficient - mc) * (q.flow_coefficient - mc) / (n - 1);
    cbc += (q.bulk_modulus - mb) * (q.flow_coefficient - mc) / (n - 1);
  }
  // Standard errors for n = 4000: mean sigma/63, sigma 1.1 %, correlation ~0.01.
  EXPECT_NEAR(mb, 7e8, 4.0 * 2e7 / std::sqrt(n));
  EXPECT_NEAR(mc, 1.5e-4, 4.0 * 3e-6 / std::sqrt(n));
  EXPECT_NEAR(std::sqrt(vb), 2e7, 0.05 * 2e7);
  EXPECT_NEAR(std::sqrt(vc), 3e-6, 0.05 * 3e-6);
  EXPECT_NEAR(cbc / std::sqrt(vb * vc), -0.6, 0.05);
  // Other parameters stay at the plant's values.
  EXPECT_EQ(s[0].mass, p.params.mass);
  const auto a = Draw(p, 3, 7, "id.json", "k");
  const auto b = Draw(p, 3, 8, "id.json", "k");
  EXPECT_EQ(a[2].bulk_modulus, s[2].bulk_modulus);
  EXPECT_NE(a[2].bulk_modulus, b[2].bulk_modulus);
}

TEST(Optimize, ParameterSamplesNeedACovariance) {
  PlantConfig none = LoadPlantFile(hydtune::test::Source("/models/paper_rig.json"));
  EXPECT_THROW(Draw(none, 2, 1, "f", "k"), InputError);
  EXPECT_THROW(Draw(IdentifiedPlant(0.0, false), 2, 1, "f", "k"), InputError);
  try {
    Draw(IdentifiedPlant(1.5), 2, 1, "tune.json", "parameter_samples");
    FAIL() << "an indefinite correlation matrix was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("tune.json"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("positive definite"), std::string::npos);
  }
}

// Samples become stability corners and, for scenarios marked on_samples, scenario plants.
TEST(Optimize, ParameterSamplesEnterTheTune) {
  const std::string dir = ::testing::TempDir();
  WriteFileAtomic(dir + "/identified_plant.json", DumpJson(PlantFileJson(IdentifiedPlant(-0.6))));
  const std::string path = dir + "/optimize_test_samples.json";
  WriteFileAtomic(path, R"({
    "schema": "hydtune.tune/1", "name": "t", "plant": "identified_plant.json",
    "defaults": { "duration": "0.4 s" },
    "controller": { "type": "pd", "kp": 0.1, "free": { "kp": [0.01, 1] } },
    "scenarios": [
      { "name": "sine", "on_samples": true, "reference": { "type": "sine", "amplitude": "5 mm", "frequency": "4 Hz", "offset": "0.15 m" } },
      { "name": "hold", "reference": { "type": "constant", "value": "0.15 m" } } ],
    "parameter_samples": { "count": 3, "seed": 4 }
  })");
  const TuneConfig c = LoadTune(path);
  ASSERT_EQ(c.corners.size(), 4u);  // nominal + 3 samples
  ASSERT_EQ(c.scenarios.size(), 4u);
  EXPECT_EQ(c.scenarios[0].name, "sine sample 1");
  EXPECT_NEAR(c.scenarios[0].weight, 1.0 / 3.0, 1e-15);
  EXPECT_EQ(c.scenarios[1].plant.bulk_modulus, c.corners[2].second.bulk_modulus);
  EXPECT_NE(c.scenarios[0].plant.bulk_modulus, c.scenarios[1].plant.bulk_modulus);
  EXPECT_EQ(c.scenarios[3].name, "hold");
}

// The plant's valve signal travels into the controller file ("valve_signal"), which the deploy
// runtime reads; a plant without it writes no such key (the committed files keep their bytes).
TEST(Optimize, ControllerFileCarriesTheValveSignal) {
  TuneConfig c = SmallTune();
  TuneOptions o;
  o.threads = 2;
  const TuneResult r = RunTune(c, o);
  ASSERT_TRUE(r.controller.best.has_value());
  EXPECT_FALSE(ControllerFileJson(c, r).contains("valve_signal"));
  PlantParams<double>& p = c.plant.params;
  p.valve.rated_signal = 0.04;
  p.valve.rated_opening = 2.0 * p.valve.spool_limit;
  p.valve.signal_unit = SignalUnit::kAmpere;
  const Json j = ControllerFileJson(c, r);
  EXPECT_EQ(j["valve_signal"],
            Json({{"rated_opening", p.valve.rated_opening}, {"rated_signal", "0.04 A"}}));
  // Read back as the runtime reads it (its law here reads velocities, which a rig's refuses;
  // deploy_valve_signal loads such blocks into the runtime).
  ObjectReader block(j["valve_signal"], "c.json", "valve_signal");
  const ValveSignal v = ReadValveSignal(block);
  EXPECT_EQ(v.unit, SignalUnit::kAmpere);
  EXPECT_EQ(v.rated_signal, 0.04);
  EXPECT_EQ(v.rated_opening, p.valve.rated_opening);
}

}  // namespace
}  // namespace hydtune::tune
