#include "identify/holdout_replay.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <random>

#include <Eigen/Dense>

#include "core/errors.h"
#include "hydtune/rk.h"
#include "identify/equation_error.h"
#include "identify/fit_record.h"
#include "identify/savitzky_golay.h"

namespace hydtune {
namespace {

// The validation slice as a log for Replay(), with its initial velocities from SG derivatives
// (Replay starts from the first row's state; only that row's v and x_v' are used).
LogData SliceForReplay(const LogData& log, std::size_t begin) {
  LogData s;
  s.path = log.path;
  auto cut = [&](const std::vector<double>& v) {
    return v.empty() ? v : std::vector<double>(v.begin() + begin, v.end());
  };
  s.t = cut(log.t);
  s.x = cut(log.x);
  s.xv = cut(log.xv);
  s.pc = cut(log.pc);
  s.pa = cut(log.pa);
  s.pb = cut(log.pb);
  s.u = cut(log.u);
  s.ps = cut(log.ps);
  s.line = std::vector<std::size_t>(log.line.begin() + begin, log.line.end());
  if (s.rows() >= 31) {
    const int hw = SgHalfWidth(s.t, 0.015, 3);
    if (log.v.empty()) s.v = SavitzkyGolay(s.t, s.x, hw, 3).d1;
    else s.v = cut(log.v);
    if (log.xv_dot.empty()) s.xv_dot = SavitzkyGolay(s.t, s.xv, hw, 3).d1;
    else s.xv_dot = cut(log.xv_dot);
  }
  return s;
}

// Initial spool state (x_v, x_v') of a log for the replay, by least squares over its first
// `n` samples: eq. (4) is linear, so the spool response is affine in its initial state and
// three RK4 runs (command held as Replay holds it) give the exact sensitivities. The dither
// makes x_v' large (0.06 m/s) and an SG derivative of noisy x_v cannot follow it; a wrong x_v'
// leaves a lasting x offset in the open-loop replay (5 % NRMSE instead of 0.3 %).
// The spool from t_k to t_k+1 with the commands held and delayed by valve.delay, as Replay
// drives it (before the log's first command takes effect, that first command).
std::array<double, 2> SpoolStep(const LogData& log, const PlantParams<double>& p, std::size_t k,
                                std::array<double, 2> y) {
  const std::vector<double>& t = log.t;
  const double delay = p.valve.delay;
  double ta = t[k];
  while (ta < t[k + 1]) {
    const auto it = std::upper_bound(t.begin(), t.end(), ta - delay + 1e-12);
    const std::size_t j = it == t.begin() ? 0 : static_cast<std::size_t>(it - t.begin()) - 1;
    const double next = j + 1 < t.size() ? t[j + 1] + delay : t[k + 1];
    const double tb = next > ta && next < t[k + 1] ? next : t[k + 1];
    const double u = log.u[j];
    auto f = [&](double, const std::array<double, 2>& s) {
      return std::array<double, 2>{s[1], SpoolAcceleration(p, s[0], s[1], u)};
    };
    y = Rk4Integrate(f, ta, tb, y, 10);
    ta = tb;
  }
  return y;
}

std::array<double, 2> SpoolInitialState(const LogData& log, const PlantParams<double>& p,
                                        std::size_t n) {
  auto run = [&](double xv0, double xvd0) {
    std::vector<double> out = {xv0};
    std::array<double, 2> y = {xv0, xvd0};
    for (std::size_t k = 0; k + 1 < n; ++k) {
      y = SpoolStep(log, p, k, y);
      out.push_back(y[0]);
    }
    return out;
  };
  const double dx = 1e-4, dv = 1e-1;  // superposition is exact; the sizes only set scaling
  const std::vector<double> base = run(0.0, 0.0), sx = run(dx, 0.0), sv = run(0.0, dv);
  Eigen::MatrixXd a(n, 2);
  Eigen::VectorXd b(n);
  for (std::size_t k = 0; k < n; ++k) {
    a(k, 0) = (sx[k] - base[k]) / dx;
    a(k, 1) = (sv[k] - base[k]) / dv;
    b(k) = log.xv[k] - base[k];
  }
  const Eigen::Vector2d s = a.colPivHouseholderQr().solve(b);
  return {s(0), s(1)};
}

// The replay starts from the validation data's first state. Its velocity is estimated like
// the fit's, by shooting over the first segment with the identified parameters fixed: an SG
// derivative there gave 4 % x NRMSE instead of 0.3 % (x is an integrator in open loop).
void EstimateInitialState(const LogData& log, const PlantParams<double>& plant,
                          const OutputErrorOptions& options, LogData* slice) {
  const std::size_t n0 = std::min<std::size_t>(slice->rows(), 200);
  if (n0 < 50) return;
  const FitRecord head = MakeRecord(*slice, plant, 0, n0);
  OutputErrorOptions so = options;
  so.progress = nullptr;
  so.segment_s = head.t.back() - head.t.front() + 1.0;
  const OutputErrorResult r0 = OutputErrorFit({head}, plant, {}, so);
  slice->v.assign(slice->rows(), 0.0);
  slice->v[0] = r0.first_states[0][1];
  if (log.xv_dot.empty()) {
    const auto sp = SpoolInitialState(*slice, plant, std::min<std::size_t>(n0, 30));
    slice->xv_dot.assign(slice->rows(), 0.0);
    slice->xv[0] = sp[0];
    slice->xv_dot[0] = sp[1];
  }
}

}  // namespace

Validation ReplayHoldout(const LogData& log, std::size_t begin, const PlantParams<double>& plant,
                         const OutputErrorOptions& options) {
  Validation v;
  try {
    LogData slice = SliceForReplay(log, begin);
    EstimateInitialState(log, plant, options, &slice);
    IntegratorConfig ic;
    ic.type = "cvode";
    v.replay = Replay(slice, plant, ic);
    v.ok = true;
  } catch (const NumericalError& err) {
    v.error = err.what();
  }
  return v;
}

// One channel's measurement noise (DifferenceNoise).
static double NoiseOf(const std::vector<double>& y) {
  DifferenceNoise dn;
  dn.Add(y);
  return dn.Sigma();
}

void NoiseFloor(const LogData& log, std::size_t begin, const PlantParams<double>& plant,
                const OutputErrorOptions& options, std::uint64_t seed, Validation* v) {
  if (!v->ok) return;
  const LogData slice = SliceForReplay(log, begin);
  const RunTrace& tr = v->replay.trace;
  if (tr.rows() != slice.rows()) return;
  LogData syn = slice;
  syn.v.clear();
  syn.xv_dot.clear();
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  auto noisy = [&](const std::vector<double>& measured, const std::string& column,
                   std::vector<double>* out) {
    const double sigma = NoiseOf(measured);
    const std::size_t c = tr.Column(column);
    for (std::size_t k = 0; k < out->size(); ++k) (*out)[k] = tr.at(k, c) + sigma * normal(rng);
  };
  noisy(slice.x, "x", &syn.x);
  const bool four_way = plant.configuration == Configuration::kFourWay;
  if (four_way) {
    noisy(slice.pa, "pa", &syn.pa);
    noisy(slice.pb, "pb", &syn.pb);
  } else {
    noisy(slice.pc, "pc", &syn.pc);
  }
  noisy(slice.xv, "xv", &syn.xv);
  if (!slice.ps.empty()) {
    // The replay was driven by the measured p_s, which is the synthetic truth; its noise again.
    const double sigma = NoiseOf(slice.ps);
    for (double& p : syn.ps) p += sigma * normal(rng);
  }
  try {
    LogData s2 = SliceForReplay(syn, 0);
    EstimateInitialState(syn, plant, options, &s2);
    IntegratorConfig ic;
    ic.type = "cvode";
    const ReplayResult r = Replay(s2, plant, ic);
    v->x_noise_floor_percent = r.fit.x_nrmse_percent;
    v->pc_noise_floor_percent = r.fit.pc_nrmse_percent;
    v->pa_noise_floor_percent = r.fit.pa_nrmse_percent;
    v->pb_noise_floor_percent = r.fit.pb_nrmse_percent;
  } catch (const NumericalError&) {
    // Left NaN: the report says the floor could not be estimated.
  }
}

}  // namespace hydtune
