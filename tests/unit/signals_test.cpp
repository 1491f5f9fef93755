// Time signals: every analytic derivative 1..5 against a sixth-order central difference of the
// one below it (so the chain value -> s' -> ... -> s^(5) is checked link by link), the smooth
// step's C^5 start at t0 and its final value, sum / held / interpolated semantics, the chirp's
// instantaneous frequency, and the SineFrequency / IsConstant flags the metrics rely on.
#include "core/signals.h"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <numbers>
#include <optional>
#include <string>
#include <vector>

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

TEST(Signals, InterpolatedIsLinearBetweenSamplesAndClampsAtTheEnds) {
  const auto s = MakeInterpolated({1.0, 2.0, 4.0}, {0.0, 3.0, -1.0});
  EXPECT_EQ(s->Value(0.0), 0.0);
  EXPECT_EQ(s->Eval(0.0)[1], 0.0);
  EXPECT_EQ(s->Value(9.0), -1.0);
  EXPECT_EQ(s->Eval(9.0)[1], 0.0);
  EXPECT_DOUBLE_EQ(s->Value(1.5), 1.5);
  EXPECT_DOUBLE_EQ(s->Eval(1.5)[1], 3.0);
  EXPECT_DOUBLE_EQ(s->Value(2.0), 3.0);
  EXPECT_DOUBLE_EQ(s->Value(3.0), 1.0);
  EXPECT_DOUBLE_EQ(s->Eval(3.5)[1], -2.0);
  EXPECT_DOUBLE_EQ(s->Value(3.5), 0.0);
  for (int k = 2; k < kSignalOrder; ++k) EXPECT_EQ(s->Eval(3.5)[k], 0.0);
  EXPECT_DOUBLE_EQ(s->Clone()->Value(3.0), 1.0);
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

}  // namespace
}  // namespace hydtune
