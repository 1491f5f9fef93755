// Run metrics, computed from a trace over a time window (default: the second half of the run).
#pragma once

#include <optional>
#include <string>
#include <utility>

#include "core/signals.h"
#include "core/simulate.h"

namespace hydtune {

struct StepMetrics {
  double rise_time_s;        // 10 % -> 90 % of the raw step's final value
  double overshoot_percent;  // beyond the final value, % of the step size
  double settling_time_s;    // after the step time: last exit from the 2 % band
  bool settled;
  bool first_rise_saturated;  // |u| reached the spool limit before 90 % of the step
};

struct RunMetrics {
  std::string name, controller;
  std::pair<double, double> window;  // [s]
  double rms_error_m = 0.0, max_error_m = 0.0;
  double saturation_fraction = 0.0;  // samples in the window with |u_raw| >= spool limit
  std::optional<double> force_rms_error_N;  // if the controller logs force_desired
  std::optional<double> phase_lag_deg;      // single-sine reference: lag of x behind x^d
  std::optional<double> amplitude_ratio;    // single-sine reference: |x| / |x^d|
  std::optional<StepMetrics> step;
  double residual_motion_m = 0.0;           // peak-to-peak / 2 of x in the window
  double early_rms_error_m = 0.0;           // over the first quarter of the run
  // Modelled end stops: samples of the whole run past a stop (in contact), times the period [s].
  std::optional<double> end_stop_contact_s;
  // Adaptive runs: final estimates and their errors against the true plant [%].
  std::optional<double> theta1_final, theta2_final, theta1_error_percent, theta2_error_percent,
      c_error_percent;
};

struct StepSpec {
  double time, initial, final_value;  // raw step (absolute lengths)
  // Its prefilter (w/(s+w))^order, for the report's description of the reference.
  double bandwidth = kSmoothStepBandwidth;  // w [rad/s]
  int order = kSmoothStepOrder;
};

RunMetrics ComputeMetrics(const std::string& name, const RunTrace& tr,
                          const PlantParams<double>& plant, const RunSettings& settings,
                          std::optional<StepSpec> step);

}  // namespace hydtune
