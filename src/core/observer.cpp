#include "core/observer.h"

#include <Eigen/Cholesky>
#include <cmath>
#include <stdexcept>
#include <utility>

#include "hydtune/rk.h"

namespace hydtune {
namespace {

using Index = Eigen::Index;
// Rows of z that y = [x, p_c, x_v] selects (H).
constexpr std::array<Index, kObserverMeasurementSize> kMeasured = {kX, kPc, kXv};

// The model's vector field with the disturbance force: v' gains d/m, d' = 0 (its random walk is
// the process noise).
template <class T>
std::array<T, kObserverStateSize> AugmentedField(const PlantParams<T>& p,
                                                 const std::array<T, kObserverStateSize>& z,
                                                 const T& u, const T& ps) {
  const State<T> s = {z[kX], z[kV], z[kPc], z[kXv], z[kXvDot]};
  const State<T> f = Derivatives(p, s, u, ps);
  return {f[kX], f[kV] + z[kDisturbance] / p.mass, f[kPc], f[kXv], f[kXvDot], T(0.0)};
}

bool Finite(double v) { return std::isfinite(v); }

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
  const std::array<std::pair<double, const char*>, 6> process = {{
      {c.x_process, "x_process"}, {c.v_process, "v_process"}, {c.pc_process, "pc_process"},
      {c.xv_process, "xv_process"}, {c.xv_dot_process, "xv_dot_process"},
      {c.disturbance_process, "disturbance_process"}}};
  for (const auto& [v, name] : process)
    if (!non_negative(v)) return std::string(name) + " must be >= 0 and finite";
  const std::array<std::pair<double, const char*>, 6> initial = {{
      {c.x_initial, "x_initial"}, {c.v_initial, "v_initial"}, {c.pc_initial, "pc_initial"},
      {c.xv_initial, "xv_initial"}, {c.xv_dot_initial, "xv_dot_initial"},
      {c.disturbance_initial, "disturbance_initial"}}};
  for (const auto& [v, name] : initial)
    if (!positive(v)) return std::string(name) + " must be positive and finite";
  if (c.substeps < 1 || c.substeps > 1000) return "substeps must be in [1, 1000]";
  if (!non_negative(c.min_extension)) return "min_extension must be >= 0 and finite [m]";
  if (!(Finite(c.pc_min) && Finite(c.pc_max) && c.pc_min < c.pc_max))
    return "expected finite pc_min < pc_max [Pa]";
  return "";
}

Observer::Observer(const PlantParams<double>& model, const ObserverConfig& config)
    : model_(model), model_dual_(model.Cast<Jd>()), c_(config) {
  const std::string bad = ValidateObserverConfig(c_);
  if (!bad.empty()) throw std::invalid_argument("observer: " + bad);
  if (!(Finite(model_.mass) && model_.mass > 0.0))
    throw std::invalid_argument("observer: the model's mass must be positive");
  for (std::size_t i = 0; i < kObserverStateSize; ++i) scale_[i] = kObserverScale[i];
  const Vector q = (Vector() << c_.x_process, c_.v_process, c_.pc_process, c_.xv_process,
                    c_.xv_dot_process, c_.disturbance_process).finished();
  const Vector s0 = (Vector() << c_.x_initial, c_.v_initial, c_.pc_initial, c_.xv_initial,
                     c_.xv_dot_initial, c_.disturbance_initial).finished();
  q_ = q.cwiseQuotient(scale_).array().square().matrix();
  p0_ = s0.cwiseQuotient(scale_).array().square().matrix().asDiagonal();
  const Measurement3 r(c_.x_noise / scale_[kX], c_.pc_noise / scale_[kPc],
                       c_.xv_noise / scale_[kXv]);
  r_ = r.array().square().matrix().asDiagonal();
  const double ps = model_.supply_pressure;
  Reset(Equilibrium(model_, model_.retracted_length + 0.5 * model_.stroke, ps), ps);
}

void Observer::Reset(const State<double>& initial, double ps, double disturbance) {
  for (std::size_t i = 0; i < kStateSize; ++i) z_[i] = initial[i];
  z_[kDisturbance] = disturbance;
  if (Finite(ps)) ps_ = ps;
  ResetCovariance();
  f_.setZero();
  has_before_ = false;
  if (frozen_) k_frozen_ = GainOf(p_);
}

void Observer::ResetCovariance() { p_ = p0_; }

Observer::Gain Observer::GainOf(const Matrix& pn) const {
  Gain pht;  // P H'
  for (std::size_t m = 0; m < kObserverMeasurementSize; ++m) pht.col(m) = pn.col(kMeasured[m]);
  Matrix3 s = r_;  // H P H' + R
  for (std::size_t m = 0; m < kObserverMeasurementSize; ++m) s.row(m) += pht.row(kMeasured[m]);
  return s.llt().solve(pht.transpose()).transpose();
}

unsigned Observer::Clamp(Vector& z) const {
  unsigned flags = kObserverOk;
  const double x_min = model_.retracted_length + c_.min_extension;
  if (z[kX] < x_min) {
    z[kX] = x_min;
    flags |= kObserverClamped;
  }
  if (z[kPc] < c_.pc_min || z[kPc] > c_.pc_max) {
    z[kPc] = z[kPc] < c_.pc_min ? c_.pc_min : c_.pc_max;
    flags |= kObserverClamped;
  }
  return flags;
}

unsigned Observer::Update(double x, double pc, double xv, double ps) {
  if (!(Finite(x) && Finite(pc) && Finite(xv) && Finite(ps))) return kObserverRejected;
  ps_ = ps;
  const Measurement3 innovation((x - z_[kX]) / scale_[kX], (pc - z_[kPc]) / scale_[kPc],
                                (xv - z_[kXv]) / scale_[kXv]);
  const Gain k = frozen_ ? k_frozen_ : GainOf(p_);
  const Vector dz = k * innovation;
  if (!AllFinite(dz)) {
    ResetCovariance();
    return kObserverDiverged;
  }
  z_ += scale_.cwiseProduct(dz);
  if (!frozen_) {
    // Joseph form: P = (I - K H) P (I - K H)' + K R K', symmetric and positive by construction.
    Matrix a = Matrix::Identity();
    for (std::size_t m = 0; m < kObserverMeasurementSize; ++m) a.col(kMeasured[m]) -= k.col(m);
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
__attribute__((flatten)) bool Observer::Propagate(double u, double dt, Vector& next,
                                                 Matrix& f) const {
  // One pass for all columns of F: direction j is seeded with z_j's scale, so that
  // F_n(i, j) = dz_i/dz_j s_j / s_i comes out nondimensional.
  const Jd ud(u), psd(ps_);
  auto field = [&](double, const std::array<Jd, kObserverStateSize>& s) {
    return AugmentedField(model_dual_, s, ud, psd);
  };
  std::array<Jd, kObserverStateSize> y;
  for (std::size_t i = 0; i < kObserverStateSize; ++i)
    y[i] = Jd(z_[i], Jd::Grad::Unit(i) * scale_[i]);
  y = Rk4Integrate(field, 0.0, dt, y, c_.substeps);
  for (std::size_t i = 0; i < kObserverStateSize; ++i) {
    next[i] = y[i].v;
    f.row(i) = y[i].d.transpose() / scale_[i];
  }
  return AllFinite(next) && AllFinite(f);
}

unsigned Observer::Predict(double u, double ps, double dt) {
  if (!(Finite(u) && Finite(dt) && dt > 0.0)) {
    has_before_ = false;  // z_ is still the posterior: nothing to redo
    return kObserverRejected;
  }
  if (Finite(ps)) ps_ = ps;
  z_before_ = z_;
  p_before_ = p_;
  has_before_ = true;
  Vector next;
  if (frozen_) {
    std::array<double, kObserverStateSize> y;
    for (std::size_t i = 0; i < kObserverStateSize; ++i) y[i] = z_[i];
    auto field = [&](double, const std::array<double, kObserverStateSize>& s) {
      return AugmentedField(model_, s, u, ps_);
    };
    y = Rk4Integrate(field, 0.0, dt, y, c_.substeps);
    for (std::size_t i = 0; i < kObserverStateSize; ++i) next[i] = y[i];
    if (!AllFinite(next)) return kObserverDiverged;
  } else {
    Matrix f;
    const bool finite = Propagate(u, dt, next, f);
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

unsigned Observer::RedoPredict(double u, double ps, double dt) {
  if (!has_before_ || !(Finite(u) && Finite(dt) && dt > 0.0)) return kObserverRejected;
  z_ = z_before_;
  p_ = p_before_;
  return Predict(u, ps, dt);
}

bool Observer::SettleCovariance(double u, double ps, double dt, int max_iterations) {
  if (frozen_ || !(Finite(u) && Finite(dt) && dt > 0.0) || max_iterations < 1) return false;
  if (Finite(ps)) ps_ = ps;
  Vector next;
  Matrix f;
  if (!Propagate(u, dt, next, f)) return false;
  Matrix p = p_;
  for (int it = 0; it < max_iterations; ++it) {
    const Gain k = GainOf(p);
    Matrix a = Matrix::Identity();
    for (std::size_t m = 0; m < kObserverMeasurementSize; ++m) a.col(kMeasured[m]) -= k.col(m);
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

State<double> Observer::state() const { return {z_[kX], z_[kV], z_[kPc], z_[kXv], z_[kXvDot]}; }

Observer::Matrix Observer::Covariance() const {
  return scale_.asDiagonal() * p_ * scale_.asDiagonal();
}

Observer::Vector Observer::CovarianceDiagonal() const {
  return p_.diagonal().cwiseProduct(scale_.cwiseProduct(scale_));
}

Observer::Gain Observer::KalmanGain() const {
  Gain k = frozen_ ? k_frozen_ : GainOf(p_);
  for (std::size_t m = 0; m < kObserverMeasurementSize; ++m)
    k.col(m) = k.col(m).cwiseProduct(scale_) / scale_[kMeasured[m]];
  return k;
}

void Observer::FreezeCovariance(bool frozen) {
  if (frozen && !frozen_) k_frozen_ = GainOf(p_);
  frozen_ = frozen;
}

Observer::Matrix Observer::Transition() const {
  return scale_.asDiagonal() * f_ * scale_.cwiseInverse().asDiagonal();
}

}  // namespace hydtune
