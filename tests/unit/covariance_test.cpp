// The small-sample factor of identify's cluster-robust sigma: Student's t quantiles against
// tabulated values, and the factor t_{C-1, 0.975} / z_{0.975} it applies for C clusters.
#include <cmath>

#include <gtest/gtest.h>

#include "identify/covariance.h"

namespace hydtune {
namespace {

TEST(Covariance, StudentTQuantileMatchesTables) {
  EXPECT_NEAR(StudentTQuantile(0.975, 1.0), 12.706204736, 1e-8);
  EXPECT_NEAR(StudentTQuantile(0.975, 5.0), 2.570581836, 1e-8);
  EXPECT_NEAR(StudentTQuantile(0.975, 14.0), 2.144786688, 1e-8);
  EXPECT_NEAR(StudentTQuantile(0.975, 30.0), 2.042272456, 1e-8);
  EXPECT_NEAR(StudentTQuantile(0.995, 10.0), 3.169272673, 1e-8);
  EXPECT_NEAR(StudentTQuantile(0.975, 1e7), 1.959964, 1e-5);
  EXPECT_NEAR(StudentTQuantile(0.025, 14.0), -2.144786688, 1e-8);
  EXPECT_EQ(StudentTQuantile(0.5, 3.0), 0.0);
  EXPECT_TRUE(std::isnan(StudentTQuantile(1.0, 3.0)));
}

TEST(Covariance, ClusterSigmaFactorIsTheTOverNormalQuantile) {
  EXPECT_EQ(ClusterSigmaFactor(0), 1.0);
  EXPECT_EQ(ClusterSigmaFactor(1), 1.0);
  EXPECT_NEAR(ClusterSigmaFactor(15), 2.144786688 / 1.959963985, 1e-8);  // 15 clusters: 1.094
  EXPECT_NEAR(ClusterSigmaFactor(2), 12.706204736 / 1.959963985, 1e-7);
  EXPECT_GT(ClusterSigmaFactor(1000), 1.0);
  EXPECT_LT(ClusterSigmaFactor(1000), 1.002);  // t_999 = 1.9623
}

}  // namespace
}  // namespace hydtune
