#include "identify/multiple_shooting.h"

#include <mutex>

#include <Eigen/SparseCholesky>
#include <glog/logging.h>

#include "identify/covariance.h"

namespace hydtune::shooting {
namespace {

// Covariance of the last p parameters (after `first` shooting parameters) that is robust to
// any correlation of the residuals within a cluster of consecutive segments: the cluster
// ("sandwich") estimator H^-1 (sum_c g_c g_c^T) H^-1 with H = J^T J and g_c = J_c^T r_c over
// cluster c's residuals, times C / (C - 1) and (t_{C-1,0.975} / z_{0.975})^2. The residuals
// are correlated (the spool and supply noise is integrated by the model); clusters far apart are
// treated as independent. Returns false if H is singular.
bool SegmentSandwich(ceres::Problem& problem, const std::vector<double*>& order,
                     const std::vector<ceres::ResidualBlockId>& residual_ids,
                     const std::vector<int>& cluster, std::size_t first, std::size_t p,
                     Eigen::MatrixXd* out) {
  std::vector<double> res;
  Eigen::SparseMatrix<double> jc;
  if (!EvaluateJacobian(problem, order, residual_ids, &res, &jc)) return false;
  const Eigen::SparseMatrix<double> h = jc.transpose() * jc;
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt(h);
  if (ldlt.info() != Eigen::Success) return false;
  Eigen::MatrixXd e = Eigen::MatrixXd::Zero(jc.cols(), p);
  for (std::size_t i = 0; i < p; ++i) e(first + i, i) = 1.0;
  const Eigen::MatrixXd b = ldlt.solve(e);  // columns of H^-1 for the parameters
  if (ldlt.info() != Eigen::Success || !b.allFinite()) return false;
  const Eigen::MatrixXd jb = jc * b;  // N x p
  const int nc = cluster.empty() ? 0 : *std::max_element(cluster.begin(), cluster.end()) + 1;
  Eigen::MatrixXd u = Eigen::MatrixXd::Zero(p, nc);
  std::size_t row = 0;
  for (std::size_t b = 0; b < residual_ids.size(); ++b) {
    const int nr = problem.GetCostFunctionForResidualBlock(residual_ids[b])->num_residuals();
    for (int k = 0; k < nr; ++k, ++row) u.col(cluster[b]) += jb.row(row).transpose() * res[row];
  }
  const Eigen::MatrixXd m = u * u.transpose();
  const double s = static_cast<double>(nc);
  // CR1's C / (C - 1), and the t quantile of C - 1 degrees of freedom over the normal one as
  // a factor of sigma (covariance.h): with the 15 clusters of a 7.5 s fit, the plain sandwich
  // put the truth within 2 sigma in 17-19 of 20 seeds (docs/identification.md).
  const double f = ClusterSigmaFactor(static_cast<std::size_t>(nc));
  *out = m * (s > 1.0 ? s / (s - 1.0) * f * f : 1.0);
  return out->allFinite();
}

}  // namespace

bool EvaluateJacobian(ceres::Problem& problem, const std::vector<double*>& order,
                      const std::vector<ceres::ResidualBlockId>& ids, std::vector<double>* res,
                      Eigen::SparseMatrix<double>* jacobian) {
  ceres::Problem::EvaluateOptions eo;
  eo.parameter_blocks = order;
  eo.residual_blocks = ids;
  eo.apply_loss_function = true;
  eo.num_threads = 1;
  ceres::CRSMatrix crs;
  if (!problem.Evaluate(eo, nullptr, res, nullptr, &crs)) return false;
  using RowSparse = Eigen::SparseMatrix<double, Eigen::RowMajor>;
  *jacobian = Eigen::Map<const RowSparse>(crs.num_rows, crs.num_cols,
                                          static_cast<Eigen::Index>(crs.values.size()),
                                          crs.rows.data(), crs.cols.data(), crs.values.data());
  return true;
}

ceres::CallbackReturnType ProgressCallback::operator()(const ceres::IterationSummary& s) {
  if (fn_) {
    const double el =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
    fn_({stage_, s.iteration, s.cost, el});
  }
  if (interrupt_ && interrupt_->load()) return ceres::SOLVER_ABORT;
  return ceres::SOLVER_CONTINUE;
}

void Autocorrelation(const std::vector<std::vector<double>>& seqs, ChannelStats* st) {
  constexpr int kMaxLag = 50;
  double c0 = 0.0;
  for (const auto& s : seqs)
    for (double v : s) c0 += v * v;
  st->rho1 = 0.0;
  st->acf_sum = 0.0;
  st->acf.clear();
  if (!(c0 > 0.0)) return;
  st->acf.push_back(1.0);
  bool positive_run = true;
  for (int lag = 1; lag <= kMaxLag; ++lag) {
    double c = 0.0;
    for (const auto& s : seqs)
      for (std::size_t i = lag; i < s.size(); ++i) c += s[i] * s[i - lag];
    const double rho = c / c0;
    st->acf.push_back(rho);
    if (lag == 1) st->rho1 = rho;
    if (!(rho > 0.0)) positive_run = false;
    if (positive_run) st->acf_sum += rho;
  }
}

std::vector<std::size_t> SegmentCuts(const std::vector<double>& t, double segment_s) {
  std::vector<std::size_t> cuts = {0};
  for (std::size_t k = 1; k < t.size(); ++k)
    if (t[k] - t[cuts.back()] >= segment_s - 1e-12) cuts.push_back(k);
  if (cuts.size() > 1 && t.back() - t[cuts.back()] < 0.5 * segment_s) cuts.pop_back();
  cuts.push_back(t.size());
  return cuts;
}

// Ceres logs through glog: before InitGoogleLogging its first line says so, and its ERROR lines
// (a failed evaluation, a rank-deficient covariance) reach stderr raw. hydtune reports every
// outcome itself, so glog is set up once: stderr only (never files in /tmp), FATAL only.
void QuietSolverLogging() {
  static std::once_flag once;
  std::call_once(once, [] {
    FLAGS_logtostderr = true;
    FLAGS_minloglevel = google::GLOG_FATAL;
    if (!google::IsGoogleLoggingInitialized()) google::InitGoogleLogging("hydtune");
  });
}

std::string FailureReason(const ceres::Solver::Summary& summary) {
  const std::string& m = summary.message;
  std::string why;
  if (!std::isfinite(summary.final_cost) && summary.termination_type != ceres::FAILURE) {
    why = "the cost is not finite";
  } else if (m.find("Residual and Jacobian evaluation failed") != std::string::npos ||
             m.find("evaluation failed") != std::string::npos) {
    why = "the model leaves its domain (x > L, finite states) along the logs at the start "
          "values, so not even the first evaluation succeeded";
  } else if (m.find("invalid steps") != std::string::npos) {
    why = "every step the solver tried took the model out of its domain (x > L, finite states)";
  } else {
    why = "the solver stopped without a solution";
  }
  return why + "; check the logs' units (--columns) and the guess";
}

std::string TerminationText(const ceres::Solver::Summary& summary) {
  switch (summary.termination_type) {
    case ceres::CONVERGENCE:
      return "converged";
    case ceres::NO_CONVERGENCE: {
      const int n = summary.iterations.empty() ? 0 : summary.iterations.back().iteration;
      return "stopped at the iteration limit (" + std::to_string(n) +
             " iterations) before converging";
    }
    case ceres::USER_SUCCESS:
    case ceres::USER_FAILURE:
      return "stopped on request";
    case ceres::FAILURE:
      break;
  }
  return FailureReason(summary);
}

ceres::Solver::Options FitSolverOptions(int max_iterations) {
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
  so.num_threads = 1;  // byte-identical reruns: no thread-order-dependent sums
  so.max_num_iterations = max_iterations;
  so.function_tolerance = 1e-10;
  so.gradient_tolerance = 1e-12;
  so.parameter_tolerance = 1e-10;
  so.logging_type = ceres::SILENT;
  return so;
}

bool WhiteCovariance(ceres::Problem& problem, const std::vector<double*>& theta,
                     double residual_variance, const std::vector<double>& scale,
                     Eigen::MatrixXd* out) {
  ceres::Covariance::Options copt;
  copt.algorithm_type = ceres::SPARSE_QR;
  copt.num_threads = 1;
  ceres::Covariance cov(copt);
  const std::size_t n = theta.size();
  std::vector<std::pair<const double*, const double*>> pairs;
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i; j < n; ++j) pairs.emplace_back(theta[i], theta[j]);
  if (n == 0 || !cov.Compute(pairs, &problem)) return false;
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = i; j < n; ++j) {
      double c = 0.0;
      cov.GetCovarianceBlock(theta[i], theta[j], &c);
      (*out)(i, j) = (*out)(j, i) = residual_variance * c * scale[i] * scale[j];
    }
  }
  return true;
}

bool ClusterCovariance(ceres::Problem& problem, const std::vector<FitRecord>& records,
                       const std::vector<Segment>& segs,
                       const std::vector<ceres::ResidualBlockId>& ids,
                       std::vector<double*> states, const std::vector<double*>& theta,
                       std::size_t shooting_parameters, const std::vector<double>& scale,
                       double cluster_s, std::size_t* clusters, Eigen::MatrixXd* out) {
  std::vector<double*> order = std::move(states);
  for (double* th : theta) order.push_back(th);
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
  *clusters = id + 1;
  const std::size_t n = theta.size();
  Eigen::MatrixXd sandwich;
  if (n == 0 || !SegmentSandwich(problem, order, ids, cluster, shooting_parameters, n, &sandwich))
    return false;
  *out = sandwich;
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = 0; j < n; ++j) (*out)(i, j) *= scale[i] * scale[j];
  return true;
}

}  // namespace hydtune::shooting
