#include "identify/valve_fit.h"

#include <algorithm>
#include <array>
#include <cmath>

#include "hydtune/rk.h"
#include "identify/multiple_shooting.h"
#include "identify/score_test.h"

namespace hydtune {
namespace {

double Value(double v) { return v; }
template <class J>
double Value(const J& j) {
  return j.a;
}

// n equal RK4 steps of the autonomous y' = f(y) from ta to tb, the span's ends of the scalar
// type (a free valve delay moves them): for ends without a derivative, the same values as
// rk.h's Rk4Integrate.
template <class T, class F>
std::array<T, 2> Rk4Span(const F& f, const T& ta, const T& tb, std::array<T, 2> y, int n) {
  const T h = (tb - ta) / static_cast<double>(n);
  for (int i = 0; i < n; ++i) {
    std::array<T, 2> tmp;
    const std::array<T, 2> k1 = f(y);
    for (int c = 0; c < 2; ++c) tmp[c] = y[c] + (0.5 * h) * k1[c];
    const std::array<T, 2> k2 = f(tmp);
    for (int c = 0; c < 2; ++c) tmp[c] = y[c] + (0.5 * h) * k2[c];
    const std::array<T, 2> k3 = f(tmp);
    for (int c = 0; c < 2; ++c) tmp[c] = y[c] + h * k3[c];
    const std::array<T, 2> k4 = f(tmp);
    for (int c = 0; c < 2; ++c)
      y[c] = y[c] + (h / 6.0) * (k1[c] + 2.0 * k2[c] + 2.0 * k3[c] + k4[c]);
  }
  return y;
}

// The spool: states (x_v, x_v'), channel x_v (multiple_shooting.h).
struct SpoolModel {
  static constexpr int kStates = 2, kChannels = 1, kStride = 8;
  static constexpr std::array<int, 2> kChannelOf = {0, 0};
  static constexpr std::array<bool, 2> kDerivative = {false, true};
  static constexpr std::array<int, 1> kMeasuredState = {0};
  // A shorter window than the piston's: x_v follows the 23-67 Hz dither.
  static constexpr double kSgWindow = 0.005;
  static constexpr std::array<double, 1> kSigmaFloor = {1e-12}, kRmsFloor = {1e-12};
  static constexpr bool kParametersFirst = false;
  static constexpr const char* kStage = "valve fit";
  static constexpr const char* kTooShort = "identify: the logs are too short for the valve fit";
  static constexpr const char* kFailed = "identify: the valve fit failed: ";

  static const std::vector<double>& Measured(const FitRecord& r, int) { return r.xv; }
  static double Rate(const PlantParams<double>& start, double) {
    return start.valve.natural_frequency;
  }
  template <class T>
  static bool InDomain(const std::array<T, 2>& y, const PlantParams<double>&) {
    using std::isfinite;
    return isfinite(y[0]) && isfinite(y[1]);
  }
  static constexpr int kPcChannel = -1;

  // The command u_j acts from t_j + delay to t_j+1 + delay (zero-order hold, as simulated);
  // before the record's first command takes effect, that first command is assumed. Each piece
  // of [t_k, t_k+1] is integrated by RK4 over its own length, whose ends t_j + delay carry the
  // delay's derivative when it is free.
  template <class T>
  static std::array<T, 2> Step(const PlantParams<T>& P, const shooting::Drive<T>& drive,
                               const PlantParams<double>&, int substeps, const FitRecord& rec,
                               std::size_t k, std::array<T, 2> y) {
    const T& delay = P.valve.delay;
    const double d = Value(delay);
    const std::vector<double>& t = rec.t;
    auto piece = [&](std::size_t j, const T& ta, const T& tb) {
      const T u = T(rec.u[j]);
      auto f = [&](const std::array<T, 2>& s) {
        return std::array<T, 2>{s[1], SpoolAcceleration(P, s[0], s[1], u)};
      };
      // A fixed delay: rk.h's steps over double ends (a Jet's division by the step count
      // multiplies by its reciprocal, which would move the last bits of every committed fit).
      if (drive.delay_free)
        y = Rk4Span(f, ta, tb, y, substeps);
      else
        y = Rk4Integrate([&](double, const std::array<T, 2>& s) { return f(s); }, Value(ta),
                         Value(tb), y, substeps);
    };
    double ta_v = t[k];
    T ta = T(t[k]);
    while (ta_v < t[k + 1]) {
      const auto it = std::upper_bound(t.begin(), t.end(), ta_v - d + 1e-12);
      const std::size_t j = it == t.begin() ? 0 : static_cast<std::size_t>(it - t.begin()) - 1;
      // A free delay switching exactly at t_k (a delay of whole samples, 0 included): the
      // command before it acts over a zero-length piece, so the fit sees the right derivative.
      if (drive.delay_free && ta_v == t[k] && j > 0 && std::abs(t[j] + d - ta_v) <= 1e-12) {
        const T switch_at = T(t[j]) + delay;
        piece(j - 1, ta, switch_at);
        ta = switch_at;
      }
      const double next = j + 1 < t.size() ? t[j + 1] + d : t[k + 1];
      const bool inner = next > ta_v && next < t[k + 1];
      const T tb = inner ? T(T(t[j + 1]) + delay) : T(t[k + 1]);
      piece(j, ta, tb);
      ta = tb;
      ta_v = inner ? next : t[k + 1];
    }
    return y;
  }
};

}  // namespace

OutputErrorResult ValveFit(const std::vector<FitRecord>& records,
                           const PlantParams<double>& start, const std::vector<ParamId>& free,
                           const OutputErrorOptions& options) {
  shooting::Fit<SpoolModel> fit;
  OutputErrorResult out = shooting::ShootingFit(records, start, {}, free, options, &fit);
  out.scores = shooting::ScoreTests(
      records, fit, options.score_candidates, options.score_bandwidth_s);
  for (ScoreTest& s : out.scores) s.channel = "xv";
  return out;
}

}  // namespace hydtune
