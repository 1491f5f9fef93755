#include "tune/stability.h"

#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>
#include <memory>
#include <numbers>
#include <tuple>

#include <Eigen/Dense>

#include "core/errors.h"
#include "hydtune/configuration.h"
#include "hydtune/rk.h"

namespace hydtune::tune {
namespace {

// What the map needs of a plant configuration: its state, the state scales (typical
// small-signal sizes near rest [m, m/s, Pa, ..., m, m/s], so that the scaled Jacobian is well
// conditioned for the eigenvalue solver; p_a and p_b like p_c), rest, vector field, domain and
// what a rig measures. The three-way one is the code this was written on, operation for operation.
template <class Y>
struct PlantModel;

template <>
struct PlantModel<State<double>> : ThreeWayPlant {
  static constexpr double kScale[kStateSize] = {1e-4, 1e-3, 1e4, 1e-6, 1e-4};
  // x, p_c, p_s, x_v, and v and x_v' only if read (NaN otherwise, as with sensors "none").
  static Measurement Measure(unsigned reads, const State<double>& y, double ps) {
    constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
    return Measurement{y[kX], (reads & kChannelV) ? y[kV] : kNaN, y[kPc], ps, y[kXv],
                       (reads & kChannelXvDot) ? y[kXvDot] : kNaN};
  }
};

template <>
struct PlantModel<FourWayState<double>> : FourWayPlant {
  static constexpr double kScale[kFourWayStateSize] = {1e-4, 1e-3, 1e4, 1e4, 1e-6, 1e-4};
  // As a four-way run's sensors give it: p_a and p_b, p_c NaN.
  static Measurement Measure(unsigned reads, const FourWayState<double>& y, double ps) {
    constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
    return Measurement{y[kFwX], (reads & kChannelV) ? y[kFwV] : kNaN, kNaN, ps, y[kFwXv],
                       (reads & kChannelXvDot) ? y[kFwXvDot] : kNaN, y[kPa], y[kPb]};
  }
};

constexpr double kCommandScale = 1e-6;  // [m] spool command, and the delay line's entries

// The valve's pure delay tau = (whole + frac) T as a line of past (saturated) commands,
// oldest first: over sample k the valve sees u_{k-whole-1} for frac T, then u_{k-whole}
// (u_k itself when whole = 0), as SimulateRun's queue does.
struct DelayLine {
  int whole = 0;
  double frac = 0.0;
  explicit DelayLine(double tau, double dt) {
    const double q = std::max(0.0, tau / dt);
    whole = static_cast<int>(std::floor(q + 1e-9));
    frac = q - whole;
    if (frac < 1e-9) frac = 0.0;
  }
  int size() const { return whole + (frac > 0.0 ? 1 : 0); }
};

// What the runtime gives a law (PlantModel::Measure) for the controller's channels.
template <class Y>
Measurement MeasureFor(const Controller& c, const Y& y, double ps) {
  return PlantModel<Y>::Measure(c.ReadsChannels(), y, ps);
}

// z = [plant state (Y), delay line (DelayLine::size, [m]), controller InternalState].
template <class Y>
class SampledMap {
  static constexpr std::size_t kStateSize = std::tuple_size_v<Y>;

 public:
  SampledMap(const PlantParams<double>& p, double dt, int substeps)
      : p_(p), dt_(dt), substeps_(substeps), line_(p.valve.delay, dt), nd_(line_.size()) {}

  std::size_t fixed() const { return kStateSize + nd_; }  // states with a fixed scale
  int delay_states() const { return static_cast<int>(nd_); }

  // The law's command (unsaturated) and its internal state after one Step from z.
  double ControllerStep(const Controller& c, const std::vector<double>& z, double t,
                        const SignalSample& ref, std::vector<double>* internal) const {
    auto k = c.Clone();
    if (z.size() > fixed()) k->SetInternalState(std::vector<double>(z.begin() + fixed(), z.end()));
    const double u = k->Step(t, MeasureFor(*k, Plant(z), p_.supply_pressure), ref, dt_);
    if (internal) *internal = k->InternalState();
    return u;
  }
  // The plant over one period: the valve sees the delay line's commands and then the new
  // (saturated) command `u`, per DelayLine.
  Y PlantStep(const Y& y0, const double* line, double t, double u) const {
    const double ps = p_.supply_pressure;
    auto seg = [&](const Y& y, double t0, double t1, double uv, int n) {
      auto f = [&](double, const Y& s) { return PlantModel<Y>::Rate(p_, s, uv, ps); };
      return Rk4Integrate(f, t0, t1, y, std::max(1, n));
    };
    // Command issued m samples ago (m = 0: this sample's).
    auto cmd = [&](int m) { return m == 0 ? u : line[nd_ - m]; };
    if (line_.frac == 0.0) return seg(y0, t, t + dt_, cmd(line_.whole), substeps_);
    const double ts = t + line_.frac * dt_;
    const int n1 = static_cast<int>(std::lround(substeps_ * line_.frac));
    const Y y1 = seg(y0, t, ts, cmd(line_.whole + 1), n1);
    return seg(y1, ts, t + dt_, cmd(line_.whole), substeps_ - n1);
  }
  // The delay line after this sample's command `u` entered it.
  void Shift(double* line, double u) const {
    if (nd_ == 0) return;
    for (std::size_t i = 0; i + 1 < nd_; ++i) line[i] = line[i + 1];
    line[nd_ - 1] = u;
  }

