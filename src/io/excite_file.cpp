#include "io/excite_file.h"

#include <cmath>
#include <numbers>

#include "io/log.h"

namespace hydtune {
namespace {

Json Components(const std::vector<SineComponent>& cs) {
  Json a = Json::array();
  for (const SineComponent& c : cs)
    a.push_back({{"amplitude_m", c.amplitude},
                 {"frequency_hz", c.frequency_hz},
                 {"phase_deg", c.phase_rad * 180.0 / std::numbers::pi}});
  return a;
}

Json DesignJson(const ExcitationDesign& d) {
  return {{"reference", {{"type", "faded multisine"},
                         {"offset_m", d.offset},
                         {"components", Components(d.reference)}}},
          {"dither", {{"type", "faded multisine"},
                      {"peak_m", d.dither_peak},
                      {"components", Components(d.dither)}}},
          {"fade_in_s", d.ramp_s}};
}

Json LimitsJson(const ExcitationLimits& l) {
  return {{"min_extension_m", l.min_extension},
          {"max_extension_m", l.max_extension},
          {"max_spool_m", l.max_spool},
          {"min_pressure_Pa", l.min_pressure},
          {"max_pressure_Pa", l.max_pressure},
          {"max_tracking_error_m", l.max_error},
          {"max_error_growth", l.max_error_growth},
          {"max_reference_amplitude_m", l.max_reference_amplitude},
          {"max_dither_amplitude_m", l.max_dither_amplitude}};
}

Json CheckJson(const ExcitationCheck& c) {
  return {{"min_extension_m", c.min_extension},
          {"max_extension_m", c.max_extension},
          {"max_spool_m", c.max_spool},
          {"min_pressure_Pa", c.min_pressure},
          {"max_pressure_Pa", c.max_pressure},
          {"max_tracking_error_m", c.max_error},
          {"error_growth", c.error_growth},
          {"within_limits", c.feasible()},
          {"violations", c.violations}};
}

Json PredictionJson(const ExcitationPrediction& p) {
  return {{"design", DesignJson(p.design)},
          {"simulated", CheckJson(p.check)},
          {"log_det_fisher_relative", p.log_det},
          {"amplitude_scale", p.scale}};
}

// sigma designed, hand-made and their ratio per free parameter; null where not finite.
Json SigmaJson(const ExcitationRecord& r) {
  Json out = Json::object();
  auto num = [](double v) { return std::isfinite(v) ? Json(v) : Json(nullptr); };
  for (std::size_t i = 0; i < r.free.size(); ++i) {
    const double d = r.designed.sigma.at(i), h = r.handmade.sigma.at(i), v = r.values.at(i);
    out[r.free[i]] = {{"unit", r.units.at(i)},
                      {"guess", v},
                      {"sigma_designed", num(d)},
                      {"sigma_handmade", num(h)},
                      {"sigma_designed_percent", num(v != 0.0 ? 100.0 * d / std::abs(v) : NAN)},
                      {"sigma_handmade_percent", num(v != 0.0 ? 100.0 * h / std::abs(v) : NAN)},
                      {"ratio_designed_to_handmade", num(d / h)}};
  }
  return out;
}

}  // namespace

void WriteExcitationCsv(const std::string& path, const ExcitationSamples& s) {
  CsvFileWriter w(path, {"t", "reference", "dither"});
  for (std::size_t i = 0; i < s.t.size(); ++i) {
    const double row[3] = {s.t[i], s.reference[i], s.dither[i]};
    w.Row(row, 3);
  }
  w.Commit();
}

Json ExcitationJson(const ExcitationRecord& r, const std::string& csv_file) {
  Json noise = Json::object();
  for (std::size_t i = 0; i < r.outputs.size(); ++i) noise[r.outputs[i]] = r.output_noise.at(i);
  return {{"schema", "hydtune.excitation/1"},
          {"csv", csv_file},
          {"plant", r.plant_file},
          {"controller", {{"file", r.controller_file}, {"use", r.use}, {"type", r.controller_type}}},
          {"sample_rate_hz", r.sample_rate},
          {"duration_s", r.duration_s},
          {"seed", r.seed},
          {"free", r.free},
          {"outputs_noise", noise},
          {"limits", LimitsJson(r.limits)},
          {"designed", PredictionJson(r.designed)},
          {"handmade", PredictionJson(r.handmade)},
          {"sigma", SigmaJson(r)},
          {"search", {{"evaluations", r.evaluations}, {"method", r.method}}},
          {"hydtune_version", HYDTUNE_VERSION}};
}

}  // namespace hydtune
