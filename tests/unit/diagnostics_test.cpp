// The statistics behind identify's "is the model right?" (identify/diagnostics.h): the chi^2
// tail, the Ljung-Box whiteness test and the score tests' critical |z| for few clusters.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "identify/diagnostics.h"

namespace hydtune {
namespace {

TEST(Diagnostics, ChiSquareTailAtKnownQuantiles) {
  // chi^2_1 at 3.8415 and chi^2_10 at 18.307 leave 5 %; k = 1 is exact, k > 1 Wilson-Hilferty.
  EXPECT_NEAR(ChiSquareUpperTail(3.841458820694124, 1), 0.05, 1e-9);
  EXPECT_NEAR(ChiSquareUpperTail(18.307038053275146, 10), 0.05, 1e-3);
  EXPECT_NEAR(ChiSquareUpperTail(67.50480642, 50), 0.05, 1e-3);
  EXPECT_EQ(ChiSquareUpperTail(0.0, 5), 1.0);
  EXPECT_EQ(ChiSquareUpperTail(-1.0, 1), 1.0);
  EXPECT_LT(ChiSquareUpperTail(200.0, 50), 1e-15);
}

TEST(Diagnostics, LjungBoxIsItsFormula) {
  // Q = n (n + 2) sum_k rho_k^2 / (n - k), lags 1..3 of n = 100.
  const std::vector<double> acf = {1.0, 0.3, -0.2, 0.1};
  const WhitenessTest w = LjungBox("x", acf, 100);
  const double q = 100.0 * 102.0 * (0.09 / 99.0 + 0.04 / 98.0 + 0.01 / 97.0);
  EXPECT_EQ(w.channel, "x");
  EXPECT_EQ(w.lags, 3);
  EXPECT_EQ(w.samples, 100u);
  EXPECT_NEAR(w.statistic, q, 1e-12 * q);
  EXPECT_DOUBLE_EQ(w.p_value, ChiSquareUpperTail(q, 3));
  EXPECT_LT(w.p_value, 0.01);  // rho_1 = 0.3 over 100 samples is not white (Q = 14.2)
  // White residuals: Q = 0, p = 1.
  const WhitenessTest white = LjungBox("xv", {1.0, 0.0, 0.0}, 1000);
  EXPECT_EQ(white.statistic, 0.0);
  EXPECT_EQ(white.p_value, 1.0);
}

TEST(Diagnostics, CriticalZWidensForFewClusters) {
  EXPECT_EQ(CriticalZ(1e-3, 2), std::numeric_limits<double>::infinity());
  // Many clusters: the normal quantile z_(1 - 5e-4) = 3.2905.
  EXPECT_NEAR(CriticalZ(1e-3, 100000), 3.2905, 2e-3);
  double previous = std::numeric_limits<double>::infinity();
  for (const std::size_t c : {3u, 5u, 10u, 30u, 100u, 1000u}) {
    const double z = CriticalZ(1e-3, c);
    EXPECT_LT(z, previous) << c;
    previous = z;
  }
  // Student's t with 9 degrees of freedom at 0.9995 is 4.781.
  EXPECT_NEAR(CriticalZ(1e-3, 10), 4.781, 0.01);
}

}  // namespace
}  // namespace hydtune