  // One sample from z with a clone of `c`.
  std::vector<double> Apply(const Controller& c, const std::vector<double>& z, double t,
                            const SignalSample& ref) const {
    std::vector<double> internal;
    const double u = SaturateCommand(p_, ControllerStep(c, z, t, ref, &internal));
    const Y y = PlantStep(Plant(z), z.data() + kStateSize, t, u);
    std::vector<double> out(y.begin(), y.end());
    out.insert(out.end(), z.begin() + kStateSize, z.begin() + fixed());
    Shift(out.data() + kStateSize, u);
    out.insert(out.end(), internal.begin(), internal.end());
    return out;
  }

  // The loop broken at the law's command, ahead of the delay line, in the scaled coordinates
  // of `scale` (as filled by Jacobian): w+ = Aw w + Bw u, u_law = Kw w. Plant and law are
  // differenced separately; the law's own filters and observer see the command it computed.
  bool Loop(const Controller& c, const std::vector<double>& z, double t, const SignalSample& ref,
            double h, const std::vector<double>& scale, std::vector<double>& Aw,
            std::vector<double>& Bw, std::vector<double>& Kw) const {
    const std::size_t n = z.size(), nf = fixed();
    Aw.assign(n * n, 0.0);
    Bw.assign(n, 0.0);
    Kw.assign(n, 0.0);
    const double u0 = SaturateCommand(p_, ControllerStep(c, z, t, ref, nullptr));
    auto plant_next = [&](const std::vector<double>& zz, double u) {
      return PlantStep(Plant(zz), zz.data() + kStateSize, t, u);
    };
    for (std::size_t j = 0; j < n; ++j) {
      std::vector<double> zp = z, zm = z, ip, im;
      zp[j] += h * scale[j];
      zm[j] -= h * scale[j];
      if (j < kStateSize || j >= nf) {
        const double up = ControllerStep(c, zp, t, ref, &ip),
                     um = ControllerStep(c, zm, t, ref, &im);
        Kw[j] = (up - um) / (2.0 * h) / kCommandScale;
        for (std::size_t i = nf; i < n; ++i)
          Aw[i * n + j] = (ip[i - nf] - im[i - nf]) / (2.0 * h) / scale[i];
      }
      if (j < nf) {
        const Y fp = plant_next(zp, u0), fm = plant_next(zm, u0);
        for (std::size_t i = 0; i < kStateSize; ++i)
          Aw[i * n + j] = (fp[i] - fm[i]) / (2.0 * h) / scale[i];
      }
    }
    // The line shifts by one; its newest entry is the command (both on the command's scale).
    for (std::size_t i = kStateSize; i + 1 < nf; ++i) Aw[i * n + i + 1] = 1.0;
    if (nf > kStateSize) Bw[nf - 1] = 1.0;
    const Y fp = plant_next(z, u0 + h * kCommandScale), fm = plant_next(z, u0 - h * kCommandScale);
    for (std::size_t i = 0; i < kStateSize; ++i) Bw[i] = (fp[i] - fm[i]) / (2.0 * h) / scale[i];
    for (double v : Aw)
      if (!std::isfinite(v)) return false;
    for (std::size_t i = 0; i < n; ++i)
      if (!std::isfinite(Bw[i]) || !std::isfinite(Kw[i])) return false;
    return true;
  }

