// `hydtune identify`: fits the free plant parameters to rig logs in stages, all through the
// templated plant of models/hydtune/plant.h:
//   1. the logs cut into records (fit_record.h), the last log's tail held out for validation;
//   2. equation-error start (equation_error.h), insensitive to the guess;
//   3. output-error multiple-shooting refinement with Ceres (output_error.h), and the valve's
//      own fit from the u -> x_v channel when valve parameters are free (valve_fit.h);
//   4. sigma and correlation (covariance.h), and the validation replay (holdout_replay.h).
// Typed in and out: the logs come read (io/log.h), and Record gives the result as the plain
// record io writes as a plant file (io/identified_plant.h). The library never prints: progress goes
// through options.progress.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "core/identification_record.h"  // AutoStep, IdentificationRecord
#include "core/log_data.h"
#include "hydtune/plant.h"
#include "identify/covariance.h"
#include "identify/diagnostics.h"
#include "identify/equation_error.h"
#include "identify/fit_record.h"
#include "identify/holdout_replay.h"
#include "identify/output_error.h"
#include "identify/parameters.h"

namespace hydtune {

struct IdentifyOptions {
  std::vector<ParamId> free;       // distinct, in the report's order; empty = DefaultFreeParams()
  // --free auto: from `free`, add the fixed parameter with the largest significant score test
  // and refit, until the fit is consistent or nothing significant is left (Identification::
  // auto_steps records the sequence).
  bool free_auto = false;
  int max_auto_steps = 6;          // parameters --free auto may add
  int auto_trials = 3;             // significant candidates refitted at each step
  ConsistencyLimits limits;
  std::uint64_t seed = 1;          // the validation noise floor's synthetic noise
  // Start the output-error fit here instead of at the equation-error fit of the guess (the
  // table's "eq. error" column then shows it); --free auto's refits.
  std::optional<PlantParams<double>> start;
  SensorBias<double> start_bias;   // with `start`: the sensor biases to start from
  double holdout_fraction = 0.25;  // of the last log, held out when there is no validation log
  EquationErrorOptions equation_error;
  OutputErrorOptions output_error;  // its progress callback is set from `progress`
  ProgressFn progress;
};

struct Identification {
  PlantParams<double> plant;           // the guess with every fitted value
  SensorBias<double> bias;             // the p_c and p_s sensors' biases (0 unless free)
  std::vector<ParamEstimate> params;   // every identifiable parameter, free or not
  std::vector<std::string> free_keys;  // the free parameters, in IdentifyOptions::free order
  Eigen::MatrixXd covariance, covariance_white, correlation;  // of free_keys, in that order
  OutputErrorResult fit;        // x, p_c channels
  OutputErrorResult valve_fit;  // u -> x_v channel, when valve parameters are free
  bool valve_fitted = false;
  std::vector<LogFitInfo> logs;  // one per fitted log
  Validation validation;
  std::vector<std::string> notes;  // dropped rows, kept guesses, non-convergence, failures
  // The u -> x_v fit with no valve parameter free, run to score-test the valve pair when it is
  // fixed (its shooting states only); empty when valve_fitted.
  OutputErrorResult valve_check;
  Diagnostics diagnostics;
  std::vector<AutoStep> auto_steps;  // --free auto's sequence; empty otherwise
  std::string auto_stop;             // why --free auto stopped
};

// `logs` are fitted (at least one); `validation` is replayed, or without it the last
// holdout_fraction of the last log is held out of the fit and replayed. InputError for too
// little data; NumericalError if a fit fails; Interrupted on options.output_error.interrupt.
Identification Identify(const PlantParams<double>& guess, const std::vector<LogData>& logs,
                        const std::optional<LogData>& validation,
                        const IdentifyOptions& options);

// --free auto (options.free_auto need not be set): Identify, then the sequence above; the
// result is the last step kept, with auto_steps and auto_stop.
Identification IdentifyAuto(const PlantParams<double>& guess, const std::vector<LogData>& logs,
                            const std::optional<LogData>& validation,
                            const IdentifyOptions& options);

// `id` as the record of the identified plant file (core/identification_record.h): `options`
// are those it ran with, `columns_file` the column map the logs were read through ("" =
// canonical SI columns).
IdentificationRecord Record(const Identification& id, const IdentifyOptions& options,
                            const std::string& columns_file);

// The plant keys of the parameters `options` fits (its `free`, else the default free set).
std::vector<std::string> FittedKeys(const IdentifyOptions& options, Configuration configuration,
                                    const std::string& model = "");

// --free's plant keys, in order; empty = DefaultFreeParams(). InputError naming an unknown key
// (with the nearest name), one given twice, or one of the other configuration's plant (a
// three-way plant's dead_volume or leakage on a four-way one; `model`, the guess's file, is
// named with its 'configuration' key).
std::vector<ParamId> ParseFreeParams(const std::vector<std::string>& keys,
                                     Configuration configuration = Configuration::kThreeWay,
                                     const std::string& model = "");

}  // namespace hydtune
