// Floquet (periodic) margins of a loop linearised sample by sample (tune/stability.h,
// SampledLoop): the monodromy matrix of the loop with its command scaled, or with an extra pure
// delay, composed from the per-sample plant and law parts without re-linearising.
#include <algorithm>
#include <cmath>
#include <complex>

#include <Eigen/Dense>

#include "tune/stability.h"

namespace hydtune::tune {
namespace {

using Mat = Eigen::MatrixXd;
using RowMat = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// The loop's delay tau = (W + F) T: W whole samples and the fraction F, rounded as the map's
// DelayLine rounds valve.delay.
struct Delay {
  int whole = 0;
  double frac = 0.0;
  Delay(double tau, double dt) {
    const double q = std::max(0.0, tau / dt);
    whole = static_cast<int>(std::floor(q + 1e-9));
    frac = q - whole;
    if (frac < 1e-9) frac = 0.0;
  }
};

// One sample's plant input split by the delay: g_new sees u_{k-W}, g_old u_{k-W-1}.
void SplitInputs(const LoopSample& s, int np, double frac, Eigen::VectorXd& g_new,
                 Eigen::VectorXd& g_old) {
  const int pieces = static_cast<int>(s.piece_end.size());
  g_new.setZero(np);
  g_old.setZero(np);
  double s0 = 0.0;
  for (int j = 0; j < pieces; ++j) {
    const double s1 = s.piece_end[j];
    const double old = s1 > s0 ? std::clamp((frac - s0) / (s1 - s0), 0.0, 1.0) : 0.0;
    for (int i = 0; i < np; ++i) {
      const double gij = s.g[i * pieces + j];
      g_old[i] += old * gij;
      g_new[i] += (1.0 - old) * gij;
    }
    s0 = s1;
  }
}

// The spectral radius of M and log of the scale it was divided by.
double RadiusOf(const Mat& M, double log_scale, long samples) {
  if (!M.allFinite()) return INFINITY;
  Eigen::EigenSolver<Mat> es(M, false);
  if (es.info() != Eigen::Success) return INFINITY;
  double rho = 0.0;
  for (int i = 0; i < M.rows(); ++i) rho = std::max(rho, std::abs(es.eigenvalues()[i]));
  if (rho == 0.0) return 0.0;
  return std::exp((std::log(rho) + log_scale) / static_cast<double>(samples));
}

// The first point of the scan x_{i+1} = next(x_i) from `start` (up to `limit`) where the loop's
// per-sample radius reaches 1, refined by regula falsi (Illinois) on ln(radius) between it and
// the last stable point until they are within `rel` (relative) or `abs_tol`; INFINITY (upward)
// or 0 (downward) if the scan finds none.
template <class Radius, class Next>
double FirstCrossing(double start, double limit, const Radius& radius, const Next& next,
                     double rel, double abs_tol, bool upward) {
  double lo = start, hi = start, flo = std::log(radius(start)), fhi = 0.0;
  bool found = false;
  for (int i = 0; i < 200; ++i) {
    double x = next(lo);
    if (upward ? x > limit : x < limit) {  // the limit itself is the scan's last point
      if (lo == limit) break;
      x = limit;
    }
    const double f = std::log(radius(x));
    if (!(f < 0.0)) {
      hi = x, fhi = f, found = true;
      break;
    }
    lo = x, flo = f;
  }
  if (!found) return upward ? INFINITY : 0.0;
  int side = 0;  // Illinois: halve the weight of an end kept twice
  for (int i = 0; i < 60; ++i) {
    if (std::abs(hi - lo) <= rel * std::max(std::abs(lo), std::abs(hi)) ||
        std::abs(hi - lo) <= abs_tol)
      break;
    const double mid = std::isfinite(fhi) ? lo + (hi - lo) * (-flo) / (fhi - flo)
                                          : 0.5 * (lo + hi);
    const double f = std::log(radius(mid));
    if (f < 0.0) {
      lo = mid, flo = f;
      if (side == -1 && std::isfinite(fhi)) fhi *= 0.5;
      side = -1;
    } else {
      hi = mid, fhi = f;
      if (side == 1) flo *= 0.5;
      side = 1;
    }
  }
  return 0.5 * (lo + hi);
}

}  // namespace

double LoopRadius(const SampledLoop& loop, double gain, double extra_delay_s) {
  const int np = loop.np, nc = loop.nc, nw = np + nc;
  const Delay d(loop.delay_s + extra_delay_s, loop.dt);
  const int L = d.whole + 1;  // the line holds u_{k-1} .. u_{k-W-1}
  const int n = nw + L;
  Mat phi = Mat::Identity(n, n), next(n, n);
  double log_scale = 0.0;
  Eigen::VectorXd g_new, g_old;
  Eigen::RowVectorXd u(n);
  for (std::size_t k = 0; k < loop.samples.size(); ++k) {
    const LoopSample& s = loop.samples[k];
    const Eigen::Map<const RowMat> a(s.a.data(), np, np);
    const Eigen::Map<const Eigen::RowVectorXd> kk(s.k.data(), nw);
    SplitInputs(s, np, d.frac, g_new, g_old);
    u.noalias() = gain * (kk * phi.topRows(nw));
    // The commands the valve sees: u_{k-W} (u_k itself for W = 0) and u_{k-W-1}.
    const Eigen::RowVectorXd c_new = d.whole == 0 ? u : Eigen::RowVectorXd(phi.row(nw + d.whole - 1));
    next.topRows(np).noalias() = a * phi.topRows(np);
    next.topRows(np).noalias() += g_new * c_new + g_old * phi.row(nw + d.whole);
    if (nc > 0) {
      const Eigen::Map<const RowMat> c(s.c.data(), nc, nw);
      next.middleRows(np, nc).noalias() = c * phi.topRows(nw);
    }
    next.row(nw) = u;
    if (L > 1) next.bottomRows(L - 1) = phi.middleRows(nw, L - 1);
    phi.swap(next);
    if (k % 8 == 7) {  // keep the product in range; its radius is what matters
      const double m = phi.cwiseAbs().maxCoeff();
      if (!std::isfinite(m)) return INFINITY;
      if (m > 1e30 || (m > 0.0 && m < 1e-30)) {
        phi /= m;
        log_scale += std::log(m);
      }
    }
  }
  return RadiusOf(phi, log_scale, static_cast<long>(loop.samples.size()));
}

void SampleLoopMatrices(const SampledLoop& loop, std::size_t i, std::vector<double>& A,
                        std::vector<double>& B, std::vector<double>& K, int& n) {
  const int np = loop.np, nc = loop.nc, nw = np + nc;
  const Delay d(loop.delay_s, loop.dt);
  const int L = d.whole + 1;
  n = nw + L;
  const LoopSample& s = loop.samples[i];
  Eigen::VectorXd g_new, g_old;
  SplitInputs(s, np, d.frac, g_new, g_old);
  A.assign(static_cast<std::size_t>(n) * n, 0.0);
  B.assign(n, 0.0);
  K.assign(n, 0.0);
  for (int r = 0; r < np; ++r) {
    for (int c = 0; c < np; ++c) A[r * n + c] = s.a[r * np + c];
    if (d.whole == 0) B[r] = g_new[r];
    else A[r * n + nw + d.whole - 1] += g_new[r];
    A[r * n + nw + d.whole] += g_old[r];
  }
  for (int r = 0; r < nc; ++r)
    for (int c = 0; c < nw; ++c) A[(np + r) * n + c] = s.c[r * nw + c];
  B[nw] = 1.0;  // the line's newest entry is this sample's command
  for (int r = 1; r < L; ++r) A[(nw + r) * n + nw + r - 1] = 1.0;
  for (int c = 0; c < nw; ++c) K[c] = s.k[c];
}

FloquetMargins ComputeFloquetMargins(const SampledLoop& loop, double gain_limit,
                                      double delay_limit) {
  FloquetMargins m;
  m.radius = LoopRadius(loop, 1.0, 0.0);
  if (!(m.radius < 1.0)) {
    m.gain_low = m.gain_high = m.gain_margin = m.delay_margin_s = NAN;
    return m;
  }
  auto gain = [&](double k) { return LoopRadius(loop, k, 0.0); };
  m.gain_high = FirstCrossing(
      1.0, gain_limit, gain, [](double k) { return 1.5 * k; }, 2e-3, 0.0, true);
  m.gain_low = FirstCrossing(
      1.0, 1.0 / gain_limit, gain, [](double k) { return k / 2.0; }, 2e-3, 0.0, false);
  m.gain_margin = std::min(m.gain_high, m.gain_low > 0.0 ? 1.0 / m.gain_low : INFINITY);
  const double dt = loop.dt;
  auto delay = [&](double tau) { return LoopRadius(loop, 1.0, tau); };
  m.delay_margin_s = FirstCrossing(
      0.0, delay_limit, delay,
      [dt](double tau) { return std::max(tau + 0.5 * dt, 1.25 * tau); }, 2e-3, 1e-3 * dt, true);
  return m;
}

}  // namespace hydtune::tune