  // Scaled Jacobian S^-1 J S (row-major n x n) by central differences. `scale` is filled on
  // first use: plant and delay-line scales fixed, internal-state scales from their response
  // to those.
  bool Jacobian(const Controller& c, const std::vector<double>& z, double t,
                const SignalSample& ref, double h, std::vector<double>& scale,
                std::vector<double>& J) const {
    const std::size_t n = z.size(), nf = fixed();
    J.assign(n * n, 0.0);
    const bool fill = scale.size() != n;
    if (fill) {
      scale.assign(n, 0.0);
      for (std::size_t i = 0; i < kStateSize; ++i) scale[i] = PlantModel<Y>::kScale[i];
      for (std::size_t i = kStateSize; i < nf; ++i) scale[i] = kCommandScale;
    }
    std::vector<double> raw(n * n, 0.0);  // raw[i*n+j]: dF_i per scaled unit of z_j
    auto column = [&](std::size_t j) {
      std::vector<double> zp = z, zm = z;
      zp[j] += h * scale[j];
      zm[j] -= h * scale[j];
      const auto fp = Apply(c, zp, t, ref), fm = Apply(c, zm, t, ref);
      for (std::size_t i = 0; i < n; ++i) raw[i * n + j] = (fp[i] - fm[i]) / (2.0 * h);
    };
    for (std::size_t j = 0; j < std::min(n, nf); ++j) column(j);
    if (fill) {
      for (std::size_t i = nf; i < n; ++i) {
        double s = 0.0;
        for (std::size_t j = 0; j < nf; ++j) s = std::max(s, std::abs(raw[i * n + j]));
        scale[i] = s > 0.0 ? s : std::max(1e-3 * std::abs(z[i]), 1e-12);
      }
    }
    for (std::size_t j = nf; j < n; ++j) column(j);
    for (std::size_t i = 0; i < n; ++i)
      for (std::size_t j = 0; j < n; ++j) {
        J[i * n + j] = raw[i * n + j] / scale[i];
        if (!std::isfinite(J[i * n + j])) return false;
      }
    return true;
  }

  double dt() const { return dt_; }

 private:
  static Y Plant(const std::vector<double>& z) {
    Y y;
    std::copy(z.begin(), z.begin() + kStateSize, y.begin());
    return y;
  }
  PlantParams<double> p_;
  double dt_;
  int substeps_;
  DelayLine line_;
  std::size_t nd_;
};

template <class Y>
std::vector<double> Concat(const Y& y, const std::vector<double>& line,
                           const std::vector<double>& internal) {
  std::vector<double> z(y.begin(), y.end());
  z.insert(z.end(), line.begin(), line.end());
  z.insert(z.end(), internal.begin(), internal.end());
  return z;
}

bool UsesDamping(const StabilityOptions& o) { return o.criterion != Criterion::kMargins; }
bool UsesMargins(const StabilityOptions& o) { return o.criterion != Criterion::kDamping; }

double RadiusLimit(const StabilityOptions& o, double dt) { return std::exp(-o.min_decay_rate * dt); }

double DelayFloor(const StabilityOptions& o, double dt) {
  return o.min_delay_margin > 0.0 ? o.min_delay_margin : dt;
}

// Folds one linearisation's loop margins into the point's worst.
void AddLoop(PointReport& r, const LoopMargins& m) {
  r.has_loop = true;
  r.gain_margin = std::min(r.gain_margin, m.gain_margin);
  r.phase_margin_deg = std::min(r.phase_margin_deg, m.phase_margin_deg);
  if (m.delay_margin_s < r.delay_margin_s) {
    r.delay_margin_s = m.delay_margin_s;
    r.crossover_rad_s = m.crossover_rad_s;
  }
  r.modulus_margin = std::min(r.modulus_margin, m.modulus_margin);
}

void Judge(PointReport& r, const StabilityOptions& o, bool damping_checked, double dt) {
  r.criterion = o.criterion;
  r.radius_margin = RadiusLimit(o, dt) - r.spectral_radius;
  r.decay_rate = r.spectral_radius > 0.0 ? -std::log(r.spectral_radius) / dt : INFINITY;
  r.damping_margin = damping_checked ? r.min_damping - o.min_damping : 0.0;
  r.gain_margin_margin = 0.0;
  r.delay_margin_margin = 0.0;
  // Margins measure the distance to instability of a stable loop; an unstable one has none.
  const bool unstable = !(r.spectral_radius < 1.0);
  if (unstable && r.has_loop) {
    r.gain_margin = r.phase_margin_deg = r.delay_margin_s = r.modulus_margin =
        std::numeric_limits<double>::quiet_NaN();
    r.crossover_rad_s = 0.0;
  }
  bool loop_ok = true;
  if (UsesMargins(o)) {
    if (!r.has_loop && r.error.empty()) r.error = "loop margins not computed";
    if (unstable) {
      // Worse than any stable loop (whose margin terms are >= -1), and graded by how fast it
      // grows, so that a search can still climb out of the unstable region.
      const double grow = std::isfinite(r.spectral_radius) ? r.spectral_radius - 1.0 : 1.0;
      r.gain_margin_margin = r.delay_margin_margin = -(1.0 + 10.0 * grow);
    } else {
      // Relative, so that both sit on the radius' scale; capped where there is no crossing.
      r.gain_margin_margin = std::min(1.0, r.gain_margin / o.min_gain_margin - 1.0);
      r.delay_margin_margin = std::min(1.0, r.delay_margin_s / DelayFloor(o, dt) - 1.0);
    }
    loop_ok = r.gain_margin_margin >= 0.0 && r.delay_margin_margin >= 0.0;
  }
  const bool damping_ok = !UsesDamping(o) || r.damping_margin >= 0.0;
  r.pass = r.error.empty() && !unstable && r.radius_margin >= 0.0 && damping_ok && loop_ok;
}

}  // namespace


ModeSummary SummarizeModes(const std::vector<double>& jacobian, int n, double dt) {
  Eigen::MatrixXd J(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) J(i, j) = jacobian[i * n + j];
  Eigen::EigenSolver<Eigen::MatrixXd> es(J, false);
  ModeSummary m{0.0, 1.0};
  if (es.info() != Eigen::Success) return {INFINITY, -1.0};
  for (int i = 0; i < n; ++i) {
    const std::complex<double> z = es.eigenvalues()[i];
    const double r = std::abs(z);
    m.radius = std::max(m.radius, r);
    if (r < 1e-12) continue;  // deadbeat: s -> -inf, zeta = 1
    // z = exp(s T): s T = log|z| + i arg z, zeta = -Re(s) / |s|.
    const double a = std::log(r), w = std::arg(z);
    const double mag = std::hypot(a, w);
    m.min_damping = std::min(m.min_damping, mag > 0.0 ? -a / mag : 1.0);
  }
  (void)dt;  // zeta is scale-free in s T; dt kept for callers converting to rad/s
  return m;
}

namespace {

// L(e^{j theta}) = -K (zI - A)^-1 B of ComputeLoopMargins. Modal form: L(z) = -sum_i r_i /
// (z - lambda_i), O(n) per frequency. A defective or badly conditioned basis falls back to an LU
// solve at each frequency.
class DiscreteLoop {
 public:
  using C = std::complex<double>;

