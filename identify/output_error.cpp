#include "identify/output_error.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>

#include <Eigen/SparseCholesky>
#include <ceres/ceres.h>

#include "core/errors.h"
#include "hydtune/rk.h"
#include "identify/savitzky_golay.h"
#include "identify/equation_error.h"

namespace hydtune {
namespace {

// Settings every segment reads at evaluation time (the channel weights change between passes).
struct Shared {
  PlantParams<double> base;
  std::vector<ParamId> free;
  std::vector<double> scale;  // parameter = scale * theta
  double sx = 1.0, spc = 1.0;  // channel noise sigmas [m], [Pa]
  double huber = 3.0;
  int substeps = 1;
  std::array<double, 3> cont{1.0, 1.0, 1.0};  // continuity scales for x, v, p_c
  // Shooting states are stored divided by these (about one noise sigma each), so that the
  // Jacobian's columns are of similar size (QR rank detection in ceres::Covariance).
  std::array<double, 3> state_scale{1.0, 1.0, 1.0};
};

struct Segment {
  std::size_t record, begin, end;  // measured samples [begin, end)
  bool has_next;                   // integrate on to sample `end`, the next segment's start
  std::size_t state;               // index of its shooting state
};

// Huber's loss per residual, applied as a square-root transform because a ceres::LossFunction
// acts on a whole residual block (a segment) rather than on each sample:
// r' = sign(r) sqrt(2 d |r| - d^2) for |r| > d, so r'^2 is Huber's rho.
template <class T>
T Robust(const T& r, double d) {
  using std::abs;
  using std::sqrt;
  if (!(abs(r) > T(d))) return r;
  const T mag = sqrt(T(2.0 * d) * abs(r) - T(d * d));
  return r < T(0.0) ? T(-mag) : mag;
}

// Lagrange interpolation on [t_k, t_k+1] through the samples k-1..k+2 at their actual times
// (irregular sampling), falling back to fewer points at the ends of a record.
class Cubic {
 public:
  Cubic(const std::vector<double>& t, std::size_t k) : t_(t) {
    lo_ = k > 0 ? k - 1 : k;
    hi_ = std::min(k + 2, t.size() - 1);
  }
  double operator()(const std::vector<double>& y, double t) const {
    double sum = 0.0;
    for (std::size_t i = lo_; i <= hi_; ++i) {
      double w = 1.0;
      for (std::size_t j = lo_; j <= hi_; ++j)
        if (j != i) w *= (t - t_[j]) / (t_[i] - t_[j]);
      sum += w * y[i];
    }
    return sum;
  }

 private:
  const std::vector<double>& t_;
  std::size_t lo_, hi_;
};

class SegmentFunctor {
 public:
  SegmentFunctor(const FitRecord* rec, const Segment& seg, const Shared* shared)
      : rec_(rec), seg_(seg), sh_(shared) {}

  int num_residuals() const {
    return 2 * static_cast<int>(seg_.end - seg_.begin) + (seg_.has_next ? 3 : 0);
  }

  template <class T>
  bool operator()(T const* const* p, T* r) const {
    return Eval(p, r, true);
  }

