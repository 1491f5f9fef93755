#include "core/observer.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <utility>

#include "hydtune/rk.h"

namespace hydtune {
namespace {

using Index = Eigen::Index;

// Per plant: the rows of z that y selects (H), z's scales, the augmented field, the process,
// initial and measurement standard deviations in z's and y's order, the clamp, and the state.
template <class Model>
struct Spec;

// An offset state that is off (no process noise) starts and stays exactly at 0.
double OffsetInitial(double process, double initial) { return process > 0.0 ? initial : 0.0; }

template <>
struct Spec<ThreeWayObserverModel> {
  static constexpr std::size_t kN = kObserverStateSize, kM = kObserverMeasurementSize;
  static constexpr std::array<Index, kM> kMeasured = {kX, kPc, kXv};
  static constexpr std::array<double, kN> kScale = kObserverScale;
  // The model's vector field with the disturbances: v' gains d/m, the metering edges see
  // x_v + x_q, the valve is driven by sat(u) + u_0, and d' = x_q' = u_0' = 0 (their random walks
  // are the process noise). With x_q = u_0 = 0 this is Derivatives (plant.h) plus d/m.
  template <class T, class P>
  static std::array<T, kN> Field(const PlantParams<P>& p, const std::array<T, kN>& z, const T& u,
                                 const T& ps) {
    const T metering = z[kXv] + z[kFlowOffset];
    const T drive = SaturateCommand(p, u) + z[kCommandOffset];
    return {z[kV],
            Acceleration(p, z[kX], z[kV], z[kPc], ps) + z[kDisturbance] / p.mass,
            PressureRate(p, z[kX], z[kV], z[kPc], metering, ps),
            z[kXvDot],
            SpoolAcceleration(p, z[kXv], z[kXvDot], drive),
            T(0.0),
            T(0.0),
            T(0.0)};
  }
  static std::array<double, kN> Process(const ObserverConfig& c) {
    return {c.x_process,  c.v_process,           c.pc_process,          c.xv_process,
            c.xv_dot_process, c.disturbance_process, c.flow_offset_process,
            c.command_offset_process};
  }
  static std::array<double, kN> Initial(const ObserverConfig& c) {
    return {c.x_initial,      c.v_initial,           c.pc_initial,
            c.xv_initial,     c.xv_dot_initial,      c.disturbance_initial,
            OffsetInitial(c.flow_offset_process, c.flow_offset_initial),
            OffsetInitial(c.command_offset_process, c.command_offset_initial)};
  }
  static std::array<double, kM> Noise(const ObserverConfig& c) {
    return {c.x_noise, c.pc_noise, c.xv_noise};
  }
  template <class V>
  static double Extension(const PlantParams<double>& p, const V& z) {
    return z[kX] - p.retracted_length;
  }
  template <class V>
  static unsigned Clamp(const PlantParams<double>& p, const ObserverConfig& c, V& z) {
    unsigned flags = kObserverOk;
    const double x_min = p.retracted_length + c.min_extension;
    if (z[kX] < x_min) {
      z[kX] = x_min;
      flags |= kObserverClamped;
    }
    if (z[kPc] < c.pc_min || z[kPc] > c.pc_max) {
      z[kPc] = z[kPc] < c.pc_min ? c.pc_min : c.pc_max;
      flags |= kObserverClamped;
    }
    return flags;
  }
  template <class V>
  static State<double> StateOf(const V& z) {
    return {z[kX], z[kV], z[kPc], z[kXv], z[kXvDot]};
  }
  static State<double> Rest(const PlantParams<double>& p, double ps) {
    return Equilibrium(p, p.retracted_length + 0.5 * p.stroke, ps);
  }
};

template <>
struct Spec<FourWayObserverModel> {
  static constexpr std::size_t kN = kFourWayObserverStateSize;
  static constexpr std::size_t kM = kFourWayObserverMeasurementSize;
  static constexpr std::size_t kD = kFourWayDisturbance;
  static constexpr std::array<Index, kM> kMeasured = {kFwX, kPa, kPb, kFwXv};
  static constexpr std::array<double, kN> kScale = {0.1, 0.1, 1e7,  1e7, 1e-3,
                                                     0.1, 1e3, 1e-5, 1e-5};
  // As the three-way Field, over FourWayDerivatives' terms (four_way.h).
  template <class T, class P>
  static std::array<T, kN> Field(const PlantParams<P>& p, const std::array<T, kN>& z, const T& u,
                                 const T& ps) {
    const T metering = z[kFwXv] + z[kFourWayFlowOffset];
    const T drive = SaturateCommand(p, u) + z[kFourWayCommandOffset];
    return {z[kFwV],
            LoadAcceleration(p, z[kFwX], z[kFwV], FourWayForce(p, z[kPa], z[kPb])) + z[kD] / p.mass,
            PressureRateA(p, z[kFwX], z[kFwV], z[kPa], z[kPb], metering, ps),
            PressureRateB(p, z[kFwX], z[kFwV], z[kPa], z[kPb], metering, ps),
            z[kFwXvDot],
            SpoolAcceleration(p, z[kFwXv], z[kFwXvDot], drive),
            T(0.0),
            T(0.0),
            T(0.0)};
  }
  static std::array<double, kN> Process(const ObserverConfig& c) {
    return {c.x_process,  c.v_process,      c.pc_process,          c.pc_process,
            c.xv_process, c.xv_dot_process, c.disturbance_process, c.flow_offset_process,
            c.command_offset_process};
  }
  static std::array<double, kN> Initial(const ObserverConfig& c) {
    return {c.x_initial,      c.v_initial,           c.pc_initial,
            c.pc_initial,     c.xv_initial,          c.xv_dot_initial,
            c.disturbance_initial,
            OffsetInitial(c.flow_offset_process, c.flow_offset_initial),
            OffsetInitial(c.command_offset_process, c.command_offset_initial)};
  }
  static std::array<double, kM> Noise(const ObserverConfig& c) {
    return {c.x_noise, c.pc_noise, c.pc_noise, c.xv_noise};
  }
  template <class V>
  static double Extension(const PlantParams<double>& p, const V& z) {
    return z[kFwX] - p.retracted_length;
  }
  template <class V>
  static unsigned Clamp(const PlantParams<double>& p, const ObserverConfig& c, V& z) {
    unsigned flags = kObserverOk;
    const double x_min = p.retracted_length + c.min_extension;
    const double x_max =
        p.retracted_length + p.stroke + p.dead_volume_b / p.annulus_area - c.min_extension;
    if (z[kFwX] < x_min || z[kFwX] > x_max) {
      z[kFwX] = z[kFwX] < x_min ? x_min : x_max;
      flags |= kObserverClamped;
    }
    for (const std::size_t i : {kPa, kPb})
      if (z[i] < c.pc_min || z[i] > c.pc_max) {
        z[i] = z[i] < c.pc_min ? c.pc_min : c.pc_max;
        flags |= kObserverClamped;
      }
    return flags;
  }
  template <class V>
  static FourWayState<double> StateOf(const V& z) {
    return {z[kFwX], z[kFwV], z[kPa], z[kPb], z[kFwXv], z[kFwXvDot]};
  }
  static FourWayState<double> Rest(const PlantParams<double>& p, double ps) {
    return FourWayEquilibrium(p, p.retracted_length + 0.5 * p.stroke, ps);
  }
};

bool Finite(double v) { return std::isfinite(v); }

// RK4 steps for a piece of length h of a sample dt integrated in `substeps` steps.
int StepsFor(double h, double dt, int substeps) {
  if (h >= dt) return substeps;
  return std::max(1, static_cast<int>(std::ceil(substeps * h / dt - 1e-9)));
}

template <class M>
bool AllFinite(const M& m) {
  return m.allFinite();
}

}  // namespace

std::string ValidateObserverConfig(const ObserverConfig& c) {
  auto positive = [](double v) { return Finite(v) && v > 0.0; };
  auto non_negative = [](double v) { return Finite(v) && v >= 0.0; };
  if (!positive(c.x_noise)) return "x_noise must be positive and finite [m]";
  if (!positive(c.pc_noise)) return "pc_noise must be positive and finite [Pa]";
  if (!positive(c.xv_noise)) return "xv_noise must be positive and finite [m]";
  const std::array<std::pair<double, const char*>, 8> process = {{
      {c.x_process, "x_process"}, {c.v_process, "v_process"}, {c.pc_process, "pc_process"},
      {c.xv_process, "xv_process"}, {c.xv_dot_process, "xv_dot_process"},
      {c.disturbance_process, "disturbance_process"},
      {c.flow_offset_process, "flow_offset_process"},
      {c.command_offset_process, "command_offset_process"}}};
  for (const auto& [v, name] : process)
    if (!non_negative(v)) return std::string(name) + " must be >= 0 and finite";
  const std::array<std::pair<double, const char*>, 8> initial = {{
      {c.x_initial, "x_initial"}, {c.v_initial, "v_initial"}, {c.pc_initial, "pc_initial"},
      {c.xv_initial, "xv_initial"}, {c.xv_dot_initial, "xv_dot_initial"},
      {c.disturbance_initial, "disturbance_initial"},
      {c.flow_offset_initial, "flow_offset_initial"},
      {c.command_offset_initial, "command_offset_initial"}}};
  for (const auto& [v, name] : initial)
    if (!positive(v)) return std::string(name) + " must be positive and finite";
  if (c.substeps < 1 || c.substeps > 1000) return "substeps must be in [1, 1000]";
  if (!non_negative(c.friction_smoothing))
    return "friction_smoothing must be >= 0 and finite [m/s]";
  if (!non_negative(c.min_extension)) return "min_extension must be >= 0 and finite [m]";
  if (!non_negative(c.delay)) return "delay must be >= 0 and finite [s]";
  if (!non_negative(c.disturbance_limit))
    return "disturbance_limit must be >= 0 and finite [N] (0: no limit)";
  if (!(Finite(c.pc_min) && Finite(c.pc_max) && c.pc_min < c.pc_max))
    return "expected finite pc_min < pc_max [Pa]";
  return "";
}

template <class Model>
BasicObserver<Model>::BasicObserver(const PlantParams<double>& model, const ObserverConfig& config)
    : model_(WithFrictionSmoothing(model, config.friction_smoothing)), c_(config) {
  using S = Spec<Model>;
  const std::string bad = ValidateObserverConfig(c_);
  if (!bad.empty()) throw std::invalid_argument("observer: " + bad);
  if (!(Finite(model_.mass) && model_.mass > 0.0))
    throw std::invalid_argument("observer: the model's mass must be positive");
  for (std::size_t i = 0; i < kN; ++i) scale_[i] = S::kScale[i];
  const std::array<double, kN> qa = S::Process(c_), s0a = S::Initial(c_);
  const std::array<double, kM> ra = S::Noise(c_);
  Vector q, s0;
  for (std::size_t i = 0; i < kN; ++i) {
    q[i] = qa[i];
    s0[i] = s0a[i];
  }
  q_ = q.cwiseQuotient(scale_).array().square().matrix();
  p0_ = s0.cwiseQuotient(scale_).array().square().matrix().asDiagonal();
  Measurement3 r;
  for (std::size_t m = 0; m < kM; ++m) r[m] = ra[m] / scale_[S::kMeasured[m]];
  r_ = r.array().square().matrix().asDiagonal();
  const double ps = model_.supply_pressure;
  Reset(S::Rest(model_, ps), ps);
}

template <class Model>
void BasicObserver<Model>::Reset(const PlantState& initial, double ps, double disturbance) {
  for (std::size_t i = 0; i < initial.size(); ++i) z_[i] = initial[i];
  z_[Model::kD] = disturbance;
  z_[Model::kQ] = 0.0;
  z_[Model::kU] = 0.0;
  hist_.fill(0.0);
  saturated_ = false;
  if (Finite(ps)) ps_ = ps;
  ResetCovariance();
  f_.setZero();
  has_before_ = false;
  if (frozen_) k_frozen_ = GainOf(p_);
}

template <class Model>
void BasicObserver<Model>::ResetCovariance() {
  p_ = p0_;
}

template <class Model>
typename BasicObserver<Model>::Gain BasicObserver<Model>::GainOf(const Matrix& pn) const {
  constexpr auto& kMeasured = Spec<Model>::kMeasured;
  Gain pht;  // P H'
  for (std::size_t m = 0; m < kM; ++m) pht.col(m) = pn.col(kMeasured[m]);
  Matrix3 s = r_;  // H P H' + R
  for (std::size_t m = 0; m < kM; ++m) s.row(m) += pht.row(kMeasured[m]);
  return s.llt().solve(pht.transpose()).transpose();
}

template <class Model>
unsigned BasicObserver<Model>::Clamp(Vector& z) const {
  unsigned flags = Spec<Model>::Clamp(model_, c_, z);
  const double lim = c_.disturbance_limit;
  if (lim > 0.0 && std::abs(z[Model::kD]) > lim) {
    z[Model::kD] = std::copysign(lim, z[Model::kD]);
    flags |= kObserverClamped;
  }
  return flags;
}

template <class Model>
bool BasicObserver<Model>::HoldDisturbances() const {
  const double ext = Spec<Model>::Extension(model_, z_);
  return saturated_ || ext < model_.end_stops.cushion || ext > model_.stroke;
}

template <class Model>
int BasicObserver<Model>::Pieces(double dt, std::array<std::pair<double, double>, 2>& pieces) const {
  const double frac = c_.delay - delay_samples_ * dt;
  const auto n = static_cast<std::size_t>(delay_samples_);
  if (!(frac > 1e-12 * dt)) {
    pieces[0] = {dt, hist_[n]};
    return 1;
  }
  pieces[0] = {frac, hist_[n + 1]};
  pieces[1] = {dt - frac, hist_[n]};
  return 2;
}

template <class Model>
unsigned BasicObserver<Model>::UpdateMeasured(const Measured& y, double ps) {
  constexpr auto& kMeasured = Spec<Model>::kMeasured;
  for (std::size_t m = 0; m < kM; ++m)
    if (!Finite(y[m])) return kObserverRejected;
  if (!Finite(ps)) return kObserverRejected;
  ps_ = ps;
  Measurement3 innovation;
  for (std::size_t m = 0; m < kM; ++m)
    innovation[m] = (y[m] - z_[kMeasured[m]]) / scale_[kMeasured[m]];
  Gain k = frozen_ ? k_frozen_ : GainOf(p_);
  if (HoldDisturbances()) {
    k.row(Model::kD).setZero();
    k.row(Model::kQ).setZero();
  }
  const Vector dz = k * innovation;
  if (!AllFinite(dz)) {
    ResetCovariance();
    return kObserverDiverged;
  }
  z_ += scale_.cwiseProduct(dz);
  if (!frozen_) {
    // Joseph form: P = (I - K H) P (I - K H)' + K R K', symmetric and positive by construction.
    Matrix a = Matrix::Identity();
    for (std::size_t m = 0; m < kM; ++m) a.col(kMeasured[m]) -= k.col(m);
    Matrix pn = a * p_ * a.transpose() + k * r_ * k.transpose();
    pn = 0.5 * (pn + pn.transpose()).eval();
    if (!AllFinite(pn)) {
      ResetCovariance();
      return kObserverDiverged | Clamp(z_);
    }
    p_ = pn;
  }
  return Clamp(z_);
}

// flatten: the dual field and its helpers inlined here (the same operations in the same order,
// so the same bits: the baseline x86-64 ISA has no FMA to contract into).
template <class Model>
__attribute__((flatten)) bool BasicObserver<Model>::Propagate(double u, double dt, Vector& next,
                                                              Matrix& f) const {
  // One pass for all columns of F: direction j is seeded with z_j's scale, so that
  // F_n(i, j) = dz_i/dz_j s_j / s_i comes out nondimensional. The parameters stay double: a
  // constant's zero derivative would only be multiplied through. u < NaN: the pieces of the
  // modelled delay line; else u held over the sample.
  std::array<std::pair<double, double>, 2> pieces{{{dt, u}, {0.0, 0.0}}};
  const int count = std::isnan(u) ? Pieces(dt, pieces) : 1;
  std::array<Jd, kN> y;
  for (std::size_t i = 0; i < kN; ++i) y[i] = Jd(z_[i], Jd::Grad::Unit(i) * scale_[i]);
  const Jd psd(ps_);
  for (int k = 0; k < count; ++k) {
    const Jd ud(pieces[k].second);
    auto field = [&](double, const std::array<Jd, kN>& s) {
      return Spec<Model>::Field(model_, s, ud, psd);
    };
    y = Rk4Integrate(field, 0.0, pieces[k].first, y, StepsFor(pieces[k].first, dt, c_.substeps));
  }
  for (std::size_t i = 0; i < kN; ++i) {
    next[i] = y[i].v;
    f.row(i) = y[i].d.transpose() / scale_[i];
  }
  return AllFinite(next) && AllFinite(f);
}

template <class Model>
typename BasicObserver<Model>::PlantState BasicObserver<Model>::PredictAhead(
    double horizon) const {
  const double dt = dt_, tau = c_.delay;
  std::array<double, kN> y;
  for (std::size_t i = 0; i < kN; ++i) y[i] = z_[i];
  if (dt > 0.0 && tau > 0.0) {
    // The valve sees at t + s the command applied at t + s - tau: hist_[j - 1], applied j
    // samples ago, with j = ceil((tau - s) / dt).
    const double end = std::min(horizon, tau);
    for (double s = 0.0; s < end - 1e-12 * dt;) {
      const double j = std::max(1.0, std::ceil((tau - s) / dt - 1e-9));
      const double to = std::min(end, tau - (j - 1.0) * dt);
      const std::size_t at = std::min<std::size_t>(static_cast<std::size_t>(j) - 1, hist_.size() - 1);
      const double u = hist_[at];
      auto field = [&](double, const std::array<double, kN>& st) {
        return Spec<Model>::Field(model_, st, u, ps_);
      };
      y = Rk4Integrate(field, 0.0, to - s, y, StepsFor(to - s, dt, c_.substeps));
      s = to;
    }
  }
  Vector z;
  for (std::size_t i = 0; i < kN; ++i) z[i] = y[i];
  return Spec<Model>::StateOf(z);
}

template <class Model>
void BasicObserver<Model>::PushCommand(double u, double dt) {
  std::copy_backward(hist_.begin(), hist_.end() - 1, hist_.end());
  hist_[0] = u;
  dt_ = dt;
  delay_samples_ = std::min(kMaxDelaySamples, static_cast<int>(std::floor(c_.delay / dt + 1e-9)));
  saturated_ = std::abs(u) >= model_.valve.spool_limit;
}

template <class Model>
unsigned BasicObserver<Model>::Predict(double u, double ps, double dt) {
  if (!(Finite(u) && Finite(dt) && dt > 0.0)) {
    has_before_ = false;  // z_ is still the posterior: nothing to redo
    return kObserverRejected;
  }
  if (Finite(ps)) ps_ = ps;
  z_before_ = z_;
  p_before_ = p_;
  hist_before_ = hist_;
  has_before_ = true;
  PushCommand(u, dt);
  // Without a delay, u over the whole sample (the six-state filter's operations); with one, the
  // delay line's pieces.
  const double held = c_.delay > 0.0 ? std::numeric_limits<double>::quiet_NaN() : u;
  Vector next;
  if (frozen_) {
    std::array<std::pair<double, double>, 2> pieces{{{dt, u}, {0.0, 0.0}}};
    const int count = std::isnan(held) ? Pieces(dt, pieces) : 1;
    std::array<double, kN> y;
    for (std::size_t i = 0; i < kN; ++i) y[i] = z_[i];
    for (int k = 0; k < count; ++k) {
      const double uk = pieces[k].second;
      auto field = [&](double, const std::array<double, kN>& s) {
        return Spec<Model>::Field(model_, s, uk, ps_);
      };
      y = Rk4Integrate(field, 0.0, pieces[k].first, y, StepsFor(pieces[k].first, dt, c_.substeps));
    }
    for (std::size_t i = 0; i < kN; ++i) next[i] = y[i];
    if (!AllFinite(next)) return kObserverDiverged;
  } else {
    Matrix f;
    const bool finite = Propagate(held, dt, next, f);
    Matrix pn = f * p_ * f.transpose();
    pn.diagonal() += q_ * dt;
    pn = 0.5 * (pn + pn.transpose()).eval();
    if (!(finite && AllFinite(pn))) {
      ResetCovariance();
      return kObserverDiverged;
    }
    f_ = f;
    p_ = pn;
  }
  z_ = next;
  return Clamp(z_);
}

template <class Model>
unsigned BasicObserver<Model>::RedoPredict(double u, double ps, double dt) {
  if (!has_before_ || !(Finite(u) && Finite(dt) && dt > 0.0)) return kObserverRejected;
  z_ = z_before_;
  p_ = p_before_;
  hist_ = hist_before_;
  return Predict(u, ps, dt);
}

template <class Model>
bool BasicObserver<Model>::SettleCovariance(double u, double ps, double dt, int max_iterations) {
  constexpr auto& kMeasured = Spec<Model>::kMeasured;
  if (frozen_ || !(Finite(u) && Finite(dt) && dt > 0.0) || max_iterations < 1) return false;
  if (Finite(ps)) ps_ = ps;
  Vector next;
  Matrix f;
  if (!Propagate(u, dt, next, f)) return false;
  Matrix p = p_;
  for (int it = 0; it < max_iterations; ++it) {
    const Gain k = GainOf(p);
    Matrix a = Matrix::Identity();
    for (std::size_t m = 0; m < kM; ++m) a.col(kMeasured[m]) -= k.col(m);
    const Matrix post = a * p * a.transpose() + k * r_ * k.transpose();
    Matrix prior = f * post * f.transpose();
    prior.diagonal() += q_ * dt;
    prior = 0.5 * (prior + prior.transpose()).eval();
    if (!AllFinite(prior)) return false;
    const double change = (prior - p).cwiseAbs().maxCoeff();
    p = prior;
    if (change <= 1e-12 * p.cwiseAbs().maxCoeff()) {
      p_ = p;
      f_ = f;
      return true;
    }
  }
  return false;
}

template <class Model>
typename BasicObserver<Model>::PlantState BasicObserver<Model>::state() const {
  return Spec<Model>::StateOf(z_);
}

template <class Model>
typename BasicObserver<Model>::Matrix BasicObserver<Model>::Covariance() const {
  return scale_.asDiagonal() * p_ * scale_.asDiagonal();
}

template <class Model>
typename BasicObserver<Model>::Vector BasicObserver<Model>::CovarianceDiagonal() const {
  return p_.diagonal().cwiseProduct(scale_.cwiseProduct(scale_));
}

template <class Model>
typename BasicObserver<Model>::Gain BasicObserver<Model>::KalmanGain() const {
  constexpr auto& kMeasured = Spec<Model>::kMeasured;
  Gain k = frozen_ ? k_frozen_ : GainOf(p_);
  for (std::size_t m = 0; m < kM; ++m)
    k.col(m) = k.col(m).cwiseProduct(scale_) / scale_[kMeasured[m]];
  return k;
}

template <class Model>
void BasicObserver<Model>::FreezeCovariance(bool frozen) {
  if (frozen && !frozen_) k_frozen_ = GainOf(p_);
  frozen_ = frozen;
}

template <class Model>
typename BasicObserver<Model>::Matrix BasicObserver<Model>::Transition() const {
  return scale_.asDiagonal() * f_ * scale_.cwiseInverse().asDiagonal();
}

template class BasicObserver<ThreeWayObserverModel>;
template class BasicObserver<FourWayObserverModel>;

}  // namespace hydtune