  DiscreteLoop(const std::vector<double>& A, const std::vector<double>& B,
               const std::vector<double>& K, int n)
      : n_(n), Am_(n, n), Bm_(n), Km_(n) {
    for (int i = 0; i < n; ++i) {
      for (int j = 0; j < n; ++j) Am_(i, j) = A[i * n + j];
      Bm_[i] = B[i];
      Km_[i] = K[i];
    }
    Eigen::EigenSolver<Eigen::MatrixXd> es(Am_, true);
    if (es.info() != Eigen::Success) return;
    const Eigen::MatrixXcd V = es.eigenvectors();
    Eigen::PartialPivLU<Eigen::MatrixXcd> lu(V);
    const Eigen::MatrixXcd Vi = lu.inverse();
    const double cond = V.cwiseAbs().colwise().sum().maxCoeff() *
                        Vi.cwiseAbs().colwise().sum().maxCoeff();
    if (std::isfinite(cond) && cond < 1e8) {
      lam_ = es.eigenvalues();
      const Eigen::VectorXcd kv = (Km_.transpose().cast<C>() * V).transpose();
      const Eigen::VectorXcd vb = Vi * Bm_.cast<C>();
      res_ = kv.cwiseProduct(vb);
      modal_ = true;
    }
  }

  C operator()(double theta) const {
    const C z = std::polar(1.0, theta);
    if (modal_) {
      C g = 0.0;
      for (int i = 0; i < n_; ++i) g += res_[i] / (z - lam_[i]);
      return -g;
    }
    Eigen::MatrixXcd M = -Am_.cast<C>();
    M.diagonal().array() += z;
    return C(-(Km_.transpose().cast<C>() * M.partialPivLu().solve(Bm_.cast<C>()))(0));
  }