  // Residuals in noise units: x, p_c per sample, then the continuity residuals.
  template <class T>
  bool Eval(T const* const* p, T* r, bool robust) const {
    using std::isfinite;
    PlantParams<T> P = sh_->base.template Cast<T>();
    const int off = seg_.has_next ? 2 : 1;
    for (std::size_t i = 0; i < sh_->free.size(); ++i)
      ParamRef(P, sh_->free[i]) = T(sh_->scale[i]) * p[off + i][0];
    const auto& ss = sh_->state_scale;
    std::array<T, 3> y = {p[0][0] * ss[0], p[0][1] * ss[1], p[0][2] * ss[2]};
    const double L = sh_->base.retracted_length;
    const double huber = robust ? sh_->huber : std::numeric_limits<double>::infinity();
    int ri = 0;
    const std::size_t last = seg_.has_next ? seg_.end : seg_.end - 1;
    for (std::size_t k = seg_.begin;; ++k) {
      // Outside eq. (6)'s domain (x <= L) or diverged: reject the step (Ceres shrinks it).
      if (!(y[0] > T(L)) || !isfinite(y[0]) || !isfinite(y[1]) || !isfinite(y[2])) return false;
      if (k == seg_.end) break;
      r[ri++] = Robust(T((y[0] - rec_->x[k]) / sh_->sx), huber);
      r[ri++] = Robust(T((y[2] - rec_->pc[k]) / sh_->spc), huber);
      if (k == last) break;
      const double t0 = rec_->t[k], t1 = rec_->t[k + 1];
      // The measured spool and supply drive eqs. (1)-(3) and (6). Interpolated by a cubic
      // through samples k-1..k+2: linear interpolation of a 40-70 Hz dither leaves a systematic
      // ~1 um spool error at mid-interval, which biased beta by 0.4 % on noise-free data.
      const Cubic cu(rec_->t, k);
      auto f = [&](double t, const std::array<T, 3>& s) {
        const T xv = T(cu(rec_->xv, t));
        const T ps = T(cu(rec_->ps, t));
        return std::array<T, 3>{s[1], Acceleration(P, s[0], s[1], s[2], ps),
                                PressureRate(P, s[0], s[1], s[2], xv, ps)};
      };
      y = Rk4Integrate(f, t0, t1, y, sh_->substeps);
    }
    if (seg_.has_next) {
      for (int i = 0; i < 3; ++i) r[ri++] = (y[i] - p[1][i] * ss[i]) / T(sh_->cont[i]);
    }
    return true;
  }

 private:
  const FitRecord* rec_;
  Segment seg_;
  const Shared* sh_;
};

class ProgressCallback : public ceres::IterationCallback {
 public:
  ProgressCallback(const ProgressFn& fn, std::string stage,
                   std::chrono::steady_clock::time_point t0,
                   const std::atomic<bool>* interrupt = nullptr)
      : fn_(fn), stage_(std::move(stage)), t0_(t0), interrupt_(interrupt) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary& s) override {
    if (fn_) {
      const double el =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
      fn_({stage_, s.iteration, s.cost, el});
    }
    if (interrupt_ && interrupt_->load()) return ceres::SOLVER_ABORT;
    return ceres::SOLVER_CONTINUE;
  }

