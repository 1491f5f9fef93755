#include "identify/score_test.h"

#include <algorithm>
#include <cmath>

#include <Eigen/SparseCholesky>

namespace hydtune::shooting {

bool ScoreCore(ceres::Problem& problem, const std::vector<double*>& order,
               const std::vector<ceres::ResidualBlockId>& ids, std::size_t n_candidates,
               const std::vector<double>& candidate_scale, int lags,
               std::vector<ScoreTest>* out) {
  std::vector<double> res;
  Eigen::SparseMatrix<double> j;
  if (!EvaluateJacobian(problem, order, ids, &res, &j)) return false;
  const Eigen::Index nn = j.cols() - static_cast<Eigen::Index>(n_candidates);
  const Eigen::SparseMatrix<double> jn = j.leftCols(nn);
  const Eigen::MatrixXd jc = Eigen::MatrixXd(j.rightCols(n_candidates));
  const Eigen::Map<const Eigen::VectorXd> r(res.data(), static_cast<Eigen::Index>(res.size()));
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt(jn.transpose() * jn);
  if (ldlt.info() != Eigen::Success) return false;
  const Eigen::MatrixXd x = ldlt.solve(jn.transpose() * jc);
  if (ldlt.info() != Eigen::Success || !x.allFinite()) return false;
  const Eigen::MatrixXd jp = jc - jn * x;  // the candidates' columns projected off J_N
  // The scores' variance, robust to the residuals' autocorrelation: Newey-West (Bartlett
  // weights) over the per-sample score contributions in time order, bandwidth `lags`.
  const Eigen::Index nr = jp.rows();
  const Eigen::MatrixXd contrib = jp.array().colwise() * r.array();
  Eigen::VectorXd var = contrib.colwise().squaredNorm().transpose();
  for (int l = 1; l <= lags && l < nr; ++l) {
    const double w = 1.0 - static_cast<double>(l) / (lags + 1);
    var += 2.0 * w *
           (contrib.topRows(nr - l).array() * contrib.bottomRows(nr - l).array())
               .colwise()
               .sum()
               .matrix()
               .transpose();
  }
  const int nc = std::max<int>(1, static_cast<int>(nr / std::max(lags, 1)));
  out->clear();
  for (std::size_t i = 0; i < n_candidates; ++i) {
    const Eigen::Index c = static_cast<Eigen::Index>(i);
    const double h = jp.col(c).squaredNorm();
    const double g = jp.col(c).dot(r);
    const double v = var(c);
    ScoreTest s;
    s.clusters = static_cast<std::size_t>(nc);  // bandwidth blocks, for CriticalZ
    if (h > 0.0 && v > 0.0) {
      s.step = -candidate_scale[i] * g / h;
      s.step_sigma = candidate_scale[i] * std::sqrt(v) / h;
      s.z = s.step / s.step_sigma;
      s.statistic = s.z * s.z;
      s.cost_drop = g * g / (2.0 * h);
    }
    out->push_back(s);
  }
  return true;
}

}  // namespace hydtune::shooting
