#include "tune/slow_mode.h"

#include <Eigen/Dense>
#include <cmath>
#include <complex>
#include <cstdio>

#include "tune/evaluation.h"

namespace hydtune::tune {
namespace {

struct Pole {
  std::complex<double> z;
  Eigen::VectorXcd vector;
};

// The eigenvalue of largest modulus (the slowest decay) of a linearisation's A, with its
// eigenvector; or the eigenvalue nearest `near` when given.
std::optional<Pole> FindPole(const RestLinearization& lin,
                             std::optional<std::complex<double>> near = std::nullopt) {
  if (lin.n == 0) return std::nullopt;
  Eigen::MatrixXd a(lin.n, lin.n);
  for (int i = 0; i < lin.n; ++i)
    for (int j = 0; j < lin.n; ++j) a(i, j) = lin.a[static_cast<std::size_t>(i * lin.n + j)];
  Eigen::EigenSolver<Eigen::MatrixXd> es(a, true);
  if (es.info() != Eigen::Success) return std::nullopt;
  int best = -1;
  for (int i = 0; i < lin.n; ++i) {
    const std::complex<double> z = es.eigenvalues()[i];
    if (best < 0 || (near ? std::abs(z - *near) < std::abs(es.eigenvalues()[best] - *near)
                          : std::abs(z) > std::abs(es.eigenvalues()[best])))
      best = i;
  }
  return Pole{es.eigenvalues()[best], es.eigenvectors().col(best)};
}

// The plant part of `v` (scaled coordinates) on the pressure-sum direction: equal SI changes of
// p_a and p_b, i.e. 1 / scale in each of the two scaled coordinates.
double PressureSumShare(const RestLinearization& lin, const Eigen::VectorXcd& v, bool four_way) {
  if (!four_way || lin.n < static_cast<int>(kFourWayStateSize)) return 0.0;
  Eigen::VectorXcd plant = v.head(kFourWayStateSize);
  Eigen::VectorXd d = Eigen::VectorXd::Zero(kFourWayStateSize);
  d[kPa] = 1.0 / lin.scale[kPa];
  d[kPb] = 1.0 / lin.scale[kPb];
  const double n = plant.norm() * d.norm();
  return n > 0.0 ? std::abs(plant.dot(d.cast<std::complex<double>>())) / n : 0.0;
}

double Rate(std::complex<double> z, double dt) { return -std::log(std::abs(z)) / dt; }

}  // namespace

std::optional<SlowMode> SlowestRestMode(const TuneConfig& c, const ControllerSpec& spec,
                                        const std::vector<double>& gains) {
  const auto law = MakeController(CandidateConfig(spec, gains));
  std::optional<SlowMode> out;
  RestLinearization at;
  const PlantParams<double>* at_plant = nullptr;
  double at_ext = 0.0;
  for (const auto& [cname, plant] : c.corners)
    for (double ext : c.extensions) {
      char name[96];
      std::snprintf(name, sizeof name, "rest %.4g m, %s", ext, cname.c_str());
      RestLinearization lin =
          LinearizeAtRest(plant, *law, ext, c.sample_rate, spec.stability, name, true);
      const auto p = FindPole(lin);
      if (!p) continue;
      const double rate = Rate(p->z, lin.dt);
      if (!out) out = SlowMode{name, std::abs(p->z), rate, rate, 0.0, 0.0, false, {}};
      out->fastest_decay_rate = std::max(out->fastest_decay_rate, rate);
      out->rest_rates.emplace_back(name, rate);
      if (rate > out->decay_rate) continue;
      out->point = name, out->radius = std::abs(p->z), out->decay_rate = rate;
      at = std::move(lin), at_plant = &plant, at_ext = ext;
    }
  if (!out) return out;
  const auto pole = FindPole(at);
  out->pressure_sum_share =
      PressureSumShare(at, pole->vector, at_plant->configuration == Configuration::kFourWay);
  // Each free gain halved and doubled: how far the same pole moves.
  for (std::size_t i = 0; i < gains.size(); ++i)
    for (double f : {0.5, 2.0}) {
      std::vector<double> g = gains;
      g[i] *= f;
      const auto k = MakeController(CandidateConfig(spec, g));
      const auto q = FindPole(
          LinearizeAtRest(*at_plant, *k, at_ext, c.sample_rate, spec.stability, out->point, true),
          pole->z);
      if (q) out->moved_by_gains = std::max(out->moved_by_gains,
                                            std::fabs(Rate(q->z, at.dt) - out->decay_rate));
    }
  out->gain_independent = out->moved_by_gains <= 1e-2 * std::fabs(out->decay_rate) + 1e-6;
  return out;
}

std::string DescribeSlowMode(const SlowMode& m, double floor_per_s) {
  char buf[700];
  const bool sum = m.pressure_sum_share >= 0.9;
  std::snprintf(buf, sizeof buf,
                "the slowest closed-loop mode at rest (|z| %.5f, %.3g 1/s at '%s'; %.3g to %.3g "
                "1/s over the rest points) is %s (its eigenvector's plant part lies %.3f on "
                "p_a + p_b)%s; halving or doubling any free gain moves its rate by at most "
                "%.2g 1/s (%.2g %%)",
                m.radius, m.decay_rate, m.point.c_str(), m.decay_rate, m.fastest_decay_rate,
                sum ? "the pressure sum p_a + p_b" : "not the pressure sum",
                m.pressure_sum_share, m.gain_independent ? ", so no gain moves it" : "",
                m.moved_by_gains, 100.0 * m.moved_by_gains / m.decay_rate);
  std::string out = buf;
  if (m.gain_independent && m.decay_rate < floor_per_s) {
    // The floor it allows: its slowest rate, rounded down to two significant digits.
    const double e = std::pow(10.0, std::floor(std::log10(m.decay_rate)) - 1.0);
    std::snprintf(buf, sizeof buf,
                  ". The floor of %.3g 1/s cannot be met by any gains; a \"min_decay_rate\" of "
                  "%.3g 1/s or lower is one this plant allows",
                  floor_per_s, std::floor(m.decay_rate / e) * e);
    out += buf;
  }
  return out;
}

}  // namespace hydtune::tune
