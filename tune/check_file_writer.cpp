// CHECK.json: the nominal check (points with their margins, scenario results) and, with
// --samples, the Monte Carlo spread and the worst plant with its drawn parameters.
#include <cmath>
#include <string>

#include "core/errors.h"
#include "hydtune/plant_fields.h"
#include "tune/check_file.h"
#include "tune/optimize.h"

namespace hydtune::tune {
namespace {

Json Finite(double v) { return std::isfinite(v) ? Json(v) : Json(nullptr); }

// Order statistics; non-finite (an infinite margin: no crossing) written as null.
Json SpreadJson(const Spread& s) {
  return {{"min", Finite(s.min)}, {"p5", Finite(s.p5)},   {"median", Finite(s.median)},
          {"p95", Finite(s.p95)}, {"max", Finite(s.max)}, {"count", s.count}};
}

Json PointsJson(const CheckRun& run, const std::vector<PointReport>& pts) {
  StabilityOptions o = run.stability;
  return StabilityJson(*run.config, o, pts)["points"];
}

Json ScenariosJson(const std::vector<ScenarioResult>& scenarios) {
  Json arr = Json::array();
  for (const auto& s : scenarios) arr.push_back(ScenarioJson(s));
  return arr;
}

Json SamplesJson(const CheckRun& run) {
  const MonteCarloRun& mc = *run.samples;
  const MonteCarloSummary& m = mc.summary;
  Json j;
  j["count"] = m.count;
  j["seed"] = mc.seed;
  j["source"] = mc.source;
  if (!mc.ranges.empty()) {
    Json r = Json::object();
    for (const ParameterRange& p : mc.ranges)
      r[p.name] = {RangeValue(p, p.low, run.config->plant.params),
                   RangeValue(p, p.high, run.config->plant.params)};
    j["ranges"] = r;  // [low, high] in SI on the nominal plant
  } else if (!mc.plants.empty()) {
    Json names = Json::array();
    for (const FieldValue& v : mc.plants.front().values) names.push_back(v.name);
    j["parameters"] = names;
  }
  j["pass_fraction"] = m.pass_fraction;
  j["stability_pass_fraction"] = m.stability_pass_fraction;
  j["scenarios_pass_fraction"] = m.scenarios_pass_fraction;
  Json sc = Json::array();
  for (const ScenarioSpread& s : m.scenarios)
    sc.push_back({{"name", s.name},
                  {"rms_error_m", SpreadJson(s.rms_error_m)},
                  {"saturation_fraction", SpreadJson(s.saturation_fraction)},
                  {"residual_motion_m", SpreadJson(s.residual_motion_m)},
                  {"failed", s.failed},
                  {"pass_fraction", s.pass_fraction}});
  j["scenarios"] = sc;
  Json pts = Json::array();
  for (const PointSpread& p : m.points)
    pts.push_back({{"name", p.name},
                   {"decay_rate_per_s", SpreadJson(p.decay_rate_per_s)},
                   {"gain_margin", SpreadJson(p.gain_margin)},
                   {"delay_margin_s", SpreadJson(p.delay_margin_s)},
                   {"pass_fraction", p.pass_fraction}});
  j["points"] = pts;
  return j;
}

Json WorstJson(const CheckRun& run) {
  const MonteCarloRun& mc = *run.samples;
  const std::size_t k = mc.result.worst;
  const Evaluation& e = mc.result.samples[k];
  Json j;
  j["index"] = k;  // 0-based, in draw order
  j["pass"] = e.feasible;
  j["violation"] = e.violation;
  if (!e.feasible) j["why"] = DescribeViolation(e, run.stability, run.config->sample_rate);
  Json par = Json::object();
  for (const FieldValue& v : mc.plants[k].values) par[v.name] = v.value;
  j["parameters"] = par;  // SI
  j["points"] = PointsJson(run, e.stability);
  j["scenarios"] = ScenariosJson(e.scenarios);
  return j;
}

}  // namespace

Json CheckFileJson(const CheckRun& run) {
  HYDTUNE_CHECK(run.config != nullptr, "CheckRun without its config");
  const TuneConfig& c = *run.config;
  Json j;
  j["schema"] = "hydtune.check/1";
  j["controller_file"] = run.controller_file;
  j["use"] = run.use;
  j["controller_type"] = run.controller_type;
  j["setup"] = run.setup;
  j["plant"] = c.plant.name;
  j["sample_rate"] = c.sample_rate;
  j["pass"] = run.pass();
  j["nominal_pass"] = run.nominal.pass;
  if (!run.nominal.pass) j["why"] = run.nominal.why;
  Json st = StabilityJson(c, run.stability, run.nominal.evaluation.stability);
  j["points"] = st["points"];
  st.erase("points");
  j["stability"] = st;
  j["scenarios"] = ScenariosJson(run.nominal.evaluation.scenarios);
  if (run.samples) {
    j["samples"] = SamplesJson(run);
    j["worst"] = WorstJson(run);
  }
  return j;
}

}  // namespace hydtune::tune
