#include "core/excitation.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <string>
#include <utility>

#include "core/errors.h"

namespace hydtune {
namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;

// r(s) = s^6 (462 - 1980 s + 3465 s^2 - 3080 s^3 + 1386 s^4 - 252 s^5), ascending powers.
constexpr std::array<double, 12> kRamp = {0, 0, 0, 0, 0, 0, 462, -1980, 3465, -3080, 1386, -252};

// The ramp r(t / T) and its time derivatives 0..5 at t.
SignalSample Ramp(double t, double T) {
  SignalSample out{};
  if (t <= 0.0) return out;
  if (t >= T) {
    out[0] = 1.0;
    return out;
  }
  const double s = t / T;
  std::array<double, 12> c = kRamp;
  double scale = 1.0;
  for (int k = 0; k < kSignalOrder; ++k, scale /= T) {
    double v = 0.0;
    for (std::size_t i = c.size(); i-- > 0;) v = v * s + c[i];
    out[k] = v * scale;
    for (std::size_t i = 0; i + 1 < c.size(); ++i) c[i] = c[i + 1] * static_cast<double>(i + 1);
    c.back() = 0.0;
  }
  return out;
}

class FadedMultisine final : public Signal {
 public:
  FadedMultisine(std::vector<SineComponent> c, double offset, double ramp)
      : c_(std::move(c)), offset_(offset), ramp_(ramp) {}
  SignalSample Eval(double t) const override {
    SignalSample f{};  // the sum of sines and its derivatives
    for (const SineComponent& c : c_) {
      const double w = kTwoPi * c.frequency_hz, ph = w * t + c.phase_rad;
      const double cyc[4] = {std::sin(ph), std::cos(ph), -std::sin(ph), -std::cos(ph)};
      double wk = c.amplitude;
      for (int k = 0; k < kSignalOrder; ++k, wk *= w) f[k] += wk * cyc[k % 4];
    }
    const SignalSample r = Ramp(t, ramp_);
    // Leibniz: (f r)^(n) = sum_j C(n, j) f^(n - j) r^(j).
    static constexpr int kBinomial[kSignalOrder][kSignalOrder] = {
        {1}, {1, 1}, {1, 2, 1}, {1, 3, 3, 1}, {1, 4, 6, 4, 1}, {1, 5, 10, 10, 5, 1}};
    SignalSample out{};
    for (int n = 0; n < kSignalOrder; ++n)
      for (int j = 0; j <= n; ++j) out[n] += kBinomial[n][j] * f[n - j] * r[j];
    out[0] += offset_;
    return out;
  }
  double Value(double t) const override {
    double f = 0.0;
    for (const SineComponent& c : c_)
      f += c.amplitude * std::sin(kTwoPi * c.frequency_hz * t + c.phase_rad);
    return offset_ + f * Ramp(t, ramp_)[0];
  }
  std::unique_ptr<Signal> Clone() const override {
    return std::make_unique<FadedMultisine>(*this);
  }

 private:
  std::vector<SineComponent> c_;
  double offset_, ramp_;
};

}  // namespace

std::unique_ptr<Signal> MakeFadedMultisine(std::vector<SineComponent> components, double offset,
                                           double ramp_s) {
  return std::make_unique<FadedMultisine>(std::move(components), offset, ramp_s);
}

std::vector<double> SchroederPhases(int n) {
  std::vector<double> phi(static_cast<std::size_t>(std::max(n, 0)));
  for (int k = 1; k <= n; ++k) phi[k - 1] = -std::numbers::pi * k * (k - 1) / n;
  return phi;
}

PlayedExcitation PlayExcitation(const ExcitationSamples& s) {
  const std::size_t n = s.t.size();
  if (n < 2 || s.reference.size() != n || s.dither.size() != n)
    throw InputError("excitation: expected columns t, reference and dither of the same length, "
                     "at least two samples");
  for (std::size_t i = 1; i < n; ++i)
    if (!(s.t[i] > s.t[i - 1]))
      throw InputError("excitation: t must be strictly increasing (sample " + std::to_string(i) +
                       ")");
  PlayedExcitation p;
  p.reference_ext = MakeInterpolated(s.t, s.reference);
  p.dither = MakeHeld(s.t, s.dither);
  return p;
}

}  // namespace hydtune
