// CONTROLLER.json ("schema": "hydtune.controller/1"): the tuned controller's block and the PD
// baseline's, each with its cost, its stability report and the search's record, and the run's
// provenance. The controller objects come from the typed configs (ControllerConfigToJson).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

#include "core/errors.h"
#include "io/controller_reader.h"
#include "io/sha256.h"
#include "tune/optimize.h"
#include "tune/slow_mode.h"

namespace hydtune::tune {
namespace {

// A margin with no crossing is infinite, and an unstable loop's is NaN; JSON has neither, so
// both are written as null ("stable" tells them apart).
Json Finite(double v) { return std::isfinite(v) ? Json(v) : Json(nullptr); }

}  // namespace

Json StabilityJson(const TuneConfig& c, const StabilityOptions& o,
                   const std::vector<PointReport>& pts) {
  Json j;
  bool pass = true;
  double worst = -std::numeric_limits<double>::infinity();
  Json arr = Json::array();
  for (const auto& p : pts) {
    Json e;
    e["name"] = p.name;
    e["spectral_radius"] = p.spectral_radius;
    e["decay_rate_per_s"] = Finite(p.decay_rate);
    e["stable"] = p.error.empty() && p.spectral_radius < 1.0;  // a failed linearisation: not shown stable
    if (p.delay_states > 0) e["delay_states"] = p.delay_states;
    e["min_damping"] = p.min_damping;
    e["radius_margin"] = p.radius_margin;
    e["damping_margin"] = p.damping_margin;
    e["margins"] = MarginKindName(p.kind);
    if (p.substeps > 0) e["substeps"] = p.substeps;
    if (p.kind == MarginKind::kFloquet) {
      e["period_s"] = p.period_s;
      e["window_start_s"] = p.window_start_s;
      e["window_s"] = p.window_s;
    } else if (p.kind == MarginKind::kFrozenTime) {
      e["frozen_samples"] = p.frozen_samples;
      e["worst_time_s"] = p.worst_time_s;
    }
    if (p.has_loop) {
      e["gain_margin"] = Finite(p.gain_margin);
      e["delay_margin_s"] = Finite(p.delay_margin_s);
      if (p.kind == MarginKind::kFloquet) {
        // The command scalings at which the periodic loop loses stability (null: none found).
        e["gain_scale_low"] = p.gain_low > 0.0 ? Json(p.gain_low) : Json(nullptr);
        e["gain_scale_high"] = Finite(p.gain_high);
      } else {
        e["phase_margin_deg"] = Finite(p.phase_margin_deg);
        e["crossover_rad_s"] = p.crossover_rad_s;
        e["modulus_margin"] = Finite(p.modulus_margin);
      }
    }
    e["pass"] = p.pass;
    if (!p.error.empty()) e["error"] = p.error;
    arr.push_back(e);
    pass = pass && p.pass;
    worst = std::max(worst, p.violation());
  }
  j["pass"] = pass;
  j["criterion"] = CriterionName(o.criterion);
  j["radius_limit"] = std::exp(-o.min_decay_rate / c.sample_rate);
  j["min_decay_rate_per_s"] = o.min_decay_rate;
  if (o.criterion != Criterion::kMargins) j["damping_floor"] = o.min_damping;
  if (o.criterion != Criterion::kDamping) {
    j["gain_margin_floor"] = o.min_gain_margin;
    j["delay_margin_floor_s"] = o.min_delay_margin > 0.0 ? o.min_delay_margin : 1.0 / c.sample_rate;
  }
  j["worst_violation"] = worst;
  j["points"] = arr;
  return j;
}

Json ScenarioJson(const ScenarioResult& s) {
  Json o;
  o["name"] = s.name;
  o["cost"] = s.cost;
  o["rms_error_m"] = s.metrics.rms_error_m;
  o["max_error_m"] = s.metrics.max_error_m;
  o["saturation_fraction"] = s.metrics.saturation_fraction;
  o["residual_motion_m"] = s.metrics.residual_motion_m;
  if (s.metrics.force_rms_error_N) o["force_rms_error_N"] = *s.metrics.force_rms_error_N;
  o["violation"] = s.violation;
  if (!s.error.empty()) o["error"] = s.error;
  return o;
}

namespace {

Json CostJson(const Evaluation& e) {
  Json j;
  // The sum of scenario costs, also for an infeasible baseline (whose objective was a penalty).
  double total = 0.0;
  for (const auto& s : e.scenarios) total += s.cost;
  j["total"] = e.scenarios.empty() ? e.cost : total;
  Json arr = Json::array();
  for (const auto& s : e.scenarios) arr.push_back(ScenarioJson(s));
  j["scenarios"] = arr;
  return j;
}

Json OptimizerJson(const TunedController& t) {
  Json j;
  j["evaluations"] = t.evaluations;
  j["infeasible"] = t.infeasible;
  j["stopped_by_maxtime"] = t.stopped_by_maxtime;
  j["interrupted"] = t.interrupted;
  Json st = Json::array();
  for (const auto& s : t.stages)
    st.push_back({{"algorithm", s.algorithm}, {"evaluations", s.evaluations}, {"result", s.result}});
  j["stages"] = st;
  return j;
}

Json ValuesJson(const std::vector<FieldValue>& values) {
  Json j = Json::object();
  for (const FieldValue& v : values) j[v.name] = v.value;
  return j;
}

Json GainsJson(const ControllerSpec& spec, const std::vector<double>& gains) {
  Json j = Json::object();
  for (std::size_t k = 0; k < spec.free.size() && k < gains.size(); ++k) j[spec.free[k].key] = gains[k];
  return j;
}

// The one-sided 95 % Wilson lower bound of a pass fraction of `passed` in `n`.
double WilsonLower95(std::size_t passed, std::size_t n) {
  if (n == 0) return 0.0;
  const double z = 1.6448536269514722, N = static_cast<double>(n), p = passed / N;
  const double centre = p + z * z / (2 * N), half = z * std::sqrt(p * (1 - p) / N + z * z / (4 * N * N));
  return std::max(0.0, (centre - half) / (1 + z * z / N));
}

// The final check on fresh draws: the pass fractions, per scenario and point, and the worst plant.
Json VerifyJson(const MonteCarloStage& m) {
  const MonteCarloSummary& v = *m.verify;
  Json j;
  j["samples"] = v.count;
  j["seed"] = m.verify_seed;
  j["passed"] = m.verify_passed;
  j["pass_fraction"] = v.pass_fraction;
  j["pass_fraction_lower_95"] = WilsonLower95(m.verify_passed, v.count);
  j["meets"] = m.verify_passed >= RequiredPasses(m.spec.pass_fraction, v.count);
  j["stability_pass_fraction"] = v.stability_pass_fraction;
  j["scenarios_pass_fraction"] = v.scenarios_pass_fraction;
  Json per = Json::array();
  for (const ScenarioSpread& s : v.scenarios)
    per.push_back({{"name", s.name}, {"pass_fraction", s.pass_fraction}});
  for (const PointSpread& p : v.points)
    per.push_back({{"name", p.name}, {"pass_fraction", p.pass_fraction}});
  j["per_check"] = per;
  j["worst"] = {{"sample", m.verify_worst}, {"why", m.verify_worst_why},
                {"values", ValuesJson(m.verify_worst_values)}};
  return j;
}

// A block's "monte_carlo": whether the stage ran (else why not), its verdict, the chosen gains'
// pass fraction on the search draw and on the fresh one, the candidates, cuts and re-searches.
Json MonteCarloJson(const TuneConfig& c, const TunedController& t) {
  const MonteCarloStage& m = *t.monte_carlo;
  Json j;
  j["ran"] = m.ran;
  if (!m.ran) {
    j["skipped"] = m.skipped;
    return j;
  }
  j["pass"] = m.pass;
  j["required_pass_fraction"] = m.spec.pass_fraction;
  const McCandidate& k = m.candidates[m.chosen];
  j["search"] = {{"samples", k.count}, {"seed", m.spec.seed}, {"passed", k.passed},
                 {"pass_fraction", k.count ? static_cast<double>(k.passed) / k.count : 0.0},
                 {"meets", k.meets}};
  j["verify"] = m.verify ? VerifyJson(m) : Json(nullptr);
  j["corner_winner_cost"] = m.corner_cost;
  Json cands = Json::array();
  for (const McCandidate& x : m.candidates)
    cands.push_back({{"round", x.round}, {"cost", x.cost}, {"passed", x.passed},
                     {"samples", x.count}, {"meets", x.meets}, {"gains", GainsJson(t.spec, x.gains)}});
  j["candidates"] = cands;
  Json cuts = Json::array();
  for (const McCut& x : m.cuts)
    cuts.push_back({{"round", x.round}, {"seed", x.seed}, {"sample", x.sample}, {"violation", x.violation},
                    {"why", x.why}, {"values", ValuesJson(x.values)}});
  j["cuts"] = cuts;
  Json rs = Json::array();
  for (const StageResult& st : m.rounds)
    rs.push_back({{"algorithm", st.algorithm}, {"evaluations", st.evaluations}, {"result", st.result}});
  j["re_searches"] = rs;
  Json earlier = Json::array();
  for (const auto& v : m.earlier_verifies)
    earlier.push_back({{"seed", v.seed}, {"passed", v.passed}, {"samples", v.count}});
  j["earlier_verifications"] = earlier;
  j["evaluations"] = m.evaluations;
  j["interrupted"] = m.interrupted;
  if (!m.pass) j["diagnosis"] = MonteCarloDiagnosis(c, t);
  return j;
}

// One tuned controller's block: its best feasible gains (or the least violating), simulated
// if the search did not, and the final gains' check again, with the loop margins at the valve
// command reported for every point whatever the criterion (pass/fail is the criterion's, as in
// the search).
Json Block(const TuneConfig& c, const TunedController& t) {
  const Evaluation& e0 = t.best ? *t.best : t.least_violating;
  // A search interrupted before its first evaluation reports its start gains.
  const std::vector<double> gains = e0.gains.empty() ? StartGains(t.spec) : e0.gains;
  const Evaluation e = e0.scenarios.empty() || e0.gains.empty()
                           ? EvaluateCandidate(c, t.spec, gains, 1, true)
                           : e0;
  const ControllerConfig k = CandidateConfig(t.spec, e.gains);
  Json b;
  b["controller"] = ControllerConfigToJson(k, t.spec.model);
  // Feasible: the tune's checks and, when the Monte Carlo stage ran, its pass fraction.
  const bool mc_ok = !t.monte_carlo || !t.monte_carlo->ran || t.monte_carlo->pass;
  b["feasible"] = e.feasible && mc_ok;
  b["cost"] = CostJson(e);
  StabilityOptions report = t.spec.stability;
  report.report_loop = true;
  const auto law = MakeController(k);
  b["margin"] = StabilityJson(c, t.spec.stability, StabilityPoints(c, *law, report, 1));
  b["optimizer"] = OptimizerJson(t);
  if (t.monte_carlo) b["monte_carlo"] = MonteCarloJson(c, t);
  return b;
}

Json Provenance(const TuneConfig& c) {
  Json prov;
  const std::string tune_name = c.file.substr(c.file.find_last_of('/') + 1);
  prov["tune"] = {{"file", tune_name}, {"sha256", Sha256File(c.file)}};
  if (!c.plant_file.empty())
    prov["plant"] = {{"file", c.plant_file.substr(c.plant_file.find_last_of('/') + 1)},
                     {"sha256", Sha256File(c.plant_file)}};
  else
    prov["plant"] = {{"file", "(inline in " + tune_name + ")"},
                     {"sha256", Sha256Hex(DumpJson(PlantToJson(c.plant)))}};
  prov["hydtune_version"] = HYDTUNE_VERSION;
  prov["seed"] = c.seed;
  const MonteCarloSpec& mc = c.monte_carlo;
  if (mc.enabled) {
    // The draws of the Monte Carlo stage: `hydtune check --tune T --samples N --seed S` draws
    // the same plants.
    Json ranges = Json::object();
    for (const ParameterRange& r : c.ranges)
      ranges[r.name] = {RangeValue(r, r.low, c.plant.params), RangeValue(r, r.high, c.plant.params)};
    prov["monte_carlo"] = {{"ranges", ranges},           {"samples", mc.samples},
                           {"seed", mc.seed},            {"pass_fraction", mc.pass_fraction},
                           {"verify_samples", mc.verify_samples}, {"verify_seed", mc.verify_seed}};
  } else {
    prov["monte_carlo"] = {{"skipped", mc.skipped}};
  }
  return prov;
}

// The sweep: every floor (ascending) with its feasibility, cost, smallest margins, gains and
// evaluations, and which point the controller block is.
Json ParetoJson(const TuneResult& r) {
  Json pts = Json::array();
  const std::vector<ParetoRow> rows = ParetoRows(r);
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const ParetoRow& row = rows[i];
    const TunedController& t = r.pareto[i].tuned;
    Json p;
    p["floor"] = DelayFloorLabel(row.min_delay_margin);
    p["min_delay_margin_s"] = row.min_delay_margin;
    p["feasible"] = row.feasible;
    p["cost"] = Finite(row.cost);
    p["delay_margin_s"] = Finite(row.delay_margin_s);
    p["gain_margin"] = Finite(row.gain_margin);
    Json g = Json::object();
    for (std::size_t k = 0; k < t.spec.free.size() && k < row.gains.size(); ++k)
      g[t.spec.free[k].key] = row.gains[k];
    p["gains"] = g;
    p["evaluations"] = row.evaluations;
    // The floor whose search found these gains (ShareAcrossFloors): its own, or a looser one's
    // gains that meet this floor with margin to spare.
    if (row.feasible) p["found_by_floor"] = DelayFloorLabel(r.pareto[i].found_at);
    p["stopped_by_maxtime"] = t.stopped_by_maxtime;
    p["interrupted"] = t.interrupted;
    pts.push_back(p);
  }
  Json j;
  j["parameter"] = "min_delay_margin";
  j["points"] = pts;
  j["chosen"] = DelayFloorLabel(r.pareto[r.chosen].min_delay_margin);
  j["chosen_by"] = r.chosen_by;
  return j;
}

}  // namespace

