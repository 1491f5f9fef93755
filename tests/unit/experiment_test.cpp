// The experiment file through ExperimentFromJson with an inline plant: shared settings and each
// run's overrides, strict keys with suggestions, controller file references (and --controller's
// replacement), and SimulateExperiment's output folder (files, metrics.json, claims, bytes).
#include "test_util.h"
#include "io/experiment.h"

#include <gtest/gtest.h>

#include <stdlib.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <functional>
#include <set>
#include <sstream>
#include <string>

#include "core/errors.h"
#include "test_paths.h"

namespace hydtune {
namespace {

using ::hydtune::testing::Contains;
using ::hydtune::testing::FailureOf;

// A fresh folder of its own under the test temp dir.
std::string UniqueTempDir(const std::string& stem) {
  std::string tmpl = ::testing::TempDir() + "/" + stem + "_XXXXXX";
  char* made = mkdtemp(tmpl.data());
  EXPECT_NE(made, nullptr);
  return tmpl;
}

std::string ReadText(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

Json PaperPlantJson() { return LoadJsonFile(hydtune::test::Source("/models/paper_rig.json")); }
PlantParams<double> Paper() { return PlantFromJson(PaperPlantJson(), "", "").params; }

// Shared settings at the top, three runs: one inheriting everything, one overriding the scalar
// settings and the reference, one overriding the initial state.
Json Experiment() {
  Json j = Json::parse(R"({
    "schema": "hydtune.experiment/1",
    "name": "exp",
    "duration": "0.2 s",
    "sample_rate": "500 Hz",
    "seed": 3,
    "integrator": { "type": "rk", "substeps": 4 },
    "initial": { "extension": "0.15 m" },
    "reference": { "type": "sine", "amplitude": "5 mm", "frequency": "4 Hz", "offset": "0.15 m" },
    "runs": [
      { "name": "inherits", "controller": { "type": "pd", "kp": 0.3, "kd": 5e-4 } },
      { "name": "overrides", "duration": "0.1 s", "sample_rate": "1000 Hz", "seed": 9,
        "reference": { "type": "step", "time": "0.02 s", "amplitude": "2 mm", "offset": "0.15 m" },
        "controller": { "type": "pd", "kp": 0.3 } },
      { "name": "held", "initial": { "extension": "0.2 m", "v": "10 mm/s" },
        "reference": { "type": "constant", "value": "0.2 m" },
        "controller": { "type": "pd", "kp": 0.3 } }
    ]
  })");
  j["plant"] = PaperPlantJson();
  return j;
}

TEST(Experiment, RunsInheritTheSharedSettingsAndOverrideThem) {
  const ExperimentConfig e = ExperimentFromJson(Experiment(), "/nowhere/exp.json");
  const PlantParams<double> p = Paper();
  const double L = p.retracted_length;
  EXPECT_EQ(e.name, "exp");
  EXPECT_EQ(e.plant.source, "");  // inline
  EXPECT_EQ(e.plant.params.bulk_modulus, p.bulk_modulus);
  ASSERT_EQ(e.runs.size(), 3u);

  const RunSettings& a = e.runs[0].settings;
  EXPECT_EQ(e.runs[0].name, "inherits");
  EXPECT_EQ(a.duration, 0.2);
  EXPECT_EQ(a.sample_rate, 500.0);
  EXPECT_EQ(a.seed, 3u);
  EXPECT_EQ(a.integrator.type, "rk");
  EXPECT_EQ(a.integrator.substeps, 4);
  EXPECT_FALSE(e.runs[0].step.has_value());
  // The reference is absolute (x^d = L + extension), a single 4 Hz sine.
  EXPECT_NEAR(a.reference->Value(0.0), L + 0.15, 1e-15);
  EXPECT_NEAR(a.reference->Value(1.0 / 16), L + 0.155, 1e-15);
  EXPECT_EQ(a.reference->SineFrequency(), 4.0);
  // At rest at the equilibrium of the initial extension, supplied at the plant's p_s.
  const State<double> eq = Equilibrium(p, L + 0.15, p.supply_pressure);
  for (std::size_t k = 0; k < kStateSize; ++k) EXPECT_EQ(a.initial[k], eq[k]) << k;
  EXPECT_EQ(a.supply->Value(0.7), p.supply_pressure);
  EXPECT_TRUE(a.supply->IsConstant());
  EXPECT_FALSE(a.sensors.any());
  EXPECT_FALSE(a.metrics_window.has_value());
  EXPECT_EQ(e.runs[0].controller->type(), "pd");

  const RunSettings& b = e.runs[1].settings;
  EXPECT_EQ(b.duration, 0.1);
  EXPECT_EQ(b.sample_rate, 1000.0);
  EXPECT_EQ(b.seed, 9u);
  EXPECT_EQ(b.integrator.substeps, 4);  // not overridden: inherited
  ASSERT_TRUE(e.runs[1].step.has_value());
  EXPECT_EQ(e.runs[1].step->time, 0.02);
  EXPECT_NEAR(e.runs[1].step->initial, L + 0.15, 1e-15);
  EXPECT_NEAR(e.runs[1].step->final_value, L + 0.152, 1e-15);
  EXPECT_NEAR(b.reference->Value(0.02), L + 0.15, 1e-15);
  EXPECT_NEAR(b.reference->Value(2.0), L + 0.152, 1e-12);
  EXPECT_EQ(b.reference->SineFrequency(), std::nullopt);
  EXPECT_EQ(b.initial[kX], L + 0.15);  // the shared initial state

  const RunSettings& c = e.runs[2].settings;
  EXPECT_EQ(c.duration, 0.2);
  EXPECT_EQ(c.initial[kX], L + 0.2);
  EXPECT_NEAR(c.initial[kV], 0.01, 1e-17);
  EXPECT_EQ(c.initial[kPc], StaticPressure(p, p.supply_pressure));
  EXPECT_TRUE(c.reference->IsConstant());
  EXPECT_NEAR(c.reference->Value(0.1), L + 0.2, 1e-15);
}

TEST(Experiment, InitialExtensionDefaultsToTheReferenceAtTimeZero) {
  Json j = Experiment();
  j.erase("initial");
  j["runs"] = Json::array({j["runs"][0]});
  j["reference"]["phase_deg"] = 90;  // x^d(0) = offset + amplitude
  const ExperimentConfig e = ExperimentFromJson(j, "exp.json");
  EXPECT_NEAR(e.runs[0].settings.initial[kX], Paper().retracted_length + 0.155, 1e-12);
}

TEST(Experiment, SensorsSupplyAndMetricsWindowAreReadPerRun) {
  Json j = Experiment();
  j["metrics_window"] = {"50 ms", 0.1};
  j["sensors"] = Json::parse(R"({"x": {"noise": "1 um", "quantization": "2 um"},
                                 "v": {"source": "alpha_beta", "alpha": 0.4, "beta": 0.08}})");
  j["runs"][1]["sensors"] = Json::parse(R"({"pc": {"noise": "10 kPa"}})");
  j["runs"][2]["supply"] = Json::parse(R"({"type": "constant", "value": "1000 psi"})");
  const ExperimentConfig e = ExperimentFromJson(j, "exp.json");
  const RunSettings& a = e.runs[0].settings;
  ASSERT_TRUE(a.metrics_window.has_value());
  EXPECT_NEAR(a.metrics_window->first, 0.05, 1e-15);
  EXPECT_EQ(a.metrics_window->second, 0.1);
  EXPECT_NEAR(a.sensors.x.noise, 1e-6, 1e-18);
  EXPECT_NEAR(a.sensors.x.quantization, 2e-6, 1e-18);
  EXPECT_EQ(a.sensors.v.source, "alpha_beta");
  EXPECT_EQ(a.sensors.v.alpha, 0.4);
  EXPECT_EQ(a.sensors.v.beta, 0.08);
  // A run's "sensors" object replaces the shared one.
  const SensorsConfig& b = e.runs[1].settings.sensors;
  EXPECT_EQ(b.x.noise, 0.0);
  EXPECT_EQ(b.v.source, "true");
  EXPECT_NEAR(b.pc.noise, 1e4, 1e-9);
  EXPECT_TRUE(e.runs[1].settings.metrics_window.has_value());
  // A run's supply: the equilibrium follows it.
  const PlantParams<double> p = Paper();
  const double ps = 1000 * 6894.757293168361;
  EXPECT_NEAR(e.runs[2].settings.supply->Value(0.0), ps, 1e-6);
  EXPECT_NEAR(e.runs[2].settings.initial[kPc], StaticPressure(p, ps), 1e-6);
}

TEST(Experiment, UnknownKeysAreRefusedWithASuggestion) {
  const struct {
    std::function<void(Json&)> edit;
    const char* message;
  } cases[] = {
      {[](Json& j) { j["duraton"] = "1 s"; }, "unknown key 'duraton' (did you mean 'duration'?)"},
      {[](Json& j) { j["runs"][1]["sampel_rate"] = 100; },
       "unknown key 'runs[1].sampel_rate' (did you mean 'sample_rate'?)"},
      {[](Json& j) { j["runs"][0]["controller"]["kpp"] = 1; },
       "unknown key 'runs[0].controller.kpp' (did you mean 'kp'?)"},
      {[](Json& j) { j["integrator"]["substep"] = 2; },
       "unknown key 'integrator.substep' (did you mean 'substeps'?)"},
      {[](Json& j) { j["initial"]["extention"] = 0.1; },
       "unknown key 'initial.extention' (did you mean 'extension'?)"},
      {[](Json& j) { j["runs"][2]["initial"]["xv_dott"] = 0; },
       "unknown key 'runs[2].initial.xv_dott' (did you mean 'xv_dot'?)"},
      {[](Json& j) { j["reference"]["amplitud"] = 0.01; }, "reference.amplitud"},
      {[](Json& j) { j["plant"]["mas"] = 30; }, "unknown key 'plant.mas' (did you mean 'mass'?)"},
  };
  for (const auto& c : cases) {
    Json j = Experiment();
    c.edit(j);
    const std::string e = FailureOf([&] { ExperimentFromJson(j, "exp.json"); });
    EXPECT_TRUE(Contains(e, "exp.json: ")) << e;
    EXPECT_TRUE(Contains(e, c.message)) << c.message << "\n -> " << e;
  }
}

TEST(Experiment, InvalidRunsAreInputErrorsNamingTheKey) {
  const struct {
    std::function<void(Json&)> edit;
    const char* key;
    const char* also;
  } cases[] = {
      {[](Json& j) { j["schema"] = "hydtune.tune/1"; }, "schema", "hydtune.experiment/1"},
      {[](Json& j) { j["runs"] = Json::array(); }, "'runs'", "non-empty"},
      {[](Json& j) { j["runs"][1]["name"] = "inherits"; }, "runs[1].name", "duplicate"},
      {[](Json& j) { j["runs"][0]["name"] = "a/b"; }, "runs[0].name", "file-name-safe"},
      {[](Json& j) { j["runs"][0]["name"] = ".hidden"; }, "runs[0].name", "file-name-safe"},
      {[](Json& j) { j["runs"][2]["initial"]["extension"] = "0.31 m"; }, "runs[2].initial",
       "outside the stroke"},
      {[](Json& j) { j["runs"][0].erase("controller"); }, "runs[0].controller", "missing"},
      {[](Json& j) { j["runs"][1]["duration"] = "1 ms"; }, "runs[1].duration", "two samples"},
      {[](Json& j) { j["metrics_window"] = {0.05, 0.15}; }, "runs[1].metrics_window",
       "after the run's duration"},
      {[](Json& j) { j["metrics_window"] = {0.1, 0.05}; }, "metrics_window", "start < end"},
      {[](Json& j) { j["sample_rate"] = "-1 Hz"; }, "sample_rate", "positive"},
      {[](Json& j) { j["runs"][0]["controller"]["type"] = "lqr"; }, "runs[0].controller.type",
       "expected one of"},
  };
  for (const auto& c : cases) {
    Json j = Experiment();
    c.edit(j);
    const std::string e = FailureOf([&] { ExperimentFromJson(j, "exp.json"); });
    EXPECT_TRUE(Contains(e, "exp.json: ")) << e;
    EXPECT_TRUE(Contains(e, c.key)) << c.key << "\n -> " << e;
    EXPECT_TRUE(Contains(e, c.also)) << c.also << "\n -> " << e;
  }
}

// A hydtune.controller/1 file with a tuned block and a PD baseline.
void WriteControllerFile(const std::string& path, double kp, double kd, double base_kp) {
  Json c;
  c["schema"] = "hydtune.controller/1";
  c["controller"] = {{"type", "pd"}, {"kp", kp}, {"kd", kd}};
  c["pd_baseline"] = {{"controller", {{"type", "pd"}, {"kp", base_kp}, {"kd", 0.0}}}};
  WriteFileAtomic(path, DumpJson(c));
}

RunTrace Simulated(const PlantParams<double>& p, Controller& c, const RunSettings& s) {
  return SimulateRun(p, c, s);
}

TEST(Experiment, ControllerFileReferencesAreResolvedBesideTheExperiment) {
  const std::string dir = UniqueTempDir("experiment_ctrl");
  WriteControllerFile(dir + "/tuned.controller.json", 0.5, 1e-4, 0.2);
  Json j = Experiment();
  j["runs"][0]["controller"] = {{"file", "tuned.controller.json"}};
  j["runs"][1]["controller"] = {{"file", "tuned.controller.json"}, {"use", "pd_baseline"}};
  const ExperimentConfig e = ExperimentFromJson(j, dir + "/exp.json");
  const PlantParams<double> p = e.plant.params;
  // The runs' controllers behave as PD with the file's gains: identical traces.
  for (int i = 0; i < 2; ++i) {
    const RunSettings& s = e.runs[i].settings;
    auto from_file = e.runs[i].controller->Clone();
    auto same = MakePd(i == 0 ? PdGains{0.5, 1e-4} : PdGains{0.2, 0.0});
    auto other = MakePd(i == 0 ? PdGains{0.2, 0.0} : PdGains{0.5, 1e-4});
    const RunTrace a = Simulated(p, *from_file, s), b = Simulated(p, *same, s), c = Simulated(p, *other, s);
    EXPECT_EQ(a.data, b.data) << "run " << i;
    EXPECT_NE(a.data, c.data) << "run " << i;
  }
  // A missing file, a "use" that is no block, and a block the file lacks name the key.
  j["runs"][0]["controller"] = {{"file", "missing.json"}};
  EXPECT_TRUE(Contains(FailureOf([&] { ExperimentFromJson(j, dir + "/exp.json"); }),
                       "missing.json"));
  j["runs"][0]["controller"] = {{"file", "tuned.controller.json"}, {"use", "pd_ff"}};
  EXPECT_TRUE(Contains(FailureOf([&] { ExperimentFromJson(j, dir + "/exp.json"); }),
                       "runs[0].controller.use"));
  j["runs"][0]["controller"] = {{"file", "tuned.controller.json"}, {"use", "baseline"}};
  EXPECT_TRUE(Contains(FailureOf([&] { ExperimentFromJson(j, dir + "/exp.json"); }),
                       "'baseline'"));
}

TEST(Experiment, ControllerOptionReplacesEveryFileReference) {
  const std::string dir = UniqueTempDir("experiment_ctrl_opt");
  WriteControllerFile(dir + "/a.controller.json", 0.5, 1e-4, 0.2);
  WriteControllerFile(dir + "/b.controller.json", 0.4, 2e-4, 0.1);
  Json j = Experiment();
  j["runs"][0]["controller"] = {{"file", "a.controller.json"}};
  WriteFileAtomic(dir + "/exp.json", DumpJson(j));
  const ExperimentConfig e = LoadExperiment(dir + "/exp.json", dir + "/b.controller.json");
  auto replaced = e.runs[0].controller->Clone();
  auto b = MakePd({0.4, 2e-4}), a = MakePd({0.5, 1e-4});
  const RunTrace run = Simulated(e.plant.params, *replaced, e.runs[0].settings);
  EXPECT_EQ(run.data, Simulated(e.plant.params, *b, e.runs[0].settings).data);
  EXPECT_NE(run.data, Simulated(e.plant.params, *a, e.runs[0].settings).data);
  // Runs with inline gains keep them.
  auto inline_pd = e.runs[1].controller->Clone();
  auto pd = MakePd({0.3, 0.0});
  EXPECT_EQ(Simulated(e.plant.params, *inline_pd, e.runs[1].settings).data,
            Simulated(e.plant.params, *pd, e.runs[1].settings).data);
  // Without any file reference, --controller is refused.
  WriteFileAtomic(dir + "/inline.json", DumpJson(Experiment()));
  EXPECT_TRUE(Contains(
      FailureOf([&] { LoadExperiment(dir + "/inline.json", dir + "/b.controller.json"); }),
      "--controller given"));
}

std::size_t Lines(const std::string& text) {
  return static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n'));
}

Json SimulatedExperiment() {
  Json j = Experiment();
  j["runs"][2]["sensors"] = Json::parse(R"({"x": {"noise": "1 um"}})");
  j["claims"] = Json::parse(R"([
    {"id": "tracks", "claim": "PD tracks the 4 Hz sine to 5 mm", "value": "inherits.rms_error_m",
     "threshold": 0.005},
    {"id": "never", "claim": "impossible", "value": "held.rms_error_m", "op": "<", "threshold": 0,
     "expected": "fails"}])");
  return j;
}

