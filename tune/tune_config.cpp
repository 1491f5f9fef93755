// TUNE.json ("schema": "hydtune.tune/1") -> TuneConfig.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iterator>
#include <random>

#include <Eigen/Cholesky>
#include <Eigen/Dense>

#include "core/errors.h"
#include "io/experiment.h"
#include "tune/optimize.h"
#include "tune/plant_variation_reader.h"

namespace hydtune::tune {

namespace {

// Keys a scenario passes through to the experiment reader (run-level settings).
const char* kRunKeys[] = {"duration", "sample_rate", "seed", "integrator", "sensors", "supply",
                          "initial", "reference", "metrics_window"};

std::string RewriteRuns(std::string what) {
  for (std::size_t pos; (pos = what.find("'runs[")) != std::string::npos;)
    what.replace(pos, 6, "'scenarios[");
  return what;
}

StageSpec StageFromJson(ObjectReader& r, const std::string& key, const std::string& def,
                        long def_evals, const std::vector<std::string>& allowed) {
  StageSpec s;
  s.algorithm = r.Choice(key, allowed, def);
  if (s.algorithm == "none") s.algorithm.clear();
  s.maxeval = r.Integer(key + "_maxeval", def_evals, 0, 10000000);
  return s;
}

}  // namespace


StabilityOptions ReadStabilityOptions(ObjectReader& o, StabilityOptions s) {
  s.margin = o.Positive("margin", Dimension::kDimensionless, s.margin);
  if (!(s.margin < 1.0)) o.Fail("margin", "expected 0 < margin < 1");
  if (o.Has("criterion")) {
    const std::string k = o.Choice("criterion", {"damping", "margins", "both"}, "damping");
    s.criterion = k == "damping" ? Criterion::kDamping
                                 : (k == "margins" ? Criterion::kMargins : Criterion::kBoth);
  }
  s.min_damping = o.NonNegative("min_damping", Dimension::kDimensionless, s.min_damping);
  if (!(s.min_damping < 1.0)) o.Fail("min_damping", "expected 0 <= min_damping < 1");
  s.min_gain_margin = o.Positive("min_gain_margin", Dimension::kDimensionless, s.min_gain_margin);
  if (!(s.min_gain_margin > 1.0)) o.Fail("min_gain_margin", "expected a factor > 1 (2 = 6 dB)");
  s.min_delay_margin = o.NonNegative("min_delay_margin", Dimension::kTime, s.min_delay_margin);
  s.substeps = static_cast<int>(o.Integer("substeps", s.substeps, 1, 1000));
  return s;
}

TuneConfig LoadTune(const std::string& path, const std::string& plant_file) {
  const Json j = LoadJsonFile(path);
  // ObjectReader refuses a non-object top level, naming the file.
  ObjectReader r(j, path, "");
  TuneConfig c;
  c.file = path;
  r.RequireSchema("hydtune.tune/1");
  c.name = r.String("name");
  r.String("description", "");
  const std::string base = DirName(path);
  Json pj = r.Raw("plant");
  if (!plant_file.empty()) pj = AbsolutePath(plant_file, "plant file");
  c.plant = PlantFromReference(pj, base, path, "plant");
  c.plant_file = c.plant.source;
  c.sample_rate = r.Positive("sample_rate", Dimension::kCyclicFrequency, 1000.0);
  c.seed = static_cast<std::uint64_t>(r.Integer("seed", 1, 0, (1LL << 31)));

  c.controller = ControllerSpecFromJson(r.Object("controller"), "backstepping", c.plant.params, base);
  if (auto o = r.OptionalObject("pd_baseline")) {
    c.pd = ControllerSpecFromJson(*o, "pd", c.plant.params, base);
  } else {
    Json d = {{"type", "pd"}, {"free", {{"kp", {0.01, 10.0}}, {"kd", {1e-6, 0.1}}}}};
    c.pd = ControllerSpecFromJson(ObjectReader(d, path, "pd_baseline"), "pd", c.plant.params, base);
  }
  if (c.pd.type != "pd") r.Fail("pd_baseline", "the baseline must be of type pd");

  // Scenarios go through the experiment reader, so references, initial states, sensors and
  // integrators mean exactly what they mean in `simulate`.
  const Json& sj = r.Raw("scenarios");
  if (!sj.is_array() || sj.empty()) r.Fail("scenarios", "expected a non-empty array");
  Json ex = {{"schema", "hydtune.experiment/1"}, {"name", c.name}, {"plant", pj},
             {"sample_rate", c.sample_rate}, {"runs", Json::array()}};
  // Scenario checks may have defaults too; the scenario's own value wins.
  Scenario check_defaults;
  if (const Json* d = r.OptionalRaw("defaults")) {
    if (!d->is_object()) r.Fail("defaults", "expected an object of run settings");
    for (const auto& [k, v] : d->items()) {
      if (k == "max_saturation" || k == "max_rms_error") continue;
      if (std::find(std::begin(kRunKeys), std::end(kRunKeys), k) == std::end(kRunKeys))
        r.Fail("defaults", "unknown run setting '" + k + "'");
      ex[k] = v;
    }
    ObjectReader dr(*d, path, "defaults");
    check_defaults.max_saturation =
        dr.Positive("max_saturation", Dimension::kDimensionless, check_defaults.max_saturation);
    check_defaults.max_rms_error =
        dr.Positive("max_rms_error", Dimension::kLength, check_defaults.max_rms_error);
  }
  std::vector<Scenario> sc;
  std::vector<bool> on_samples;
  for (std::size_t i = 0; i < sj.size(); ++i) {
    ObjectReader s = r.Element("scenarios", i);
    Scenario x;
    x.name = s.String("name");
    x.weight = s.Positive("weight", Dimension::kDimensionless, 1.0);
    x.max_saturation =
        s.Positive("max_saturation", Dimension::kDimensionless, check_defaults.max_saturation);
    x.max_rms_error = s.Positive("max_rms_error", Dimension::kLength, check_defaults.max_rms_error);
    if (s.Has("max_residual_motion"))
      x.max_residual_motion = s.Positive("max_residual_motion", Dimension::kLength);
    x.plant = c.plant.params;
    if (auto v = s.OptionalObject("plant_scale")) x.plant = VaryPlant(c.plant.params, *v);
    on_samples.push_back(s.Bool("on_samples", false));
    if (on_samples.back() && s.Has("plant_scale"))
      s.Fail("on_samples", "a scenario takes either plant_scale or on_samples");
    Json run = {{"name", x.name}, {"controller", {{"type", "pd"}}}};
    for (const char* k : kRunKeys)
      if (s.Has(k)) run[k] = s.json()[k];
    s.Finish();
    ex["runs"].push_back(run);
    sc.push_back(x);
  }
  try {
    ExperimentConfig e = ExperimentFromJson(ex, path);
    for (std::size_t i = 0; i < sc.size(); ++i) {
      sc[i].settings = e.runs[i].settings;
      sc[i].step = e.runs[i].step;
      if (sc[i].settings.sample_rate != c.sample_rate)
        r.Element("scenarios", i).Fail("sample_rate", "must equal the controller's sample_rate");
    }
  } catch (const InputError& err) {
    throw InputError(RewriteRuns(err.what()));
  }
  c.scenarios = std::move(sc);

  if (auto o = r.OptionalObject("cost")) {
    c.cost.effort = o->NonNegative("effort", Dimension::kDimensionless, 0.0);
    c.cost.saturation = o->NonNegative("saturation", Dimension::kDimensionless, 0.0);
    c.cost.force = o->NonNegative("force", Dimension::kDimensionless, 0.0);
    o->Finish();
  }
  c.extensions = {0.15};
  c.corners = {{"nominal", c.plant.params}};
  // Plants drawn from the identification covariance: stability corners, and the plants of
  // scenarios marked "on_samples" (parsed above, expanded below).
  std::vector<PlantParams<double>> samples;
  if (auto o = r.OptionalObject("parameter_samples")) {
    const int count = static_cast<int>(o->Integer("count", 8, 1, 1000));
    const auto seed = static_cast<std::uint64_t>(o->Integer("seed", static_cast<long long>(c.seed), 0, (1LL << 31)));
    const double scale = o->Positive("sigma_scale", Dimension::kDimensionless, 1.0);
    o->Finish();
    samples = DrawParameterSamples(RequireCovariance(c.plant, path, "parameter_samples"),
                                   c.plant.params, count, seed, scale, path, "parameter_samples");
    for (std::size_t k = 0; k < samples.size(); ++k)
      c.corners.emplace_back("sample " + std::to_string(k + 1), samples[k]);
  }
  {
    std::vector<Scenario> expanded;
    for (std::size_t i = 0; i < c.scenarios.size(); ++i) {
      if (!on_samples[i]) {
        expanded.push_back(c.scenarios[i]);
        continue;
      }
      if (samples.empty())
        r.Element("scenarios", i).Fail("on_samples", "needs a top-level \"parameter_samples\" block");
      for (std::size_t k = 0; k < samples.size(); ++k) {
        Scenario s = c.scenarios[i];
        s.name += " sample " + std::to_string(k + 1);
        s.plant = samples[k];
        s.weight /= static_cast<double>(samples.size());  // the scenario's weight, shared
        expanded.push_back(std::move(s));
      }
    }
    c.scenarios = std::move(expanded);
  }
  if (auto o = r.OptionalObject("stability")) {
    c.stability = ReadStabilityOptions(*o, c.stability);
    if (o->Has("extensions")) {
      c.extensions = o->NumberArray("extensions", Dimension::kLength);
      if (c.extensions.empty()) o->Fail("extensions", "expected at least one stroke point");
      for (double e : c.extensions)
        if (!(e > 0.0 && e < c.plant.params.stroke))
          o->Fail("extensions", "a stroke point lies outside (0, stroke)");
    }
    // {"bulk_modulus": [0.8, 1.2], ...}: every combination of low/high scale factors.
    for (NamedPlant& corner : ReadCornerPlants(c.plant.params, *o, "corners"))
      c.corners.push_back(std::move(corner));
    o->Finish();
  }
  for (ControllerSpec* spec : {&c.controller, &c.pd}) {
    ObjectReader o(spec->stability_override, path, spec->path + ".stability");
    spec->stability = ReadStabilityOptions(o, c.stability);
  }
  if (auto o = r.OptionalObject("algorithm")) {
    c.global = StageFromJson(*o, "global", "GN_ISRES", 200,
                             {"GN_ISRES", "AUGLAG:GN_CRS2_LM", "GRID", "none"});
    c.global.population = o->Integer("global_population", 0, 0, 100000);
    c.local = StageFromJson(*o, "local", "LN_COBYLA", 100,
                            {"LN_COBYLA", "AUGLAG:LN_BOBYQA", "AUGLAG:LN_SBPLX", "none"});
    c.maxtime = o->Positive("maxtime", Dimension::kTime, c.maxtime);
    c.scenario_wall_budget =
        o->Positive("scenario_wall_budget", Dimension::kTime, c.scenario_wall_budget);
    o->Finish();
  } else {
    c.global = {"GN_ISRES", 200};
    c.local = {"LN_COBYLA", 100};
  }
  for (auto& s : c.scenarios) s.settings.wall_budget_s = c.scenario_wall_budget;
  r.Finish();
  return c;
}

}  // namespace hydtune::tune