std::string FailedSearchDiagnosis(const TuneConfig& c, const TuneResult& r) {
  return FailedSearchDiagnosis(c, r.controller);
}

std::string MonteCarloDiagnosis(const TuneConfig& c, const TunedController& t) {
  const MonteCarloStage& m = *t.monte_carlo;
  const McCandidate& k = m.candidates[m.chosen];
  const std::size_t need = RequiredPasses(m.spec.pass_fraction, k.count);
  char buf[512];
  if (!m.winner) {
    std::snprintf(buf, sizeof buf,
                  "no %s gains passed %zu of the %zu plants drawn within the ranges (seed %llu): "
                  "%zu candidates over %zu re-searches with %zu failing plants added; the most "
                  "passing (cost %.4g) passed %zu",
                  t.spec.base.type.c_str(), need, k.count,
                  static_cast<unsigned long long>(m.spec.seed), m.candidates.size(),
                  m.rounds.size(), m.cuts.size(), k.cost, k.passed);
  } else if (m.verify) {
    std::snprintf(buf, sizeof buf,
                  "the %s gains that passed %zu of %zu drawn plants passed %zu of %zu fresh ones "
                  "(seed %llu), fewer than the %zu a pass fraction of %.4g asks for",
                  t.spec.base.type.c_str(), k.passed, k.count, m.verify_passed, m.verify->count,
                  static_cast<unsigned long long>(m.verify_seed),
                  RequiredPasses(m.spec.pass_fraction, m.verify->count), m.spec.pass_fraction);
  } else {
    return "the Monte Carlo stage was interrupted before its verification";
  }
  std::string out = buf;
  if (m.verify && !m.verify_worst_why.empty())
    out += "; worst fresh plant #" + std::to_string(m.verify_worst) + ": " + m.verify_worst_why;
  else if (!m.cuts.empty())
    out += "; most violated plant #" + std::to_string(m.cuts.front().sample) + ": " + m.cuts.front().why;
  (void)c;
  return out + ". Lower \"monte_carlo.pass_fraction\", narrow the \"ranges\", or add the "
               "failing plants' parameters to the corners or scenarios";
}

