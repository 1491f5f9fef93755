// The valve fit (identify/valve_fit.h) on generated u -> x_v logs: eq. (4),
// x_v'' = w^2 (u - x_v) - 2 z w x_v', driven by a known command at 1 kHz and measured with
// 1 um of white noise, as the rig's spool sensor.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include "hydtune/plant.h"
#include "hydtune/rk.h"
#include "identify/valve_fit.h"

namespace hydtune {
namespace {

constexpr double kNoise = 1e-6;  // x_v sensor noise [m]
constexpr double kTrueFrequency = 300.0, kTrueDamping = 0.7;
const std::vector<ParamId> kValvePair = {ParamId::kValveFrequency, ParamId::kValveDamping};

PlantParams<double> TrueValve(double delay = 0.0) {
  PlantParams<double> p;
  p.valve.natural_frequency = kTrueFrequency;
  p.valve.damping = kTrueDamping;
  p.valve.delay = delay;
  return p;
}

// 4 s at 1 kHz. The command, well inside the spool limit, is held over each sample as the
// simulator holds it, and reaches the spool `delay_samples` samples late (the first command
// until then). A 1.3 Hz swing plus the rig's 23/41/67 Hz dither, which brackets w / 2 pi.
FitRecord SpoolLog(const PlantParams<double>& p, int delay_samples, unsigned seed) {
  FitRecord r;
  r.source = "generated";
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, kNoise);
  const double two_pi = 2 * std::numbers::pi, dt = 1e-3;
  std::array<double, 2> y = {0.0, 0.0};  // x_v, x_v'
  for (int k = 0; k < 4000; ++k) {
    const double t = k * dt;
    r.t.push_back(t);
    r.xv.push_back(y[0] + noise(rng));
    r.u.push_back(3e-4 * std::sin(two_pi * 1.3 * t) + 1e-4 * std::sin(two_pi * 23 * t) +
                  7e-5 * std::sin(two_pi * 41 * t + 1.0) + 5e-5 * std::sin(two_pi * 67 * t + 2.0));
    const double u = r.u[k >= delay_samples ? k - delay_samples : 0];
    auto f = [&](double, const std::array<double, 2>& s) {
      return std::array<double, 2>{s[1], SpoolAcceleration(p, s[0], s[1], u)};
    };
    y = Rk4Integrate(f, t, t + dt, y, 10);
  }
  return r;
}

PlantParams<double> Start(double frequency, double damping, double delay = 0.0) {
  PlantParams<double> p = TrueValve(delay);
  p.valve.natural_frequency = frequency;
  p.valve.damping = damping;
  return p;
}

// Measured over seeds 1-8: errors up to 0.055 % (w) and 0.08 % (z), |error| / sigma up to 1.8.
void ExpectRecovered(const OutputErrorResult& r) {
  ASSERT_TRUE(r.converged) << r.termination;
  ASSERT_TRUE(r.covariance_ok);
  const double w = r.plant.valve.natural_frequency, z = r.plant.valve.damping;
  EXPECT_NEAR(w / kTrueFrequency, 1.0, 2e-3);
  EXPECT_NEAR(z / kTrueDamping, 1.0, 3e-3);
  EXPECT_LT(std::fabs(w - kTrueFrequency), 4.0 * std::sqrt(r.covariance(0, 0)));
  EXPECT_LT(std::fabs(z - kTrueDamping), 4.0 * std::sqrt(r.covariance(1, 1)));
  // The model explains everything but the sensor noise.
  EXPECT_NEAR(r.x.rms / kNoise, 1.0, 0.05);
}

// From the identify_valve case's guess (255 rad/s, 0.6), 15 % and 14 % low.
TEST(ValveFitTest, RecoversNaturalFrequencyAndDampingEq4) {
  const FitRecord log = SpoolLog(TrueValve(), 0, 3);
  const OutputErrorResult r = ValveFit({log}, Start(255.0, 0.6), kValvePair, {});
  ExpectRecovered(r);
  EXPECT_EQ(r.free, kValvePair);
  EXPECT_GT(r.segments, 30u);  // 0.1 s shooting segments
}

// Half and twice the frequency, with the damping off the other way: the same minimum, to a
// few percent of sigma (the second pass's weights come from the first pass's residuals).
TEST(ValveFitTest, WrongStartingGuessStillConverges) {
  const FitRecord log = SpoolLog(TrueValve(), 0, 3);
  const OutputErrorResult near = ValveFit({log}, Start(255.0, 0.6), kValvePair, {});
  ASSERT_TRUE(near.converged);
  for (const auto& [w0, z0] : {std::pair{150.0, 1.5}, std::pair{600.0, 0.35}}) {
    SCOPED_TRACE(testing::Message() << "start " << w0 << " rad/s, " << z0);
    const OutputErrorResult r = ValveFit({log}, Start(w0, z0), kValvePair, {});
    ExpectRecovered(r);
    EXPECT_NEAR(r.plant.valve.natural_frequency, near.plant.valve.natural_frequency,
                0.05 * std::sqrt(near.covariance(0, 0)));
    EXPECT_NEAR(r.plant.valve.damping, near.plant.valve.damping,
                0.05 * std::sqrt(near.covariance(1, 1)));
  }
}

// A 2 ms command delay (valve.delay): known, the pair is recovered; ignored, the fit cannot
// explain the lag (w came out 28 % low and the residuals 12x the noise).
TEST(ValveFitTest, HonoursTheCommandDelay) {
  const FitRecord log = SpoolLog(TrueValve(0.002), 2, 3);
  ExpectRecovered(ValveFit({log}, Start(255.0, 0.6, 0.002), kValvePair, {}));
  const OutputErrorResult ignored = ValveFit({log}, Start(255.0, 0.6, 0.0), kValvePair, {});
  EXPECT_GT(std::fabs(ignored.plant.valve.natural_frequency / kTrueFrequency - 1.0), 0.1);
  EXPECT_GT(ignored.x.rms, 5.0 * kNoise);
}

// 4 s at 1 kHz as SpoolLog, with a delay of any length: over each sample the spool sees the
// commands held since t_j + delay, integrated piece by piece.
FitRecord SpoolLogDelayed(const PlantParams<double>& p, double delay, unsigned seed) {
  FitRecord r = SpoolLog(p, 0, seed);  // its t, u and noise draws; x_v recomputed below
  std::mt19937 rng(seed + 100);
  std::normal_distribution<double> noise(0.0, kNoise);
  std::array<double, 2> y = {0.0, 0.0};
  const double dt = 1e-3;
  for (std::size_t k = 0; k < r.t.size(); ++k) {
    r.xv[k] = y[0] + noise(rng);
    double ta = r.t[k];
    const double t1 = ta + dt;
    while (ta < t1 - 1e-15) {
      const double shifted = (ta - delay) / dt + 1e-9;
      const long j = std::max(0L, static_cast<long>(std::floor(shifted)));
      const double tb = std::min(t1, (j + 1) * dt + delay);
      const double u = r.u[std::min<std::size_t>(j, r.u.size() - 1)];
      auto f = [&](double, const std::array<double, 2>& s) {
        return std::array<double, 2>{s[1], SpoolAcceleration(p, s[0], s[1], u)};
      };
      y = Rk4Integrate(f, ta, tb, y, 10);
      ta = tb;
    }
  }
  return r;
}

// valve.delay free: a 1.4 ms delay (not a whole number of samples) comes back from a start of
// 0, where the held command's switching instants carry the delay's right derivative, within
// 0.5 % and 4 sigma, with the valve pair.
TEST(ValveFitTest, FitsASubSampleDelayFromZero) {
  const double delay = 1.4e-3;
  const FitRecord log = SpoolLogDelayed(TrueValve(delay), delay, 3);
  const std::vector<ParamId> free = {ParamId::kValveFrequency, ParamId::kValveDamping,
                                     ParamId::kValveDelay};
  const OutputErrorResult r = ValveFit({log}, Start(255.0, 0.6, 0.0), free, {});
  ASSERT_TRUE(r.converged) << r.termination;
  ASSERT_TRUE(r.covariance_ok);
  EXPECT_NEAR(r.plant.valve.delay / delay, 1.0, 5e-3);
  EXPECT_LT(std::fabs(r.plant.valve.delay - delay), 4.0 * std::sqrt(r.covariance(2, 2)));
  EXPECT_NEAR(r.plant.valve.natural_frequency / kTrueFrequency, 1.0, 3e-3);
  EXPECT_NEAR(r.x.rms / kNoise, 1.0, 0.05);
}

// The score test of a fixed delay of 0 on that log points to it (a large positive step), and
// on a log without a delay it does not.
TEST(ValveFitTest, ScoreTestOfTheDelay) {
  OutputErrorOptions o;
  o.score_candidates = {ParamId::kValveDelay};
  o.score_bandwidth_s = 0.02;
  const double delay = 1.4e-3;
  const FitRecord late = SpoolLogDelayed(TrueValve(delay), delay, 4);
  const OutputErrorResult r = ValveFit({late}, Start(255.0, 0.6, 0.0), kValvePair, o);
  ASSERT_EQ(r.scores.size(), 1u);
  EXPECT_GT(r.scores[0].step, 0.0);
  EXPECT_GT(r.scores[0].z, 10.0);
  const FitRecord on_time = SpoolLogDelayed(TrueValve(0.0), 0.0, 4);
  const OutputErrorResult r0 = ValveFit({on_time}, Start(255.0, 0.6, 0.0), kValvePair, o);
  ASSERT_EQ(r0.scores.size(), 1u);
  EXPECT_LT(std::fabs(r0.scores[0].z), 3.5);
}

}  // namespace
}  // namespace hydtune
