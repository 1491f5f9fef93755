#include "tune/robustness.h"


#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <utility>

#include "core/errors.h"
#include "core/run_variation.h"
#include "core/sensors.h"
#include "core/signals.h"
#include "hydtune/four_way.h"
#include "tune/parallel.h"

namespace hydtune::tune {
namespace {

// A reference in extension, made absolute (x^d = L + ext(t)) as the experiment reader does.
std::shared_ptr<const Signal> Absolute(std::unique_ptr<Signal> ext, double L) {
  std::vector<std::unique_ptr<Signal>> terms;
  terms.push_back(std::move(ext));
  terms.push_back(MakeConstant(L));
  return MakeSum(std::move(terms));
}

// A run's initial state at rest at x on p, in p's configuration.
void SetRest(RunSettings& s, const PlantParams<double>& p, double x, double ps) {
  if (p.configuration == Configuration::kFourWay)
    s.initial_four_way = FourWayEquilibrium(p, x, ps);
  else
    s.initial = Equilibrium(p, x, ps);
}

// The initial position of a run on p [m].
double InitialX(const RunSettings& s, const PlantParams<double>& p) {
  return p.configuration == Configuration::kFourWay ? s.initial_four_way[kFwX] : s.initial[kX];
}

// Whether a run starts at rest at its own position on `a` or on `b` (same configuration).
bool StartsAtRest(const RunSettings& s, const PlantParams<double>& a, const PlantParams<double>& b,
                  double ps) {
  const double x0 = InitialX(s, a);
  if (a.configuration == Configuration::kFourWay)
    return s.initial_four_way == FourWayEquilibrium(a, x0, ps) ||
           s.initial_four_way == FourWayEquilibrium(b, x0, ps);
  return s.initial == Equilibrium(a, x0, ps) || s.initial == Equilibrium(b, x0, ps);
}

Scenario DefaultScenario(const std::string& name, const PlantParams<double>& p,
                         std::unique_ptr<Signal> reference_ext, double initial_ext,
                         double duration, const RunSettings& base) {
  Scenario s;
  s.name = name;
  s.plant = p;
  s.settings = base;
  s.settings.duration = duration;
  s.settings.reference = Absolute(std::move(reference_ext), p.retracted_length);
  SetRest(s.settings, p, p.retracted_length + initial_ext, p.supply_pressure);
  s.max_saturation = kCheckMaxSaturation;
  s.max_rms_error = kCheckMaxRmsError;
  return s;
}

double Violation(const Evaluation& e) {
  double v = -1.0;
  for (const auto& p : e.stability) v = std::max(v, p.violation());
  for (const auto& s : e.scenarios) v = std::max(v, s.violation);
  return v;
}

}  // namespace

TuneConfig DefaultCheckTune(const PlantConfig& plant, double sample_rate, std::uint64_t seed) {
  const PlantParams<double>& p = plant.params;
  TuneConfig c;
  c.name = "check";
  c.plant = plant;
  c.plant_file = plant.source;
  c.sample_rate = sample_rate;
  c.seed = seed;
  c.extensions = DefaultRestPoints(p);
  c.corners = {{"nominal", p}};
  c.stability = StabilityOptions{};
  RunSettings base;
  base.sample_rate = sample_rate;
  base.seed = seed;
  base.integrator.type = "rk";
  base.integrator.substeps = 4;
  base.sensors = RigSensors();
  base.supply = MakeConstant(p.supply_pressure);
  base.wall_budget_s = c.scenario_wall_budget;
  const double mid = 0.5 * p.stroke;
  c.scenarios.push_back(
      DefaultScenario("sine_6hz", p, MakeSine(0.01, 6.0, 0.0, mid), mid, 2.0, base));
  const char* names[] = {"hold_low", "hold_mid", "hold_high"};
  for (std::size_t i = 0; i < c.extensions.size() && i < 3; ++i) {
    const double x = c.extensions[i];
    const double start = x > mid ? x - 1e-3 : x + 1e-3;
    Scenario s = DefaultScenario(names[i], p, MakeConstant(x), start, 1.0, base);
    s.max_residual_motion = kCheckMaxResidualMotion;
    c.scenarios.push_back(std::move(s));
  }
  return c;
}

CheckResult CheckController(const TuneConfig& c, const Controller& proto, const StabilityOptions& o,
                            int threads) {
  StabilityOptions report = o;
  report.report_loop = true;
  CheckResult r;
  r.evaluation = EvaluateController(c, proto, report, {}, threads, /*simulate=*/true);
  r.pass = r.evaluation.feasible;
  if (!r.pass) {
    r.why = DescribeViolation(r.evaluation, o, c.sample_rate);
    if (r.why.empty()) r.why = "a scenario was not simulated";
  }
  return r;
}

MonteCarloResult MonteCarlo(const TuneConfig& c, const Controller& proto, const StabilityOptions& o,
                            const std::vector<DrawnPlant>& plants, std::uint64_t seed, int threads,
                            const std::function<void(std::size_t, std::size_t)>& progress,
                            const std::vector<std::size_t>& streams) {
  HYDTUNE_CHECK(streams.empty() || streams.size() == plants.size(), "one stream per plant");
  StabilityOptions report = o;
  report.report_loop = true;
  MonteCarloResult r;
  r.samples.resize(plants.size());
  // Which scenarios start at rest at the nominal plant's equilibrium (re-equilibrated on each
  // drawn plant); the others keep their initial state as given.
  std::vector<bool> at_rest(c.scenarios.size());
  for (std::size_t j = 0; j < c.scenarios.size(); ++j) {
    const Scenario& s = c.scenarios[j];
    const double ps0 = s.settings.supply ? s.settings.supply->Value(0.0) : s.plant.supply_pressure;
    at_rest[j] = StartsAtRest(s.settings, c.plant.params, s.plant, ps0);
  }
  auto run = [&](std::size_t k) {
    const PlantParams<double>& plant = plants[k].plant;
    Evaluation& e = r.samples[k];
    for (const double ext : c.extensions) {
      char name[64];
      std::snprintf(name, sizeof name, "rest %.4g m", ext);
      e.stability.push_back(CheckEquilibrium(plant, proto, ext, c.sample_rate, report, name));
    }
    const std::uint64_t sample_seed = StreamSeed(seed, streams.empty() ? k : streams[k]);
    for (std::size_t j = 0; j < c.scenarios.size(); ++j) {
      Scenario s = c.scenarios[j];
      s.plant = plant;
      s.settings.seed = StreamSeed(sample_seed, j);
      ApplyRunValues(plants[k].values, &s.settings);  // the sample's sensor biases and jitter
      if (at_rest[j]) {
        const double ps0 = s.settings.supply ? s.settings.supply->Value(0.0) : plant.supply_pressure;
        SetRest(s.settings, plant, InitialX(s.settings, plant), ps0);
      }
      e.scenarios.push_back(RunScenario(c, s, proto));
    }
    e.violation = Violation(e);
    bool all = true;
    for (const auto& s : e.scenarios) all = all && s.simulated;
    e.feasible = all && e.violation <= 0.0;
  };
  ParallelFor(plants.size(), threads, run, [&](std::size_t done) {
    if (progress) progress(done, plants.size());
  });
  // The highest violation; among equals (violations are clamped at kMaxViolation) the most
  // failing points and scenarios; then the first drawn.
  auto failing = [](const Evaluation& e) {
    int n = 0;
    for (const auto& p : e.stability) n += !p.pass;
    for (const auto& s : e.scenarios) n += !(s.simulated && s.violation <= 0.0);
    return n;
  };
  for (std::size_t k = 1; k < r.samples.size(); ++k) {
    const Evaluation &a = r.samples[k], &w = r.samples[r.worst];
    if (a.violation > w.violation || (a.violation == w.violation && failing(a) > failing(w)))
      r.worst = k;
  }
  return r;
}

Spread SpreadOf(std::vector<double> v) {
  Spread s;
  s.count = v.size();
  if (v.empty()) return s;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  // Nearest rank: the smallest value with at least q n values at or below it.
  auto rank = [&](double q) {
    const auto k = static_cast<std::size_t>(std::ceil(q * static_cast<double>(n) - 1e-9));
    return v[std::min(n - 1, k == 0 ? 0 : k - 1)];
  };
  s.min = v.front();
  s.p5 = rank(0.05);
  s.median = rank(0.5);
  s.p95 = rank(0.95);
  s.max = v.back();
  return s;
}

MonteCarloSummary SummarizeMonteCarlo(const MonteCarloResult& r) {
  MonteCarloSummary out;
  out.count = r.samples.size();
  if (r.samples.empty()) return out;
  const double n = static_cast<double>(r.samples.size());
  std::size_t pass = 0, stable = 0, scen = 0;
  for (const Evaluation& e : r.samples) {
    bool st = true, sc = true;
    for (const auto& p : e.stability) st = st && p.pass;
    for (const auto& s : e.scenarios) sc = sc && s.simulated && s.violation <= 0.0;
    pass += e.feasible;
    stable += st;
    scen += sc;
  }
  out.pass_fraction = pass / n;
  out.stability_pass_fraction = stable / n;
  out.scenarios_pass_fraction = scen / n;
  const Evaluation& first = r.samples.front();
  for (std::size_t j = 0; j < first.scenarios.size(); ++j) {
    ScenarioSpread s;
    s.name = first.scenarios[j].name;
    std::vector<double> rms, sat, res;
    std::size_t ok = 0;
    for (const Evaluation& e : r.samples) {
      const ScenarioResult& x = e.scenarios[j];
      ok += x.simulated && x.violation <= 0.0;
      if (!x.simulated) {
        ++s.failed;
        continue;
      }
      rms.push_back(x.metrics.rms_error_m);
      sat.push_back(x.metrics.saturation_fraction);
      res.push_back(x.metrics.residual_motion_m);
    }
    s.rms_error_m = SpreadOf(std::move(rms));
    s.saturation_fraction = SpreadOf(std::move(sat));
    s.residual_motion_m = SpreadOf(std::move(res));
    s.pass_fraction = ok / n;
    out.scenarios.push_back(std::move(s));
  }
  for (std::size_t i = 0; i < first.stability.size(); ++i) {
    PointSpread p;
    p.name = first.stability[i].name;
    std::vector<double> rate, gm, dm;
    std::size_t ok = 0;
    for (const Evaluation& e : r.samples) {
      const PointReport& x = e.stability[i];
      ok += x.pass;
      if (std::isfinite(x.decay_rate) && x.error.empty()) rate.push_back(x.decay_rate);
      const bool stable_loop = x.error.empty() && x.spectral_radius < 1.0;
      gm.push_back(stable_loop && !std::isnan(x.gain_margin) ? x.gain_margin : 1.0);
      dm.push_back(stable_loop && !std::isnan(x.delay_margin_s) ? x.delay_margin_s : 0.0);
    }
    p.decay_rate_per_s = SpreadOf(std::move(rate));
    p.gain_margin = SpreadOf(std::move(gm));
    p.delay_margin_s = SpreadOf(std::move(dm));
    p.pass_fraction = ok / n;
    out.points.push_back(std::move(p));
  }
  return out;
}

}  // namespace hydtune::tune