// A decay-rate floor missed at a rest point: the slowest mode there, named and tested against
// the gains (tune/slow_mode.h); otherwise where a floor no gain meets points.
static std::string DecayFloorDiagnosis(const TuneConfig& c, const ControllerSpec& spec,
                                       const Evaluation& e) {
  bool decay_missed = false;
  for (const auto& p : e.stability)
    decay_missed = decay_missed || (p.kind == MarginKind::kRest && p.error.empty() &&
                                    p.radius_margin < 0.0 && p.spectral_radius < 1.0);
  if (decay_missed && !e.gains.empty())
    if (const auto m = SlowestRestMode(c, spec, e.gains); m && m->gain_independent)
      return "The decay-rate floor: " + DescribeSlowMode(*m, spec.stability.min_decay_rate) +
             "; a scenario limit may need more budget or wider bounds";
  return "A margin or decay-rate floor that no gain meets points at the sample rate or the "
         "requirement; a scenario limit may need more budget or wider bounds";
}

std::string FailedSearchDiagnosis(const TuneConfig& c, const TunedController& t) {
  if (t.best) return "";
  if (t.monte_carlo && t.monte_carlo->ran) return MonteCarloDiagnosis(c, t);
  // What limits the least-violating candidate, and its gains.
  const Evaluation& lv = t.least_violating;
  const Evaluation e = lv.scenarios.empty() && !lv.gains.empty()
                           ? EvaluateCandidate(c, t.spec, lv.gains, 1, true)
                           : lv;
  std::string gains;
  for (std::size_t i = 0; i < t.spec.free.size() && i < e.gains.size(); ++i) {
    char buf[96];
    std::snprintf(buf, sizeof buf, "%s%s %.4g", gains.empty() ? "" : ", ",
                  t.spec.free[i].key.c_str(), e.gains[i]);
    gains += buf;
  }
  const std::string why = DescribeViolation(e, t.spec.stability, c.sample_rate);
  return "no feasible " + t.spec.base.type + " gains in " + std::to_string(t.evaluations) +
         " evaluations (least violation " + std::to_string(lv.violation) + ", at " + gains +
         "). Most violated: " +
         (why.empty() ? "nothing (interrupted before a feasible point)" : why) + ". " +
         DecayFloorDiagnosis(c, t.spec, e);
}

