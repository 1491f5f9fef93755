// What an identification reports, as plain numbers: the estimates, each fit's figures, the
// validation, the diagnostics (is the model right?) and --free auto's steps. identify/ fills
// these (identify.h) and io writes them into the identified plant file
// (io/identified_plant.h): below both, so that io needs nothing of identify's solvers.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "core/replay.h"
#include "hydtune/plant.h"

namespace hydtune {

// One plant parameter's estimate (identify/covariance.h).
struct ParamEstimate {
  std::string key;
  bool free = false;
  double guess = 0.0, equation_error = 0.0, value = 0.0;  // [SI]
  double std = 0.0;        // cluster-robust (sandwich), see output_error.h; 0 if not free
  double std_white = 0.0;  // ceres::Covariance x residual variance (white residuals)
};

// A fitted channel's residual statistics at the solution (identify/output_error.h).
struct ChannelStats {
  double noise_sigma = 0.0;     // the channel's weight at the solution (pass 1's residual RMS) [SI]
  double noise_estimate = 0.0;  // the measurement noise from the data (DifferenceNoise) [SI]
  double rms = 0.0;             // output-error residual RMS at the solution [SI]
  double rho1 = 0.0;            // lag-1 autocorrelation of the residuals
  double acf_sum = 0.0;         // sum of positive-run autocorrelations (Geyer), lags >= 1
  std::vector<double> acf;      // the residual autocorrelation at lags 0..50 (acf[0] = 1)
  std::size_t samples = 0;
  // What the supply's measurement noise leaves in this channel's residuals with a right model
  // (identify/multiple_shooting.h, SupplyNoiseResponse): the RMS of the fitted model's response
  // to a fresh draw of the p_s noise [SI], and the positive-run autocorrelation sum of that
  // response plus white sensor noise (the residual a right model would leave). 0 without p_s
  // noise and in the valve fit.
  double supply_response = 0.0;
  double expected_acf_sum = 0.0;
};

// One fixed parameter's score test (score_test.h). Units: the parameter's SI unit.
struct ScoreTest {
  std::string key;
  std::string channel;      // "x, pc" or "x, pa, pb" (the piston fit) or "xv" (the valve fit)
  double value = 0.0;       // its fixed value
  double step = 0.0;        // the change one Gauss-Newton step of freeing it would make
  double step_sigma = 0.0;  // that step's cluster-robust sigma
  double z = 0.0;           // step / step_sigma
  double statistic = 0.0;   // z^2, chi^2 with 1 degree of freedom under "it is right"
  double p_value = 1.0;
  double cost_drop = 0.0;    // the cost decrease of that step, g^2 / (2 j^T j) [cost units]
  std::size_t clusters = 0;  // samples / bandwidth: the robust variance's independent blocks
  bool significant = false;  // p_value < the test level, corrected for the clusters
};

// Ljung-Box portmanteau test of a channel's residuals over lags 1..lags.
struct WhitenessTest {
  std::string channel;
  int lags = 0;
  double statistic = 0.0;  // Q = n (n + 2) sum_k rho_k^2 / (n - k)
  double p_value = 1.0;    // chi^2 with `lags` degrees of freedom (Wilson-Hilferty)
  std::size_t samples = 0;
};

// A channel's residual RMS against the noise a right model leaves.
struct NoiseRatio {
  std::string channel;
  double residual_rms = 0.0;  // output-error residual RMS [SI]
  // What a right model leaves: the sensor noise estimated from the data and the response to
  // the supply's measurement noise, sqrt(sensor_noise^2 + supply_response^2) [SI].
  double noise_sigma = 0.0;
  double sensor_noise = 0.0;     // the channel's measurement noise (DifferenceNoise) [SI]
  double supply_response = 0.0;  // ChannelStats::supply_response [SI]
  double ratio = 0.0;            // residual_rms / noise_sigma
};

// Thresholds of `consistent`, calibrated on right-model logs (docs/identification.md, "When the
// model is wrong").
struct ConsistencyLimits {
  double max_noise_ratio = 1.6;             // residual RMS / noise sigma, each channel
  double max_autocorrelation_factor = 5.0;  // N / N_eff of the worst channel
  double max_validation_ratio = 3.0;        // validation x NRMSE / its noise floor
  double score_level = 1e-3;                // two-sided level of each score test
  double whiteness_level = 1e-3;            // of the x_v channel's Ljung-Box test
};

struct Diagnostics {
  bool consistent = true;
  double residual_variance = 0.0;       // sum r^2 / (N - n), r in noise units
  double autocorrelation_factor = 0.0;  // N / N_eff = 1 + 2 sum rho_k, worst channel
  // The factor a right model would leave, from its simulated residual (sensor noise plus the
  // supply-noise response, ChannelStats::expected_acf_sum, worst pressure channel), and the
  // limit the factor is held to: max(ConsistencyLimits::max_autocorrelation_factor, 2 x that).
  double expected_autocorrelation_factor = 1.0;
  double autocorrelation_limit = 0.0;
  std::vector<NoiseRatio> noise;        // x, pc (or pa, pb) and, with a valve fit, xv
  std::vector<WhitenessTest> whiteness;
  // Validation x and pc NRMSE [%], and what a perfect model would get from the noise alone:
  // the replay of a synthetic copy of the validation data (the identified model's own replay
  // plus noise at the estimated levels), NaN when the validation failed.
  double validation_nrmse = 0.0, validation_pc_nrmse = 0.0;
  double validation_noise_floor = 0.0, validation_pc_noise_floor = 0.0;
  // A four-way plant's chambers in place of pc (whose figures are NaN there).
  bool four_way = false;
  double validation_pa_nrmse = 0.0, validation_pb_nrmse = 0.0;
  double validation_pa_noise_floor = 0.0, validation_pb_noise_floor = 0.0;
  std::vector<ScoreTest> scores;            // every fixed parameter tested, largest z^2 first
  std::vector<std::string> suggested_free;  // the significant ones, in that order
  std::vector<std::string> warnings;        // plain sentences, also printed
};

// What the fit made of one log (identify/fit_record.h).
struct LogFitInfo {
  std::string path;
  std::size_t rows = 0;          // rows read
  std::size_t rows_fitted = 0;   // in the records (not held out, not in a short piece)
  std::size_t pieces = 0;        // records: the log split where bad rows were dropped
  std::size_t skipped_rows = 0;  // bad rows dropped while reading (LogLimits::skip_bad_rows)
};

// One step of --free auto.
struct AutoStep {
  std::vector<std::string> free;  // the free set fitted at this step
  std::string added;              // the parameter this step added ("" for the first)
  double z = 0.0;                 // its score test's z when it was added
  double final_cost = 0.0;
  bool consistent = false;
  // Candidates refused at this step, each "key: why" (the data cannot pin it).
  std::vector<std::string> rejected;
  // Candidates refitted at this step, each "key: misfit M" (sum over the channels of
  // (residual RMS / noise)^2; the smallest was added).
  std::vector<std::string> tried;
};

// One fit's figures (identify/output_error.h's OutputErrorResult without its Jacobian-sized
// parts): the piston fit (x and p_c, or x, p_a and p_b) or the valve fit (x is x_v).
struct FitFigures {
  double initial_cost = 0.0, final_cost = 0.0;
  int iterations = 0;
  bool converged = false;
  ChannelStats x, pc, pa, pb;
  double residual_variance = 1.0;   // sum r^2 / (N - n_parameters), r in noise units
  double correlation_factor = 1.0;  // N / N_eff = 1 + 2 sum rho_k (worst channel)
  std::size_t segments = 0, residuals = 0, clusters = 0;
};

// How the identification ran, as the file records it: the settings and, in words, the
// integrator, shooting states, loss and sigma method (identify/ knows them; io writes them).
struct IdentificationMethod {
  double savitzky_golay_window_s = 0.0;  // equation-error stage [s]
  int savitzky_golay_order = 0;
  double segment_s = 0.0;  // output-error shooting segment [s]
  std::string integrator, shooting_states, loss;
  double huber_scale = 0.0;  // in noise sigmas
  double cluster_s = 0.0;    // sandwich-covariance cluster length [s]
  std::string sigma_method;
};

// The validation replay on data the fit did not see (identify/holdout_replay.h).
struct ValidationFigures {
  std::string source;    // what was replayed
  std::string log_path;  // the separate validation log; "" when held out of a fitted log
  bool ok = false;       // false: the replay failed
  std::string error;     // why, when !ok
  ReplayFit fit;         // NRMSE and RMS, when ok
};

struct IdentificationRecord {
  PlantParams<double> plant;           // the guess with every fitted value
  std::vector<ParamEstimate> params;   // every identifiable parameter, free or not
  std::vector<std::string> free_keys;  // the free parameters, in the order of `correlation`
  Eigen::MatrixXd correlation;         // of free_keys; NaN where it could not be computed
  FitFigures fit;                      // the piston fit
  bool valve_fitted = false;
  FitFigures valve_fit;  // u -> x_v, when valve_fitted
  IdentificationMethod method;
  ValidationFigures validation;
  std::vector<LogFitInfo> logs;    // one per fitted log
  std::string columns_file;        // the column map the logs were read through; "" = SI columns
  std::vector<std::string> notes;  // dropped rows, kept guesses, non-convergence, failures
  Diagnostics diagnostics;
  ConsistencyLimits limits;          // those `diagnostics` was judged by
  std::vector<AutoStep> auto_steps;  // --free auto's sequence; empty otherwise
  std::string auto_stop;             // why --free auto stopped
};

}  // namespace hydtune