TEST(Experiment, SimulateWritesEachRunAndMetrics) {
  const std::string dir = UniqueTempDir("experiment_sim");
  const ExperimentConfig e = ExperimentFromJson(SimulatedExperiment(), "exp.json");
  const ExperimentOutcome out = SimulateExperiment(e, dir + "/out", SimulateOptions{false});
  // CSVs for every run, the measured CSV only where sensors are configured, no plots.
  const std::set<std::string> expected = {dir + "/out/inherits.csv", dir + "/out/overrides.csv",
                                          dir + "/out/held.csv", dir + "/out/held_measured.csv",
                                          dir + "/out/metrics.json"};
  EXPECT_EQ(std::set<std::string>(out.written.begin(), out.written.end()), expected);
  EXPECT_EQ(out.written.size(), expected.size());
  for (const auto& f : expected) EXPECT_FALSE(ReadText(f).empty()) << f;
  EXPECT_TRUE(ReadText(dir + "/out/inherits_measured.csv").empty());  // not written
  EXPECT_TRUE(ReadText(dir + "/out/inherits.svg").empty());

  // One CSV row per sample, after the header: 0.2 s at 500 Hz, 0.1 s at 1 kHz.
  EXPECT_EQ(Lines(ReadText(dir + "/out/inherits.csv")), 1u + 100u);
  EXPECT_EQ(Lines(ReadText(dir + "/out/overrides.csv")), 1u + 100u);
  EXPECT_EQ(ReadText(dir + "/out/held_measured.csv").substr(0, 15), "t,x,xv,pc,ps,u\n");
  EXPECT_EQ(Lines(ReadText(dir + "/out/held_measured.csv")), 1u + 100u);

  const Json m = LoadJsonFile(dir + "/out/metrics.json");
  EXPECT_EQ(m["schema"], "hydtune.metrics/1");
  EXPECT_EQ(m["experiment"], "exp");
  ASSERT_EQ(m["runs"].size(), 3u);
  ASSERT_EQ(out.runs.size(), 3u);
  const char* names[] = {"inherits", "overrides", "held"};
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(m["runs"][i]["name"], names[i]);
    EXPECT_EQ(m["runs"][i]["controller"], "pd");
    EXPECT_EQ(m["runs"][i]["rms_error_m"].get<double>(), out.runs[i].metrics.rms_error_m);
  }
  EXPECT_TRUE(m["runs"][0].contains("phase_lag_deg"));  // a single-sine reference
  EXPECT_TRUE(m["runs"][1].contains("step"));           // a step reference
  EXPECT_FALSE(m["runs"][2].contains("step"));
  // The run is PD tracking 5 mm at 4 Hz: an error well below the amplitude, not zero.
  EXPECT_GT(out.runs[0].metrics.rms_error_m, 1e-6);
  EXPECT_LT(out.runs[0].metrics.rms_error_m, 0.005);
  ASSERT_EQ(m["claims"].size(), 2u);
  EXPECT_EQ(m["claims"][0]["id"], "tracks");
  EXPECT_EQ(m["claims"][0]["holds"], true);
  EXPECT_EQ(m["claims"][0]["as_expected"], true);
  EXPECT_EQ(m["claims"][1]["holds"], false);
  EXPECT_EQ(m["claims"][1]["as_expected"], true);
  ASSERT_EQ(out.claims.size(), 2u);
  EXPECT_TRUE(out.claims[0].holds);
}

