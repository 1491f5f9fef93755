// Stage 2 of identification: the output-error fit by multiple shooting (Ceres).
//
// Each record is cut into segments of `segment_s`. Every segment has its own shooting state
// (x, x', p_c), estimated with the parameters, so the velocity is never differentiated from the
// data (beta enters eq. (1) only through -A x', so its estimate is as good as x' is). A segment
// is integrated by the templated RK4 (models/hydtune/rk.h) on ceres::Jet over the plant's
// eqs. (1)-(3), (5)-(6), driven by the measured x_v and p_s (linear between samples), and
// matched to the measured x and p_c; its end state must meet the next segment's shooting state
// (weighted continuity residuals). The machinery is shared with the valve fit
// (multiple_shooting.h).
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "core/identification_record.h"  // ChannelStats
#include "hydtune/plant.h"
#include "identify/diagnostics.h"
#include "identify/fit_record.h"
#include "identify/parameters.h"

namespace hydtune {

struct FitProgress {
  std::string stage;
  int iteration = 0;
  double cost = 0.0;
  double elapsed_s = 0.0;
};
using ProgressFn = std::function<void(const FitProgress&)>;

struct OutputErrorOptions {
  double segment_s = 0.1;         // shooting segment length [s]
  int substeps = 2;               // RK4 steps per sample interval (1 biased beta by 0.05 %)
  double huber_scale = 3.0;       // Huber loss per sample, in units of the channel's noise sigma
  double continuity_sigma = 0.1;  // continuity residual scale, as a fraction of the noise sigma
  double cluster_s = 0.5;         // sandwich-covariance cluster length [s]
  int max_iterations = 100;
  // Fixed parameters to score-test at the solution (score_test.h); only those of the fit's own
  // channels (the valve pair in the valve fit, the others in the piston fit).
  std::vector<ParamId> score_candidates;
  double score_bandwidth_s = 0.3;  // their Newey-West bandwidth [s] (score_test.h)
  // Seeds the fresh draw of the supply's noise whose response the piston fit reports
  // (ChannelStats::supply_response; multiple_shooting.h's SupplyNoiseResponse).
  std::uint64_t supply_noise_seed = 1;
  ProgressFn progress;            // may be empty
  // Set asynchronously (SIGINT): the solver aborts at its next iteration and the fit throws
  // Interrupted, so no result is written.
  const std::atomic<bool>* interrupt = nullptr;
};

// One fitted sample at the solution: where it is and, per channel, the measured value and the
// model's (integrated from its segment's shooting state) [SI]; a fit of fewer than three
// channels leaves the rest NaN.
struct FitSample {
  std::size_t record = 0;  // index into the fitted records
  double t = 0.0;          // log time [s]
  std::array<double, 3> measured{}, simulated{};  // x, p_c (NaN) or x, p_a, p_b
};

struct OutputErrorResult {
  PlantParams<double> plant;
  SensorBias<double> bias;  // the sensor biases, fitted or as started
  std::vector<ParamId> free;
  // Of the free parameters [SI]: the segment-cluster sandwich (robust to correlated residuals
  // within a segment), and ceres::Covariance x residual variance (white-residual assumption).
  Eigen::MatrixXd covariance, covariance_white;
  bool covariance_ok = false;
  double initial_cost = 0.0, final_cost = 0.0;
  int iterations = 0;
  std::string termination;
  bool converged = false;
  ChannelStats x, pc;  // the valve fit: x is x_v
  ChannelStats pa, pb;  // a four-way plant's piston fit has these in place of pc
  double residual_variance = 1.0;   // sum r^2 / (N - n_parameters), r in noise units
  double correlation_factor = 1.0;  // N / N_eff = 1 + 2 sum rho_k (worst channel)
  std::size_t segments = 0, residuals = 0, shooting_parameters = 0, clusters = 0;
  // (x, v, p_c, NaN) or, four-way, (x, v, p_a, p_b) at each record's start.
  std::vector<std::array<double, 4>> first_states;
  // Every sample of the segments that evaluate at the solution, in record and time order: the
  // residuals the channel statistics (rms, acf) are computed from, for the report's plots.
  std::vector<FitSample> fit_samples;
  std::vector<ScoreTest> scores;  // of options.score_candidates, in that order (p, z unset)
};

// NumericalError if the fit cannot start (the start leaves the model's domain) or fails.
// `free` must not hold valve parameters (see valve_fit.h).
// `start_bias`: the sensor biases the fit starts from (or holds, when not free).
OutputErrorResult OutputErrorFit(const std::vector<FitRecord>& records,
                                 const PlantParams<double>& start,
                                 const std::vector<ParamId>& free,
                                 const OutputErrorOptions& options,
                                 const SensorBias<double>& start_bias = {});

}  // namespace hydtune