 private:
  const ProgressFn& fn_;
  std::string stage_;
  std::chrono::steady_clock::time_point t0_;
  const std::atomic<bool>* interrupt_;
};

// 1 + 2 sum of the autocorrelations over the initial positive run (Geyer), lags 1..max_lag,
// of residual sequences that are each contiguous in time.
void Autocorrelation(const std::vector<std::vector<double>>& seqs, ChannelStats* st) {
  constexpr int kMaxLag = 50;
  double c0 = 0.0;
  for (const auto& s : seqs)
    for (double v : s) c0 += v * v;
  st->rho1 = 0.0;
  st->acf_sum = 0.0;
  if (!(c0 > 0.0)) return;
  for (int lag = 1; lag <= kMaxLag; ++lag) {
    double c = 0.0;
    for (const auto& s : seqs)
      for (std::size_t i = lag; i < s.size(); ++i) c += s[i] * s[i - lag];
    const double rho = c / c0;
    if (lag == 1) st->rho1 = rho;
    if (!(rho > 0.0)) break;
    st->acf_sum += rho;
  }
}

// Covariance of the last p parameters (after `first` shooting parameters) that is robust to
// any correlation of the residuals within a cluster of consecutive segments: the cluster
// ("sandwich") estimator H^-1 (sum_c g_c g_c^T) H^-1 with H = J^T J and g_c = J_c^T r_c over
// cluster c's residuals, times C / (C - 1). The residuals are correlated (the spool and supply
// noise is integrated by the model); clusters far apart are treated as independent. Returns false if H is singular.
bool SegmentSandwich(ceres::Problem& problem, const std::vector<double*>& order,
                     const std::vector<ceres::ResidualBlockId>& residual_ids,
                     const std::vector<int>& cluster, std::size_t first, std::size_t p,
                     Eigen::MatrixXd* out) {
  ceres::Problem::EvaluateOptions eo;
  eo.parameter_blocks = order;
  eo.residual_blocks = residual_ids;
  eo.apply_loss_function = true;
  eo.num_threads = 1;
  std::vector<double> res;
  ceres::CRSMatrix crs;
  if (!problem.Evaluate(eo, nullptr, &res, nullptr, &crs)) return false;
  using Sparse = Eigen::SparseMatrix<double, Eigen::RowMajor>;
  const Eigen::Map<const Sparse> j(crs.num_rows, crs.num_cols,
                                   static_cast<Eigen::Index>(crs.values.size()), crs.rows.data(),
                                   crs.cols.data(), crs.values.data());
  const Eigen::SparseMatrix<double> jc = j;
  const Eigen::SparseMatrix<double> h = jc.transpose() * jc;
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt(h);
  if (ldlt.info() != Eigen::Success) return false;
  Eigen::MatrixXd e = Eigen::MatrixXd::Zero(crs.num_cols, p);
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
  *out = m * (s > 1.0 ? s / (s - 1.0) : 1.0);
  return out->allFinite();
}

// Cuts of about segment_s over one record's samples (the tail joins the last segment).
std::vector<std::size_t> SegmentCuts(const std::vector<double>& t, double segment_s) {
  std::vector<std::size_t> cuts = {0};
  for (std::size_t k = 1; k < t.size(); ++k)
    if (t[k] - t[cuts.back()] >= segment_s - 1e-12) cuts.push_back(k);
  if (cuts.size() > 1 && t.back() - t[cuts.back()] < 0.5 * segment_s) cuts.pop_back();
  cuts.push_back(t.size());
  return cuts;
}

// A multiple-shooting problem's residual blocks: one per segment, over its start state, the
// next segment's start (continuity) and every free parameter, with autodiff through Functor.
template <class Functor>
struct ShootingBlocks {
  std::vector<Functor*> functors;  // owned by the problem's cost functions
  std::vector<std::vector<double*>> blocks;
  std::vector<ceres::ResidualBlockId> ids;
  std::size_t residuals = 0;
};

template <class Functor, int kStride, class Shared, std::size_t kDim>
ShootingBlocks<Functor> AddShootingBlocks(ceres::Problem& problem,
                                          const std::vector<FitRecord>& records,
                                          const std::vector<Segment>& segs,
                                          std::vector<std::array<double, kDim>>& states,
                                          std::vector<double>& theta, const Shared* sh) {
  ShootingBlocks<Functor> b;
  for (const Segment& sg : segs) {
    auto* f = new Functor(&records[sg.record], sg, sh);
    b.functors.push_back(f);
    auto* cost = new ceres::DynamicAutoDiffCostFunction<Functor, kStride>(f);
    std::vector<double*> pb = {states[sg.state].data()};
    cost->AddParameterBlock(static_cast<int>(kDim));
    if (sg.has_next) {
      cost->AddParameterBlock(static_cast<int>(kDim));
      pb.push_back(states[sg.state + 1].data());
    }
    for (double& th : theta) {
      cost->AddParameterBlock(1);
      pb.push_back(&th);
    }
    cost->SetNumResiduals(f->num_residuals());
    b.ids.push_back(problem.AddResidualBlock(cost, nullptr, pb));
    b.blocks.push_back(pb);
    b.residuals += f->num_residuals();
  }
  return b;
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

// ceres::Covariance x the residual variance (white residuals), in parameter units; false if
// the Jacobian is rank-deficient. `out` is left as it is then.
bool WhiteCovariance(ceres::Problem& problem, std::vector<double>& theta, double residual_variance,
                     const std::vector<double>& scale, Eigen::MatrixXd* out) {
  ceres::Covariance::Options copt;
  copt.algorithm_type = ceres::SPARSE_QR;
  copt.num_threads = 1;
  ceres::Covariance cov(copt);
  const std::size_t n = theta.size();
  std::vector<std::pair<const double*, const double*>> pairs;
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i; j < n; ++j) pairs.emplace_back(&theta[i], &theta[j]);
  if (n == 0 || !cov.Compute(pairs, &problem)) return false;
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = i; j < n; ++j) {
      double c = 0.0;
      cov.GetCovarianceBlock(&theta[i], &theta[j], &c);
      (*out)(i, j) = (*out)(j, i) = residual_variance * c * scale[i] * scale[j];
    }
  }
  return true;
}

