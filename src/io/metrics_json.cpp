#include "io/metrics_json.h"

namespace hydtune {

Json MetricsToJson(const RunMetrics& m) {
  Json j;
  j["name"] = m.name;
  j["controller"] = m.controller;
  j["metrics_window_s"] = {m.window.first, m.window.second};
  j["rms_error_m"] = m.rms_error_m;
  j["max_error_m"] = m.max_error_m;
  j["saturation_fraction"] = m.saturation_fraction;
  j["residual_motion_m"] = m.residual_motion_m;
  j["force_rms_error_N"] = m.force_rms_error_N ? Json(*m.force_rms_error_N) : Json(nullptr);
  j["early_rms_error_m"] = m.early_rms_error_m;
  if (m.theta1_final) {
    j["theta1_final"] = *m.theta1_final;
    j["theta2_final"] = *m.theta2_final;
    j["theta1_error_percent"] = *m.theta1_error_percent;
    j["theta2_error_percent"] = *m.theta2_error_percent;
    j["c_error_percent"] = *m.c_error_percent;
    j["abs_c_error_percent"] = std::abs(*m.c_error_percent);
    j["abs_theta1_error_percent"] = std::abs(*m.theta1_error_percent);
    j["abs_theta2_error_percent"] = std::abs(*m.theta2_error_percent);
  }
  if (m.end_stop_contact_s) j["end_stop_contact_s"] = *m.end_stop_contact_s;
  if (m.phase_lag_deg) j["phase_lag_deg"] = *m.phase_lag_deg;
  if (m.amplitude_ratio) j["amplitude_ratio"] = *m.amplitude_ratio;
  if (m.step) {
    auto num = [](double v) { return std::isfinite(v) ? Json(v) : Json(nullptr); };
    j["step"] = {{"rise_time_s", num(m.step->rise_time_s)},
                 {"overshoot_percent", num(m.step->overshoot_percent)},
                 {"settling_time_s", num(m.step->settling_time_s)},
                 {"settled", m.step->settled},
                 {"first_rise_saturated", m.step->first_rise_saturated}};
  }
  return j;
}

}  // namespace hydtune