namespace {

// A failed tune's diagnosis names what limits each of the other controllers too, so that a
// user can tell the requirement (every controller at its floor) from the main law.
std::string LimitsOfTheOthers(const TuneConfig& c, const TuneResult& r) {
  std::string out;
  auto add = [&](const char* name, const TunedController& t) {
    const Evaluation& e = t.best ? *t.best : t.least_violating;
    if (e.stability.empty()) return;
    out += std::string(out.empty() ? ". Limiting requirement of the " : "; of the ") + name +
           (t.best ? "" : " (no feasible gains either)") + ": " +
           LimitingMargin(e.stability, t.spec.stability, c.sample_rate);
  };
  if (r.baseline) add("baseline", *r.baseline);
  add("pd_baseline", r.pd);
  return out;
}

}  // namespace

Json ControllerFileJson(const TuneConfig& c, const TuneResult& r) {
  Json j;
  j["schema"] = "hydtune.controller/1";
  j["name"] = c.name;
  // The tuned controller's block at the top level, the bare PD's under "pd_baseline" and the
  // industrial baseline's (if tuned) under "baseline".
  const Json main = Block(c, r.controller);
  for (const char* k : {"controller", "feasible", "cost", "margin", "optimizer"}) j[k] = main[k];
  if (main.contains("monte_carlo")) j["monte_carlo"] = main["monte_carlo"];
  // A failed search keeps its least-violating gains (for diagnosis; the runtime refuses them)
  // and the PD baseline, which is not lost.
  if (!r.controller.best) j["diagnosis"] = FailedSearchDiagnosis(c, r) + LimitsOfTheOthers(c, r);
  const bool interrupted =
      r.controller.interrupted || r.pd.interrupted || (r.baseline && r.baseline->interrupted);
  j["complete"] = !interrupted;
  if (interrupted)
    j["incomplete_reason"] = "interrupted (SIGINT) after " + std::to_string(TotalEvaluations(r)) +
                             (r.controller.best ? " evaluations: best feasible gains so far"
                                                : " evaluations, before any feasible gains");
  j["sample_rate"] = c.sample_rate;
  j["saturation"] = {{"spool_limit", c.plant.params.valve.spool_limit}};
  // A four_way rig: the runtime needs its configuration (which pressures it measures), and a
  // law without a model of its own (pd) its stroke and pressures. Three-way files stay as they
  // were (the runtime's default).
  if (c.plant.params.configuration == Configuration::kFourWay) j["plant"] = PlantToJson(c.plant);
  // The valve's electrical side, when the plant gives it: the runtime's command in signal units.
  if (const ValveSignal v = ValveSignalOf(c.plant.params); v.unit != SignalUnit::kNone)
    j["valve_signal"] = ValveSignalJson(v);
  j["pd_baseline"] = Block(c, r.pd);
  if (r.baseline) {
    // The industrial baseline (pd_ff), tuned as the main controller is.
    j["baseline"] = Block(c, *r.baseline);
    if (!r.baseline->best) j["baseline"]["diagnosis"] = FailedSearchDiagnosis(c, *r.baseline);
  }
  if (!r.pareto.empty()) j["pareto"] = ParetoJson(r);
  j["provenance"] = Provenance(c);
  return j;
}

}  // namespace hydtune::tune
