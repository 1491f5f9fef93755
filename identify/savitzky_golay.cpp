#include "identify/savitzky_golay.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <Eigen/Dense>

namespace hydtune {

SgResult SavitzkyGolay(const std::vector<double>& t, const std::vector<double>& y,
                       int half_width, int order) {
  const int n = static_cast<int>(t.size());
  const int w = 2 * half_width + 1;
  if (order < 1 || order > 5 || half_width < 1 || n < w || y.size() != t.size())
    throw std::invalid_argument("SavitzkyGolay: bad window/order for the record length");
  SgResult r;
  r.value.resize(n);
  r.d1.resize(n);
  r.d2.resize(n);
  r.leverage.resize(n);
  Eigen::MatrixXd v(w, order + 1);
  Eigen::VectorXd rhs(w);
  for (int i = 0; i < n; ++i) {
    const int lo = std::clamp(i - half_width, 0, n - w);
    // Scale time to O(1) so the normal equations stay well conditioned.
    const double scale = std::max(t[lo + w - 1] - t[lo], 1e-300) / 2.0;
    for (int j = 0; j < w; ++j) {
      const double tau = (t[lo + j] - t[i]) / scale;
      double pw = 1.0;
      for (int k = 0; k <= order; ++k, pw *= tau) v(j, k) = pw;
      rhs(j) = y[lo + j];
    }
    const Eigen::MatrixXd ata = v.transpose() * v;
    const Eigen::LDLT<Eigen::MatrixXd> ldlt(ata);
    const Eigen::VectorXd a = ldlt.solve(v.transpose() * rhs);
    r.value[i] = a(0);
    r.d1[i] = a(1) / scale;
    r.d2[i] = order >= 2 ? 2.0 * a(2) / (scale * scale) : 0.0;
    // h_ii = e0^T (V^T V)^{-1} e0, since the row of V at tau = 0 is e0.
    r.leverage[i] = ldlt.solve(Eigen::VectorXd::Unit(order + 1, 0))(0);
  }
  return r;
}

double SgNoiseStd(const std::vector<double>& y, const SgResult& sg) {
  double s = 0.0, dof = 0.0;
  for (std::size_t i = 0; i < y.size(); ++i) {
    const double e = y[i] - sg.value[i];
    s += e * e;
    dof += 1.0 - sg.leverage[i];
  }
  return dof > 0.0 ? std::sqrt(s / dof) : 0.0;
}

void DifferenceNoise::Add(const std::vector<double>& y) {
  std::vector<double> d = y;
  for (int k = 1; k <= kOrders && d.size() > 1; ++k) {
    for (std::size_t i = 0; i + 1 < d.size(); ++i) d[i] = d[i + 1] - d[i];
    d.pop_back();
    for (double v : d) sum_[k - 1] += v * v;
    count_[k - 1] += static_cast<double>(d.size());
  }
}

double DifferenceNoise::Sigma() const {
  double best = 0.0;
  double binom = 1.0;  // C(2k, k)
  for (int k = 1; k <= kOrders; ++k) {
    binom = binom * (2.0 * k) * (2.0 * k - 1.0) / (static_cast<double>(k) * k);
    if (!(count_[k - 1] > 0.0)) return best;
    const double s = std::sqrt(sum_[k - 1] / (count_[k - 1] * binom));
    if (k == 1 || s < best) best = s;
  }
  return best;
}

}  // namespace hydtune
