#include "tune/stability.h"

#include <algorithm>
#include <cmath>
#include <complex>
#include <memory>

#include <Eigen/Dense>

#include "hydtune/rk.h"

namespace hydtune::tune {
namespace {

// Plant state scales [m, m/s, Pa, m, m/s]: typical small-signal sizes near rest, so that the
// scaled Jacobian is well conditioned for the eigenvalue solver.
constexpr double kPlantScale[kStateSize] = {1e-4, 1e-3, 1e4, 1e-6, 1e-4};
constexpr double kFailViolation = 10.0;

class SampledMap {
 public:
  SampledMap(const PlantParams<double>& p, double dt, int substeps)
      : p_(p), dt_(dt), substeps_(substeps) {}

  // One sample from z = [plant state, controller internal state] with a clone of `c`.
  std::vector<double> Apply(const Controller& c, const std::vector<double>& z, double t,
                            const SignalSample& ref) const {
    auto k = c.Clone();
    const std::size_t nc = z.size() - kStateSize;
    if (nc > 0) k->SetInternalState(std::vector<double>(z.begin() + kStateSize, z.end()));
    const double ps = p_.supply_pressure;
    const Measurement m{z[kX], z[kV], z[kPc], ps, z[kXv], z[kXvDot]};
    const double u = SaturateCommand(p_, k->Step(t, m, ref, dt_));
    State<double> y{z[0], z[1], z[2], z[3], z[4]};
    auto f = [&](double, const State<double>& s) { return Derivatives(p_, s, u, ps); };
    y = Rk4Integrate(f, t, t + dt_, y, substeps_);
    std::vector<double> out(y.begin(), y.end());
    const auto internal = k->InternalState();
    out.insert(out.end(), internal.begin(), internal.end());
    return out;
  }

  // Scaled Jacobian S^-1 J S (row-major n x n) by central differences. `scale` is filled on
  // first use: plant scales fixed, internal-state scales from their response to the plant ones.
  bool Jacobian(const Controller& c, const std::vector<double>& z, double t,
                const SignalSample& ref, double h, std::vector<double>& scale,
                std::vector<double>& J) const {
    const std::size_t n = z.size();
    J.assign(n * n, 0.0);
    const bool fill = scale.size() != n;
    if (fill) {
      scale.assign(n, 0.0);
      for (std::size_t i = 0; i < kStateSize; ++i) scale[i] = kPlantScale[i];
    }
    std::vector<double> raw(n * n, 0.0);  // raw[i*n+j]: dF_i per scaled unit of z_j
    auto column = [&](std::size_t j) {
      std::vector<double> zp = z, zm = z;
      zp[j] += h * scale[j];
      zm[j] -= h * scale[j];
      const auto fp = Apply(c, zp, t, ref), fm = Apply(c, zm, t, ref);
      for (std::size_t i = 0; i < n; ++i) raw[i * n + j] = (fp[i] - fm[i]) / (2.0 * h);
    };
    for (std::size_t j = 0; j < std::min(n, kStateSize); ++j) column(j);
    if (fill) {
      for (std::size_t i = kStateSize; i < n; ++i) {
        double s = 0.0;
        for (std::size_t j = 0; j < kStateSize; ++j) s = std::max(s, std::abs(raw[i * n + j]));
        scale[i] = s > 0.0 ? s : std::max(1e-3 * std::abs(z[i]), 1e-12);
      }
    }
    for (std::size_t j = kStateSize; j < n; ++j) column(j);
    for (std::size_t i = 0; i < n; ++i)
      for (std::size_t j = 0; j < n; ++j) {
        J[i * n + j] = raw[i * n + j] / scale[i];
        if (!std::isfinite(J[i * n + j])) return false;
      }
    return true;
  }

  double dt() const { return dt_; }

