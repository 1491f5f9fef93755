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
  static constexpr std::size_t kVelocity = kV;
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
  static constexpr std::size_t kVelocity = kFwV;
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
  // The plant's RK4 steps over a sample, as PlantStep takes them: fractions [s0, s1] of the
  // sample and the command the valve sees (issued `cmd` samples ago).
  struct Piece {
    double s0, s1;
    int cmd;
  };
  std::vector<Piece> Pieces() const {
    std::vector<Piece> out;
    auto add = [&](double a, double b, int cmd, int n) {
      n = std::max(1, n);
      for (int i = 0; i < n; ++i) out.push_back({a + (b - a) * i / n, a + (b - a) * (i + 1) / n, cmd});
    };
    if (line_.frac == 0.0) {
      add(0.0, 1.0, line_.whole, substeps_);
    } else {
      const int n1 = static_cast<int>(std::lround(substeps_ * line_.frac));
      add(0.0, line_.frac, line_.whole + 1, n1);
      add(line_.frac, 1.0, line_.whole, substeps_ - n1);
    }
    return out;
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

  // The sample's loop broken at the law's command (tune/stability.h, LoopSample), in the
  // scaled coordinates of `scale` (filled on first use as Jacobian fills it): the law and each
  // of the plant's RK4 steps differenced separately.
  bool Linearize(const Controller& c, const std::vector<double>& z, double t,
                 const SignalSample& ref, double h, std::vector<double>& scale,
                 LoopSample& out) const {
    if (scale.size() != z.size()) FillScale(c, z, t, ref, h, scale);
    if (!LinearizeLaw(c, z, t, ref, h, scale, out)) return false;
    const double u0 = SaturateCommand(p_, ControllerStep(c, z, t, ref, nullptr));
    return LinearizePlant(z, u0, h, scale, out);
  }

  double dt() const { return dt_; }
  int substeps() const { return substeps_; }

 private:
  // Plant and delay-line scales fixed; the law's states' from their response to the plant's.
  void FillScale(const Controller& c, const std::vector<double>& z, double t,
                 const SignalSample& ref, double h, std::vector<double>& scale) const {
    const std::size_t n = z.size(), nf = fixed();
    scale.assign(n, 0.0);
    for (std::size_t i = 0; i < kStateSize; ++i) scale[i] = PlantModel<Y>::kScale[i];
    for (std::size_t i = kStateSize; i < nf; ++i) scale[i] = kCommandScale;
    std::vector<double> s(n - nf, 0.0), ip, im;
    for (std::size_t j = 0; j < kStateSize; ++j) {
      std::vector<double> zp = z, zm = z;
      zp[j] += h * scale[j];
      zm[j] -= h * scale[j];
      ControllerStep(c, zp, t, ref, &ip);
      ControllerStep(c, zm, t, ref, &im);
      for (std::size_t i = 0; i < n - nf; ++i)
        s[i] = std::max(s[i], std::abs(ip[i] - im[i]) / (2.0 * h));
    }
    for (std::size_t i = nf; i < n; ++i)
      scale[i] = s[i - nf] > 0.0 ? s[i - nf] : std::max(1e-3 * std::abs(z[i]), 1e-12);
  }
  // out.k and out.c: the law's command and state update per scaled plant and law state.
  bool LinearizeLaw(const Controller& c, const std::vector<double>& z, double t,
                    const SignalSample& ref, double h, const std::vector<double>& scale,
                    LoopSample& out) const {
    const std::size_t n = z.size(), nf = fixed(), nc = n - nf, nw = kStateSize + nc;
    out.k.assign(nw, 0.0);
    out.c.assign(nc * nw, 0.0);
    std::vector<double> ip, im;
    for (std::size_t jw = 0; jw < nw; ++jw) {
      const std::size_t j = jw < kStateSize ? jw : jw - kStateSize + nf;
      std::vector<double> zp = z, zm = z;
      zp[j] += h * scale[j];
      zm[j] -= h * scale[j];
      const double up = ControllerStep(c, zp, t, ref, &ip), um = ControllerStep(c, zm, t, ref, &im);
      out.k[jw] = (up - um) / (2.0 * h) / kCommandScale;
      for (std::size_t i = 0; i < nc; ++i)
        out.c[i * nw + jw] = (ip[i] - im[i]) / (2.0 * h) / scale[nf + i];
    }
    for (double v : out.k)
      if (!std::isfinite(v)) return false;
    for (double v : out.c)
      if (!std::isfinite(v)) return false;
    return true;
  }
  // out.a, out.g, out.piece_end: the plant over the sample's RK4 steps, from the nominal
  // commands (the delay line's and this sample's `u0`).
  bool LinearizePlant(const std::vector<double>& z, double u0, double h,
                      const std::vector<double>& scale, LoopSample& out) const {
    constexpr std::size_t np = kStateSize;
    const double ps = p_.supply_pressure;
    const std::vector<Piece> pieces = Pieces();
    const std::size_t P = pieces.size();
    Eigen::MatrixXd acc = Eigen::MatrixXd::Identity(np, np), g(np, P), aj(np, np);
    Eigen::VectorXd bj(np);
    Y y = Plant(z);
    out.piece_end.clear();
    for (std::size_t j = 0; j < P; ++j) {
      const Piece& pc = pieces[j];
      const double uv = pc.cmd == 0 ? u0 : z[kStateSize + nd_ - pc.cmd], len = (pc.s1 - pc.s0) * dt_;
      auto step = [&](const Y& y0, double u) {
        auto f = [&](double, const Y& s) { return PlantModel<Y>::Rate(p_, s, u, ps); };
        return Rk4Integrate(f, 0.0, len, y0, 1);
      };
      for (std::size_t l = 0; l < np; ++l) {
        Y yp = y, ym = y;
        yp[l] += h * scale[l];
        ym[l] -= h * scale[l];
        const Y fp = step(yp, uv), fm = step(ym, uv);
        for (std::size_t i = 0; i < np; ++i) aj(i, l) = (fp[i] - fm[i]) / (2.0 * h) / scale[i];
      }
      const Y fp = step(y, uv + h * kCommandScale), fm = step(y, uv - h * kCommandScale);
      for (std::size_t i = 0; i < np; ++i) bj[i] = (fp[i] - fm[i]) / (2.0 * h) / scale[i];
      if (j > 0) g.leftCols(j) = aj * g.leftCols(j);
      g.col(j) = bj;
      acc = aj * acc;
      y = step(y, uv);
      out.piece_end.push_back(j + 1 == P ? 1.0 : pc.s1);
    }
    out.a.resize(np * np);
    out.g.resize(np * P);
    for (std::size_t i = 0; i < np; ++i) {
      for (std::size_t l = 0; l < np; ++l) out.a[i * np + l] = acc(i, l);
      for (std::size_t j = 0; j < P; ++j) out.g[i * P + j] = g(i, j);
    }
    return acc.allFinite() && g.allFinite();
  }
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

constexpr int kSweepPoints = 800;

// L(e^{j theta}) = -K (zI - A)^-1 B of ComputeLoopMargins. Modal form: L(z) = -sum_i r_i /
// (z - lambda_i), O(n) per frequency. A defective or badly conditioned basis falls back to an LU
// solve at each frequency.
class DiscreteLoop {
 public:
  using C = std::complex<double>;

  DiscreteLoop(const std::vector<double>& A, const std::vector<double>& B,
               const std::vector<double>& K, int n) {
    const std::vector<int> keep = Reachable(A, B, n);
    n_ = static_cast<int>(keep.size());
    Am_.resize(n_, n_);
    Bm_.resize(n_);
    Km_.resize(n_);
    for (int i = 0; i < n_; ++i) {
      for (int j = 0; j < n_; ++j) Am_(i, j) = A[keep[i] * n + keep[j]];
      Bm_[i] = B[keep[i]];
      Km_[i] = K[keep[i]];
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

  C operator()(C z) const {
    if (modal_) {  // r / d = r conj(d) / |d|^2: no overflow guard needed on the unit circle
      double gr = 0.0, gi = 0.0;
      for (int i = 0; i < n_; ++i) {
        const double dr = z.real() - lam_[i].real(), di = z.imag() - lam_[i].imag();
        const double rr = res_[i].real(), ri = res_[i].imag(), q = 1.0 / (dr * dr + di * di);
        gr += (rr * dr + ri * di) * q;
        gi += (ri * dr - rr * di) * q;
      }
      return C(-gr, -gi);
    }
    Eigen::MatrixXcd M = -Am_.cast<C>();
    M.diagonal().array() += z;
    return C(-(Km_.transpose().cast<C>() * M.partialPivLu().solve(Bm_.cast<C>()))(0));
  }

 private:
  // The states the loop's input reaches through A's pattern (B's nonzero entries, then every
  // state an edge A(k, i) != 0 leads to from a reached i), in order. The others, e.g. a supply-
  // rate filter driven only by the measured supply, leave (zI - A)^-1 B zero in their rows, so
  // L(z) is the same without them, and they cannot make the modal basis defective.
  static std::vector<int> Reachable(const std::vector<double>& A, const std::vector<double>& B,
                                    int n) {
    std::vector<char> seen(n, 0);
    std::vector<int> stack;
    auto reach = [&](int i) {
      seen[i] = 1;
      stack.push_back(i);
    };
    for (int i = 0; i < n; ++i)
      if (B[i] != 0.0) reach(i);
    while (!stack.empty()) {
      const int i = stack.back();
      stack.pop_back();
      for (int k = 0; k < n; ++k)
        if (!seen[k] && A[k * n + i] != 0.0) reach(k);
    }
    std::vector<int> keep;
    for (int i = 0; i < n; ++i)
      if (seen[i]) keep.push_back(i);
    return keep;
  }

  int n_ = 0;
  Eigen::MatrixXd Am_;
  Eigen::VectorXd Bm_, Km_;
  Eigen::VectorXcd lam_, res_;
  bool modal_ = false;
};

// Between two sweep points (theta0, l0) and (theta, l): a phase crossing (L real negative: the
// gain change that puts L on -1, either way) into ln_gm, and a gain crossing |L| = 1 (phase
// margin and the delay that rotates L onto -1) into m. At theta = pi (`last`) L is real (a real
// system), so the Nyquist point is a crossing too.
void Crossings(double th0, std::complex<double> l0, double a0, double th, std::complex<double> l,
               double a1, bool last, double dt, double& ln_gm, LoopMargins& m) {
  using C = std::complex<double>;
  if (last) {
    if (l.real() < 0.0) ln_gm = std::min(ln_gm, std::abs(std::log(-l.real())));
  } else if ((l0.imag() <= 0.0) != (l.imag() <= 0.0)) {
    const double s = l0.imag() / (l0.imag() - l.imag());
    const C lx = l0 + s * (l - l0);
    if (lx.real() < 0.0) ln_gm = std::min(ln_gm, std::abs(std::log(-lx.real())));
  }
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
  // log-spaced over 1e-4 pi .. pi: 1.2 % per step; the points on the unit circle computed once.
  struct Grid {
    double th[kSweepPoints];
    C z[kSweepPoints];
    Grid() {
      for (int i = 0; i < kSweepPoints; ++i) {
        th[i] = std::numbers::pi * std::pow(10.0, -4.0 + 4.0 * i / (kSweepPoints - 1));
        z[i] = std::polar(1.0, th[i]);
      }
    }
  };
  static const Grid grid;
  LoopMargins m;
  double th0 = 0.0, a0 = 0.0;
  C l0 = 0.0;
  double ln_gm = INFINITY;
  for (int i = 0; i < kSweepPoints; ++i) {
    const double th = grid.th[i];
    const C l = loop(grid.z[i]);
    if (!std::isfinite(l.real()) || !std::isfinite(l.imag())) continue;
    const double mod = std::norm(1.0 + l), a = 0.5 * std::log(std::norm(l));
    if (mod < m.modulus_margin * m.modulus_margin) m.modulus_margin = std::sqrt(mod);
    if (i > 0) Crossings(th0, l0, a0, th, l, a, i == kSweepPoints - 1, dt, ln_gm, m);
    th0 = th;
    l0 = l;
    a0 = a;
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

// The map's RK4 steps per sample: at least `floor`, and enough that h |lambda| <= 1 on the
// stiffest mode of the plant's vector field (continuous-time Jacobian, scaled) at each probe
// state, taken at v = 0 where the friction's tanh is steepest ((F_c + F_s) / v_eps / m).
template <class Y>
int MapSubsteps(const PlantParams<double>& p, const std::vector<Y>& probes, double dt, int floor) {
  constexpr std::size_t np = std::tuple_size_v<Y>;
  double fastest = 0.0;
  for (Y y : probes) {
    y[PlantModel<Y>::kVelocity] = 0.0;
    const double u = y[PlantModel<Y>::kSpool], ps = p.supply_pressure;
    Eigen::MatrixXd J(np, np);
    for (std::size_t j = 0; j < np; ++j) {
      const double h = 1e-4 * PlantModel<Y>::kScale[j];
      Y yp = y, ym = y;
      yp[j] += h;
      ym[j] -= h;
      const Y fp = PlantModel<Y>::Rate(p, yp, u, ps), fm = PlantModel<Y>::Rate(p, ym, u, ps);
      for (std::size_t i = 0; i < np; ++i)
        J(i, j) = (fp[i] - fm[i]) / (2.0 * h) * PlantModel<Y>::kScale[j] / PlantModel<Y>::kScale[i];
    }
    if (!J.allFinite()) continue;
    Eigen::EigenSolver<Eigen::MatrixXd> es(J, false);
    if (es.info() != Eigen::Success) continue;
    for (int i = 0; i < static_cast<int>(np); ++i)
      fastest = std::max(fastest, std::abs(es.eigenvalues()[i]));
  }
  constexpr double kStiffness = 1.0;  // h |lambda| on the stiffest mode
  constexpr int kMaxSubsteps = 1000;
  const double need = std::ceil(dt * fastest / kStiffness - 1e-9);
  return std::clamp(static_cast<int>(std::min<double>(need, kMaxSubsteps)), std::max(1, floor),
                    std::max(kMaxSubsteps, floor));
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
  const double xr = plant.retracted_length + extension;
  const int substeps = MapSubsteps(
      plant, std::vector<Y>{PlantModel<Y>::Rest(plant, xr, plant.supply_pressure)}, dt, o.substeps);
  const SampledMap<Y> f(plant, dt, substeps);
  r.delay_states = f.delay_states();
  r.substeps = substeps;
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

// The window of a periodic reference: the fewest whole periods spanning a whole number of
// samples (at most kMaxFloquetWindow); 0 for none (not periodic, or no such window).
long PeriodWindow(const Signal& reference, double sample_rate) {
  const auto period = reference.Period();
  if (!period || !(*period > 0.0)) return 0;
  const double per = *period * sample_rate;
  for (int m = 1; m <= kMaxPeriodRatio && m * per <= kMaxFloquetWindow + 0.5; ++m) {
    const double len = m * per;
    if (std::abs(len - std::round(len)) < 1e-6 * len) return std::lround(len);
  }
  return 0;
}

// The noise-free closed loop from `initial` for N samples, as a rig runs it: the run adapts and
// propagates its covariance; `at(k, t, ref, running controller, plant state, delay line)` is
// called before each sample's step and returns false to stop. An error text, or empty.
template <class Y, class At>
std::string RunAlong(const PlantParams<double>& plant, const SampledMap<Y>& f,
                     const Controller& controller, const Signal& reference, const Y& initial,
                     long N, const At& at) {
  auto c = controller.Clone();
  c->Reset();
  Y y = initial;
  std::vector<double> line(f.delay_states(), 0.0);  // SimulateRun commands 0 until the first
  const double ps = plant.supply_pressure, dt = f.dt();
  for (long k = 0; k < N; ++k) {
    const double t = k * dt;
    const SignalSample ref = reference.Eval(t);
    if (PlantModel<Y>::Domain(plant, y) != DomainStatus::kOk)
      return std::string("closed loop left the model's domain at t = ") + std::to_string(t) +
             " s: " + DomainStatusName(PlantModel<Y>::Domain(plant, y));
    if (!at(k, t, ref, *c, y, line)) return {};
    const double u_raw = c->Step(t, MeasureFor(*c, y, ps), ref, dt);
    if (!std::isfinite(u_raw))
      return "controller returned a non-finite command at t = " + std::to_string(t) + " s";
    const double u = SaturateCommand(plant, u_raw);
    y = f.PlantStep(y, line.data(), t, u);
    f.Shift(line.data(), u);
  }
  return {};
}

// The frozen-time loop of one sample (LoopSample at the plant's own delay): its modes, and its
// margins when `margins`.
struct FrozenLoop {
  ModeSummary modes{0.0, 1.0};
  bool has_loop = false;
  LoopMargins loop;
};
FrozenLoop FrozenOf(const SampledLoop& one, bool margins) {
  std::vector<double> A, B, K;
  int n = 0;
  SampleLoopMatrices(one, 0, A, B, K, n);
  std::vector<double> J = A;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) J[i * n + j] += B[i] * K[j];
  FrozenLoop out;
  out.modes = SummarizeModes(J, n, one.dt);
  if (margins) {
    out.loop = ComputeLoopMargins(A, B, K, n, one.dt);
    out.has_loop = true;
  }
  return out;
}

template <class Y>
SampledLoop EmptyLoop(const SampledMap<Y>& f, const PlantParams<double>& plant) {
  SampledLoop loop;
  loop.np = static_cast<int>(std::tuple_size_v<Y>);
  loop.dt = f.dt();
  loop.delay_s = plant.valve.delay;
  return loop;
}

constexpr int kDampingInstants = 12;

// A periodic reference's Floquet point over the window [start, start + len) samples.
template <class Y>
void CheckFloquet(const PlantParams<double>& plant, const SampledMap<Y>& f,
                  const Controller& controller, const Signal& reference, const Y& initial,
                  long start, long len, const StabilityOptions& o, PointReport& r) {
  const double dt = f.dt();
  r.kind = MarginKind::kFloquet;
  r.window_start_s = start * dt;
  r.window_s = len * dt;
  r.period_s = reference.Period().value_or(0.0);
  SampledLoop loop = EmptyLoop(f, plant);
  std::vector<double> scale;
  r.error = RunAlong(plant, f, controller, reference, initial, start + len,
                     [&](long k, double t, const SignalSample& ref, const Controller& running,
                         const Y& y, const std::vector<double>& line) {
    if (k < start) return true;
    auto frozen = running.Clone();
    frozen->FreezeForLinearization(true);
    LoopSample s;
    if (!f.Linearize(*frozen, Concat(y, line, frozen->InternalState()), t, ref, o.fd_step, scale, s)) {
      r.error = "non-finite linearisation at t = " + std::to_string(t) + " s";
      return false;
    }
    loop.samples.push_back(std::move(s));
    return true;
  });
  if (!r.error.empty()) return;
  loop.nc = static_cast<int>(loop.samples.front().k.size()) - loop.np;
  if (UsesDamping(o)) {
    // The damping criterion judges frozen loops at kDampingInstants spread over the window (a
    // heuristic, as it was over the run's second half): a Floquet multiplier's N-th root has no
    // defined angle, and the frozen loops at every sample can be unstable (zeta < 0) where the
    // periodic loop is not.
    SampledLoop one = loop;
    const std::size_t N = loop.samples.size();
    for (int i = 0; i < kDampingInstants; ++i) {
      one.samples.assign(1, loop.samples[(N - 1) * i / (kDampingInstants - 1)]);
      r.min_damping = std::min(r.min_damping, FrozenOf(one, false).modes.min_damping);
    }
  }
  if (UsesMargins(o) || o.report_loop) {
    // Without a report (a search's evaluation) the margins only count up to twice their floors
    // (Judge caps the relative margins at 1): the scans end there, with the same violation.
    const bool capped = !o.report_loop && UsesMargins(o);
    const FloquetMargins m = ComputeFloquetMargins(
        loop, capped ? std::max(2.0, 2.0 * o.min_gain_margin) : kFloquetGainLimit,
        capped ? 2.0 * DelayFloor(o, dt) : kFloquetDelayLimit);
    r.spectral_radius = m.radius;
    r.has_loop = true;
    r.gain_margin = m.gain_margin;
    r.gain_low = m.gain_low;
    r.gain_high = m.gain_high;
    r.delay_margin_s = m.delay_margin_s;
    r.phase_margin_deg = r.modulus_margin = NAN;  // not defined for the periodic loop
  } else {
    r.spectral_radius = LoopRadius(loop, 1.0, 0.0);
  }
}

// A linearisation point that moved less than this (in units of each state's scale) since the
// last one computed repeats its loop: the loop's matrices move by about as much, relatively.
constexpr double kSamePoint = 1e-3;

// The largest scaled change of the linearisation point.
double Moved(const std::vector<double>& a, const std::vector<double>& b,
             const std::vector<double>& scale) {
  if (a.size() != b.size() || scale.size() != a.size()) return INFINITY;
  double m = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) m = std::max(m, std::abs(a[i] - b[i]) / scale[i]);
  return m;
}

// Any other reference: the worst frozen-time loop over the samples [start, N).
template <class Y>
void CheckFrozen(const PlantParams<double>& plant, const SampledMap<Y>& f,
                 const Controller& controller, const Signal& reference, const Y& initial,
                 long start, long N, const StabilityOptions& o, PointReport& r) {
  r.kind = MarginKind::kFrozenTime;
  r.spectral_radius = 0.0;
  SampledLoop one = EmptyLoop(f, plant);
  std::vector<double> scale, last;
  const bool constant = reference.IsConstant(), margins = UsesMargins(o) || o.report_loop;
  double worst = INFINITY;  // the least margin relative to its floor, or -radius
  r.error = RunAlong(plant, f, controller, reference, initial, N,
                     [&](long k, double t, const SignalSample& ref, const Controller& running,
                         const Y& y, const std::vector<double>& line) {
    if (k < std::max(1L, start)) return true;
    auto frozen = running.Clone();
    frozen->FreezeForLinearization(true);
    std::vector<double> z = Concat(y, line, frozen->InternalState());
    if (constant && Moved(z, last, scale) < kSamePoint) return true;  // the same loop
    one.samples.resize(1);
    if (!f.Linearize(*frozen, z, t, ref, o.fd_step, scale, one.samples[0])) {
      r.error = "non-finite linearisation at t = " + std::to_string(t) + " s";
      return false;
    }
    last = std::move(z);
    one.nc = static_cast<int>(one.samples[0].k.size()) - one.np;
    const FrozenLoop fl = FrozenOf(one, margins);
    ++r.frozen_samples;
    r.spectral_radius = std::max(r.spectral_radius, fl.modes.radius);
    r.min_damping = std::min(r.min_damping, fl.modes.min_damping);
    double here = -fl.modes.radius;
    if (fl.has_loop) {
      AddLoop(r, fl.loop);
      here = std::min(fl.loop.gain_margin / o.min_gain_margin,
                      fl.loop.delay_margin_s / DelayFloor(o, f.dt()));
    }
    if (here < worst) worst = here, r.worst_time_s = t;
    return true;
  });
}

// The probes of MapSubsteps along a reference: the start, and rest at the reference's lowest
// and highest position over the run.
template <class Y>
std::vector<Y> ReferenceProbes(const PlantParams<double>& plant, const Signal& reference,
                               const Y& initial, long N, double dt) {
  double lo = INFINITY, hi = -INFINITY;
  for (long k = 0; k < N; ++k) {
    const double x = reference.Value(k * dt);
    lo = std::min(lo, x);
    hi = std::max(hi, x);
  }
  std::vector<Y> probes{initial};
  for (double x : {lo, hi})
    if (std::isfinite(x)) probes.push_back(PlantModel<Y>::Rest(plant, x, plant.supply_pressure));
  return probes;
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
  const long window = PeriodWindow(reference, sample_rate);
  const long settle = std::lround(o.settle_time * sample_rate);
  // A fixed phase: a whole number of windows from t = 0, the first at or after the settling.
  const long start = window > 0 ? (settle + window - 1) / window * window : std::min(settle, N / 2);
  const long run = window > 0 ? start + window : N;
  const int substeps =
      MapSubsteps(plant, ReferenceProbes(plant, reference, initial, run, dt), dt, o.substeps);
  const SampledMap<Y> f(plant, dt, substeps);
  r.delay_states = f.delay_states();
  r.substeps = substeps;
  if (window > 0)
    CheckFloquet(plant, f, controller, reference, initial, start, window, o, r);
  else
    CheckFrozen(plant, f, controller, reference, initial, start, N, o, r);
  if (r.error.empty() && r.kind == MarginKind::kFrozenTime && r.frozen_samples == 0)
    r.error = "no sample to linearise along the reference (duration " + std::to_string(duration) +
              " s)";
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
