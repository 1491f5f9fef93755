#include "identify/covariance.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace hydtune {
namespace {

bool IsValve(ParamId id) { return AllParams()[static_cast<int>(id)].valve; }

std::size_t IndexIn(const std::vector<ParamId>& v, ParamId id) {
  return static_cast<std::size_t>(std::find(v.begin(), v.end(), id) - v.begin());
}

// The regularized incomplete beta function I_x(a, b) by its continued fraction (modified Lentz),
// evaluated where it converges fast (x < (a + 1) / (a + b + 2)) and by symmetry elsewhere.
double IncompleteBeta(double x, double a, double b) {
  if (!(x > 0.0)) return 0.0;
  if (!(x < 1.0)) return 1.0;
  if (x > (a + 1.0) / (a + b + 2.0)) return 1.0 - IncompleteBeta(1.0 - x, b, a);
  const double front = std::exp(std::lgamma(a + b) - std::lgamma(a) - std::lgamma(b) +
                                a * std::log(x) + b * std::log1p(-x)) /
                       a;
  constexpr double kTiny = 1e-300;
  double f = 1.0, c = 1.0, d = 0.0;
  for (int i = 0; i <= 400; ++i) {
    const int m = i / 2;
    double num;
    if (i == 0) {
      num = 1.0;
    } else if (i % 2 == 0) {
      num = m * (b - m) * x / ((a + 2.0 * m - 1.0) * (a + 2.0 * m));
    } else {
      num = -((a + m) * (a + b + m) * x) / ((a + 2.0 * m) * (a + 2.0 * m + 1.0));
    }
    d = 1.0 + num * d;
    if (std::abs(d) < kTiny) d = kTiny;
    d = 1.0 / d;
    c = 1.0 + num / c;
    if (std::abs(c) < kTiny) c = kTiny;
    const double cd = c * d;
    f *= cd;
    if (std::abs(1.0 - cd) < 1e-15) break;
  }
  return front * (f - 1.0);
}

// Student's t CDF for t >= 0.
double StudentTUpperHalfCdf(double t, double df) {
  return 1.0 - 0.5 * IncompleteBeta(df / (df + t * t), 0.5 * df, 0.5);
}

}  // namespace

double StudentTQuantile(double p, double df) {
  if (!(p > 0.0 && p < 1.0 && df > 0.0)) return std::numeric_limits<double>::quiet_NaN();
  if (p < 0.5) return -StudentTQuantile(1.0 - p, df);
  if (p == 0.5) return 0.0;
  double lo = 0.0, hi = 1.0;
  while (StudentTUpperHalfCdf(hi, df) < p && hi < 1e300) hi *= 2.0;
  for (int i = 0; i < 200 && hi - lo > 1e-15 * hi; ++i) {
    const double mid = 0.5 * (lo + hi);
    (StudentTUpperHalfCdf(mid, df) < p ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

double ClusterSigmaFactor(std::size_t clusters) {
  if (clusters < 2) return 1.0;
  constexpr double kZ975 = 1.959963984540054;
  return StudentTQuantile(0.975, static_cast<double>(clusters - 1)) / kZ975;
}

CombinedCovariance CombineCovariance(const std::vector<ParamId>& free,
                                     const OutputErrorResult& fit,
                                     const OutputErrorResult* valve_fit) {
  CombinedCovariance c;
  const std::size_t n = free.size();
  c.covariance = Eigen::MatrixXd::Zero(n, n);
  c.covariance_white = Eigen::MatrixXd::Zero(n, n);
  c.ok = fit.free.empty() || fit.covariance_ok;
  if (valve_fit) c.ok = c.ok && valve_fit->covariance_ok;
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = 0; j < n; ++j) {
      const bool vi = IsValve(free[i]);
      if (vi != IsValve(free[j])) continue;
      const OutputErrorResult& f = vi ? *valve_fit : fit;
      const std::size_t a = IndexIn(f.free, free[i]), b = IndexIn(f.free, free[j]);
      c.covariance(i, j) = f.covariance(a, b);
      c.covariance_white(i, j) = f.covariance_white(a, b);
    }
  }
  c.correlation = Eigen::MatrixXd::Constant(n, n, std::numeric_limits<double>::quiet_NaN());
  if (c.ok) {
    for (std::size_t i = 0; i < n; ++i)
      for (std::size_t j = 0; j < n; ++j)
        c.correlation(i, j) = c.covariance(i, j) /
                              std::sqrt(c.covariance(i, i) * c.covariance(j, j));
  }
  return c;
}

std::vector<ParamEstimate> Estimates(FittedValues g, FittedValues e, FittedValues f,
                                     const std::vector<ParamId>& free,
                                     const CombinedCovariance& covariance) {
  std::vector<ParamEstimate> out;
  for (const ParamInfo& info : ParamsOf(g.plant.configuration)) {
    ParamEstimate pe;
    pe.key = info.key;
    pe.guess = ParamRef(g.plant, g.bias, info.id);
    pe.equation_error = ParamRef(e.plant, e.bias, info.id);
    pe.value = ParamRef(f.plant, f.bias, info.id);
    const auto it = std::find(free.begin(), free.end(), info.id);
    pe.free = it != free.end();
    if (pe.free) {
      const std::size_t i = it - free.begin();
      pe.std = std::sqrt(covariance.covariance(i, i));
      pe.std_white = std::sqrt(covariance.covariance_white(i, i));
    }
    out.push_back(pe);
  }
  return out;
}

}  // namespace hydtune