 private:
  PlantParams<double> p_;
  double dt_;
  int substeps_;
};

std::vector<double> Concat(const State<double>& y, const std::vector<double>& internal) {
  std::vector<double> z(y.begin(), y.end());
  z.insert(z.end(), internal.begin(), internal.end());
  return z;
}

void Judge(PointReport& r, const StabilityOptions& o, bool damping_checked) {
  r.radius_margin = (1.0 - o.margin) - r.spectral_radius;
  r.damping_margin = damping_checked ? r.min_damping - o.min_damping : 0.0;
  r.pass = r.error.empty() && r.radius_margin >= 0.0 && r.damping_margin >= 0.0;
}

}  // namespace

double PointReport::violation() const {
  if (!error.empty()) return kFailViolation;
  const double v = std::max(-radius_margin, -damping_margin);
  if (!std::isfinite(v)) return kFailViolation;
  return std::clamp(v, -1.0, kFailViolation);
}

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

PointReport CheckEquilibrium(const PlantParams<double>& plant, const Controller& controller,
                             double extension, double sample_rate, const StabilityOptions& o,
                             const std::string& name) {
  PointReport r;
  r.name = name;
  const double dt = 1.0 / sample_rate;
  if (plant.valve.delay > 0.0) {
    r.error = "valve delay is not modelled by the sampled map";
    Judge(r, o, true);
    return r;
  }
  const SampledMap f(plant, dt, o.substeps);
  const double xr = plant.retracted_length + extension;
  SignalSample ref{};
  ref[0] = xr;
  const State<double> y0 = Equilibrium(plant, xr, plant.supply_pressure);
  // Settle the controller's filters on the measured equilibrium before Newton starts.
  auto c = controller.Clone();
  c->Reset();
  const Measurement m0{y0[kX], y0[kV], y0[kPc], plant.supply_pressure, y0[kXv], y0[kXvDot]};
  for (int i = 0; i < 200; ++i) c->Step(0.0, m0, ref, dt);
  std::vector<double> z = Concat(y0, c->InternalState());
  const std::size_t n = z.size();
  std::vector<double> scale, J;
  bool converged = false;
  for (int it = 0; it < 15 && !converged; ++it) {
    if (!f.Jacobian(*c, z, 0.0, ref, o.fd_step, scale, J)) break;
    const auto fz = f.Apply(*c, z, 0.0, ref);
    Eigen::VectorXd res(n);
    for (std::size_t i = 0; i < n; ++i) res[i] = (fz[i] - z[i]) / scale[i];
    if (!res.allFinite()) break;
    Eigen::MatrixXd A(n, n);
    for (std::size_t i = 0; i < n; ++i)
      for (std::size_t j = 0; j < n; ++j) A(i, j) = J[i * n + j] - (i == j ? 1.0 : 0.0);
    // Rounding in z is amplified by |J|: a strongly unstable map has a higher residual floor.
    if (res.cwiseAbs().maxCoeff() < 1e-9 * (1.0 + A.cwiseAbs().maxCoeff())) {
      converged = true;
      break;
    }
    const Eigen::VectorXd d = A.fullPivLu().solve(-res);
    if (!d.allFinite()) break;
    for (std::size_t i = 0; i < n; ++i) z[i] += d[i] * scale[i];
    if (d.cwiseAbs().maxCoeff() < 1e-9) converged = true;  // stagnated at the rounding floor
  }
  State<double> ye{z[0], z[1], z[2], z[3], z[4]};
  if (!converged) {
    r.error = "no equilibrium found near rest (Newton on the sampled map did not converge)";
  } else if (CheckDomain(plant, ye) != DomainStatus::kOk) {
    r.error = std::string("equilibrium outside the model's domain: ") +
              DomainStatusName(CheckDomain(plant, ye));
  } else {
    const ModeSummary s = SummarizeModes(J, static_cast<int>(n), dt);
    r.spectral_radius = s.radius;
    r.min_damping = s.min_damping;
  }
  Judge(r, o, true);
  return r;
}

PointReport CheckAlongReference(const PlantParams<double>& plant, const Controller& controller,
                                const Signal& reference, const State<double>& initial,
                                double duration, double sample_rate, const StabilityOptions& o,
                                const std::string& name) {
  PointReport r;
  r.name = name;
  const double dt = 1.0 / sample_rate;
  const long N = std::lround(duration * sample_rate);
  if (plant.valve.delay > 0.0) {
    r.error = "valve delay is not modelled by the sampled map";
    Judge(r, o, true);
    return r;
  }
  const SampledMap f(plant, dt, o.substeps);
  // Monodromy window: the last whole number of reference periods (<= 10) that spans a whole
  // number of samples, inside the second half of the run.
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
  std::vector<long> frozen;
  for (int i = 0; i < o.frozen_points; ++i)
    frozen.push_back(N / 2 + (N - 1 - N / 2) * i / std::max(1, o.frozen_points - 1));
  frozen.erase(std::unique(frozen.begin(), frozen.end()), frozen.end());

  auto c = controller.Clone();
  c->Reset();
  State<double> y = initial;
  const double ps = plant.supply_pressure;
  std::vector<double> scale, J;
  Eigen::MatrixXd M;
  double worst_radius = 0.0, worst_damping = 1.0;
  std::size_t next_frozen = 0;
  for (long k = 0; k < N; ++k) {
    const double t = k * dt;
    const SignalSample ref = reference.Eval(t);
    if (CheckDomain(plant, y) != DomainStatus::kOk) {
      r.error = std::string("closed loop left the model's domain at t = ") + std::to_string(t) +
                " s: " + DomainStatusName(CheckDomain(plant, y));
      break;
    }
    const bool is_frozen = next_frozen < frozen.size() && frozen[next_frozen] == k;
    const bool in_mono = mono_start >= 0 && k >= mono_start;
    // The internal state is only meaningful once the filters have seen a sample.
    if ((is_frozen || in_mono) && k > 0) {
      const std::vector<double> z = Concat(y, c->InternalState());
      const int n = static_cast<int>(z.size());
      if (!f.Jacobian(*c, z, t, ref, o.fd_step, scale, J)) {
        r.error = "non-finite Jacobian at t = " + std::to_string(t) + " s";
        break;
      }
      if (is_frozen) {
        const ModeSummary s = SummarizeModes(J, n, dt);
        worst_radius = std::max(worst_radius, s.radius);
        worst_damping = std::min(worst_damping, s.min_damping);
      }
      if (in_mono) {
        Eigen::MatrixXd Jk(n, n);
        for (int i = 0; i < n; ++i)
          for (int j = 0; j < n; ++j) Jk(i, j) = J[i * n + j];
        M = M.size() == 0 ? Jk : Eigen::MatrixXd(Jk * M);
      }
    }
    if (is_frozen) ++next_frozen;
    const Measurement m{y[kX], y[kV], y[kPc], ps, y[kXv], y[kXvDot]};
    const double u_raw = c->Step(t, m, ref, dt);
    if (!std::isfinite(u_raw)) {
      r.error = "controller returned a non-finite command at t = " + std::to_string(t) + " s";
      break;
    }
    const double u = SaturateCommand(plant, u_raw);
    auto rhs = [&](double, const State<double>& s) { return Derivatives(plant, s, u, ps); };
    y = Rk4Integrate(rhs, t, t + dt, y, o.substeps);
  }
  r.spectral_radius = worst_radius;
  r.min_damping = worst_damping;
  if (r.error.empty() && M.size() > 0) {
    const long len = N - mono_start;
    Eigen::EigenSolver<Eigen::MatrixXd> es(M, false);
    double rho = 0.0;
    if (es.info() == Eigen::Success && M.allFinite()) {
      for (int i = 0; i < M.rows(); ++i) rho = std::max(rho, std::abs(es.eigenvalues()[i]));
      r.spectral_radius = std::max(worst_radius, std::pow(rho, 1.0 / static_cast<double>(len)));
    } else {
      r.error = "monodromy eigenvalues failed";
    }
  }
  Judge(r, o, true);
  return r;
}

}  // namespace hydtune::tune
