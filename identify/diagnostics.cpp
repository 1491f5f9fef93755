#include "identify/diagnostics.h"

#include "identify/covariance.h"

#include <cmath>

namespace hydtune {

double ChiSquareUpperTail(double q, int k) {
  if (!(q > 0.0) || k < 1) return 1.0;
  if (k == 1) return std::erfc(std::sqrt(q / 2.0));
  const double kk = static_cast<double>(k);
  const double z = (std::cbrt(q / kk) - (1.0 - 2.0 / (9.0 * kk))) / std::sqrt(2.0 / (9.0 * kk));
  return 0.5 * std::erfc(z / std::sqrt(2.0));
}

WhitenessTest LjungBox(const std::string& channel, const std::vector<double>& acf,
                       std::size_t n) {
  WhitenessTest w;
  w.channel = channel;
  w.samples = n;
  w.lags = acf.empty() ? 0 : static_cast<int>(acf.size()) - 1;
  const double nn = static_cast<double>(n);
  for (int k = 1; k <= w.lags && k < static_cast<int>(n); ++k)
    w.statistic += acf[k] * acf[k] / (nn - k);
  w.statistic *= nn * (nn + 2.0);
  w.p_value = ChiSquareUpperTail(w.statistic, w.lags);
  return w;
}

double CriticalZ(double level, std::size_t clusters) {
  if (clusters < 3) return std::numeric_limits<double>::infinity();
  return StudentTQuantile(1.0 - level / 2.0, static_cast<double>(clusters) - 1.0);
}

}  // namespace hydtune
