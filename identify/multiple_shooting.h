// Multiple shooting with Ceres, shared by the piston fit (output_error.cpp: x, x', p_c from the
// measured x_v) and the spool fit (valve_fit.cpp: x_v, x_v' from the command). A Model says
// what it integrates and measures; the segments, the scaling, the residual, the two weighted
// passes and the covariance are written once here. Internal to identify/.
//
// A Model provides:
//   kStates, kChannels, kStride         state size, measured channels, autodiff stride
//   kChannelOf[i], kDerivative[i]       state i is channel kChannelOf[i]'s signal or its rate
//   kMeasuredState[c]                   the state channel c measures
//   kSgWindow, kSigmaFloor, kRmsFloor   noise estimate (SG window [s]) and the floors of sigma
//   kParametersFirst                    the parameters' place in memory (see PlaceParameters)
//   kStage, kTooShort, kFailed          progress stage and error messages
//   Measured(record, c)                 channel c's samples
//   Rate(start, mean of channel 0)      [rad/s]: scales the rate states
//   kPcChannel                          the channel a p_c sensor bias adds to (-1: none)
//   InDomain(y, base)                   false outside the model's domain or on divergence
//   Step(P, drive, base, substeps, record, k, y)   the state from t_k to t_k+1 (Drive)
#pragma once

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <Eigen/SparseCore>
#include <ceres/ceres.h>

#include "core/errors.h"
#include "identify/equation_error.h"
#include "identify/output_error.h"
#include "identify/savitzky_golay.h"

namespace hydtune::shooting {

struct Segment {
  std::size_t record, begin, end;  // measured samples [begin, end)
  bool has_next;                   // integrate on to sample `end`, the next segment's start
  std::size_t state;               // index of its shooting state
};

// What a step needs besides the plant: the sensor biases (the measured p_s that drives the piston
// is the true one plus its bias), and whether the valve delay is free, in which case the held
// command's switching instants t_j + delay carry its derivative even where they coincide with a
// sample (a zero-length piece: the right derivative at a delay of 0).
template <class T>
struct Drive {
  const SensorBias<T>& bias;
  bool delay_free = false;
};

// Settings every segment reads at evaluation time (the channel weights change between passes).
template <class Model>
struct Shared {
  PlantParams<double> base;
  SensorBias<double> bias;  // the sensor biases where they are not free
  bool delay_free = false;  // Drive::delay_free
  std::vector<ParamId> free;
  std::vector<double> scale;                   // parameter = scale * theta
  std::array<double, Model::kChannels> sigma;  // channel noise sigmas [SI]
  std::array<double, Model::kChannels> noise;  // DifferenceNoise estimates, for diagnostics [SI]
  double huber = 3.0;
  int substeps = 1;
  std::array<double, Model::kStates> cont;  // continuity residual scales
  // Shooting states are stored divided by these (about one noise sigma each), so that the
  // Jacobian's columns are of similar size (QR rank detection in ceres::Covariance).
  std::array<double, Model::kStates> state_scale;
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

// One segment's residuals in noise units: each channel per sample, then the continuity
// residuals to the next segment's shooting state. Parameter blocks: this segment's state, the
// next one's (when it has a next), then each free parameter.
template <class Model>
class ShootingResidual {
 public:
  static constexpr int kStates = Model::kStates, kChannels = Model::kChannels;
  using CostFunction = ceres::DynamicAutoDiffCostFunction<ShootingResidual, Model::kStride>;

  ShootingResidual(const FitRecord* rec, const Segment& seg, const Shared<Model>* shared)
      : rec_(rec), seg_(seg), sh_(shared) {}

  static ceres::CostFunction* Create(const FitRecord* rec, const Segment& seg,
                                     const Shared<Model>* shared) {
    auto* f = new ShootingResidual(rec, seg, shared);
    auto* cost = new CostFunction(f);
    cost->AddParameterBlock(kStates);
    if (seg.has_next) cost->AddParameterBlock(kStates);
    for (std::size_t i = 0; i < shared->free.size(); ++i) cost->AddParameterBlock(1);
    cost->SetNumResiduals(f->num_residuals());
    return cost;
  }