TEST(Experiment, SimulateIsByteReproducible) {
  const std::string dir = UniqueTempDir("experiment_bytes");
  const ExperimentConfig e = ExperimentFromJson(SimulatedExperiment(), "exp.json");
  SimulateExperiment(e, dir + "/a", SimulateOptions{false});
  SimulateExperiment(e, dir + "/b", SimulateOptions{false});
  for (const char* f : {"inherits.csv", "overrides.csv", "held.csv", "held_measured.csv",
                        "metrics.json"}) {
    const std::string a = ReadText(dir + "/a/" + f);
    EXPECT_FALSE(a.empty()) << f;
    EXPECT_EQ(a, ReadText(dir + "/b/" + f)) << f;
  }
}

TEST(Experiment, SimulateRefusesToOverwriteTheExperimentFile) {
  const std::string dir = UniqueTempDir("experiment_overwrite");
  const std::string path = dir + "/metrics.json";  // where its own metrics would go
  WriteFileAtomic(path, DumpJson(Experiment()));
  const ExperimentConfig e = LoadExperiment(path);
  const std::string err = FailureOf([&] { SimulateExperiment(e, dir, SimulateOptions{false}); });
  EXPECT_TRUE(Contains(err, "refusing to overwrite an input file")) << err;
  EXPECT_EQ(LoadJsonFile(path)["schema"], "hydtune.experiment/1");  // untouched
  EXPECT_TRUE(ReadText(dir + "/inherits.csv").empty());            // nothing was run
}

}  // namespace
}  // namespace hydtune