 private:
  int n_;
  Eigen::MatrixXd Am_;
  Eigen::VectorXd Bm_, Km_;
  Eigen::VectorXcd lam_, res_;
  bool modal_ = false;
};

// Between two sweep points (theta0, l0) and (theta, l): a phase crossing (L real negative: the
// gain change that puts L on -1, either way) into ln_gm, and a gain crossing |L| = 1 (phase
// margin and the delay that rotates L onto -1) into m. At theta = pi (`last`) L is real (a real
// system), so the Nyquist point is a crossing too.
void Crossings(double th0, std::complex<double> l0, double th, std::complex<double> l, bool last,
               double dt, double& ln_gm, LoopMargins& m) {
  using C = std::complex<double>;
  if (last) {
    if (l.real() < 0.0) ln_gm = std::min(ln_gm, std::abs(std::log(-l.real())));
  } else if ((l0.imag() <= 0.0) != (l.imag() <= 0.0)) {
    const double s = l0.imag() / (l0.imag() - l.imag());
    const C lx = l0 + s * (l - l0);
    if (lx.real() < 0.0) ln_gm = std::min(ln_gm, std::abs(std::log(-lx.real())));
  }
  const double a0 = std::log(std::abs(l0)), a1 = std::log(std::abs(l));
  if ((a0 <= 0.0) != (a1 <= 0.0) && std::isfinite(a0) && std::isfinite(a1)) {
    const double s = a0 / (a0 - a1);
    const double thc = th0 + s * (th - th0);
    const double phi = std::arg(l0 + s * (l - l0));  // (-pi, pi]
    const double w = thc / dt;
    m.phase_margin_deg = std::min(m.phase_margin_deg, 180.0 + phi * 180.0 / std::numbers::pi);
    const double tau = (phi + std::numbers::pi) / w;
    if (tau < m.delay_margin_s) {
      m.delay_margin_s = tau;
      m.crossover_rad_s = w;
    }
  }
}

}  // namespace

LoopMargins ComputeLoopMargins(const std::vector<double>& A, const std::vector<double>& B,
                               const std::vector<double>& K, int n, double dt) {
  using C = std::complex<double>;
  const DiscreteLoop loop(A, B, K, n);
  constexpr int kPoints = 800;  // log-spaced over 1e-4 pi .. pi: 1.2 % per step
  LoopMargins m;
  double th0 = 0.0;
  C l0 = 0.0;
  double ln_gm = INFINITY;
  for (int i = 0; i < kPoints; ++i) {
    const double th = std::numbers::pi * std::pow(10.0, -4.0 + 4.0 * i / (kPoints - 1));
    const C l = loop(th);
    if (!std::isfinite(l.real()) || !std::isfinite(l.imag())) continue;
    m.modulus_margin = std::min(m.modulus_margin, std::abs(1.0 + l));
    if (i > 0) Crossings(th0, l0, th, l, i == kPoints - 1, dt, ln_gm, m);
    th0 = th;
    l0 = l;
  }
  m.gain_margin = std::exp(ln_gm);
  return m;
}

namespace {

// The map's starting state at rest at xr: the plant at rest, the delay line full of the held
// command and the controller's internal state, after its filters have settled on the
// equilibrium's measurement (200 samples).
template <class Y>
std::vector<double> RestStart(const PlantParams<double>& plant, const SampledMap<Y>& f,
                              Controller& c, const SignalSample& ref, double xr, double dt) {
  const Y y0 = PlantModel<Y>::Rest(plant, xr, plant.supply_pressure);
  const Measurement m0 = MeasureFor(c, y0, plant.supply_pressure);
  double u0 = 0.0;
  for (int i = 0; i < 200; ++i) u0 = c.Step(0.0, m0, ref, dt);
  if (!std::isfinite(u0)) u0 = y0[PlantModel<Y>::kSpool];
  return Concat(y0, std::vector<double>(f.delay_states(), SaturateCommand(plant, u0)),
                c.InternalState());
}

// Newton's method on z = F(z) from `z` (in scaled coordinates); `scale` and `J` are the last
// Jacobian's. False if it did not converge (or a step went non-finite).
template <class Y>
bool NewtonToRest(const SampledMap<Y>& f, const Controller& c, const SignalSample& ref,
                  const StabilityOptions& o, std::vector<double>& z, std::vector<double>& scale,
                  std::vector<double>& J) {
  const std::size_t n = z.size();
  for (int it = 0; it < 15; ++it) {
    if (!f.Jacobian(c, z, 0.0, ref, o.fd_step, scale, J)) return false;
    const auto fz = f.Apply(c, z, 0.0, ref);
    Eigen::VectorXd res(n);
    for (std::size_t i = 0; i < n; ++i) res[i] = (fz[i] - z[i]) / scale[i];
    if (!res.allFinite()) return false;
    Eigen::MatrixXd A(n, n);
    for (std::size_t i = 0; i < n; ++i)
      for (std::size_t j = 0; j < n; ++j) A(i, j) = J[i * n + j] - (i == j ? 1.0 : 0.0);
    // Rounding in z is amplified by |J|: a strongly unstable map has a higher residual floor.
    if (res.cwiseAbs().maxCoeff() < 1e-9 * (1.0 + A.cwiseAbs().maxCoeff())) return true;
    const Eigen::VectorXd d = A.fullPivLu().solve(-res);
    if (!d.allFinite()) return false;
    for (std::size_t i = 0; i < n; ++i) z[i] += d[i] * scale[i];
    if (d.cwiseAbs().maxCoeff() < 1e-9) return true;  // stagnated at the rounding floor
  }
  return false;
}

// The reference's input matrix at the fixed point: w+ = J w + sum_k B_k r^(k), by central
// differences in each derivative of the reference (steps of a 1 um sine at 100 rad/s);
// n x kSignalOrder, row-major.
template <class Y>
std::vector<double> ReferenceInputs(const SampledMap<Y>& f, const Controller& c,
                                    const std::vector<double>& z, const SignalSample& ref,
                                    const std::vector<double>& scale) {
  const std::size_t n = z.size();
  constexpr std::size_t kr = kSignalOrder;
  std::vector<double> b(n * kr, 0.0);
  for (std::size_t k = 0; k < kr; ++k) {
    const double h = 1e-6 * std::pow(100.0, static_cast<double>(k));
    SignalSample rp = ref, rm = ref;
    rp[k] += h;
    rm[k] -= h;
    const auto fp = f.Apply(c, z, 0.0, rp), fm = f.Apply(c, z, 0.0, rm);
    for (std::size_t i = 0; i < n; ++i) b[i * kr + k] = (fp[i] - fm[i]) / (2.0 * h) / scale[i];
  }
  return b;
}

// At the converged fixed point z (Jacobian J): the modes, the loop margins when asked for, and
// for the analysis the matrices of the linearisation.
template <class Y>
void LinearizeAtFixedPoint(const SampledMap<Y>& f, const Controller& c, const SignalSample& ref,
                           const StabilityOptions& o, bool for_analysis,
                           const std::vector<double>& z, std::vector<double>& scale,
                           const std::vector<double>& J, RestLinearization& out) {
  PointReport& r = out.report;
  const std::size_t n = z.size();
  const ModeSummary s = SummarizeModes(J, static_cast<int>(n), out.dt);
  r.spectral_radius = s.radius;
  r.min_damping = s.min_damping;
  if (UsesMargins(o) || o.report_loop || for_analysis) {
    std::vector<double> Aw, Bw, Kw;
    if (f.Loop(c, z, 0.0, ref, o.fd_step, scale, Aw, Bw, Kw)) {
      AddLoop(r, ComputeLoopMargins(Aw, Bw, Kw, static_cast<int>(n), out.dt));
      if (for_analysis) {
        out.loop_a = std::move(Aw);
        out.loop_b = std::move(Bw);
        out.loop_k = std::move(Kw);
      }
    } else if (UsesMargins(o) || for_analysis) {
      r.error = "non-finite loop linearisation at the valve command";
    }
  }
  if (for_analysis && r.error.empty()) {
    out.n = static_cast<int>(n);
    out.z = z;
    out.scale = scale;
    out.a = J;
    out.b = ReferenceInputs(f, c, z, ref, scale);
    for (double v : out.b)
      if (!std::isfinite(v)) r.error = "non-finite linearisation in the reference";
  }
}

template <class Y>
RestLinearization LinearizeAtRestIn(const PlantParams<double>& plant, const Controller& controller,
                                    double extension, double sample_rate, const StabilityOptions& o,
                                    const std::string& name, bool for_analysis) {
  RestLinearization out;
  PointReport& r = out.report;
  r.name = name;
  const double dt = 1.0 / sample_rate;
  out.dt = dt;
  const SampledMap<Y> f(plant, dt, o.substeps);
  r.delay_states = f.delay_states();
  const double xr = plant.retracted_length + extension;
  SignalSample ref{};
  ref[0] = xr;
  // Frozen adaptation and observer gain; the filters settle on the equilibrium's measurement
  // before Newton starts.
  auto c = controller.Clone();
  c->FreezeForLinearization(true);
  c->Reset();
  std::vector<double> z = RestStart(plant, f, *c, ref, xr, dt);
  std::vector<double> scale, J;
  const bool converged = NewtonToRest(f, *c, ref, o, z, scale, J);
  Y ye;
  std::copy(z.begin(), z.begin() + ye.size(), ye.begin());
  if (!converged) {
    r.error = "no equilibrium found near rest (Newton on the sampled map did not converge)";
  } else if (PlantModel<Y>::Domain(plant, ye) != DomainStatus::kOk) {
    r.error = std::string("equilibrium outside the model's domain: ") +
              DomainStatusName(PlantModel<Y>::Domain(plant, ye));
  } else {
    LinearizeAtFixedPoint(f, *c, ref, o, for_analysis, z, scale, J, out);
  }
  Judge(r, o, true, dt);
  if (!r.error.empty()) out.n = 0;
  return out;
}

// The monodromy window's first sample: the last whole number of reference periods (<= 10) that
// spans a whole number of samples, inside the second half of the N-sample run; -1 for none (not
// a single sine, or no such window).
long MonodromyStart(const Signal& reference, double sample_rate, long N) {
  long mono_start = -1;
  if (auto hz = reference.SineFrequency(); hz && *hz > 0.0) {
    const double per = sample_rate / *hz;
    for (int m = 1; m <= 10; ++m) {
      const double len = m * per;
      if (std::abs(len - std::round(len)) < 1e-6 * len) {
        const long start = N - std::lround(len);
        if (start >= N / 2) mono_start = start;
        break;
      }
    }
  }
  return mono_start;
}

// The samples of the frozen Jacobians: `count` spread over the second half of the run.
std::vector<long> FrozenSamples(long N, int count) {
  std::vector<long> frozen;
  for (int i = 0; i < count; ++i)
    frozen.push_back(N / 2 + (N - 1 - N / 2) * i / std::max(1, count - 1));
  frozen.erase(std::unique(frozen.begin(), frozen.end()), frozen.end());
  return frozen;
}

// What CheckAlongReferenceIn gathers along the run: the worst frozen modes and the monodromy
// matrix's product so far.
struct AlongState {
  double worst_radius = 0.0, worst_damping = 1.0;
  Eigen::MatrixXd monodromy;
  std::vector<double> scale, J;
};

// At sample time t, on a frozen clone of the running controller: a frozen point's modes and
// loop margins, and the monodromy product's next factor. False (with r.error) on a non-finite
// linearisation.
template <class Y>
bool LinearizeAlong(const SampledMap<Y>& f, const Controller& running, const Y& y,
                    const std::vector<double>& line, double t, const SignalSample& ref,
                    const StabilityOptions& o, bool is_frozen, bool in_mono, double dt,
                    AlongState& st, PointReport& r) {
  auto frozen_c = running.Clone();
  frozen_c->FreezeForLinearization(true);
  const std::vector<double> z = Concat(y, line, frozen_c->InternalState());
  const int n = static_cast<int>(z.size());
  if (!f.Jacobian(*frozen_c, z, t, ref, o.fd_step, st.scale, st.J)) {
    r.error = "non-finite Jacobian at t = " + std::to_string(t) + " s";
    return false;
  }
  if (is_frozen) {
    const ModeSummary s = SummarizeModes(st.J, n, dt);
    st.worst_radius = std::max(st.worst_radius, s.radius);
    st.worst_damping = std::min(st.worst_damping, s.min_damping);
    if (UsesMargins(o) || o.report_loop) {
      std::vector<double> Aw, Bw, Kw;
      if (f.Loop(*frozen_c, z, t, ref, o.fd_step, st.scale, Aw, Bw, Kw)) {
        AddLoop(r, ComputeLoopMargins(Aw, Bw, Kw, n, dt));
      } else if (UsesMargins(o)) {
        r.error = "non-finite loop linearisation at t = " + std::to_string(t) + " s";
        return false;
      }
    }
  }
  if (in_mono) {
    Eigen::MatrixXd Jk(n, n);
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) Jk(i, j) = st.J[i * n + j];
    st.monodromy = st.monodromy.size() == 0 ? Jk : Eigen::MatrixXd(Jk * st.monodromy);
  }
  return true;
}

// The radius per sample: the worst frozen one, or the monodromy matrix's over `len` samples
// (its N-th root) if larger.
void MonodromyRadius(const AlongState& st, long len, PointReport& r) {
  const Eigen::MatrixXd& M = st.monodromy;
  Eigen::EigenSolver<Eigen::MatrixXd> es(M, false);
  double rho = 0.0;
  if (es.info() == Eigen::Success && M.allFinite()) {
    for (int i = 0; i < M.rows(); ++i) rho = std::max(rho, std::abs(es.eigenvalues()[i]));
    r.spectral_radius = std::max(st.worst_radius, std::pow(rho, 1.0 / static_cast<double>(len)));
  } else {
    r.error = "monodromy eigenvalues failed";
  }
}

template <class Y>
PointReport CheckAlongReferenceIn(const PlantParams<double>& plant, const Controller& controller,
                                  const Signal& reference, const Y& initial, double duration,
                                  double sample_rate, const StabilityOptions& o,
                                  const std::string& name) {
  PointReport r;
  r.name = name;
  const double dt = 1.0 / sample_rate;
  const long N = std::lround(duration * sample_rate);
  const SampledMap<Y> f(plant, dt, o.substeps);
  r.delay_states = f.delay_states();
  const long mono_start = MonodromyStart(reference, sample_rate, N);
  const std::vector<long> frozen = FrozenSamples(N, o.frozen_points);
  // The run adapts and propagates its covariance as on a rig; each linearisation freezes a
  // clone where it stands.
  auto c = controller.Clone();
  c->Reset();
  Y y = initial;
  std::vector<double> line(f.delay_states(), 0.0);  // SimulateRun commands 0 until the first
  const double ps = plant.supply_pressure;
  AlongState st;
  std::size_t next_frozen = 0;
  for (long k = 0; k < N; ++k) {
    const double t = k * dt;
    const SignalSample ref = reference.Eval(t);
    if (PlantModel<Y>::Domain(plant, y) != DomainStatus::kOk) {
      r.error = std::string("closed loop left the model's domain at t = ") + std::to_string(t) +
                " s: " + DomainStatusName(PlantModel<Y>::Domain(plant, y));
      break;
    }
    const bool is_frozen = next_frozen < frozen.size() && frozen[next_frozen] == k;
    const bool in_mono = mono_start >= 0 && k >= mono_start;
    // The internal state is only meaningful once the filters have seen a sample.
    if ((is_frozen || in_mono) && k > 0 &&
        !LinearizeAlong(f, *c, y, line, t, ref, o, is_frozen, in_mono, dt, st, r))
      break;
    if (is_frozen) ++next_frozen;
    const double u_raw = c->Step(t, MeasureFor(*c, y, ps), ref, dt);
    if (!std::isfinite(u_raw)) {
      r.error = "controller returned a non-finite command at t = " + std::to_string(t) + " s";
      break;
    }
    const double u = SaturateCommand(plant, u_raw);
    y = f.PlantStep(y, line.data(), t, u);
    f.Shift(line.data(), u);
  }
  r.spectral_radius = st.worst_radius;
  r.min_damping = st.worst_damping;
  if (r.error.empty() && st.monodromy.size() > 0) MonodromyRadius(st, N - mono_start, r);
  Judge(r, o, true, dt);
  return r;
}

}  // namespace

