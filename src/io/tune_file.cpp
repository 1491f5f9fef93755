// TUNE.json ("schema": "hydtune.tune/1") -> TuneConfig: one reader per block, in the order the
// blocks are checked (plant, controller specs, defaults and scenarios, cost, parameter samples,
// stability, Monte Carlo ranges, algorithm, the Monte Carlo stage, Pareto sweep).
#include "io/tune_file.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <iterator>
#include <optional>

#include "core/errors.h"
#include "core/plant_variation.h"
#include "io/controller_reader.h"
#include "io/experiment.h"
#include "io/plant_variation_reader.h"
#include "io/units.h"

namespace hydtune::tune {

namespace {

// Keys a scenario (or "defaults") passes through to the experiment's run-settings reader.
const char* kRunKeys[] = {"duration", "sample_rate", "seed", "integrator", "sensors", "supply",
                          "jitter", "initial", "reference", "metrics_window"};

StageSpec StageFromJson(ObjectReader& r, const std::string& key, const std::string& def,
                        long def_evals, const std::vector<std::string>& allowed) {
  StageSpec s;
  s.algorithm = r.Choice(key, allowed, def);
  if (s.algorithm == "none") s.algorithm.clear();
  s.maxeval = r.Integer(key + "_maxeval", def_evals, 0, 10000000);
  return s;
}

// The "free" object of spec `r`: {"k3": [min, max], ...} over the gains of `type`. A fixed
// value of a free gain in the spec is its start (SI, or a quantity with its unit: "kd": "2 ms");
// else the geometric mean of the bounds.
// The gains a spec can free: its type's, and those its options add (GainNames(config)): the
// PD's "velocity_filter" with "velocity": "filter", an observer's "observer.*_process".
std::vector<std::string> FreeableGains(const Json& spec, const std::string& type) {
  ControllerConfig probe;
  probe.type = type;
  if (type == "pd" && spec.contains("velocity") && spec["velocity"] == "filter")
    probe.pd.velocity = PdVelocity::kFilter;
  if (type != "pd" && spec.contains("observer")) probe.backstepping.observer = ObserverConfig{};
  if (type == "pd_ff" && spec.contains("pressure_feedback") && spec["pressure_feedback"] == true)
    probe.pd_ff.gains.pressure_feedback = true;
  return GainNames(probe);
}

// A gain's value in the spec: "observer.v_process" is spec["observer"]["v_process"].
const Json* SpecValue(const Json& spec, const std::string& key) {
  const auto dot = key.find('.');
  if (dot == std::string::npos) return spec.contains(key) ? &spec[key] : nullptr;
  const std::string head = key.substr(0, dot), tail = key.substr(dot + 1);
  if (!spec.contains(head) || !spec[head].is_object() || !spec[head].contains(tail)) return nullptr;
  return &spec[head][tail];
}

// A free gain's start inside its bounds; the message gives both in SI.
void CheckStart(const ObjectReader& r, const FreeGain& g) {
  if (!(g.initial >= g.lo && g.initial <= g.hi))
    r.Fail(g.key, "start value " + ShortNumber(6, g.initial) + " outside its free bounds [" +
                      ShortNumber(6, g.lo) + ", " + ShortNumber(6, g.hi) + "] (SI)");
}

std::vector<FreeGain> ReadFreeGains(ObjectReader& r, const std::string& type) {
  std::vector<FreeGain> free;
  const std::vector<std::string> keys = FreeableGains(r.json(), type);
  if (auto f = r.OptionalObject("free")) {
    for (const auto& [key, val] : f->json().items()) {
      if (std::find(keys.begin(), keys.end(), key) == keys.end()) {
        const std::string near = NearestName(key, keys);
        f->Fail(key, "not a gain of " + type +
                         (near.empty() ? "" : " (did you mean '" + near + "'?)"));
      }
      if (!val.is_array() || val.size() != 2 || !val[0].is_number() || !val[1].is_number())
        f->Fail(key, "expected [min, max] (positive numbers)");
      FreeGain g{key, val[0].get<double>(), val[1].get<double>(), 0.0};
      if (!(std::isfinite(g.lo) && std::isfinite(g.hi) && g.lo > 0.0 && g.hi > g.lo &&
            g.lo >= 1e-15 && g.hi <= 1e15))
        f->Fail(key, "expected 1e-15 <= min < max <= 1e15");
      g.initial = std::sqrt(g.lo * g.hi);
      if (const Json* start = SpecValue(r.json(), key)) {
        // A quantity ("2 ms") is read by the controller reader in the gain's own dimension;
        // its start is taken from the config it reads (ControllerSpecFromJson).
        if (start->is_number()) {
          g.initial = start->get<double>();
          CheckStart(r, g);
        } else if (start->is_string()) {
          g.initial = std::nan("");
        } else {
          r.Fail(key, std::string("a free gain's start must be a number or a quantity with its "
                                  "unit (\"2 ms\"), got ") +
                          start->type_name());
        }
      }
      free.push_back(g);
      f->Has(key);
    }
    f->Finish();
  }
  if (free.empty()) r.Fail("free", "missing: expected at least one free gain with [min, max]");
  return free;
}

// {"type": ..., fixed options..., "free": {...}, "stability": {...}}. The controller object is
// read once, by the controller reader, with the free gains at their start values: it validates
// the fixed options with them, and its config is the start candidate's. The spec's own
// "stability" options are validated here and returned in `stability_override`: they apply over
// the tune's block, which is read later.
ControllerSpec ControllerSpecFromJson(ObjectReader r, const std::string& default_type,
                                      const PlantConfig& plant, const std::string& base_dir,
                                      Json& stability_override) {
  ControllerSpec s;
  s.path = r.path();
  const std::string type =
      r.Choice("type", {"backstepping", "adaptive_backstepping", "pd_ff", "pd"}, default_type);
  if (auto st = r.OptionalObject("stability")) {
    stability_override = st->json();
    ReadStabilityOptions(*st, StabilityOptions{});
    st->Finish();
  }
  s.free = ReadFreeGains(r, type);
  Json controller = r.json();
  controller.erase("free");
  controller.erase("stability");
  controller["type"] = type;
  for (const FreeGain& g : s.free) {
    if (std::isnan(g.initial)) continue;  // a start with its unit, read as written
    const auto dot = g.key.find('.');
    if (dot == std::string::npos) controller[g.key] = g.initial;
    else controller[g.key.substr(0, dot)][g.key.substr(dot + 1)] = g.initial;
  }
  s.base = ControllerConfigFromJson(ObjectReader(controller, r.file(), r.path()), plant.params,
                                    base_dir);
  for (FreeGain& g : s.free) {
    if (!std::isnan(g.initial)) continue;
    g.initial = GainValue(s.base, g.key);
    CheckStart(r, g);
  }
  if (type != "pd") {
    // Read again for its name and identification record (the controller file's inline copy).
    s.model = controller.contains("model") ? PlantFromReference(controller["model"], base_dir,
                                                                r.file(), r.KeyPath("model"))
                                           : plant;
  }
  return s;
}

void ReadPlant(ObjectReader& r, const std::string& plant_file, TuneConfig& c) {
  Json pj = r.Raw("plant");
  if (!plant_file.empty()) pj = AbsolutePath(plant_file, "plant file");
  c.plant = PlantFromReference(pj, DirName(c.file), c.file, "plant", PlantAuthor::kUser);
  c.plant_file = c.plant.source;
}

// "controller", "pd_baseline" (default: PD with kp in [0.01, 10], kd in [1e-6, 0.1] s) and
// the optional "baseline" (type pd_ff).
void ReadControllerSpecs(ObjectReader& r, TuneConfig& c, Json& controller_stability,
                         Json& pd_stability, Json& baseline_stability) {
  const std::string base = DirName(c.file);
  c.controller = ControllerSpecFromJson(r.Object("controller"), "backstepping", c.plant, base,
                                        controller_stability);
  if (auto o = r.OptionalObject("pd_baseline")) {
    c.pd = ControllerSpecFromJson(*o, "pd", c.plant, base, pd_stability);
  } else {
    Json d = {{"type", "pd"}, {"free", {{"kp", {0.01, 10.0}}, {"kd", {1e-6, 0.1}}}}};
    c.pd = ControllerSpecFromJson(ObjectReader(d, c.file, "pd_baseline"), "pd", c.plant, base,
                                  pd_stability);
  }
  if (c.pd.base.type != "pd") r.Fail("pd_baseline", "the baseline must be of type pd");
  if (auto o = r.OptionalObject("baseline")) {
    c.baseline = ControllerSpecFromJson(*o, "pd_ff", c.plant, base, baseline_stability);
    if (c.baseline->base.type != "pd_ff")
      r.Fail("baseline", "expected \"type\": \"pd_ff\" (the industrial baseline)");
  }
}

// "defaults": run settings shared by the scenarios (returned as a reader over them), and
// defaults of the scenario checks max_saturation and max_rms_error (in `checks`).
std::optional<ObjectReader> ReadDefaults(ObjectReader& r, Scenario& checks) {
  const Json* d = r.OptionalRaw("defaults");
  if (!d) return std::nullopt;
  if (!d->is_object()) r.Fail("defaults", "expected an object of run settings");
  for (const auto& [k, v] : d->items()) {
    if (k == "max_saturation" || k == "max_rms_error") continue;
    if (std::find(std::begin(kRunKeys), std::end(kRunKeys), k) == std::end(kRunKeys))
      r.Fail("defaults", "unknown run setting '" + k + "'");
  }
  ObjectReader dr(*d, r.file(), "defaults");
  checks.max_saturation =
      dr.Positive("max_saturation", Dimension::kDimensionless, checks.max_saturation);
  checks.max_rms_error = dr.Positive("max_rms_error", Dimension::kLength, checks.max_rms_error);
  return dr;
}

// A scenario's own keys (its run settings are resolved by ResolveScenarioRuns).
Scenario ReadScenario(ObjectReader s, const TuneConfig& c, const Scenario& checks,
                      bool& on_samples) {
  Scenario x;
  x.name = s.String("name");
  x.weight = s.Positive("weight", Dimension::kDimensionless, 1.0);
  x.max_saturation =
      s.Positive("max_saturation", Dimension::kDimensionless, checks.max_saturation);
  x.max_rms_error = s.Positive("max_rms_error", Dimension::kLength, checks.max_rms_error);
  if (s.Has("max_residual_motion"))
    x.max_residual_motion = s.Positive("max_residual_motion", Dimension::kLength);
  x.plant = c.plant.params;
  if (auto v = s.OptionalObject("plant_scale")) x.plant = VaryPlant(c.plant.params, *v);
  if (auto v = s.OptionalObject("plant_set")) x.plant = SetPlantFields(x.plant, *v);
  on_samples = s.Bool("on_samples", false);
  if (on_samples && (s.Has("plant_scale") || s.Has("plant_set")))
    s.Fail("on_samples", "a scenario takes either plant_scale/plant_set or on_samples");
  for (const char* k : kRunKeys) s.Has(k);
  s.Finish();
  return x;
}

// Each scenario's run settings through the experiment's reader, so that references, initial
// states, sensors and integrators mean exactly what they mean in `simulate`: the tune's
// sample_rate, then "defaults", then the scenario's own keys, on the nominal plant. Names are
// checked as an experiment's run names are.
void ResolveScenarioRuns(ObjectReader& r, ObjectReader* defaults, TuneConfig& c) {
  RunSettings base;
  base.sample_rate = c.sample_rate;
  for (std::size_t i = 0; i < c.scenarios.size(); ++i) {
    ObjectReader s = r.Element("scenarios", i);
    Scenario& x = c.scenarios[i];
    if (x.name.empty() || x.name.find_first_of("/\\") != std::string::npos || x.name[0] == '.')
      s.Fail("name", "expected a plain file-name-safe run name");
    for (std::size_t k = 0; k < i; ++k)
      if (c.scenarios[k].name == x.name) s.Fail("name", "duplicate run name '" + x.name + "'");
    ResolvedRunSettings run = ReadRunSettings(base, defaults, s, c.plant, DirName(c.file));
    x.settings = std::move(run.settings);
    x.step = run.step;
    if (x.settings.sample_rate != c.sample_rate)
      s.Fail("sample_rate", "must equal the controller's sample_rate");
  }
}

void ReadScenarios(ObjectReader& r, TuneConfig& c, std::vector<bool>& on_samples) {
  const Json& sj = r.Raw("scenarios");
  if (!sj.is_array() || sj.empty()) r.Fail("scenarios", "expected a non-empty array");
  // Scenario checks may have defaults too; the scenario's own value wins.
  Scenario checks;
  std::optional<ObjectReader> defaults = ReadDefaults(r, checks);
  for (std::size_t i = 0; i < sj.size(); ++i) {
    bool on = false;
    c.scenarios.push_back(ReadScenario(r.Element("scenarios", i), c, checks, on));
    on_samples.push_back(on);
  }
  ResolveScenarioRuns(r, defaults ? &*defaults : nullptr, c);
}

void ReadCost(ObjectReader& r, TuneConfig& c) {
  if (auto o = r.OptionalObject("cost")) {
    c.cost.effort = o->NonNegative("effort", Dimension::kDimensionless, 0.0);
    c.cost.saturation = o->NonNegative("saturation", Dimension::kDimensionless, 0.0);
    c.cost.force = o->NonNegative("force", Dimension::kDimensionless, 0.0);
    o->Finish();
  }
}

// Plants drawn from the identification covariance: stability corners (added to c.corners),
// and the plants of scenarios marked "on_samples" (returned, expanded by ExpandOnSamples).
std::vector<PlantParams<double>> ReadParameterSamples(ObjectReader& r, TuneConfig& c) {
  const std::string& path = c.file;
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
  return samples;
}

// A scenario "on_samples" becomes one scenario per drawn plant, sharing its weight.
void ExpandOnSamples(ObjectReader& r, const std::vector<PlantParams<double>>& samples,
                     const std::vector<bool>& on_samples, TuneConfig& c) {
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

// "stability": the check's options, the stroke points ("extensions") and parameter corners.
void ReadStability(ObjectReader& r, TuneConfig& c) {
  if (auto o = r.OptionalObject("stability")) {
    c.stability = ReadStabilityOptions(*o, c.stability);
    if (o->Has("extensions")) {
      c.extensions = o->NumberArray("extensions", Dimension::kLength);
      if (c.extensions.empty()) o->Fail("extensions", "expected at least one stroke point");
      const double lo = c.plant.params.end_stops.cushion;
      const double hi = c.plant.params.stroke - c.plant.params.end_stops.cushion;
      for (double e : c.extensions)
        if (!(e >= lo && e <= hi))
          o->Fail("extensions", "a stroke point lies outside the cushions [" +
                                    std::to_string(lo) + " m, " + std::to_string(hi) + " m]");
    }
    // {"bulk_modulus": [0.8, 1.2], ...}: every combination of low/high scale factors.
    for (NamedPlant& corner : ReadCornerPlants(c.plant.params, *o, "corners"))
      c.corners.push_back(std::move(corner));
    o->Finish();
  }
}

// A spec's own "stability" options over the tune's.
void ApplySpecStability(const std::string& file, const Json& override_json, ControllerSpec& spec,
                        const StabilityOptions& tune) {
  ObjectReader o(override_json, file, spec.path + ".stability");
  spec.stability = ReadStabilityOptions(o, tune);
}

void ReadAlgorithm(ObjectReader& r, TuneConfig& c) {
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
}

// "pareto": the delay-margin floors (positive, distinct; sorted here) and the optional "choose",
// which must be one of them. Read after the specs' stability blocks: the main controller's
// criterion must judge the delay margin.
void ReadPareto(ObjectReader& r, TuneConfig& c) {
  auto o = r.OptionalObject("pareto");
  if (!o) return;
  ParetoSpec p;
  p.floors = o->NumberArray("min_delay_margin", Dimension::kTime);
  if (p.floors.empty()) o->Fail("min_delay_margin", "expected at least one delay-margin floor");
  if (p.floors.size() > 64) o->Fail("min_delay_margin", "at most 64 floors");
  for (double f : p.floors)
    if (!(f > 0.0) || !std::isfinite(f))
      o->Fail("min_delay_margin", "every floor must be a positive time (e.g. \"0.5 ms\")");
  std::sort(p.floors.begin(), p.floors.end());
  for (std::size_t i = 1; i < p.floors.size(); ++i)
    if (!(p.floors[i] > p.floors[i - 1] * (1.0 + 1e-9)))
      o->Fail("min_delay_margin", "duplicate floor " + DelayFloorLabel(p.floors[i]));
  std::string allowed;
  for (double f : p.floors) allowed += (allowed.empty() ? "" : ", ") + DelayFloorLabel(f);
  if (o->Has("choose")) {
    const double want = o->Number("choose", Dimension::kTime);
    for (std::size_t i = 0; i < p.floors.size(); ++i)
      if (std::abs(want - p.floors[i]) <= 1e-9 * p.floors[i]) p.choose = i;
    if (!p.choose)
      o->Fail("choose", "must be one of the floors in min_delay_margin: " + allowed);
  }
  o->Finish();
  if (c.controller.stability.criterion == Criterion::kDamping)
    r.Fail("pareto", "a delay-margin floor constrains nothing under the damping criterion of " +
                         c.controller.path + ": set its \"stability\": {\"criterion\": "
                         "\"margins\"} (or \"both\")");
  c.pareto = std::move(p);
}

// A range of the jitter amplitude stays below half the sample period (the samples keep their
// order), as a run's own jitter does.
void CheckJitterRange(ObjectReader& r, const TuneConfig& c) {
  for (const ParameterRange& p : c.ranges)
    if (p.name == "jitter.amplitude" && !(p.high.value < 0.5 / c.sample_rate))
      ObjectReader(r.Raw("ranges"), c.file, "ranges")
          .Fail(p.name, "high bound " + ShortNumber(6, p.high.value) +
                            " s: expected less than half the sample period (" +
                            ShortNumber(6, 0.5 / c.sample_rate) + " s)");
}

// "pass_fraction": a number in (0, 1] or a percentage ("100 %", "99.5%").
double ReadPassFraction(ObjectReader& o, const std::string& key) {
  const Json* v = o.OptionalRaw(key);
  if (!v) return 1.0;
  const char* expected = "expected a fraction of the plants in (0, 1] or a percentage (\"99 %\")";
  double f = NAN;
  if (v->is_number()) {
    f = v->get<double>();
  } else if (v->is_string()) {
    const std::string t = v->get<std::string>();
    char* end = nullptr;
    const double x = std::strtod(t.c_str(), &end);
    while (end && *end == ' ') ++end;
    if (end && end != t.c_str() && *end == '%' && end[1] == '\0') f = x / 100.0;
  }
  if (!(f > 0.0 && f <= 1.0)) o.Fail(key, expected);
  return f;
}

// "monte_carlo" (MonteCarloSpec): read after "ranges" and "algorithm". Absent: on, with the
// defaults, when the tune has ranges; else off, and the reason recorded.
void ReadMonteCarlo(ObjectReader& r, TuneConfig& c) {
  MonteCarloSpec& m = c.monte_carlo;
  m.seed = c.seed;
  m.round_maxeval = c.local.algorithm.empty() || c.local.maxeval <= 0 ? 100 : c.local.maxeval;
  const Json* raw = r.OptionalRaw("monte_carlo");
  if (raw && raw->is_string() && raw->get<std::string>() == "none") {
    m.skipped = "switched off (\"monte_carlo\": \"none\")";
    return;
  }
  if (raw && !raw->is_object())
    r.Fail("monte_carlo", "expected an object ({\"samples\": 200, \"pass_fraction\": \"100 %\", "
                          "...}) or \"none\"");
  if (c.ranges.empty()) {
    if (raw)
      r.Fail("monte_carlo", "needs a \"ranges\" block to draw the plants within "
                            "({\"mass\": [\"0 %\", \"+10 %\"], ...})");
    m.skipped = "the tune has no \"ranges\"";
    return;
  }
  m.enabled = true;
  if (!raw) {
    m.verify_seed = m.seed + 1;
    return;
  }
  ObjectReader o = r.Object("monte_carlo");
  m.samples = static_cast<int>(o.Integer("samples", m.samples, 1, 100000));
  m.pass_fraction = ReadPassFraction(o, "pass_fraction");
  m.seed = static_cast<std::uint64_t>(o.Integer("seed", static_cast<long long>(m.seed), 0, (1LL << 62)));
  m.verify_samples = static_cast<int>(o.Integer("verify_samples", m.verify_samples, 0, 1000000));
  m.verify_seed = static_cast<std::uint64_t>(
      o.Integer("verify_seed", static_cast<long long>(m.seed + 1), 0, (1LL << 62)));
  if (m.verify_samples > 0 && m.verify_seed == m.seed)
    o.Fail("verify_seed", "must differ from \"seed\": the verification draws fresh plants");
  m.rounds = static_cast<int>(o.Integer("rounds", m.rounds, 0, 100));
  m.candidates = static_cast<int>(o.Integer("candidates", m.candidates, 1, 100));
  m.cuts = static_cast<int>(o.Integer("cuts", m.cuts, 1, 1000));
  m.round_maxeval = o.Integer("round_maxeval", m.round_maxeval, 1, 10000000);
  o.Finish();
}

// The observer's measurement noise, where the tune's "controller.observer" does not give it,
// comes from what the scenarios' sensors are said to deliver (docs/tuning.md#observer-noise):
// per channel the largest over the scenarios of sqrt(noise^2 + quantization^2 / 12), and for x
// also the sampling jitter seen as position noise, |v_ref|max a / sqrt(3) (a sample taken up to
// a late or early while the loop is told the nominal instant). A channel no scenario gives a
// noise or step for keeps the observer's default.
double ReferencePeakSpeed(const RunSettings& s) {
  double v = 0.0;
  if (!s.reference) return v;
  const long n = std::lround(s.duration * s.sample_rate);
  for (long i = 0; i <= n; ++i)
    v = std::max(v, std::abs(s.reference->Eval(static_cast<double>(i) / s.sample_rate)[1]));
  return v;
}

double ChannelVariance(const ChannelConfig& ch) {
  return ch.noise * ch.noise + ch.quantization * ch.quantization / 12.0;
}

void DeriveObserverNoise(const Json& tune, TuneConfig& c) {
  if (!c.controller.base.backstepping.observer) return;
  ObserverConfig& o = *c.controller.base.backstepping.observer;
  const Json* given = nullptr;
  if (tune.contains("controller") && tune["controller"].contains("observer"))
    given = &tune["controller"]["observer"];
  auto has = [&](const char* k) { return given && given->is_object() && given->contains(k); };
  double x2 = 0.0, pc2 = 0.0, xv2 = 0.0;
  for (const Scenario& sc : c.scenarios) {
    const SensorsConfig& n = sc.settings.sensors;
    const double a = sc.settings.jitter.amplitude;
    const double v = a > 0.0 ? ReferencePeakSpeed(sc.settings) : 0.0;
    x2 = std::max(x2, ChannelVariance(n.x) + v * v * a * a / 3.0);
    pc2 = std::max({pc2, ChannelVariance(n.pc), ChannelVariance(n.PaChannel()),
                    ChannelVariance(n.PbChannel())});
    xv2 = std::max(xv2, ChannelVariance(n.xv));
  }
  if (!has("x_noise") && x2 > 0.0) o.x_noise = std::sqrt(x2);
  if (!has("pc_noise") && pc2 > 0.0) o.pc_noise = std::sqrt(pc2);
  if (!has("xv_noise") && xv2 > 0.0) o.xv_noise = std::sqrt(xv2);
}

}  // namespace

std::size_t RequiredPasses(double fraction, std::size_t count) {
  const double need = std::ceil(fraction * static_cast<double>(count) - 1e-9);
  return std::min(count, static_cast<std::size_t>(std::max(0.0, need)));
}

std::string DelayFloorLabel(double floor_s) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "%g ms", 1e3 * floor_s);
  return buf;
}