// The cluster-robust covariance (SegmentSandwich) in parameter units, over clusters of
// consecutive segments spanning about cluster_s; `clusters` is their number.
bool ClusterCovariance(ceres::Problem& problem, const std::vector<FitRecord>& records,
                       const std::vector<Segment>& segs,
                       const std::vector<ceres::ResidualBlockId>& ids,
                       std::vector<double*> states, std::vector<double>& theta,
                       std::size_t shooting_parameters, const std::vector<double>& scale,
                       double cluster_s, std::size_t* clusters, Eigen::MatrixXd* out) {
  std::vector<double*> order = std::move(states);
  for (double& th : theta) order.push_back(&th);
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

template <std::size_t kDim>
std::vector<double*> StatePointers(std::vector<std::array<double, kDim>>& states) {
  std::vector<double*> p;
  for (auto& st : states) p.push_back(st.data());
  return p;
}

}  // namespace

OutputErrorResult OutputErrorFit(const std::vector<FitRecord>& records,
                                 const PlantParams<double>& start,
                                 const std::vector<ParamId>& free,
                                 const OutputErrorOptions& options) {
  const auto t_start = std::chrono::steady_clock::now();
  OutputErrorResult out;
  out.free = free;
  auto sh = std::make_unique<Shared>();
  sh->base = start;
  sh->free = free;
  sh->huber = options.huber_scale;
  std::vector<double> theta(free.size());
  for (std::size_t i = 0; i < free.size(); ++i) {
    const ParamInfo& info = AllParams()[static_cast<int>(free[i])];
    const double v = ParamRef(sh->base, free[i]);
    sh->scale.push_back(v > 0.0 ? v : info.typical);
    theta[i] = v > 0.0 ? 1.0 : 0.0;
  }

  // Noise levels from SG residuals (pooled over records) weight the two channels.
  double ex = 0.0, dx = 0.0, ep = 0.0, dp = 0.0, xsum = 0.0;
  std::size_t nx = 0;
  std::vector<Segment> segs;
  std::vector<std::array<double, 3>> states;
  for (std::size_t ri = 0; ri < records.size(); ++ri) {
    const FitRecord& r = records[ri];
    const int hw = SgHalfWidth(r.t, 0.015, 3);
    if (static_cast<int>(r.rows()) < 2 * hw + 1) continue;
    const SgResult a = SavitzkyGolay(r.t, r.x, hw, 3);
    const SgResult b = SavitzkyGolay(r.t, r.pc, hw, 3);
    for (std::size_t k = 0; k < r.rows(); ++k) {
      ex += (r.x[k] - a.value[k]) * (r.x[k] - a.value[k]);
      dx += 1.0 - a.leverage[k];
      ep += (r.pc[k] - b.value[k]) * (r.pc[k] - b.value[k]);
      dp += 1.0 - b.leverage[k];
      xsum += r.x[k];
      ++nx;
    }
    const std::vector<std::size_t> cuts = SegmentCuts(r.t, options.segment_s);
    for (std::size_t j = 0; j + 1 < cuts.size(); ++j) {
      const std::size_t b0 = cuts[j];
      const bool has_next = j + 2 < cuts.size();
      segs.push_back({ri, b0, cuts[j + 1], has_next, states.size()});
      // Shooting states start from the smoothed data; the velocity only as a start.
      states.push_back({a.value[b0], a.d1[b0], b.value[b0]});
    }
  }
  if (segs.empty() || nx == 0)
    throw InputError("identify: the logs are too short for the output-error fit");
  sh->sx = std::max(std::sqrt(ex / dx), 1e-9);
  sh->spc = std::max(std::sqrt(ep / dp), 1.0);
  sh->substeps = options.substeps;
  const double wh = HydraulicNaturalFrequency(start, xsum / nx);
  sh->state_scale = {sh->sx, sh->sx * wh, sh->spc};
  for (auto& st : states)
    for (int i = 0; i < 3; ++i) st[i] /= sh->state_scale[i];

  ceres::Problem problem;
  const auto sb = AddShootingBlocks<SegmentFunctor, 10>(problem, records, segs, states, theta,
                                                        sh.get());
  const auto& functors = sb.functors;
  const auto& blocks = sb.blocks;
  out.residuals += sb.residuals;
  for (std::size_t i = 0; i < free.size(); ++i) {
    const ParamInfo& info = AllParams()[static_cast<int>(free[i])];
    problem.SetParameterLowerBound(&theta[i], 0, info.strictly_positive ? 1e-3 : 0.0);
  }
  out.segments = segs.size();
  out.shooting_parameters = 3 * states.size();

  ceres::Solver::Options so = FitSolverOptions(options.max_iterations);

  // Pass 1 with the SG noise levels; pass 2 re-weights each channel by its own residual RMS so
  // that both have unit variance and the covariance's single scale factor fits both.
  auto channel_stats = [&]() {
    std::vector<std::vector<double>> rx, rp;
    double sx2 = 0.0, sp2 = 0.0;
    std::size_t n = 0;
    for (std::size_t i = 0; i < segs.size(); ++i) {
      std::vector<double> r(functors[i]->num_residuals());
      std::vector<const double*> pp(blocks[i].begin(), blocks[i].end());
      if (!functors[i]->Eval(pp.data(), r.data(), false)) continue;
      std::vector<double> a, b;
      for (std::size_t k = 0; k < 2 * (segs[i].end - segs[i].begin); k += 2) {
        a.push_back(r[k]);
        b.push_back(r[k + 1]);
        sx2 += r[k] * r[k];
        sp2 += r[k + 1] * r[k + 1];
        ++n;
      }
      rx.push_back(std::move(a));
      rp.push_back(std::move(b));
    }
    out.x.noise_sigma = sh->sx;
    out.pc.noise_sigma = sh->spc;
    out.x.samples = out.pc.samples = n;
    out.x.rms = n ? sh->sx * std::sqrt(sx2 / n) : 0.0;
    out.pc.rms = n ? sh->spc * std::sqrt(sp2 / n) : 0.0;
    Autocorrelation(rx, &out.x);
    Autocorrelation(rp, &out.pc);
  };

  ceres::Solver::Summary summary;
  for (int pass = 0; pass < 2; ++pass) {
    sh->cont = {options.continuity_sigma * sh->sx, options.continuity_sigma * sh->sx * wh,
                options.continuity_sigma * sh->spc};
    ProgressCallback cb(options.progress, pass == 0 ? "output error" : "output error (reweighted)",
                        t_start, options.interrupt);
    so.callbacks = {&cb};
    ceres::Solve(so, &problem, &summary);
    if (options.interrupt && options.interrupt->load())
      throw Interrupted("identify interrupted (SIGINT); no output written");
    if (pass == 0) out.initial_cost = summary.initial_cost;
    out.iterations += summary.iterations.empty() ? 0 : summary.iterations.back().iteration;
    if (summary.termination_type == ceres::FAILURE ||
        !std::isfinite(summary.final_cost))
      throw NumericalError("identify: Ceres failed: " + summary.message, 0.0);
    channel_stats();
    if (pass == 0) {
      sh->sx = std::max(out.x.rms, 1e-12);
      sh->spc = std::max(out.pc.rms, 1e-6);
    }
  }
  so.callbacks.clear();
  out.final_cost = summary.final_cost;
  out.termination = summary.message;
  out.converged = summary.termination_type == ceres::CONVERGENCE;
  for (std::size_t i = 0; i < segs.size(); ++i) {
    if (i == 0 || segs[i].record != segs[i - 1].record) {
      const auto& st = states[segs[i].state];
      out.first_states.push_back(
          {st[0] * sh->state_scale[0], st[1] * sh->state_scale[1], st[2] * sh->state_scale[2]});
    }
  }
  out.plant = sh->base;
  for (std::size_t i = 0; i < free.size(); ++i)
    ParamRef(out.plant, free[i]) = sh->scale[i] * theta[i];

  const double dof = static_cast<double>(out.residuals) -
                     static_cast<double>(out.shooting_parameters + free.size());
  out.residual_variance = dof > 0.0 ? 2.0 * out.final_cost / dof : 1.0;
  out.correlation_factor = 1.0 + 2.0 * std::max(out.x.acf_sum, out.pc.acf_sum);

  const std::size_t n = free.size();
  out.covariance = Eigen::MatrixXd::Constant(n, n, std::numeric_limits<double>::quiet_NaN());
  out.covariance_white = out.covariance;
  if (WhiteCovariance(problem, theta, out.residual_variance, sh->scale, &out.covariance_white))
    out.covariance_ok = true;
  if (n > 0)
    out.covariance_ok = ClusterCovariance(problem, records, segs, sb.ids, StatePointers(states),
                                          theta, 3 * states.size(), sh->scale, options.cluster_s,
                                          &out.clusters, &out.covariance);
  return out;
}

