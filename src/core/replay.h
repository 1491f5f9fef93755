// Model validation against a log: the plant driven by the log's command (held row to row, and
// delayed by the plant's valve.delay as simulated) and its supply pressure, from the log's first
// measured state.
#pragma once

#include <cmath>
#include <string>

#include "core/integrators.h"
#include "core/log_data.h"
#include "core/simulate.h"

namespace hydtune {

struct ReplayFit {
  double x_rms_m, x_nrmse_percent;    // NRMSE = 100 ||x_sim - x|| / ||x - mean(x)||
  double pc_rms_Pa, pc_nrmse_percent;  // NaN for a four-way plant
  // A four-way plant's chambers; NaN for a three-way plant.
  double pa_rms_Pa = NAN, pa_nrmse_percent = NAN, pb_rms_Pa = NAN, pb_nrmse_percent = NAN;
};

struct ReplayResult {
  // t, x_measured, then the simulated x, v, pc (ps and u as the log drove it, xv, force,
  // xv_dot: a run's columns), then the measured pc_measured and xv_measured. A four-way
  // plant: pa, pb in place of pc, and pa_measured, pb_measured in place of pc_measured.
  RunTrace trace;
  ReplayFit fit;
};

// NumericalError with the simulated time if the model leaves its domain.
ReplayResult Replay(const LogData& log, const PlantParams<double>& plant,
                    const IntegratorConfig& integrator);

}  // namespace hydtune