std::vector<double> DefaultRestPoints(const PlantParams<double>& p) {
  const double cushion = p.end_stops.cushion, margin = 0.01 * p.stroke;
  return {cushion + margin, 0.5 * p.stroke, p.stroke - cushion - margin};
}

StabilityOptions ReadStabilityOptions(ObjectReader& o, StabilityOptions s) {
  if (o.Has("margin"))
    o.Fail("margin", "the radius limit is now a decay rate: use \"min_decay_rate\" [1/s] "
                     "(radius <= exp(-rate T); a per-sample margin m is rate = -ln(1 - m) * rate_Hz)");
  s.min_decay_rate = o.NonNegative("min_decay_rate", Dimension::kDimensionless, s.min_decay_rate);
  if (!(s.min_decay_rate < 1e5)) o.Fail("min_decay_rate", "expected a decay rate in 1/s below 1e5");
  if (o.Has("criterion")) {
    const std::string k = o.Choice("criterion", {"damping", "margins", "both"}, "margins");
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
  ReadPlant(r, plant_file, c);
  c.sample_rate = r.Positive("sample_rate", Dimension::kCyclicFrequency, 1000.0);
  c.seed = static_cast<std::uint64_t>(r.Integer("seed", 1, 0, (1LL << 31)));
  Json controller_stability = Json::object(), pd_stability = Json::object(),
       baseline_stability = Json::object();
  ReadControllerSpecs(r, c, controller_stability, pd_stability, baseline_stability);
  std::vector<bool> on_samples;
  ReadScenarios(r, c, on_samples);
  DeriveObserverNoise(j, c);
  ReadCost(r, c);
  c.extensions = DefaultRestPoints(c.plant.params);
  c.corners = {{"nominal", c.plant.params}};
  const std::vector<PlantParams<double>> samples = ReadParameterSamples(r, c);
  ExpandOnSamples(r, samples, on_samples, c);
  ReadStability(r, c);
  c.ranges = ReadParameterRanges(c.plant.params, r, "ranges");
  CheckJitterRange(r, c);
  ApplySpecStability(path, controller_stability, c.controller, c.stability);
  ApplySpecStability(path, pd_stability, c.pd, c.stability);
  if (c.baseline) ApplySpecStability(path, baseline_stability, *c.baseline, c.stability);
  ReadAlgorithm(r, c);
  ReadMonteCarlo(r, c);
  ReadPareto(r, c);
  for (auto& s : c.scenarios) s.settings.wall_budget_s = c.scenario_wall_budget;
  r.Finish();
  return c;
}

}  // namespace hydtune::tune
