// Time signals: every analytic derivative 1..5 against a sixth-order central difference of the
// one below it (so the chain value -> s' -> ... -> s^(5) is checked link by link), the smooth
// step's C^5 start at t0 and its final value, sum / held semantics, the chirp's instantaneous
// frequency, and the SineFrequency / IsConstant flags the metrics rely on. The sampled signal
// (MakeSpline; MakeInterpolated is the "csv" signal): a natural spline of degree 7 with knots at
// the samples, C^6, so the backstepping law's reference derivatives 1..5 are analytic and
// continuous.
#include "core/signals.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <numbers>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "core/errors.h"

namespace hydtune {
namespace {

constexpr double kPi = std::numbers::pi;

// d/dt of component k of s at t, sixth-order central difference (error O(h^6)).
double CentralDifference(const Signal& s, int k, double t, double h) {
  auto f = [&](double tt) { return k == 0 ? s.Value(tt) : s.Eval(tt)[k]; };
  return (-f(t - 3 * h) + 9 * f(t - 2 * h) - 45 * f(t - h) + 45 * f(t + h) - 9 * f(t + 2 * h) +
          f(t + 3 * h)) /
         (60 * h);
}

// For k = 0..4: Eval(t)[k+1] matches the difference of Value (k = 0) or Eval(t)[k], relative to
// `scale * rate^(k+1)` (the size of the (k+1)-th derivative), and Eval(t)[0] == Value(t).
void ExpectDerivativeChain(const Signal& s, double t, double h, double scale, double rate,
                           double rel_tol, const std::string& what) {
  const SignalSample e = s.Eval(t);
  EXPECT_NEAR(e[0], s.Value(t), 1e-14 * std::max(1.0, std::abs(e[0]))) << what << " t=" << t;
  double size = scale;
  for (int k = 0; k + 1 < kSignalOrder; ++k) {
    size *= rate;
    const double fd = CentralDifference(s, k, t, h);
    EXPECT_NEAR(e[k + 1], fd, rel_tol * size)
        << what << ": derivative " << k + 1 << " at t = " << t;
  }
}

TEST(Signals, SineDerivativesMatchFiniteDifferences) {
  const double a = 0.01, f = 6.0, w = 2 * kPi * f;
  const auto s = MakeSine(a, f, 0.3, 0.15);
  for (double t : {0.0, 0.013, 0.1, 0.377, 1.234})
    ExpectDerivativeChain(*s, t, 1e-3 / w, a, w, 1e-8, "sine");
  // The closed form: s^(k) = a w^k sin(w t + phase + k pi / 2).
  const SignalSample e = s->Eval(0.05);
  for (int k = 1; k < kSignalOrder; ++k)
    EXPECT_NEAR(e[k], a * std::pow(w, k) * std::sin(w * 0.05 + 0.3 + k * kPi / 2),
                1e-12 * a * std::pow(w, k));
  EXPECT_NEAR(e[0], 0.15 + a * std::sin(w * 0.05 + 0.3), 1e-15);
}

TEST(Signals, SmoothStepDerivativesMatchFiniteDifferences) {
  const double t0 = 0.1, a = 0.02, w = 50.0;
  for (int order : {kSmoothStepMinOrder, kSmoothStepOrder, kSmoothStepMaxOrder}) {
    const auto s = MakeSmoothStep(t0, a, w, order);
    // Away from t0 (the stencil stays on one side of it) and over the whole rise.
    for (double tau : {0.004, 0.02, 0.07, 0.15, 0.4})
      ExpectDerivativeChain(*s, t0 + tau, 1e-4, a, w, 1e-9,
                            "smooth step order " + std::to_string(order));
  }
}

// The step response of (w/(s+w))^n: its first derivative is a times the Erlang density
// w^n tau^(n-1) e^(-w tau) / (n-1)!.
TEST(Signals, SmoothStepFirstDerivativeIsTheErlangDensity) {
  const double t0 = 0.2, a = -0.03, w = 60.0;
  const int n = 7;
  const auto s = MakeSmoothStep(t0, a, w, n);
  for (double tau : {0.01, 0.05, n / w, 0.3}) {
    const double erlang = std::pow(w, n) * std::pow(tau, n - 1) * std::exp(-w * tau) /
                          std::tgamma(static_cast<double>(n));
    EXPECT_NEAR(s->Eval(t0 + tau)[1], a * erlang, 1e-12 * std::abs(a) * w) << tau;
  }
}

// C^(n-1) at t0: zero before it, and each derivative k <= 5 starts as a w^n tau^(n-k)/(n-k)!,
// so all of 0..5 tend to 0 as tau -> 0+: continuous across t0 even at the minimum order 6.
TEST(Signals, SmoothStepIsC5AtItsStartTime) {
  const double t0 = 0.1, a = 0.02, w = 50.0;
  for (int order : {kSmoothStepMinOrder, kSmoothStepOrder}) {
    const auto s = MakeSmoothStep(t0, a, w, order);
    for (double t : {t0 - 1.0, t0 - 1e-9, t0}) {
      const SignalSample e = s->Eval(t);
      for (int k = 0; k < kSignalOrder; ++k) EXPECT_EQ(e[k], 0.0) << "order " << order << " k " << k;
    }
    const double tau = 2e-6;  // w tau = 1e-4
    const SignalSample e = s->Eval(t0 + tau);
    for (int k = 0; k < kSignalOrder; ++k) {
      const double leading = a * std::pow(w, order) * std::pow(tau, order - k) /
                             std::tgamma(static_cast<double>(order - k + 1));
      // The value is 1 - (a sum near 1): only its smallness is checked, to rounding.
      EXPECT_NEAR(e[k], leading, k == 0 ? 1e-15 * std::abs(a) : 1e-3 * std::abs(leading))
          << "order " << order << " k " << k;
      // ... which is small against the derivative's size a w^k: the jump across t0 vanishes.
      EXPECT_LT(std::abs(e[k]), 1e-3 * std::abs(a) * std::pow(w, k)) << "order " << order;
    }
  }
}

TEST(Signals, SmoothStepRisesMonotonicallyToItsAmplitude) {
  const double t0 = 0.05, a = 0.02, w = 50.0;
  const auto s = MakeSmoothStep(t0, a, w, kSmoothStepOrder);
  double prev = 0.0;
  for (double t = t0; t < t0 + 1.0; t += 1e-3) {
    const double v = s->Value(t);
    EXPECT_GE(v, prev) << t;
    EXPECT_LE(v, a) << t;
    prev = v;
  }
  EXPECT_NEAR(s->Value(t0 + 2.0), a, 1e-15);  // w tau = 100
  const SignalSample late = s->Eval(t0 + 2.0);
  for (int k = 1; k < kSignalOrder; ++k) EXPECT_NEAR(late[k], 0.0, 1e-20 * std::pow(w, k));
  // Half way up: the median of Erlang(n = 7, w) is near (n - 1/3) / w.
  EXPECT_NEAR(s->Value(t0 + (kSmoothStepOrder - 1.0 / 3.0) / w), 0.5 * a, 0.01 * a);
}

TEST(Signals, ChirpDerivativesMatchFiniteDifferences) {
  const double a = 0.005, f0 = 1.0, f1 = 20.0, T = 2.0;
  const auto s = MakeChirp(a, f0, f1, T, 0.1);
  for (double t : {0.0, 0.31, 1.0, 1.7, 2.5, 3.1}) {
    const double w = 2 * kPi * (t < T ? f0 + (f1 - f0) * t / T : f1);
    ExpectDerivativeChain(*s, t, 1e-3 / (2 * kPi * f1), a, w + 2 * kPi, 1e-7, "chirp");
  }
}

// y = off + a sin(phi): phi' = |y'| / sqrt(a^2 - (y - off)^2), away from the peaks. The
// instantaneous frequency phi' / 2 pi sweeps linearly f0 -> f1 over the duration, then stays.
TEST(Signals, ChirpInstantaneousFrequencySweepsLinearlyThenHolds) {
  const double a = 0.005, f0 = 2.0, f1 = 12.0, T = 1.5, off = 0.1;
  const auto s = MakeChirp(a, f0, f1, T, off);
  int checked = 0;
  for (double t = 0.0; t < 2.5; t += 0.0137) {
    const SignalSample e = s->Eval(t);
    const double y = e[0] - off;
    if (std::abs(y) > 0.7 * a) continue;  // near a peak cos(phi) ~ 0: ill-conditioned
    const double f = std::abs(e[1]) / std::sqrt(a * a - y * y) / (2 * kPi);
    const double expected = t <= T ? f0 + (f1 - f0) * t / T : f1;
    EXPECT_NEAR(f, expected, 1e-9 * f1) << t;
    ++checked;
  }
  EXPECT_GT(checked, 80);
  EXPECT_NEAR(s->Value(0.0), off, 1e-15);  // starts at phase 0
  // Value and slope are continuous where the sweep ends.
  const SignalSample before = s->Eval(T - 1e-9), after = s->Eval(T + 1e-9);
  EXPECT_NEAR(before[0], after[0], 1e-8 * a * 2 * kPi * f1);
  EXPECT_NEAR(before[1], after[1], 1e-6 * a * 2 * kPi * f1);
  // After the sweep it is a sine at f1: the value repeats with period 1 / f1.
  EXPECT_NEAR(s->Value(T + 0.3), s->Value(T + 0.3 + 1.0 / f1), 1e-12);
  EXPECT_EQ(s->SineFrequency(), std::nullopt);
  EXPECT_FALSE(s->IsConstant());
}

TEST(Signals, SumAddsValuesAndEveryDerivative) {
  std::vector<std::unique_ptr<Signal>> terms;
  terms.push_back(MakeSine(0.01, 3.0, 0.2, 0.0));
  terms.push_back(MakeSmoothStep(0.05, 0.02, 50.0, 7));
  terms.push_back(MakeConstant(1.5));
  const auto a = MakeSine(0.01, 3.0, 0.2, 0.0), b = MakeSmoothStep(0.05, 0.02, 50.0, 7);
  const auto sum = MakeSum(std::move(terms));
  const auto copy = sum->Clone();
  for (double t : {0.0, 0.06, 0.2, 0.9}) {
    const SignalSample ea = a->Eval(t), eb = b->Eval(t), es = sum->Eval(t), ec = copy->Eval(t);
    EXPECT_DOUBLE_EQ(es[0], ea[0] + eb[0] + 1.5);
    EXPECT_DOUBLE_EQ(sum->Value(t), ea[0] + eb[0] + 1.5);
    for (int k = 1; k < kSignalOrder; ++k) EXPECT_DOUBLE_EQ(es[k], ea[k] + eb[k]) << k;
    for (int k = 0; k < kSignalOrder; ++k) EXPECT_EQ(ec[k], es[k]) << k;
  }
  EXPECT_EQ(MakeSum({})->Value(0.3), 0.0);
}

TEST(Signals, HeldHoldsEachValueUntilTheNextSample) {
  const auto s = MakeHeld({0.0, 0.1, 0.3}, {10.0, 20.0, 30.0});
  EXPECT_EQ(s->Value(-1.0), 10.0);  // before the first sample: the first value
  EXPECT_EQ(s->Value(0.0), 10.0);
  EXPECT_EQ(s->Value(0.0999), 10.0);
  EXPECT_EQ(s->Value(0.1), 20.0);  // a sample instant takes the new value
  EXPECT_EQ(s->Value(0.2999), 20.0);
  EXPECT_EQ(s->Value(0.3), 30.0);
  EXPECT_EQ(s->Value(7.0), 30.0);
  const SignalSample e = s->Eval(0.15);
  EXPECT_EQ(e[0], 20.0);
  for (int k = 1; k < kSignalOrder; ++k) EXPECT_EQ(e[k], 0.0);
  EXPECT_EQ(s->Clone()->Value(0.2), 20.0);
}

// The csv signal passes through its samples and holds the end values outside them, with zero
// derivatives (the spline's own tests are the Spline suite below).
TEST(Signals, InterpolatedPassesTheSamplesAndClampsAtTheEnds) {
  const auto s = MakeInterpolated({1.0, 2.0, 4.0}, {0.0, 3.0, -1.0});
  // Outside the samples the spline's end values are held (the samples' values to rounding).
  EXPECT_NEAR(s->Value(0.0), 0.0, 1e-14);
  EXPECT_NEAR(s->Value(9.0), -1.0, 1e-14);
  EXPECT_EQ(s->Value(0.0), s->Value(1.0));
  EXPECT_EQ(s->Value(9.0), s->Value(4.0));
  for (int k = 1; k < kSignalOrder; ++k) {
    EXPECT_EQ(s->Eval(0.0)[k], 0.0) << k;
    EXPECT_EQ(s->Eval(9.0)[k], 0.0) << k;
  }
  EXPECT_NEAR(s->Value(1.0), 0.0, 1e-14);
  EXPECT_NEAR(s->Value(2.0), 3.0, 1e-14);
  EXPECT_NEAR(s->Value(4.0), -1.0, 1e-14);
  EXPECT_EQ(s->Clone()->Value(3.0), s->Value(3.0));
}

TEST(Signals, SineFrequencyAndIsConstantFlags) {
  EXPECT_TRUE(MakeConstant(2.0)->IsConstant());
  EXPECT_EQ(MakeConstant(2.0)->SineFrequency(), std::nullopt);
  EXPECT_EQ(MakeSine(0.01, 6.0, 0.0, 0.1)->SineFrequency(), 6.0);
  EXPECT_FALSE(MakeSine(0.01, 6.0, 0.0, 0.1)->IsConstant());
  // A zero-amplitude sine is a constant, not a sinusoid.
  EXPECT_TRUE(MakeSine(0.0, 6.0, 0.0, 0.1)->IsConstant());
  EXPECT_EQ(MakeSine(0.0, 6.0, 0.0, 0.1)->SineFrequency(), std::nullopt);
  EXPECT_FALSE(MakeSmoothStep(0.0, 1.0, 50.0, 7)->IsConstant());
  EXPECT_EQ(MakeSmoothStep(0.0, 1.0, 50.0, 7)->SineFrequency(), std::nullopt);
  EXPECT_FALSE(MakeHeld({0.0}, {1.0})->IsConstant());  // not known to be constant

  auto sum = [](auto... s) {
    std::vector<std::unique_ptr<Signal>> v;
    (v.push_back(std::move(s)), ...);
    return MakeSum(std::move(v));
  };
  // A sine plus constants is still a single sinusoid (the phase-lag metric applies) ...
  const auto sine_plus_offset = sum(MakeSine(0.01, 4.0, 0.0, 0.0), MakeConstant(1.52));
  EXPECT_EQ(sine_plus_offset->SineFrequency(), 4.0);
  EXPECT_FALSE(sine_plus_offset->IsConstant());
  EXPECT_EQ(sine_plus_offset->Clone()->SineFrequency(), 4.0);
  // ... two sines (even of one frequency) or a sine plus a step are not.
  EXPECT_EQ(sum(MakeSine(0.01, 4.0, 0.0, 0.0), MakeSine(0.01, 7.0, 0.0, 0.0))->SineFrequency(),
            std::nullopt);
  EXPECT_EQ(sum(MakeSine(0.01, 4.0, 0.0, 0.0), MakeSine(0.02, 4.0, 1.0, 0.0))->SineFrequency(),
            std::nullopt);
  EXPECT_EQ(sum(MakeSine(0.01, 4.0, 0.0, 0.0), MakeSmoothStep(0.0, 1.0, 50.0, 7))->SineFrequency(),
            std::nullopt);
  EXPECT_TRUE(sum(MakeConstant(1.0), MakeConstant(2.0), MakeSine(0.0, 3.0, 0.0, 0.0))->IsConstant());
  EXPECT_FALSE(sum(MakeConstant(1.0), MakeSine(0.01, 3.0, 0.0, 0.0))->IsConstant());
  // A sine inside a sum inside a sum.
  EXPECT_EQ(sum(sum(MakeSine(0.01, 5.0, 0.0, 0.0), MakeConstant(1.0)), MakeConstant(2.0))
                ->SineFrequency(),
            5.0);
}

// The sampled signal: a natural spline of degree 7 through the samples (MakeSpline).

struct Samples {
  std::vector<double> t, v;
};

// n samples of offset + a sin(w t + ph) every h (jittered by up to `jitter` h).
Samples Sine(int n, double h, double a, double w, double ph, double offset, double jitter = 0.0) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  Samples s;
  for (int i = 0; i < n; ++i) {
    const double t = i * h + (i > 0 && i + 1 < n ? jitter * h * U(rng) : 0.0);
    s.t.push_back(t);
    s.v.push_back(offset + a * std::sin(w * t + ph));
  }
  return s;
}

// The k-th derivative of offset + a sin(w t + ph).
double SineDerivative(int k, double t, double a, double w, double ph, double offset) {
  return (k == 0 ? offset : 0.0) + a * std::pow(w, k) * std::sin(w * t + ph + k * kPi / 2);
}

TEST(Spline, PassesThroughTheSamples) {
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  Samples s = Sine(300, 2e-3, 0.01, 2 * kPi * 3, 0.3, 0.15, 0.3);  // irregular times
  for (double& v : s.v) v += 1e-4 * U(rng);                        // and rough values
  const auto sig = MakeInterpolated(s.t, s.v);
  for (std::size_t i = 0; i < s.t.size(); ++i)
    EXPECT_NEAR(sig->Eval(s.t[i])[0], s.v[i], 1e-13) << i;
  for (double t = -0.1; t < 0.7; t += 0.77e-3) EXPECT_EQ(sig->Value(t), sig->Eval(t)[0]) << t;
}

// Interpolation error of a degree-7 spline: O(h^(8-k)) in the k-th derivative. At 1 kHz a 6 Hz
// sine has w h = 0.038, so the 5th derivative is good to about (w h)^3.
TEST(Spline, DerivativesOfASineMatchTheAnalyticOnes) {
  const double a = 0.01, w = 2 * kPi * 6, ph = 0.4, off = 0.15, h = 1e-3;
  const Samples s = Sine(1001, h, a, w, ph, off);
  const auto sig = MakeInterpolated(s.t, s.v);
  double worst[kSignalOrder] = {};
  for (double t = 0.1; t < 0.9; t += 0.37e-3) {  // between knots, away from the ends
    const SignalSample y = sig->Eval(t);
    for (int k = 0; k < kSignalOrder; ++k)
      worst[k] = std::max(worst[k], std::abs(y[k] - SineDerivative(k, t, a, w, ph, off)) /
                                        (a * std::pow(w, k)));
  }
  const double tol[kSignalOrder] = {1e-11, 1e-10, 1e-8, 1e-7, 3e-6, 3e-5};
  for (int k = 0; k < kSignalOrder; ++k) {
    std::printf("6 Hz sine at 1 kHz: derivative %d relative error %.2e\n", k, worst[k]);
    EXPECT_LT(worst[k], tol[k]) << "derivative " << k;
  }
}

// C^6: derivatives 0..5 (all that Eval gives) agree on both sides of every knot, to rounding,
// even for rough data, where the old linear interpolation's slope jumped.
TEST(Spline, DerivativesUpToTheFifthAreContinuousAtTheKnots) {
  std::mt19937_64 rng(2);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  Samples s;
  for (int i = 0; i < 200; ++i) {
    s.t.push_back(i * 1e-3 + (i > 0 ? 2e-4 * U(rng) : 0.0));
    s.v.push_back(U(rng));
  }
  const auto sig = MakeInterpolated(s.t, s.v);
  double scale[kSignalOrder] = {};
  for (double t = s.t.front(); t < s.t.back(); t += 1e-5) {
    const SignalSample y = sig->Eval(t);
    for (int k = 0; k < kSignalOrder; ++k) scale[k] = std::max(scale[k], std::abs(y[k]));
  }
  for (std::size_t i = 1; i + 1 < s.t.size(); ++i) {
    const double dt = 1e-12;
    const SignalSample lo = sig->Eval(s.t[i] - dt), hi = sig->Eval(s.t[i] + dt);
    for (int k = 0; k < kSignalOrder; ++k) {
      const double next = k + 1 < kSignalOrder ? scale[k + 1] : scale[k] * 1e4;  // |f^(k+1)| bound
      EXPECT_LE(std::abs(hi[k] - lo[k]), 1e-9 * scale[k] + 2 * dt * next) << "knot " << i << " derivative " << k;
    }
  }
}

// The natural end conditions: f'''' = f^(5) = 0 at both ends (and f^(6), not returned by Eval).
TEST(Spline, NaturalEndConditions) {
  const Samples s = Sine(200, 1e-3, 0.01, 2 * kPi * 4, 0.2, 0.0);
  const auto sig = MakeInterpolated(s.t, s.v);
  const double a = 0.01, w = 2 * kPi * 4;
  for (double t : {s.t.front() + 1e-12, s.t.back() - 1e-12}) {
    const SignalSample y = sig->Eval(t);
    // Zero to rounding, which the k-th derivative amplifies by about (1/h)^k.
    EXPECT_LT(std::abs(y[4]), 1e-5 * a * std::pow(w, 4)) << t;
    EXPECT_LT(std::abs(y[5]), 1e-3 * a * std::pow(w, 5)) << t;
  }
  // Outside, the end values are held.
  EXPECT_NEAR(sig->Eval(-1.0)[0], s.v.front(), 1e-15);
  for (int k = 1; k < kSignalOrder; ++k) EXPECT_EQ(sig->Eval(-1.0)[k], 0.0);
  EXPECT_NEAR(sig->Eval(10.0)[0], s.v.back(), 1e-15);
  EXPECT_EQ(sig->Eval(10.0)[1], 0.0);
}

TEST(Spline, FewerThanFourSamplesGiveThePolynomialThroughThem) {
  const auto one = MakeInterpolated({0.5}, {2.0});
  EXPECT_EQ(one->Eval(0.0), (SignalSample{2.0, 0, 0, 0, 0, 0}));
  EXPECT_EQ(one->Eval(1.0), (SignalSample{2.0, 0, 0, 0, 0, 0}));
  const auto two = MakeInterpolated({0.0, 2.0}, {1.0, 5.0});
  const SignalSample y2 = two->Eval(0.5);
  EXPECT_NEAR(y2[0], 2.0, 1e-14);
  EXPECT_NEAR(y2[1], 2.0, 1e-14);
  for (int k = 2; k < kSignalOrder; ++k) EXPECT_NEAR(y2[k], 0.0, 1e-12) << k;
  const auto three = MakeInterpolated({0.0, 1.0, 3.0}, {0.0, 1.0, 9.0});  // t^2
  const SignalSample y3 = three->Eval(2.0);
  EXPECT_NEAR(y3[0], 4.0, 1e-12);
  EXPECT_NEAR(y3[1], 4.0, 1e-12);
  EXPECT_NEAR(y3[2], 2.0, 1e-12);
  for (int k = 3; k < kSignalOrder; ++k) EXPECT_NEAR(y3[k], 0.0, 1e-10) << k;
}

// A degree <= 3 polynomial is its own natural septic interpolant (f'''' = 0 everywhere).
TEST(Spline, ReproducesCubics) {
  std::vector<double> t, v;
  for (int i = 0; i < 50; ++i) {
    const double x = 0.1 * i + 0.03 * std::sin(i);
    t.push_back(x);
    v.push_back(1.0 - 2.0 * x + 0.5 * x * x - 0.25 * x * x * x);
  }
  const auto sig = MakeInterpolated(t, v);
  for (double x = 0.05; x < 4.85; x += 0.0731) {
    const SignalSample y = sig->Eval(x);
    EXPECT_NEAR(y[0], 1.0 - 2.0 * x + 0.5 * x * x - 0.25 * x * x * x, 1e-11);
    EXPECT_NEAR(y[1], -2.0 + x - 0.75 * x * x, 1e-10);
    EXPECT_NEAR(y[2], 1.0 - 1.5 * x, 1e-8);
    EXPECT_NEAR(y[3], -1.5, 1e-7);
    EXPECT_NEAR(y[4], 0.0, 2e-6);  // rounding of values up to 30, amplified by (1/h)^4 = 1e4
  }
}

TEST(Spline, RejectsTimesThatDoNotIncrease) {
  EXPECT_THROW(MakeInterpolated({0.0, 1.0, 1.0, 2.0}, {0, 0, 0, 0}), InputError);
  EXPECT_THROW(MakeInterpolated({0.0, 2.0, 1.0, 3.0}, {0, 0, 0, 0}), InputError);
  EXPECT_THROW(MakeInterpolated({}, {}), InputError);
}

// smoothing_time tau: on uniform samples the smoothing spline is the zero-phase low-pass
// 1 / (1 + (w tau)^8). The gain of a sine at w is read off the middle of a long record.
TEST(Spline, SmoothingTimeIsTheCornerOfAnEighthOrderLowPass) {
  const double h = 1e-3, tau = 0.01;
  for (double wt : {0.5, 1.0, 1.5}) {
    const double w = wt / tau;
    const Samples s = Sine(3001, h, 1.0, w, 0.1, 0.0);
    const auto sig = MakeSpline(s.t, s.v, tau);
    double sc = 0.0, cc = 0.0, ss = 0.0, cs = 0.0;  // least squares gain and phase
    for (double t = 1.0; t < 2.0; t += 0.1e-3) {
      const double y = sig->Eval(t)[0], sn = std::sin(w * t + 0.1), cn = std::cos(w * t + 0.1);
      sc += y * sn;
      cc += y * cn;
      ss += sn * sn;
      cs += cn * cn;
    }
    const double in_phase = sc / ss, quadrature = cc / cs;
    const double expected = 1.0 / (1.0 + std::pow(wt, 8));
    std::printf("smoothing spline, tau = %.3g s: gain at w tau = %.1f: %.4f (1/(1+(w tau)^8) = "
                "%.4f), quadrature %.1e\n", tau, wt, in_phase, expected, quadrature);
    EXPECT_NEAR(in_phase, expected, 0.02 + 0.05 * expected) << wt;
    EXPECT_LT(std::abs(quadrature), 0.01) << wt;  // zero phase
  }
}

// Noisy samples of a slow sine: the smoothing spline's derivatives follow the sine's, the
// interpolating spline's are swamped by the noise.
TEST(Spline, SmoothingKeepsTheDerivativesOfNoisyDataUsable) {
  std::mt19937_64 rng(5);
  std::normal_distribution<double> noise(0.0, 1e-6);  // 1 um on a 10 mm, 2 Hz sine
  const double a = 0.01, w = 2 * kPi * 2, h = 1e-3;
  Samples s = Sine(2001, h, a, w, 0.0, 0.0);
  for (double& v : s.v) v += noise(rng);
  const auto raw = MakeInterpolated(s.t, s.v), smooth = MakeSpline(s.t, s.v, 0.02);
  double err_raw = 0.0, err_smooth = 0.0;
  for (double t = 0.5; t < 1.5; t += 0.31e-3) {
    const double truth = SineDerivative(3, t, a, w, 0.0, 0.0);
    err_raw = std::max(err_raw, std::abs(raw->Eval(t)[3] - truth));
    err_smooth = std::max(err_smooth, std::abs(smooth->Eval(t)[3] - truth));
  }
  const double scale = a * std::pow(w, 3);
  std::printf("third derivative of a noisy sine: interpolating %.2e, smoothing (tau 20 ms) %.2e "
              "of a w^3\n", err_raw / scale, err_smooth / scale);
  EXPECT_GT(err_raw, scale);
  EXPECT_LT(err_smooth, 0.05 * scale);
}

}  // namespace
}  // namespace hydtune