namespace {

struct ValveShared {
  PlantParams<double> base;
  std::vector<ParamId> free;
  std::vector<double> scale;
  double sxv = 1e-6, huber = 3.0;
  int substeps = 2;
  std::array<double, 2> cont{1.0, 1.0}, state_scale{1.0, 1.0};
};

class ValveFunctor {
 public:
  ValveFunctor(const FitRecord* rec, const Segment& seg, const ValveShared* sh)
      : rec_(rec), seg_(seg), sh_(sh) {}
  int num_residuals() const {
    return static_cast<int>(seg_.end - seg_.begin) + (seg_.has_next ? 2 : 0);
  }
  template <class T>
  bool operator()(T const* const* p, T* r) const {
    return Eval(p, r, true);
  }
  template <class T>
  bool Eval(T const* const* p, T* r, bool robust) const {
    using std::isfinite;
    PlantParams<T> P = sh_->base.template Cast<T>();
    const int off = seg_.has_next ? 2 : 1;
    for (std::size_t i = 0; i < sh_->free.size(); ++i)
      ParamRef(P, sh_->free[i]) = T(sh_->scale[i]) * p[off + i][0];
    const auto& ss = sh_->state_scale;
    std::array<T, 2> y = {p[0][0] * ss[0], p[0][1] * ss[1]};
    const double huber = robust ? sh_->huber : std::numeric_limits<double>::infinity();
    const double delay = sh_->base.valve.delay;
    const std::vector<double>& t = rec_->t;
    int ri = 0;
    const std::size_t last = seg_.has_next ? seg_.end : seg_.end - 1;
    for (std::size_t k = seg_.begin;; ++k) {
      if (!isfinite(y[0]) || !isfinite(y[1])) return false;
      if (k == seg_.end) break;
      r[ri++] = Robust(T((y[0] - rec_->xv[k]) / sh_->sxv), huber);
      if (k == last) break;
      // The command is held from t_j + delay to t_j+1 + delay (zero-order hold, as simulated);
      // before the record's first command takes effect, that first command is assumed.
      double ta = t[k];
      while (ta < t[k + 1]) {
        const auto it = std::upper_bound(t.begin(), t.end(), ta - delay + 1e-12);
        const std::size_t j = it == t.begin() ? 0 : static_cast<std::size_t>(it - t.begin()) - 1;
        const double next = j + 1 < t.size() ? t[j + 1] + delay : t[k + 1];
        const double tb = std::min(t[k + 1], next > ta ? next : t[k + 1]);
        const T u = T(rec_->u[j]);
        auto f = [&](double, const std::array<T, 2>& s) {
          return std::array<T, 2>{s[1], SpoolAcceleration(P, s[0], s[1], u)};
        };
        y = Rk4Integrate(f, ta, tb, y, sh_->substeps);
        ta = tb;
      }
    }
    if (seg_.has_next)
      for (int i = 0; i < 2; ++i) r[ri++] = (y[i] - p[1][i] * ss[i]) / T(sh_->cont[i]);
    return true;
  }

