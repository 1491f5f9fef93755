#include "identify/valve_fit.h"

#include <algorithm>
#include <array>
#include <cmath>

#include "hydtune/rk.h"
#include "identify/multiple_shooting.h"
#include "identify/score_test.h"

namespace hydtune {
namespace {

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
  template <class T>
  static std::array<T, 2> Step(const PlantParams<T>& P, const PlantParams<double>& base,
                               int substeps, const FitRecord& rec, std::size_t k,
                               std::array<T, 2> y) {
    const double delay = base.valve.delay;
    const std::vector<double>& t = rec.t;
    // The command is held from t_j + delay to t_j+1 + delay (zero-order hold, as simulated);
    // before the record's first command takes effect, that first command is assumed.
    double ta = t[k];
    while (ta < t[k + 1]) {
      const auto it = std::upper_bound(t.begin(), t.end(), ta - delay + 1e-12);
      const std::size_t j = it == t.begin() ? 0 : static_cast<std::size_t>(it - t.begin()) - 1;
      const double next = j + 1 < t.size() ? t[j + 1] + delay : t[k + 1];
      const double tb = std::min(t[k + 1], next > ta ? next : t[k + 1]);
      const T u = T(rec.u[j]);
      auto f = [&](double, const std::array<T, 2>& s) {
        return std::array<T, 2>{s[1], SpoolAcceleration(P, s[0], s[1], u)};
      };
      y = Rk4Integrate(f, ta, tb, y, substeps);
      ta = tb;
    }
    return y;
  }
};

}  // namespace

OutputErrorResult ValveFit(const std::vector<FitRecord>& records,
                           const PlantParams<double>& start, const std::vector<ParamId>& free,
                           const OutputErrorOptions& options) {
  shooting::Fit<SpoolModel> fit;
  OutputErrorResult out = shooting::ShootingFit(records, start, free, options, &fit);
  out.scores = shooting::ScoreTests(
      records, fit, options.score_candidates, options.score_bandwidth_s);
  for (ScoreTest& s : out.scores) s.channel = "xv";
  return out;
}

}  // namespace hydtune
