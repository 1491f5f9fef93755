// Savitzky-Golay smoothing and derivatives, as local least-squares polynomials over the actual
// sample times (so irregular sampling is handled; for uniform sampling this is the classic
// filter). Used only by the equation-error start and for noise levels: the output-error fit
// never differentiates the data.
#pragma once

#include <array>
#include <vector>

namespace hydtune {

struct SgResult {
  std::vector<double> value, d1, d2;  // smoothed signal, first and second time derivative
  std::vector<double> leverage;       // hat-matrix diagonal at each sample (for noise levels)
};

// Polynomial of `order` (2..5) over 2 half_width + 1 samples, centred where possible and
// shifted inside the record at its ends. Needs t strictly increasing, y.size() == t.size() >
// 2 half_width, half_width >= order / 2 + 1.
SgResult SavitzkyGolay(const std::vector<double>& t, const std::vector<double>& y,
                       int half_width, int order);

// Standard deviation of white measurement noise on y, from the SG residuals corrected by the
// leverage: E[(y - y_hat)^2] = sigma^2 (1 - h_ii).
double SgNoiseStd(const std::vector<double>& y, const SgResult& sg);

// The measurement noise of a sampled signal from its k-th differences (Rice's estimator, k =
// 1..8): for white noise E[(D^k y)^2] = C(2k, k) sigma^2 whatever k, while a smooth signal's
// share falls as (2 sin(pi f T))^(2k), so the smallest of the eight is the estimate. Unlike SG
// residuals it is not inflated by motion faster than the SG window (a 23-67 Hz dither). Add
// pieces of contiguous samples, then Sigma(); 0 with fewer than 9 samples.
class DifferenceNoise {
 public:
  void Add(const std::vector<double>& y);
  double Sigma() const;

 private:
  static constexpr int kOrders = 8;
  std::array<double, kOrders> sum_{}, count_{};
};

}  // namespace hydtune
