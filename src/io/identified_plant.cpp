#include "io/identified_plant.h"

#include <algorithm>
#include <cmath>

#include "core/errors.h"
#include "io/sha256.h"

namespace hydtune {
namespace {

// A number, or null where it is not finite (JSON has no NaN).
Json FiniteOrNull(double v) { return std::isfinite(v) ? Json(v) : Json(nullptr); }

// A sensor's bias ("sensors.pc.bias"), not a plant parameter: written to identification.sensors,
// so that identification.parameters and .correlation, which tune and check draw plants from,
// hold plant fields only.
bool IsSensorKey(const std::string& key) { return key.rfind("sensors.", 0) == 0; }

Json ParametersJson(const IdentificationRecord& id) {
  Json params = Json::object();
  for (const ParamEstimate& pe : id.params) {
    if (IsSensorKey(pe.key)) continue;
    Json p = {{"value", pe.value}, {"free", pe.free}, {"guess", pe.guess}};
    if (pe.free) {
      p["std"] = FiniteOrNull(pe.std);
      p["std_white_residuals"] = FiniteOrNull(pe.std_white);
      p["equation_error"] = pe.equation_error;
    } else {
      p["std"] = 0.0;
    }
    params[pe.key] = p;
  }
  return params;
}

// The plant parameters' block of the correlation (the marginal of the joint one: the sensor
// biases' rows and columns left out).
Json CorrelationJson(const IdentificationRecord& id) {
  Json matrix = Json::array(), names = Json::array();
  for (Eigen::Index i = 0; i < id.correlation.rows(); ++i) {
    if (IsSensorKey(id.free_keys[i])) continue;
    names.push_back(id.free_keys[i]);
    Json row = Json::array();
    for (Eigen::Index j = 0; j < id.correlation.cols(); ++j)
      if (!IsSensorKey(id.free_keys[j])) row.push_back(FiniteOrNull(id.correlation(i, j)));
    matrix.push_back(row);
  }
  return {{"parameters", names}, {"matrix", matrix}};
}

// identification.sensors: each fitted bias as {"bias", "std", "std_white_residuals", "guess",
// "correlation": {free parameter: r}} under its channel ("pc", "ps"); null when none is free.
Json SensorsJson(const IdentificationRecord& id) {
  Json out = Json::object();
  for (const ParamEstimate& pe : id.params) {
    if (!IsSensorKey(pe.key) || !pe.free) continue;
    Json corr = Json::object();
    const auto me = std::find(id.free_keys.begin(), id.free_keys.end(), pe.key);
    const Eigen::Index i = me - id.free_keys.begin();
    for (std::size_t j = 0; me != id.free_keys.end() && j < id.free_keys.size(); ++j)
      if (static_cast<Eigen::Index>(j) != i && i < id.correlation.rows())
        corr[id.free_keys[j]] = FiniteOrNull(id.correlation(i, static_cast<Eigen::Index>(j)));
    const std::string channel = pe.key.substr(8, pe.key.find('.', 8) - 8);  // "pc", "ps"
    out[channel] = {{"bias", pe.value},
                    {"std", FiniteOrNull(pe.std)},
                    {"std_white_residuals", FiniteOrNull(pe.std_white)},
                    {"guess", pe.guess},
                    {"unit", "Pa"},
                    {"correlation", corr}};
  }
  return out.empty() ? Json(nullptr) : out;
}

// The piston fit's costs, residual statistics (x and p_c, or x, p_a and p_b) and sigma
// method, into `j`.
void FitJson(const FitFigures& fit, const std::string& sigma_method, bool four_way, Json* j) {
  Json& id = *j;
  id["final_cost"] = fit.final_cost;
  id["initial_cost"] = fit.initial_cost;
  id["iterations"] = fit.iterations;
  id["converged"] = fit.converged;
  auto acf = [](const ChannelStats& c) {
    return Json{{"lag1", c.rho1}, {"positive_sum", c.acf_sum}};
  };
  if (four_way) {
    id["residual_rms"] = {{"x_m", fit.x.rms}, {"pa_Pa", fit.pa.rms}, {"pb_Pa", fit.pb.rms}};
    id["residual_autocorrelation"] = {{"x", acf(fit.x)}, {"pa", acf(fit.pa)}, {"pb", acf(fit.pb)}};
  } else {
    id["residual_rms"] = {{"x_m", fit.x.rms}, {"pc_Pa", fit.pc.rms}};
    id["residual_autocorrelation"] = {{"x", acf(fit.x)}, {"pc", acf(fit.pc)}};
  }
  id["sigma_method"] = sigma_method;
  id["sigma_clusters"] = fit.clusters;
  id["residual_variance"] = fit.residual_variance;
  id["correlation_factor"] = fit.correlation_factor;
}

Json MethodJson(const FitFigures& fit, const IdentificationMethod& m) {
  return {{"equation_error",
           {{"savitzky_golay_window_s", m.savitzky_golay_window_s},
            {"savitzky_golay_order", m.savitzky_golay_order}}},
          {"output_error",
           {{"segment_s", m.segment_s},
            {"integrator", m.integrator},
            {"shooting_states", m.shooting_states},
            {"loss", m.loss},
            {"huber_scale", m.huber_scale},
            {"segments", fit.segments},
            {"cluster_s", m.cluster_s},
            {"residuals", fit.residuals}}}};
}

Json ValidationJson(const ValidationFigures& v, bool four_way) {
  Json val = {{"source", v.source}, {"ok", v.ok}};
  if (v.ok) {
    val["x_nrmse_percent"] = v.fit.x_nrmse_percent;
    val["x_rms_m"] = v.fit.x_rms_m;
    if (four_way) {
      val["pa_nrmse_percent"] = v.fit.pa_nrmse_percent;
      val["pb_nrmse_percent"] = v.fit.pb_nrmse_percent;
      val["pa_rms_Pa"] = v.fit.pa_rms_Pa;
      val["pb_rms_Pa"] = v.fit.pb_rms_Pa;
    } else {
      val["pc_nrmse_percent"] = v.fit.pc_nrmse_percent;
      val["pc_rms_Pa"] = v.fit.pc_rms_Pa;
    }
  } else {
    val["error"] = v.error;
  }
  return val;
}

Json ValveFitJson(const FitFigures& v) {
  return {{"channel", "u -> xv, eq. (4), command held over each sample"},
          {"final_cost", v.final_cost},
          {"iterations", v.iterations},
          {"converged", v.converged},
          {"segments", v.segments},
          {"residual_rms_xv_m", v.x.rms},
          {"residual_variance", v.residual_variance},
          {"cross_covariance_with_other_parameters", 0}};
}

Json ScoreJson(const ScoreTest& s) {
  return {{"parameter", s.key},
          {"channel", s.channel},
          {"value", s.value},
          {"step", FiniteOrNull(s.step)},
          {"step_std", FiniteOrNull(s.step_sigma)},
          {"z", FiniteOrNull(s.z)},
          {"statistic", FiniteOrNull(s.statistic)},
          {"p_value", FiniteOrNull(s.p_value)},
          {"cost_drop", FiniteOrNull(s.cost_drop)},
          {"clusters", s.clusters},
          {"significant", s.significant}};
}

Json DiagnosticsJson(const Diagnostics& d, const ConsistencyLimits& lim) {
  Json noise = Json::object(), white = Json::object();
  for (const NoiseRatio& n : d.noise)
    noise[n.channel] = {{"residual_rms", n.residual_rms},
                        {"noise_sigma", n.noise_sigma},
                        {"sensor_noise_sigma", n.sensor_noise},
                        {"supply_noise_response", n.supply_response},
                        {"ratio", FiniteOrNull(n.ratio)}};
  for (const WhitenessTest& w : d.whiteness)
    white[w.channel] = {{"test", "Ljung-Box"},
                        {"lags", w.lags},
                        {"statistic", FiniteOrNull(w.statistic)},
                        {"p_value", FiniteOrNull(w.p_value)},
                        {"samples", w.samples}};
  Json scores = Json::array();
  for (const ScoreTest& s : d.scores) scores.push_back(ScoreJson(s));
  Json suggested = Json::array();
  for (const ScoreTest& s : d.scores)
    if (s.significant) suggested.push_back(s.key);
  Json out = {{"consistent", d.consistent},
              {"residual_variance", d.residual_variance},
              {"autocorrelation_factor", d.autocorrelation_factor},
              {"expected_autocorrelation_factor", d.expected_autocorrelation_factor},
              {"autocorrelation_limit", d.autocorrelation_limit},
              {"noise", noise},
              {"whiteness", white},
              {"validation_nrmse", FiniteOrNull(d.validation_nrmse)},
              {"validation_noise_floor", FiniteOrNull(d.validation_noise_floor)},
              {"validation_pc_nrmse", FiniteOrNull(d.validation_pc_nrmse)},
              {"validation_pc_noise_floor", FiniteOrNull(d.validation_pc_noise_floor)},
              {"suggested_free", suggested},
              {"score_tests", scores},
              {"limits",
               {{"max_noise_ratio", lim.max_noise_ratio},
                {"max_autocorrelation_factor", lim.max_autocorrelation_factor},
                {"max_validation_ratio", lim.max_validation_ratio},
                {"score_level", lim.score_level},
                {"whiteness_level_xv", lim.whiteness_level}}}};
  if (d.four_way) {  // the chambers in place of pc (a three-way file is written as before)
    out.erase("validation_pc_nrmse");
    out.erase("validation_pc_noise_floor");
    out["validation_pa_nrmse"] = FiniteOrNull(d.validation_pa_nrmse);
    out["validation_pa_noise_floor"] = FiniteOrNull(d.validation_pa_noise_floor);
    out["validation_pb_nrmse"] = FiniteOrNull(d.validation_pb_nrmse);
    out["validation_pb_noise_floor"] = FiniteOrNull(d.validation_pb_noise_floor);
  }
  return out;
}

Json AutoJson(const IdentificationRecord& id) {
  Json steps = Json::array();
  for (const AutoStep& s : id.auto_steps) {
    Json j = {{"free", s.free},
              {"final_cost", s.final_cost},
              {"consistent", s.consistent},
              {"rejected", s.rejected},
              {"tried", s.tried}};
    if (!s.added.empty()) {
      j["added"] = s.added;
      j["z"] = s.z;
    }
    steps.push_back(j);
  }
  return {{"steps", steps}, {"stop", id.auto_stop}};
}

Json LogsJson(const std::vector<LogFitInfo>& logs) {
  Json out = Json::array();
  for (const LogFitInfo& log : logs)
    out.push_back({{"path", log.path},
                   {"sha256", Sha256File(log.path)},
                   {"rows", log.rows},
                   {"rows_fitted", log.rows_fitted},
                   {"pieces", log.pieces},
                   {"skipped_rows", log.skipped_rows}});
  return out;
}

// A file the identification read, with its hash.
Json FileJson(const std::string& path) { return {{"path", path}, {"sha256", Sha256File(path)}}; }

}  // namespace

Json IdentificationJson(const IdentificationRecord& id) {
  Json j;
  j["hydtune_version"] = HYDTUNE_VERSION;
  j["parameters"] = ParametersJson(id);
  j["correlation"] = CorrelationJson(id);
  if (Json sensors = SensorsJson(id); !sensors.is_null()) j["sensors"] = sensors;
  const bool four_way = id.plant.configuration == Configuration::kFourWay;
  FitJson(id.fit, id.method.sigma_method, four_way, &j);
  j["method"] = MethodJson(id.fit, id.method);
  j["validation"] = ValidationJson(id.validation, four_way);
  if (id.valve_fitted) j["valve_fit"] = ValveFitJson(id.valve_fit);
  j["logs"] = LogsJson(id.logs);
  if (!id.validation.log_path.empty()) j["validation_log"] = FileJson(id.validation.log_path);
  if (!id.columns_file.empty()) j["columns"] = FileJson(id.columns_file);
  j["notes"] = id.notes;
  j["diagnostics"] = DiagnosticsJson(id.diagnostics, id.limits);
  j["warnings"] = id.diagnostics.warnings;
  if (!id.auto_steps.empty()) j["free_auto"] = AutoJson(id);
  return j;
}

std::string IdentifiedName(const std::string& guess) {
  const std::string suffix = "_identified";
  const bool already = guess.size() >= suffix.size() &&
                       guess.compare(guess.size() - suffix.size(), suffix.size(), suffix) == 0;
  return already ? guess : guess + suffix;
}

PlantConfig IdentifiedPlant(const PlantConfig& guess, const IdentificationRecord& record,
                            const std::string& name, const Json& priors) {
  PlantConfig out = guess;
  out.name = name;
  out.params = record.plant;
  // The raw block and its typed covariance, together.
  Json block = IdentificationJson(record);
  if (priors.is_object() && !priors.empty()) block["priors"] = priors;
  SetIdentification(std::move(block), &out);
  return out;
}

void WriteIdentifiedPlant(const std::string& path, const PlantConfig& guess,
                          const IdentificationRecord& record, const std::string& name,
                          const Json& priors) {
  WriteFileAtomic(path, DumpJson(PlantFileJson(IdentifiedPlant(guess, record, name, priors))));
}

Json GuessPriors(const PlantConfig& guess, const std::vector<std::string>& fitted,
                 std::vector<std::string>* dropped) {
  Json out = Json::object();
  if (!guess.identification.is_object() || !guess.identification.contains("priors")) return out;
  for (const auto& [name, v] : guess.identification.at("priors").items()) {
    if (std::find(fitted.begin(), fitted.end(), name) == fitted.end()) {
      out[name] = v;
    } else if (dropped != nullptr) {
      dropped->push_back(name);
    }
  }
  return out;
}

void RequirePlausibleFit(const PlantParams<double>& fitted, const std::string& model) {
  if (const auto issue = CheckPlausible(fitted))
    throw InputError("identify: the fitted " + issue->key + " is implausible: " + issue->message +
                     ": the logs do not fit this plant as read; check the logs' units "
                     "(--columns MAP.json) and the guess " + model + "; nothing written");
}

}  // namespace hydtune
