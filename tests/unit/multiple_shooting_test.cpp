// The multiple-shooting machinery's own pieces (identify/multiple_shooting.h): the Huber loss as
// a square-root transform, the segment cuts, the residual autocorrelation and the Jacobian the
// covariances and score tests are computed from.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include <ceres/ceres.h>

#include "identify/multiple_shooting.h"

namespace hydtune::shooting {
namespace {

TEST(MultipleShooting, RobustSquaresToHubersRho) {
  const double d = 1.5;
  for (const double r : {-7.0, -1.5, -0.3, 0.0, 0.9, 1.5, 2.0, 40.0}) {
    const double rr = Robust(r, d);
    const double rho = std::abs(r) <= d ? r * r : 2.0 * d * std::abs(r) - d * d;
    EXPECT_NEAR(rr * rr, rho, 1e-12 * (1.0 + rho)) << r;
    EXPECT_EQ(std::signbit(rr), std::signbit(r)) << r;
  }
  EXPECT_EQ(Robust(0.7, d), 0.7);  // the identity inside the threshold
}

std::vector<double> Times(std::size_t n, double dt) {
  std::vector<double> t(n);
  for (std::size_t k = 0; k < n; ++k) t[k] = static_cast<double>(k) * dt;
  return t;
}

TEST(MultipleShooting, SegmentCutsCoverTheRecord) {
  // 1000 samples at 1 kHz in 0.1 s segments: ten of 100 samples.
  const std::vector<std::size_t> cuts = SegmentCuts(Times(1000, 1e-3), 0.1);
  ASSERT_EQ(cuts.size(), 11u);
  for (std::size_t i = 0; i < cuts.size(); ++i) EXPECT_EQ(cuts[i], 100 * i);
}

TEST(MultipleShooting, SegmentCutsJoinAShortTailToTheLastSegment) {
  // 1040 samples: the 40-sample tail (less than half a segment) joins the last segment.
  const std::vector<std::size_t> cuts = SegmentCuts(Times(1040, 1e-3), 0.1);
  ASSERT_EQ(cuts.size(), 11u);
  EXPECT_EQ(cuts[9], 900u);
  EXPECT_EQ(cuts.back(), 1040u);
  // A tail of more than half a segment is its own.
  const std::vector<std::size_t> long_tail = SegmentCuts(Times(1060, 1e-3), 0.1);
  ASSERT_EQ(long_tail.size(), 12u);
  EXPECT_EQ(long_tail[10], 1000u);
  EXPECT_EQ(long_tail.back(), 1060u);
}

TEST(MultipleShooting, AutocorrelationOfAnAr1Sequence) {
  // e_k = 0.6 e_(k-1) + w_k: rho_k = 0.6^k.
  std::mt19937_64 rng(7);
  std::normal_distribution<double> w(0.0, 1.0);
  std::vector<double> e(40000);
  for (std::size_t k = 1; k < e.size(); ++k) e[k] = 0.6 * e[k - 1] + w(rng);
  ChannelStats st;
  Autocorrelation({e}, &st);
  ASSERT_EQ(st.acf.size(), 51u);
  EXPECT_EQ(st.acf[0], 1.0);
  EXPECT_NEAR(st.rho1, 0.6, 0.02);
  EXPECT_NEAR(st.acf[2], 0.36, 0.02);
  // Geyer's positive run: about 0.6 / (1 - 0.6) = 1.5.
  EXPECT_NEAR(st.acf_sum, 1.5, 0.15);
  std::vector<double> white(40000);
  for (double& v : white) v = w(rng);
  Autocorrelation({white}, &st);
  EXPECT_NEAR(st.rho1, 0.0, 0.02);
}

TEST(MultipleShooting, AutocorrelationStaysWithinEachSequence) {
  // Two records of constant sign: lag 1 pairs (1,1) twice and (-1,-1) twice, never across the
  // records' boundary (which would pair 1 with -1).
  ChannelStats st;
  Autocorrelation({{1.0, 1.0, 1.0}, {-1.0, -1.0, -1.0}}, &st);
  EXPECT_DOUBLE_EQ(st.rho1, 4.0 / 6.0);
  Autocorrelation({{0.0, 0.0}}, &st);  // no variance: nothing to report
  EXPECT_TRUE(st.acf.empty());
  EXPECT_EQ(st.rho1, 0.0);
}

// r_i = a x_i + b - y_i.
struct Line {
  double x, y;
  template <class T>
  bool operator()(const T* a, const T* b, T* r) const {
    r[0] = a[0] * T(x) + b[0] - T(y);
    return true;
  }
};

TEST(MultipleShooting, EvaluateJacobianIsTheResidualsDerivative) {
  double a = 2.0, b = -1.0;
  ceres::Problem problem;
  std::vector<ceres::ResidualBlockId> ids;
  const std::vector<double> xs = {0.0, 0.5, 1.0, 3.0};
  for (const double x : xs)
    ids.push_back(problem.AddResidualBlock(
        new ceres::AutoDiffCostFunction<Line, 1, 1, 1>(new Line{x, x * x}), nullptr, &a, &b));
  std::vector<double> res;
  Eigen::SparseMatrix<double> j;
  ASSERT_TRUE(EvaluateJacobian(problem, {&b, &a}, ids, &res, &j));  // columns in `order`
  ASSERT_EQ(res.size(), xs.size());
  ASSERT_EQ(j.rows(), 4);
  ASSERT_EQ(j.cols(), 2);
  const Eigen::MatrixXd dense(j);
  for (std::size_t i = 0; i < xs.size(); ++i) {
    EXPECT_DOUBLE_EQ(res[i], 2.0 * xs[i] - 1.0 - xs[i] * xs[i]);
    EXPECT_DOUBLE_EQ(dense(static_cast<Eigen::Index>(i), 0), 1.0);
    EXPECT_DOUBLE_EQ(dense(static_cast<Eigen::Index>(i), 1), xs[i]);
  }
}

}  // namespace
}  // namespace hydtune::shooting