  int num_residuals() const {
    return kChannels * static_cast<int>(seg_.end - seg_.begin) + (seg_.has_next ? kStates : 0);
  }

  template <class T>
  bool operator()(T const* const* p, T* r) const {
    return Eval(p, r, true);
  }

  // robust = false: the plain residuals, for the channel statistics. False outside the model's
  // domain, with the sample index there in *out_of_domain (when given).
  template <class T>
  bool Eval(T const* const* p, T* r, bool robust, std::size_t* out_of_domain = nullptr) const {
    PlantParams<T> P = sh_->base.template Cast<T>();
    SensorBias<T> B{T(sh_->bias.pc), T(sh_->bias.ps)};
    const int off = seg_.has_next ? 2 : 1;
    for (std::size_t i = 0; i < sh_->free.size(); ++i)
      ParamRef(P, B, sh_->free[i]) = T(sh_->scale[i]) * p[off + i][0];
    const Drive<T> drive{B, sh_->delay_free};
    const auto& ss = sh_->state_scale;
    std::array<T, kStates> y;
    for (int i = 0; i < kStates; ++i) y[i] = p[0][i] * ss[i];
    const double huber = robust ? sh_->huber : std::numeric_limits<double>::infinity();
    int ri = 0;
    const std::size_t last = seg_.has_next ? seg_.end : seg_.end - 1;
    for (std::size_t k = seg_.begin;; ++k) {
      // Outside the model's domain or diverged: reject the step (Ceres shrinks it).
      if (!Model::InDomain(y, sh_->base)) {
        if (out_of_domain) *out_of_domain = k;
        return false;
      }
      if (k == seg_.end) break;
      for (int c = 0; c < kChannels; ++c) {
        T e = y[Model::kMeasuredState[c]] - Model::Measured(*rec_, c)[k];
        if (c == Model::kPcChannel) e += B.pc;  // the sensor reads the true p_c + its bias
        r[ri++] = Robust(T(e / sh_->sigma[c]), huber);
      }
      if (k == last) break;
      y = Model::Step(P, drive, sh_->base, sh_->substeps, *rec_, k, y);
    }
    if (seg_.has_next)
      for (int i = 0; i < kStates; ++i) r[ri++] = (y[i] - p[1][i] * ss[i]) / T(sh_->cont[i]);
    return true;
  }

 private:
  const FitRecord* rec_;
  Segment seg_;
  const Shared<Model>* sh_;
};

// Progress and SIGINT: the solver aborts at its next iteration when the flag is set.
class ProgressCallback : public ceres::IterationCallback {
 public:
  ProgressCallback(const ProgressFn& fn, std::string stage,
                   std::chrono::steady_clock::time_point t0, const std::atomic<bool>* interrupt)
      : fn_(fn), stage_(std::move(stage)), t0_(t0), interrupt_(interrupt) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary& s) override;

