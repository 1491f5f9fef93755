// The score (Lagrange-multiplier) test of a fixed parameter (identify/score_test.h) on a linear
// model whose answer is known: y = a x + b z + noise, fitted with b held at 0. The test must say
// how far b is from 0 (one Gauss-Newton step is exact for a linear model) and call a true b = 0
// insignificant.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include <ceres/ceres.h>

#include "identify/diagnostics.h"
#include "identify/score_test.h"

namespace hydtune::shooting {
namespace {

// r_i = a x_i + b z_i - y_i, b = scale * theta (the fits' parameter blocks are scaled so).
struct TwoRegressors {
  double x, z, y, scale;
  template <class T>
  bool operator()(const T* a, const T* theta, T* r) const {
    r[0] = a[0] * T(x) + T(scale) * theta[0] * T(z) - T(y);
    return true;
  }
};

// The test of b at 0 after fitting a alone, on 2000 samples with noise sigma 0.1.
ScoreTest ScoreOfB(double true_b, double scale = 1.0) {
  std::mt19937_64 rng(3);
  std::normal_distribution<double> noise(0.0, 0.1);
  std::vector<double> xs, zs, ys;
  for (int i = 0; i < 2000; ++i) {
    const double t = 1e-3 * i;
    xs.push_back(std::sin(2.0 * M_PI * 3.0 * t));
    zs.push_back(std::cos(2.0 * M_PI * 7.0 * t));
    ys.push_back(1.5 * xs.back() + true_b * zs.back() + noise(rng));
  }
  // The restricted optimum: least squares in a with b = 0.
  double sxy = 0.0, sxx = 0.0;
  for (std::size_t i = 0; i < xs.size(); ++i) {
    sxy += xs[i] * ys[i];
    sxx += xs[i] * xs[i];
  }
  double a = sxy / sxx, b = 0.0;
  ceres::Problem problem;
  std::vector<ceres::ResidualBlockId> ids;
  for (std::size_t i = 0; i < xs.size(); ++i)
    ids.push_back(problem.AddResidualBlock(
        new ceres::AutoDiffCostFunction<TwoRegressors, 1, 1, 1>(
            new TwoRegressors{xs[i], zs[i], ys[i], scale}),
        nullptr, &a, &b));
  std::vector<ScoreTest> out;
  if (!ScoreCore(problem, {&a, &b}, ids, 1, {scale}, 5, &out)) {
    ScoreTest singular;
    singular.key = "singular";
    return singular;
  }
  return out.at(0);
}

TEST(ScoreTest, AWrongFixedParameterIsSignificantAndItsStepPointsAtItsValue) {
  const ScoreTest s = ScoreOfB(0.05);
  // A linear model: the one Gauss-Newton step is the least-squares b (0.05 plus noise).
  EXPECT_NEAR(s.step, 0.05, 0.005);
  EXPECT_GT(std::abs(s.z), 10.0);
  EXPECT_DOUBLE_EQ(s.statistic, s.z * s.z);
  EXPECT_GT(s.cost_drop, 0.0);
  EXPECT_GT(std::abs(s.z), CriticalZ(1e-3, s.clusters));
  EXPECT_EQ(s.clusters, 2000u / 5u);  // bandwidth blocks
}

TEST(ScoreTest, ARightFixedParameterIsNot) {
  const ScoreTest s = ScoreOfB(0.0);
  EXPECT_LT(std::abs(s.z), CriticalZ(1e-3, s.clusters));
  EXPECT_LT(std::abs(s.step), 0.01);
}

TEST(ScoreTest, TheStepIsInTheCandidatesOwnUnits) {
  // The parameter block holds b / 4: the step and its sigma come back in b's units, z unchanged.
  const ScoreTest plain = ScoreOfB(0.05), scaled = ScoreOfB(0.05, 4.0);
  EXPECT_NEAR(scaled.step, plain.step, 1e-12);
  EXPECT_NEAR(scaled.step_sigma, plain.step_sigma, 1e-12);
  EXPECT_NEAR(scaled.z, plain.z, 1e-9);
}

}  // namespace
}  // namespace hydtune::shooting
