// Sensors: seeded Gaussian noise of the configured standard deviation, rounding to the
// quantisation step, reproducibility in the seed, independence of the channels' noise streams,
// the alpha-beta and difference velocity estimates (ramp tracking and noise gain), and any().
#include "core/sensors.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

namespace hydtune {
namespace {

constexpr double kDt = 1e-3;  // 1 kHz

State<double> Rest() { return {1.52, 0.0, 4.0e6, 1.0e-6, 0.0}; }

struct Stats {
  double mean = 0.0, sd = 0.0;
};
Stats Of(const std::vector<double>& v) {
  Stats s;
  for (double x : v) s.mean += x / v.size();
  for (double x : v) s.sd += (x - s.mean) * (x - s.mean) / (v.size() - 1);
  s.sd = std::sqrt(s.sd);
  return s;
}

TEST(Sensors, NoiseStandardDeviationMatchesTheConfig) {
  SensorsConfig c;
  c.x.noise = 2e-6;
  c.pc.noise = 5e3;
  c.ps.noise = 1e4;
  c.xv.noise = 1e-7;
  c.v.channel.noise = 3e-4;
  c.xv_dot.channel.noise = 2e-5;
  Sensors s(c, 42);
  const State<double> y = Rest();
  const double ps = 10e6;
  const int n = 20000;  // standard error of a sd: 0.5 %; of a mean: sd / 141
  std::vector<double> ex, epc, eps, exv, ev, exvd;
  for (int i = 0; i < n; ++i) {
    const Measurement m = s.Measure(y, ps, kDt);
    ex.push_back(m.x - y[kX]);
    epc.push_back(m.pc - y[kPc]);
    eps.push_back(m.ps - ps);
    exv.push_back(m.xv - y[kXv]);
    ev.push_back(m.v - y[kV]);
    exvd.push_back(m.xv_dot - y[kXvDot]);
  }
  const struct {
    const char* name;
    const std::vector<double>& e;
    double sd;
  } channels[] = {{"x", ex, c.x.noise},       {"pc", epc, c.pc.noise},
                  {"ps", eps, c.ps.noise},    {"xv", exv, c.xv.noise},
                  {"v", ev, c.v.channel.noise}, {"xv_dot", exvd, c.xv_dot.channel.noise}};
  for (const auto& ch : channels) {
    const Stats st = Of(ch.e);
    EXPECT_NEAR(st.mean, 0.0, 4.0 * ch.sd / std::sqrt(n)) << ch.name;
    EXPECT_NEAR(st.sd, ch.sd, 0.03 * ch.sd) << ch.name;
  }
  // The channels' noises are independent draws: correlation ~ N(0, 1/n).
  double cxy = 0.0;
  for (int i = 0; i < n; ++i) cxy += ex[i] * epc[i] / (n * c.x.noise * c.pc.noise);
  EXPECT_LT(std::abs(cxy), 4.0 / std::sqrt(n));
}

TEST(Sensors, NoNoiseAndNoQuantisationIsExact) {
  Sensors s(SensorsConfig{}, 3);
  const State<double> y = {1.5234567, 0.0123, 3.21e6, 2.5e-4, -0.001};
  const Measurement m = s.Measure(y, 9.9e6, kDt);
  EXPECT_EQ(m.x, y[kX]);
  EXPECT_EQ(m.v, y[kV]);
  EXPECT_EQ(m.pc, y[kPc]);
  EXPECT_EQ(m.ps, 9.9e6);
  EXPECT_EQ(m.xv, y[kXv]);
  EXPECT_EQ(m.xv_dot, y[kXvDot]);
}

TEST(Sensors, QuantisationRoundsToTheNearestStep) {
  SensorsConfig c;
  c.x.quantization = 1e-5;     // 10 um
  c.pc.quantization = 1e4;     // 10 kPa
  Sensors s(c, 1);
  State<double> y = Rest();
  y[kX] = 1.5234567;   // -> 1.52346
  y[kPc] = 4.123e6;    // -> 4.12e6
  Measurement m = s.Measure(y, 10e6, kDt);
  EXPECT_NEAR(m.x, 1.52346, 1e-12);
  EXPECT_NEAR(m.pc, 4.12e6, 1e-6);
  y[kX] = 1.5234549;   // -> 1.52345
  y[kPc] = 4.126e6;    // -> 4.13e6
  m = s.Measure(y, 10e6, kDt);
  EXPECT_NEAR(m.x, 1.52345, 1e-12);
  EXPECT_NEAR(m.pc, 4.13e6, 1e-6);
  // With noise too: every reading on the grid, within half a step of the noisy value's grid.
  c.x.noise = 3e-5;
  Sensors noisy(c, 9);
  for (int i = 0; i < 1000; ++i) {
    const double q = noisy.Measure(y, 10e6, kDt).x / c.x.quantization;
    EXPECT_NEAR(q, std::round(q), 1e-6) << i;
  }
}

TEST(Sensors, SameSeedSameSequenceAndAnotherSeedAnother) {
  SensorsConfig c;
  c.x.noise = 1e-6;
  c.pc.noise = 1e4;
  Sensors a(c, 7), b(c, 7), other(c, 8);
  int differ = 0;
  for (int i = 0; i < 100; ++i) {
    const Measurement ma = a.Measure(Rest(), 10e6, kDt), mb = b.Measure(Rest(), 10e6, kDt),
                      mo = other.Measure(Rest(), 10e6, kDt);
    EXPECT_EQ(ma.x, mb.x);
    EXPECT_EQ(ma.pc, mb.pc);
    differ += ma.x != mo.x;
  }
  EXPECT_EQ(differ, 100);
}

// The code draws for every channel, noisy or not: turning on noise or quantisation on one
// channel leaves the other channels' noise sequences as they were.
TEST(Sensors, EnablingOneChannelDoesNotShiftAnothersNoise) {
  SensorsConfig base;
  base.x.noise = 1e-6;
  SensorsConfig more = base;
  more.pc.noise = 2e4;
  more.ps.quantization = 1e5;
  more.xv.noise = 1e-7;
  more.v.channel.noise = 1e-3;
  Sensors a(base, 11), b(more, 11);
  for (int i = 0; i < 200; ++i) {
    const Measurement ma = a.Measure(Rest(), 10e6, kDt), mb = b.Measure(Rest(), 10e6, kDt);
    ASSERT_EQ(ma.x, mb.x) << "sample " << i;
    EXPECT_NE(mb.pc, Rest()[kPc]);
  }
}

// The same promise for the velocity source: a "true" velocity, an estimate ("alpha_beta",
// "difference") and "none" each take one draw, so switching v.source leaves the position and
// pressure noise of every later sample unchanged under the same seed.
TEST(Sensors, ChoosingAVelocityEstimateDoesNotShiftThePositionNoise) {
  SensorsConfig sensed;
  sensed.x.noise = 1e-6;
  sensed.pc.noise = 1e4;
  for (const char* source : {"alpha_beta", "difference", "none"}) {
    SensorsConfig estimated = sensed;
    estimated.v.source = source;
    estimated.xv_dot.source = source;
    Sensors a(sensed, 5), b(estimated, 5);
    for (int i = 0; i < 50; ++i) {
      const Measurement ma = a.Measure(Rest(), 10e6, kDt), mb = b.Measure(Rest(), 10e6, kDt);
      ASSERT_EQ(ma.x, mb.x) << source << " sample " << i;
      ASSERT_EQ(ma.pc, mb.pc) << source << " sample " << i;
    }
  }
}

// A ramp x = x0 + r t: the backward difference gives r from the second sample on; the
// alpha-beta filter (a type-2 tracker) converges to r with no steady-state lag. Both start at
// rest (rate 0 at the first sample). The spool velocity estimate works the same on x_v.
TEST(Sensors, VelocityEstimatesOfARampConvergeToTheSlope) {
  const double r = 0.05, rv = -2e-3;  // [m/s]
  for (const char* source : {"difference", "alpha_beta"}) {
    SensorsConfig c;
    c.v.source = source;
    c.xv_dot.source = source;
    Sensors s(c, 1);
    double v_last = 0.0, xvd_last = 0.0;
    for (int i = 0; i < 400; ++i) {
      State<double> y = Rest();
      y[kX] += r * i * kDt;
      y[kV] = 123.0;  // an estimate must not see the true velocity
      y[kXv] += rv * i * kDt;
      y[kXvDot] = 456.0;
      const Measurement m = s.Measure(y, 10e6, kDt);
      if (i == 0) {
        EXPECT_EQ(m.v, 0.0) << source;
        EXPECT_EQ(m.xv_dot, 0.0) << source;
      }
      if (std::string(source) == "difference" && i > 0) {
        EXPECT_NEAR(m.v, r, 1e-9) << i;
        EXPECT_NEAR(m.xv_dot, rv, 1e-9) << i;
      }
      v_last = m.v;
      xvd_last = m.xv_dot;
    }
    EXPECT_NEAR(v_last, r, 1e-6 * r) << source;
    EXPECT_NEAR(xvd_last, rv, 1e-6 * std::abs(rv)) << source;
  }
}

// Position noise sigma through the rate estimates: the backward difference has sd
// sqrt(2) sigma / T; the alpha-beta filter's steady-state velocity variance is
// 2 beta^2 / (alpha (4 - 2 alpha - beta)) (sigma / T)^2 (Kalata 1984): 0.117 sigma / T at the
// default alpha 0.5, beta 0.1.
TEST(Sensors, VelocityEstimateNoiseFollowsTheFilterGain) {
  const double sigma = 1e-6;
  const int n = 40000, skip = 500;
  for (const char* source : {"difference", "alpha_beta"}) {
    SensorsConfig c;
    c.x.noise = sigma;
    c.v.source = source;
    Sensors s(c, 2024);
    std::vector<double> v;
    for (int i = 0; i < n; ++i) {
      const double m = s.Measure(Rest(), 10e6, kDt).v;
      if (i >= skip) v.push_back(m);
    }
    const double a = c.v.alpha, b = c.v.beta;
    const double expected = std::string(source) == "difference"
                                ? std::sqrt(2.0) * sigma / kDt
                                : std::sqrt(2 * b * b / (a * (4 - 2 * a - b))) * sigma / kDt;
    const Stats st = Of(v);
    EXPECT_NEAR(st.mean, 0.0, 0.05 * expected) << source;
    EXPECT_NEAR(st.sd, expected, 0.04 * expected) << source;
  }
}

TEST(Sensors, AnyFlagsEveryNoiseQuantisationOrEstimate) {
  EXPECT_FALSE(SensorsConfig{}.any());
  using Edit = void (*)(SensorsConfig&);
  const Edit edits[] = {
      [](SensorsConfig& c) { c.x.noise = 1e-9; },
      [](SensorsConfig& c) { c.x.quantization = 1e-9; },
      [](SensorsConfig& c) { c.pc.noise = 1.0; },
      [](SensorsConfig& c) { c.pc.quantization = 1.0; },
      [](SensorsConfig& c) { c.ps.noise = 1.0; },
      [](SensorsConfig& c) { c.ps.quantization = 1.0; },
      [](SensorsConfig& c) { c.xv.noise = 1e-9; },
      [](SensorsConfig& c) { c.xv.quantization = 1e-9; },
      [](SensorsConfig& c) { c.v.source = "alpha_beta"; },
      [](SensorsConfig& c) { c.v.source = "difference"; },
      [](SensorsConfig& c) { c.v.channel.noise = 1e-6; },
      [](SensorsConfig& c) { c.v.channel.quantization = 1e-6; },
      [](SensorsConfig& c) { c.xv_dot.source = "alpha_beta"; },
      [](SensorsConfig& c) { c.xv_dot.source = "difference"; },
      [](SensorsConfig& c) { c.xv_dot.channel.noise = 1e-6; },
      [](SensorsConfig& c) { c.xv_dot.channel.quantization = 1e-6; },
  };
  int i = 0;
  for (Edit e : edits) {
    SensorsConfig c;
    e(c);
    EXPECT_TRUE(c.any()) << "edit " << i++;
  }
  // Changing only the (unused) alpha-beta gains of a sensed velocity is not a sensor effect.
  SensorsConfig gains;
  gains.v.alpha = 0.3;
  gains.v.beta = 0.05;
  EXPECT_FALSE(gains.any());
}

}  // namespace
}  // namespace hydtune