 private:
  const ProgressFn& fn_;
  std::string stage_;
  std::chrono::steady_clock::time_point t0_;
  const std::atomic<bool>* interrupt_;
};

// Residual autocorrelation of sequences that are each contiguous in time: rho1, the sum over
// the initial positive run (Geyer), lags 1..50, and every lag 0..50 (acf).
void Autocorrelation(const std::vector<std::vector<double>>& seqs, ChannelStats* st);

// Cuts of about segment_s over one record's samples (the tail joins the last segment).
std::vector<std::size_t> SegmentCuts(const std::vector<double>& t, double segment_s);

ceres::Solver::Options FitSolverOptions(int max_iterations);
// Ceres' glog output off (FATAL only, to stderr, never to files), once per process.
void QuietSolverLogging();

// The residuals (after the loss) and their Jacobian over `order`'s parameter blocks, one thread
// (byte-identical reruns); false if an evaluation fails.
bool EvaluateJacobian(ceres::Problem& problem, const std::vector<double*>& order,
                      const std::vector<ceres::ResidualBlockId>& ids, std::vector<double>* res,
                      Eigen::SparseMatrix<double>* jacobian);

// ceres::Covariance x the residual variance (white residuals), in parameter units; false if
// the Jacobian is rank-deficient. `out` is left as it is then.
bool WhiteCovariance(ceres::Problem& problem, const std::vector<double*>& theta,
                     double residual_variance, const std::vector<double>& scale,
                     Eigen::MatrixXd* out);

// The cluster-robust (sandwich) covariance in parameter units, over clusters of consecutive
// segments spanning about cluster_s; `clusters` is their number.
bool ClusterCovariance(ceres::Problem& problem, const std::vector<FitRecord>& records,
                       const std::vector<Segment>& segs,
                       const std::vector<ceres::ResidualBlockId>& ids,
                       std::vector<double*> states, const std::vector<double*>& theta,
                       std::size_t shooting_parameters, const std::vector<double>& scale,
                       double cluster_s, std::size_t* clusters, Eigen::MatrixXd* out);

// Everything a fit keeps between its stages. The problem's residual blocks point into
// `shared` and `memory`, so a Fit stays where it was made.
template <class Model>
struct Fit {
  Shared<Model> shared;
  std::vector<Segment> segs;
  std::vector<double> memory;   // every parameter block (PlaceParameters)
  std::vector<double*> theta;   // into memory: each free parameter / its scale
  std::vector<double*> states;  // into memory: each shooting state / state_scale
  double rate = 0.0;            // Model::Rate at the data
  ceres::Problem problem;
  std::vector<std::vector<double*>> blocks;  // each segment's parameter blocks
  std::vector<ceres::ResidualBlockId> ids;
  Fit() = default;
  Fit(const Fit&) = delete;
  Fit& operator=(const Fit&) = delete;
};

// A parameter's scale: |its start value|, or its typical value when it starts at 0.
inline double ParamScale(ParamId id, double v) {
  return v != 0.0 ? std::abs(v) : AllParams()[static_cast<int>(id)].typical;
}

// Returns theta at the start: +-1, or 0 for a parameter that starts at 0 (then scaled by its
// typical value).
template <class Model>
std::vector<double> InitParameters(const PlantParams<double>& start,
                                   const SensorBias<double>& start_bias,
                                   const std::vector<ParamId>& free,
                                   const OutputErrorOptions& options, Fit<Model>* fit) {
  Shared<Model>& sh = fit->shared;
  sh.base = start;
  sh.bias = start_bias;
  sh.free = free;
  sh.huber = options.huber_scale;
  sh.substeps = options.substeps;
  sh.delay_free = std::find(free.begin(), free.end(), ParamId::kValveDelay) != free.end();
  std::vector<double> theta(free.size(), 0.0);
  for (std::size_t i = 0; i < free.size(); ++i) {
    const double v = ParamRef(sh.base, sh.bias, free[i]);
    sh.scale.push_back(ParamScale(free[i], v));
    theta[i] = v / sh.scale.back();
  }
  return theta;
}

template <class Model>
using States = std::vector<std::array<double, Model::kStates>>;

// Segments and their shooting states (from the SG-smoothed data; a rate only as a start,
// returned divided by state_scale), and the channel noise levels from the SG residuals pooled
// over the records.
template <class Model>
States<Model> InitSegments(const std::vector<FitRecord>& records,
                           const PlantParams<double>& start, double segment_s,
                           Fit<Model>* fit) {
  constexpr int kC = Model::kChannels;
  States<Model> states;
  std::array<double, kC> e{}, d{};
  double sum0 = 0.0;
  std::size_t n = 0;
  for (std::size_t ri = 0; ri < records.size(); ++ri) {
    const FitRecord& r = records[ri];
    const int hw = SgHalfWidth(r.t, Model::kSgWindow, 3);
    if (static_cast<int>(r.rows()) < 2 * hw + 1) continue;
    std::vector<SgResult> sg;
    for (int c = 0; c < kC; ++c) sg.push_back(SavitzkyGolay(r.t, Model::Measured(r, c), hw, 3));
    for (std::size_t k = 0; k < r.rows(); ++k) {
      for (int c = 0; c < kC; ++c) {
        const double res = Model::Measured(r, c)[k] - sg[c].value[k];
        e[c] += res * res;
        d[c] += 1.0 - sg[c].leverage[k];
      }
      sum0 += Model::Measured(r, 0)[k];
      ++n;
    }
    const std::vector<std::size_t> cuts = SegmentCuts(r.t, segment_s);
    for (std::size_t j = 0; j + 1 < cuts.size(); ++j) {
      const std::size_t b0 = cuts[j];
      fit->segs.push_back({ri, b0, cuts[j + 1], j + 2 < cuts.size(), states.size()});
      std::array<double, Model::kStates> st;
      for (int i = 0; i < Model::kStates; ++i) {
        const SgResult& s = sg[Model::kChannelOf[i]];
        st[i] = Model::kDerivative[i] ? s.d1[b0] : s.value[b0];
      }
      states.push_back(st);
    }
  }
  if (fit->segs.empty()) throw InputError(Model::kTooShort);
  Shared<Model>& sh = fit->shared;
  for (int c = 0; c < kC; ++c)
    sh.sigma[c] = std::max(std::sqrt(e[c] / d[c]), Model::kSigmaFloor[c]);
  for (int c = 0; c < kC; ++c) {
    DifferenceNoise dn;
    for (const FitRecord& r : records) dn.Add(Model::Measured(r, c));
    sh.noise[c] = dn.Sigma();
  }
  fit->rate = Model::Rate(start, sum0 / n);
  for (int i = 0; i < Model::kStates; ++i) {
    const double s = sh.sigma[Model::kChannelOf[i]];
    sh.state_scale[i] = Model::kDerivative[i] ? s * fit->rate : s;
  }
  for (auto& st : states)
    for (int i = 0; i < Model::kStates; ++i) st[i] /= sh.state_scale[i];
  return states;
}

// ceres::Covariance orders the parameter blocks by their address, and that order sets the last
// bits of the white-residual sigmas. One buffer makes it part of the fit rather than of the
// heap's history: the shooting states in segment order, the parameters before them
// (kParametersFirst) or after, the orders the committed results were made with.
template <class Model>
void PlaceParameters(const std::vector<double>& theta, const States<Model>& states,
                     Fit<Model>* fit) {
  constexpr std::size_t kS = Model::kStates;
  const std::size_t ns = kS * states.size();
  fit->memory.assign(theta.size() + ns, 0.0);
  double* const base = fit->memory.data();
  double* const th = Model::kParametersFirst ? base : base + ns;
  double* const st = Model::kParametersFirst ? base + theta.size() : base;
  for (std::size_t i = 0; i < theta.size(); ++i) {
    th[i] = theta[i];
    fit->theta.push_back(th + i);
  }
  for (std::size_t j = 0; j < states.size(); ++j) {
    std::copy(states[j].begin(), states[j].end(), st + kS * j);
    fit->states.push_back(st + kS * j);
  }
}

// One residual block per segment, and the parameters' lower bounds.
template <class Model>
void BuildProblem(const std::vector<FitRecord>& records, Fit<Model>* fit,
                  OutputErrorResult* out) {
  for (const Segment& sg : fit->segs) {
    ceres::CostFunction* cost =
        ShootingResidual<Model>::Create(&records[sg.record], sg, &fit->shared);
    std::vector<double*> pb = {fit->states[sg.state]};
    if (sg.has_next) pb.push_back(fit->states[sg.state + 1]);
    for (double* th : fit->theta) pb.push_back(th);
    fit->ids.push_back(fit->problem.AddResidualBlock(cost, nullptr, pb));
    fit->blocks.push_back(pb);
    out->residuals += cost->num_residuals();
  }
  for (std::size_t i = 0; i < fit->theta.size(); ++i) {
    const ParamInfo& info = AllParams()[static_cast<int>(fit->shared.free[i])];
    if (info.may_be_negative) continue;  // the null offset and the sensor biases
    fit->problem.SetParameterLowerBound(fit->theta[i], 0, info.strictly_positive ? 1e-3 : 0.0);
  }
  out->segments = fit->segs.size();
  out->shooting_parameters = Model::kStates * fit->states.size();
}

template <class Model>
std::array<ChannelStats*, Model::kChannels> Channels(OutputErrorResult* out) {
  if constexpr (Model::kChannels == 1) return {&out->x};
  else if constexpr (Model::kChannels == 2) return {&out->x, &out->pc};
  else return {&out->x, &out->pa, &out->pb};
}

// Unweighted residual statistics of each channel at the current solution.
template <class Model>
void MeasureChannels(const std::vector<FitRecord>& records, const Fit<Model>& fit,
                     OutputErrorResult* out) {
  constexpr int kC = Model::kChannels;
  std::array<std::vector<std::vector<double>>, kC> seqs;
  std::array<double, kC> s2{};
  std::size_t n = 0;
  out->fit_samples.clear();
  for (std::size_t i = 0; i < fit.segs.size(); ++i) {
    const Segment& sg = fit.segs[i];
    const FitRecord& rec = records[sg.record];
    const ShootingResidual<Model> f(&rec, sg, &fit.shared);
    std::vector<double> r(f.num_residuals());
    std::vector<const double*> pp(fit.blocks[i].begin(), fit.blocks[i].end());
    if (!f.Eval(pp.data(), r.data(), false)) continue;
    for (int c = 0; c < kC; ++c) seqs[c].emplace_back();
    for (std::size_t k = 0; k < kC * (sg.end - sg.begin); k += kC) {
      const std::size_t row = sg.begin + k / kC;
      FitSample fs{sg.record, rec.t[row], {NAN, NAN, NAN}, {NAN, NAN, NAN}};
      for (int c = 0; c < kC; ++c) {
        seqs[c].back().push_back(r[k + c]);
        s2[c] += r[k + c] * r[k + c];
        fs.measured[c] = Model::Measured(rec, c)[row];
        fs.simulated[c] = fs.measured[c] + r[k + c] * fit.shared.sigma[c];
      }
      out->fit_samples.push_back(fs);
      ++n;
    }
  }
  const auto channels = Channels<Model>(out);
  for (int c = 0; c < kC; ++c) {
    ChannelStats* st = channels[c];
    st->noise_sigma = fit.shared.sigma[c];
    st->noise_estimate = fit.shared.noise[c];
    st->samples = n;
    st->rms = n ? fit.shared.sigma[c] * std::sqrt(s2[c] / n) : 0.0;
    Autocorrelation(seqs[c], st);
  }
}

// What the supply's measurement noise leaves in each channel's residuals with a right model: the
// fitted model (the solution's parameters and shooting states) driven by the records' p_s plus
// a fresh draw of that noise (sigma_ps, Gaussian, seeded), less the same model driven by p_s as
// measured, per sample over the segments that evaluate: its RMS (supply_response), and the
// positive-run autocorrelation sum of that response plus white noise at the channel's
// measurement noise (expected_acf_sum), i.e. of the residual a right model would leave. Nothing
// without p_s noise (a log without a ps column drives the nominal supply).
template <class Model>
void SupplyNoiseResponse(const std::vector<FitRecord>& records, const Fit<Model>& fit,
                         double sigma_ps, std::uint64_t seed, OutputErrorResult* out) {
  if (!(sigma_ps > 0.0)) return;
  constexpr int kC = Model::kChannels;
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::vector<FitRecord> noisy = records;
  for (FitRecord& r : noisy)
    for (double& p : r.ps) p += sigma_ps * normal(rng);
  const auto channels = Channels<Model>(out);
  std::array<std::vector<std::vector<double>>, kC> sim;
  std::array<double, kC> s2{};
  std::size_t n = 0;
  for (std::size_t i = 0; i < fit.segs.size(); ++i) {
    const Segment& sg = fit.segs[i];
    const ShootingResidual<Model> a(&records[sg.record], sg, &fit.shared);
    const ShootingResidual<Model> b(&noisy[sg.record], sg, &fit.shared);
    std::vector<double> ra(a.num_residuals()), rb(ra.size());
    std::vector<const double*> pp(fit.blocks[i].begin(), fit.blocks[i].end());
    if (!a.Eval(pp.data(), ra.data(), false) || !b.Eval(pp.data(), rb.data(), false)) continue;
    for (int c = 0; c < kC; ++c) sim[c].emplace_back();
    for (std::size_t k = 0; k < kC * (sg.end - sg.begin); k += kC, ++n) {
      for (int c = 0; c < kC; ++c) {
        const double d = (rb[k + c] - ra[k + c]) * fit.shared.sigma[c];
        s2[c] += d * d;
        sim[c].back().push_back(d + channels[c]->noise_estimate * normal(rng));
      }
    }
  }
  for (int c = 0; c < kC; ++c) {
    ChannelStats expected;
    Autocorrelation(sim[c], &expected);
    channels[c]->supply_response = n ? std::sqrt(s2[c] / n) : 0.0;
    channels[c]->expected_acf_sum = expected.acf_sum;
  }
}

// Why Ceres stopped, in hydtune's words (its own message is for its developers).
std::string FailureReason(const ceres::Solver::Summary& summary);
// How the solver ended, in the same words: "converged", "stopped at the iteration limit ...".
std::string TerminationText(const ceres::Solver::Summary& summary);

// Where a failed fit leaves the model's domain: the log time of the first sample outside it at
// the solver's last parameters, or the first record's start if every segment evaluates there.
template <class Model>
double FailureTime(const std::vector<FitRecord>& records, const Fit<Model>& fit) {
  for (std::size_t i = 0; i < fit.segs.size(); ++i) {
    const Segment& sg = fit.segs[i];
    const ShootingResidual<Model> f(&records[sg.record], sg, &fit.shared);
    std::vector<double> r(f.num_residuals());
    std::vector<const double*> pp(fit.blocks[i].begin(), fit.blocks[i].end());
    std::size_t k = sg.begin;
    if (!f.Eval(pp.data(), r.data(), false, &k))
      return records[sg.record].t[std::min(k, records[sg.record].t.size() - 1)];
  }
  return records.empty() || records[0].t.empty() ? 0.0 : records[0].t[0];
}

// Pass 1 with the SG noise levels; pass 2 re-weights each channel by its own residual RMS so
// that all have unit variance and the covariance's single scale factor fits them all.
template <class Model>
ceres::Solver::Summary SolveTwoPasses(const std::vector<FitRecord>& records,
                                      const OutputErrorOptions& options,
                                      std::chrono::steady_clock::time_point t_start,
                                      Fit<Model>* fit, OutputErrorResult* out) {
  Shared<Model>& sh = fit->shared;
  ceres::Solver::Options so = FitSolverOptions(options.max_iterations);
  ceres::Solver::Summary summary;
  for (int pass = 0; pass < 2; ++pass) {
    for (int i = 0; i < Model::kStates; ++i) {
      const double c = options.continuity_sigma * sh.sigma[Model::kChannelOf[i]];
      sh.cont[i] = Model::kDerivative[i] ? c * fit->rate : c;
    }
    const std::string stage =
        pass == 0 ? Model::kStage : std::string(Model::kStage) + " (reweighted)";
    ProgressCallback cb(options.progress, stage, t_start, options.interrupt);
    so.callbacks = {&cb};
    ceres::Solve(so, &fit->problem, &summary);
    if (options.interrupt && options.interrupt->load())
      throw Interrupted("identify interrupted (SIGINT); no output written");
    if (pass == 0) out->initial_cost = summary.initial_cost;
    out->iterations += summary.iterations.empty() ? 0 : summary.iterations.back().iteration;
    if (summary.termination_type == ceres::FAILURE || !std::isfinite(summary.final_cost))
      throw NumericalError(Model::kFailed + FailureReason(summary), FailureTime(records, *fit));
    MeasureChannels(records, *fit, out);
    if (pass == 0) {
      const auto channels = Channels<Model>(out);
      for (int c = 0; c < Model::kChannels; ++c)
        sh.sigma[c] = std::max(channels[c]->rms, Model::kRmsFloor[c]);
    }
  }
  return summary;
}

// The fitted plant, the residual variance and both covariances.
template <class Model>
void Conclude(const std::vector<FitRecord>& records, const ceres::Solver::Summary& summary,
              double cluster_s, Fit<Model>* fit, OutputErrorResult* out) {
  const Shared<Model>& sh = fit->shared;
  out->final_cost = summary.final_cost;
  out->termination = TerminationText(summary);
  out->converged = summary.termination_type == ceres::CONVERGENCE;
  out->plant = sh.base;
  out->bias = sh.bias;
  const std::size_t n = fit->theta.size();
  for (std::size_t i = 0; i < n; ++i)
    ParamRef(out->plant, out->bias, sh.free[i]) = sh.scale[i] * *fit->theta[i];
  const double dof = static_cast<double>(out->residuals) -
                     static_cast<double>(out->shooting_parameters + n);
  out->residual_variance = dof > 0.0 ? 2.0 * out->final_cost / dof : 1.0;
  double acf = 0.0;
  for (const ChannelStats* st : Channels<Model>(out)) acf = std::max(acf, st->acf_sum);
  out->correlation_factor = 1.0 + 2.0 * acf;
  out->covariance = Eigen::MatrixXd::Constant(n, n, std::numeric_limits<double>::quiet_NaN());
  out->covariance_white = out->covariance;
  WhiteCovariance(fit->problem, fit->theta, out->residual_variance, sh.scale,
                  &out->covariance_white);
  if (n > 0)
    out->covariance_ok =
        ClusterCovariance(fit->problem, records, fit->segs, fit->ids, fit->states, fit->theta,
                          Model::kStates * fit->states.size(), sh.scale, cluster_s,
                          &out->clusters, &out->covariance);
}

// The whole fit; `fit` keeps the problem and its solved shooting states for the caller.
// NumericalError if Ceres fails; InputError if no record is long enough.
template <class Model>
OutputErrorResult ShootingFit(const std::vector<FitRecord>& records,
                              const PlantParams<double>& start,
                              const SensorBias<double>& start_bias,
                              const std::vector<ParamId>& free,
                              const OutputErrorOptions& options, Fit<Model>* fit) {
  QuietSolverLogging();
  const auto t_start = std::chrono::steady_clock::now();
  OutputErrorResult out;
  out.free = free;
  const std::vector<double> theta = InitParameters(start, start_bias, free, options, fit);
  PlaceParameters(theta, InitSegments(records, start, options.segment_s, fit), fit);
  BuildProblem(records, fit, &out);
  const ceres::Solver::Summary summary = SolveTwoPasses(records, options, t_start, fit, &out);
  Conclude(records, summary, options.cluster_s, fit, &out);
  return out;
}

}  // namespace hydtune::shooting