 private:
  const FitRecord* rec_;
  Segment seg_;
  const ValveShared* sh_;
};

}  // namespace

OutputErrorResult ValveFit(const std::vector<FitRecord>& records,
                           const PlantParams<double>& start, const std::vector<ParamId>& free,
                           const OutputErrorOptions& options) {
  const auto t_start = std::chrono::steady_clock::now();
  OutputErrorResult out;
  out.free = free;
  auto sh = std::make_unique<ValveShared>();
  sh->base = start;
  sh->free = free;
  sh->huber = options.huber_scale;
  sh->substeps = options.substeps;
  std::vector<double> theta(free.size(), 1.0);
  for (ParamId id : free) sh->scale.push_back(ParamRef(sh->base, id));
  double e = 0.0, d = 0.0;
  std::vector<Segment> segs;
  std::vector<std::array<double, 2>> states;
  for (std::size_t ri = 0; ri < records.size(); ++ri) {
    const FitRecord& r = records[ri];
    const int hw = SgHalfWidth(r.t, 0.005, 3);
    if (static_cast<int>(r.rows()) < 2 * hw + 1) continue;
    const SgResult a = SavitzkyGolay(r.t, r.xv, hw, 3);
    for (std::size_t k = 0; k < r.rows(); ++k) {
      e += (r.xv[k] - a.value[k]) * (r.xv[k] - a.value[k]);
      d += 1.0 - a.leverage[k];
    }
    const std::vector<std::size_t> cuts = SegmentCuts(r.t, options.segment_s);
    for (std::size_t j = 0; j + 1 < cuts.size(); ++j) {
      segs.push_back({ri, cuts[j], cuts[j + 1], j + 2 < cuts.size(), states.size()});
      states.push_back({a.value[cuts[j]], a.d1[cuts[j]]});
    }
  }
  if (segs.empty()) throw InputError("identify: the logs are too short for the valve fit");
  sh->sxv = std::max(std::sqrt(e / d), 1e-12);
  const double wn = start.valve.natural_frequency;
  sh->state_scale = {sh->sxv, sh->sxv * wn};
  for (auto& st : states)
    for (int i = 0; i < 2; ++i) st[i] /= sh->state_scale[i];

  ceres::Problem problem;
  const auto sb = AddShootingBlocks<ValveFunctor, 8>(problem, records, segs, states, theta,
                                                     sh.get());
  const auto& functors = sb.functors;
  const auto& blocks = sb.blocks;
  out.residuals += sb.residuals;
  for (double& th : theta) problem.SetParameterLowerBound(&th, 0, 1e-3);
  out.segments = segs.size();
  out.shooting_parameters = 2 * states.size();

  ceres::Solver::Options so = FitSolverOptions(options.max_iterations);
  auto stats = [&]() {
    std::vector<std::vector<double>> rs;
    double s2 = 0.0;
    std::size_t n = 0;
    for (std::size_t i = 0; i < segs.size(); ++i) {
      std::vector<double> r(functors[i]->num_residuals());
      std::vector<const double*> pp(blocks[i].begin(), blocks[i].end());
      if (!functors[i]->Eval(pp.data(), r.data(), false)) continue;
      r.resize(segs[i].end - segs[i].begin);
      for (double v : r) s2 += v * v;
      n += r.size();
      rs.push_back(std::move(r));
    }
    out.x.noise_sigma = sh->sxv;
    out.x.samples = n;
    out.x.rms = n ? sh->sxv * std::sqrt(s2 / n) : 0.0;
    Autocorrelation(rs, &out.x);
  };
  ceres::Solver::Summary summary;
  for (int pass = 0; pass < 2; ++pass) {
    sh->cont = {options.continuity_sigma * sh->sxv, options.continuity_sigma * sh->sxv * wn};
    ProgressCallback cb(options.progress, pass == 0 ? "valve fit" : "valve fit (reweighted)",
                        t_start, options.interrupt);
    so.callbacks = {&cb};
    ceres::Solve(so, &problem, &summary);
    if (options.interrupt && options.interrupt->load())
      throw Interrupted("identify interrupted (SIGINT); no output written");
    if (pass == 0) out.initial_cost = summary.initial_cost;
    out.iterations += summary.iterations.empty() ? 0 : summary.iterations.back().iteration;
    if (summary.termination_type == ceres::FAILURE || !std::isfinite(summary.final_cost))
      throw NumericalError("identify: Ceres failed in the valve fit: " + summary.message, 0.0);
    stats();
    if (pass == 0) sh->sxv = std::max(out.x.rms, 1e-12);
  }
  so.callbacks.clear();
  out.final_cost = summary.final_cost;
  out.termination = summary.message;
  out.converged = summary.termination_type == ceres::CONVERGENCE;
  out.plant = sh->base;
  for (std::size_t i = 0; i < free.size(); ++i)
    ParamRef(out.plant, free[i]) = sh->scale[i] * theta[i];
  const double dof = static_cast<double>(out.residuals) -
                     static_cast<double>(out.shooting_parameters + free.size());
  out.residual_variance = dof > 0.0 ? 2.0 * out.final_cost / dof : 1.0;
  out.correlation_factor = 1.0 + 2.0 * out.x.acf_sum;
  const std::size_t n = free.size();
  out.covariance = out.covariance_white =
      Eigen::MatrixXd::Constant(n, n, std::numeric_limits<double>::quiet_NaN());
  WhiteCovariance(problem, theta, out.residual_variance, sh->scale, &out.covariance_white);
  if (ClusterCovariance(problem, records, segs, sb.ids, StatePointers(states), theta,
                        2 * states.size(), sh->scale, options.cluster_s, &out.clusters,
                        &out.covariance))
    out.covariance_ok = true;
  return out;
}

}  // namespace hydtune
