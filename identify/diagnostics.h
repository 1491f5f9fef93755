// Is the identified model right? The statistics that say whether the residuals and the
// validation are what the measurement noise explains, which fixed parameter is most likely
// wrong (score tests, score_test.h), and the plain-sentence warnings identify prints.
#pragma once

#include <array>
#include <cstddef>
#include <string>
#include <vector>

namespace hydtune {

// One fixed parameter's score test (score_test.h). Units: the parameter's SI unit.
struct ScoreTest {
  std::string key;
  std::string channel;       // "x, pc" or "x, pa, pb" (the piston fit) or "xv" (the valve fit)
  double value = 0.0;        // its fixed value
  double step = 0.0;         // the change one Gauss-Newton step of freeing it would make
  double step_sigma = 0.0;   // that step's cluster-robust sigma
  double z = 0.0;            // step / step_sigma
  double statistic = 0.0;    // z^2, chi^2 with 1 degree of freedom under "it is right"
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
  double noise_sigma = 0.0;   // the measurement noise estimated from the data [SI]
  double ratio = 0.0;         // residual_rms / noise_sigma
};

// Thresholds of `consistent`, calibrated on right-model logs (docs/identification.md, "When the
// model is wrong").
struct ConsistencyLimits {
  double max_noise_ratio = 1.6;              // residual RMS / noise sigma, each channel
  double max_autocorrelation_factor = 5.0;  // N / N_eff of the worst channel
  double max_validation_ratio = 3.0;        // validation x NRMSE / its noise floor
  double score_level = 1e-3;                // two-sided level of each score test
  double whiteness_level = 1e-3;            // of the x_v channel's Ljung-Box test
};

struct Diagnostics {
  bool consistent = true;
  double residual_variance = 0.0;       // sum r^2 / (N - n), r in noise units
  double autocorrelation_factor = 0.0;  // N / N_eff = 1 + 2 sum rho_k, worst channel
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

// Ljung-Box over lags 1..acf.size()-1 of an autocorrelation acf[0..] of n samples.
WhitenessTest LjungBox(const std::string& channel, const std::vector<double>& acf,
                       std::size_t n);

// The upper tail of the chi^2 distribution with k degrees of freedom at q (Wilson-Hilferty for
// k > 1, exact for k = 1).
double ChiSquareUpperTail(double q, int k);

// The two-sided critical |z| at `level` for a score whose variance rests on `clusters`
// independent blocks: Student's t with clusters - 1 degrees of freedom, since a robust variance
// over few blocks is itself uncertain.
double CriticalZ(double level, std::size_t clusters);

}  // namespace hydtune
