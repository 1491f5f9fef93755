#include "tune/analysis.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>

namespace hydtune::tune {
namespace {

using C = std::complex<double>;

Eigen::MatrixXd Square(const std::vector<double>& a, int n) {
  Eigen::MatrixXd m(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) m(i, j) = a[static_cast<std::size_t>(i * n + j)];
  return m;
}

// Magnitude [dB] and unwrapped phase [deg] of a response over increasing frequencies.
std::vector<ResponsePoint> Bode(const std::vector<double>& hz, const std::vector<C>& h) {
  std::vector<ResponsePoint> out;
  double prev = 0.0, offset = 0.0;
  for (std::size_t i = 0; i < h.size(); ++i) {
    double ph = std::arg(h[i]) * 180.0 / std::numbers::pi;
    if (i > 0) {
      while (ph + offset - prev > 180.0) offset -= 360.0;
      while (ph + offset - prev < -180.0) offset += 360.0;
    }
    ph += offset;
    prev = ph;
    out.push_back({hz[i], 20.0 * std::log10(std::abs(h[i])), ph});
  }
  return out;
}

}  // namespace

std::vector<double> AnalysisFrequencies(double sample_rate, const std::vector<double>& extra,
                                        int count) {
  const double lo = 0.1, hi = 0.5 * sample_rate;
  std::vector<double> f = extra;
  for (int i = 0; i < count; ++i) f.push_back(lo * std::pow(hi / lo, i / (count - 1.0)));
  std::sort(f.begin(), f.end());
  f.erase(std::unique(f.begin(), f.end()), f.end());
  return f;
}

std::complex<double> ClosedLoopAt(const RestLinearization& lin, double frequency_hz, int orders) {
  const int n = lin.n;
  const double w = 2.0 * std::numbers::pi * frequency_hz;
  Eigen::MatrixXcd M = -Square(lin.a, n).cast<C>();
  M.diagonal().array() += std::polar(1.0, w * lin.dt);
  Eigen::VectorXcd b = Eigen::VectorXcd::Zero(n);
  C jw_k = 1.0;
  for (int k = 0; k < std::min(orders, kSignalOrder); ++k, jw_k *= C(0.0, w))
    for (int i = 0; i < n; ++i) b[i] += jw_k * lin.b[static_cast<std::size_t>(i * kSignalOrder + k)];
  return lin.scale[0] * M.partialPivLu().solve(b)[0];
}

AnalysisPoint AnalyzeAtRest(const PlantParams<double>& plant, const Controller& controller,
                            double extension, double sample_rate, const StabilityOptions& o,
                            const std::string& plant_name, const std::vector<double>& hz) {
  AnalysisPoint p;
  p.extension_m = extension;
  p.plant = plant_name;
  char name[96];
  std::snprintf(name, sizeof name, "rest %.4g m, %s", extension, plant_name.c_str());
  p.lin = LinearizeAtRest(plant, controller, extension, sample_rate, o, name, true);
  p.bandwidth_hz = std::numeric_limits<double>::quiet_NaN();
  if (p.lin.n == 0) return p;
  const int n = p.lin.n;
  const Eigen::MatrixXd A = Square(p.lin.a, n), La = Square(p.lin.loop_a, n);
  Eigen::EigenSolver<Eigen::MatrixXd> es(A, false);
  if (es.info() == Eigen::Success)
    for (int i = 0; i < n; ++i) p.poles.push_back(es.eigenvalues()[i]);
  Eigen::VectorXd lb(n), lk(n);
  for (int i = 0; i < n; ++i) {
    lb[i] = p.lin.loop_b[static_cast<std::size_t>(i)];
    lk[i] = p.lin.loop_k[static_cast<std::size_t>(i)];
  }
  std::vector<C> t, l, s;
  for (double f : hz) {
    t.push_back(ClosedLoopAt(p.lin, f));
    Eigen::MatrixXcd M = -La.cast<C>();
    M.diagonal().array() += std::polar(1.0, 2.0 * std::numbers::pi * f * p.lin.dt);
    const C lf = -(lk.transpose().cast<C>() * M.partialPivLu().solve(lb.cast<C>()))(0);
    l.push_back(lf);
    s.push_back(1.0 / (1.0 + lf));
  }
  p.closed_loop = Bode(hz, t);
  p.loop = Bode(hz, l);
  p.sensitivity = Bode(hz, s);
  // An unstable loop has no steady response, and so no bandwidth.
  if (!(p.lin.report.spectral_radius < 1.0)) return p;
  for (const ResponsePoint& r : p.closed_loop)
    if (r.magnitude_db < -3.0) {
      p.bandwidth_hz = r.frequency_hz;
      break;
    }
  return p;
}

}  // namespace hydtune::tune
