#include "identify/score_test.h"

#include <algorithm>
#include <cmath>

#include <Eigen/SparseCholesky>

namespace hydtune::shooting {

std::vector<int> SegmentClusters(const std::vector<FitRecord>& records,
                                 const std::vector<Segment>& segs, double cluster_s) {
  std::vector<int> cluster;
  int id = -1;
  std::size_t rec = SIZE_MAX;
  double t_cluster = 0.0;
  for (const Segment& sg : segs) {
    const double ts = records[sg.record].t[sg.begin];
    if (sg.record != rec || ts - t_cluster >= cluster_s - 1e-12) {
      ++id;
      rec = sg.record;
      t_cluster = ts;
    }
    cluster.push_back(id);
  }
  return cluster;
}

bool ScoreCore(ceres::Problem& problem, const std::vector<double*>& order,
               const std::vector<ceres::ResidualBlockId>& ids, const std::vector<int>& cluster,
               std::size_t n_candidates, const std::vector<double>& candidate_scale,
               std::vector<ScoreTest>* out) {
  ceres::Problem::EvaluateOptions eo;
  eo.parameter_blocks = order;
  eo.residual_blocks = ids;
  eo.apply_loss_function = true;
  eo.num_threads = 1;
  std::vector<double> res;
  ceres::CRSMatrix crs;
  if (!problem.Evaluate(eo, nullptr, &res, nullptr, &crs)) return false;
  using RowSparse = Eigen::SparseMatrix<double, Eigen::RowMajor>;
  const Eigen::Map<const RowSparse> jr(crs.num_rows, crs.num_cols,
                                       static_cast<Eigen::Index>(crs.values.size()),
                                       crs.rows.data(), crs.cols.data(), crs.values.data());
  const Eigen::SparseMatrix<double> j = jr;
  const Eigen::Index nn = crs.num_cols - static_cast<Eigen::Index>(n_candidates);
  const Eigen::SparseMatrix<double> jn = j.leftCols(nn);
  const Eigen::MatrixXd jc = Eigen::MatrixXd(j.rightCols(n_candidates));
  const Eigen::Map<const Eigen::VectorXd> r(res.data(), static_cast<Eigen::Index>(res.size()));
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt(jn.transpose() * jn);
  if (ldlt.info() != Eigen::Success) return false;
  const Eigen::MatrixXd x = ldlt.solve(jn.transpose() * jc);
  if (ldlt.info() != Eigen::Success || !x.allFinite()) return false;
  const Eigen::MatrixXd jp = jc - jn * x;  // the candidates' columns projected off J_N
  // Per-cluster scores.
  const int nc = cluster.empty() ? 0 : *std::max_element(cluster.begin(), cluster.end()) + 1;
  Eigen::MatrixXd u = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(n_candidates), nc);
  Eigen::Index row = 0;
  for (std::size_t b = 0; b < ids.size(); ++b) {
    const int nr = problem.GetCostFunctionForResidualBlock(ids[b])->num_residuals();
    for (int k = 0; k < nr; ++k, ++row) u.col(cluster[b]) += jp.row(row).transpose() * r(row);
  }
  const double cf = nc > 1 ? static_cast<double>(nc) / (nc - 1) : 1.0;
  out->clear();
  for (std::size_t i = 0; i < n_candidates; ++i) {
    const Eigen::Index c = static_cast<Eigen::Index>(i);
    const double h = jp.col(c).squaredNorm();
    const double g = jp.col(c).dot(r);
    const double v = cf * u.row(c).squaredNorm();
    ScoreTest s;
    s.clusters = static_cast<std::size_t>(nc);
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
