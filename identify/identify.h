// `hydtune identify`: fits the free plant parameters to rig logs in three stages, all through
// the templated plant of models/hydtune/plant.h:
//   1. equation-error start (equation_error.h), insensitive to the guess;
//   2. output-error multiple-shooting refinement with Ceres (output_error.h);
//   3. report: sigma from ceres::Covariance, validation replay through CVODE (core/replay.h).
// The library never prints: progress goes through options.progress.
#pragma once

#include <string>
#include <vector>

#include "io/plant_config.h"
#include "core/replay.h"
#include "identify/equation_error.h"
#include "identify/output_error.h"

namespace hydtune {

struct IdentifyOptions {
  std::vector<std::string> logs;
  std::string columns;                 // --columns MAP.json ("" = canonical SI columns)
  std::vector<std::string> free;       // plant keys; empty = DefaultFreeParams()
  std::string validate;                // "" = hold out the last `holdout_fraction` of the last log
  double holdout_fraction = 0.25;
  bool skip_bad_rows = false;          // drop bad rows and split the logs there (LogLimits)
  EquationErrorOptions equation_error;
  OutputErrorOptions output_error;     // its progress callback is set from `progress`
  ProgressFn progress;
};

struct ParamEstimate {
  std::string key;
  bool free = false;
  double guess = 0.0, equation_error = 0.0, value = 0.0;
  double std = 0.0;        // cluster-robust (sandwich), see output_error.h
  double std_white = 0.0;  // ceres::Covariance x residual variance (white residuals)
};

struct IdentifyReport {
  PlantConfig identified;  // the guess with the fitted values and the "identification" block
  std::vector<ParamEstimate> params;  // every identifiable parameter, free or not
  Eigen::MatrixXd correlation;        // of the free parameters, in --free order (free_keys)
  std::vector<std::string> free_keys;
  OutputErrorResult fit;        // x, p_c channels (the plant holds every fitted value)
  OutputErrorResult valve_fit;  // u -> x_v channel, when valve parameters are free
  bool valve_fitted = false;
  Eigen::MatrixXd covariance, covariance_white;  // of the free parameters, in --free order
  std::string validation_source;
  bool validation_ok = false;
  std::string validation_error;
  ReplayResult validation;
  std::vector<std::string> notes;
};

// InputError (file and line) for bad logs or options; NumericalError if the fit fails.
IdentifyReport Identify(const PlantConfig& guess, const IdentifyOptions& options);

}  // namespace hydtune