RestLinearization LinearizeAtRest(const PlantParams<double>& plant, const Controller& controller,
                                  double extension, double sample_rate, const StabilityOptions& o,
                                  const std::string& name, bool for_analysis) {
  if (plant.configuration == Configuration::kFourWay)
    return LinearizeAtRestIn<FourWayState<double>>(plant, controller, extension, sample_rate, o,
                                                   name, for_analysis);
  return LinearizeAtRestIn<State<double>>(plant, controller, extension, sample_rate, o, name,
                                          for_analysis);
}

PointReport CheckEquilibrium(const PlantParams<double>& plant, const Controller& controller,
                             double extension, double sample_rate, const StabilityOptions& o,
                             const std::string& name) {
  return LinearizeAtRest(plant, controller, extension, sample_rate, o, name, false).report;
}

PointReport CheckAlongReference(const PlantParams<double>& plant, const Controller& controller,
                                const Signal& reference, const State<double>& initial,
                                double duration, double sample_rate, const StabilityOptions& o,
                                const std::string& name) {
  HYDTUNE_CHECK(plant.configuration == Configuration::kThreeWay,
                "CheckAlongReference: a three-way state for a four-way plant");
  return CheckAlongReferenceIn(plant, controller, reference, initial, duration, sample_rate, o,
                               name);
}

PointReport CheckAlongReference(const PlantParams<double>& plant, const Controller& controller,
                                const Signal& reference, const FourWayState<double>& initial,
                                double duration, double sample_rate, const StabilityOptions& o,
                                const std::string& name) {
  HYDTUNE_CHECK(plant.configuration == Configuration::kFourWay,
                "CheckAlongReference: a four-way state for a three-way plant");
  return CheckAlongReferenceIn(plant, controller, reference, initial, duration, sample_rate, o,
                               name);
}

}  // namespace hydtune::tune
