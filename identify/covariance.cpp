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

}  // namespace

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

std::vector<ParamEstimate> Estimates(const PlantParams<double>& guess,
                                     const PlantParams<double>& equation_error,
                                     const PlantParams<double>& identified,
                                     const std::vector<ParamId>& free,
                                     const CombinedCovariance& covariance) {
  PlantParams<double> g = guess, e = equation_error, f = identified;
  std::vector<ParamEstimate> out;
  for (const ParamInfo& info : AllParams()) {
    ParamEstimate pe;
    pe.key = info.key;
    pe.guess = ParamRef(g, info.id);
    pe.equation_error = ParamRef(e, info.id);
    pe.value = ParamRef(f, info.id);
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
