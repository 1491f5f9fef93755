#include "core/signals.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <utility>

#include "core/errors.h"
#include "hydtune/dual.h"

namespace hydtune {
namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;

class Constant final : public Signal {
 public:
  explicit Constant(double v) : v_(v) {}
  SignalSample Eval(double) const override { return {v_, 0, 0, 0, 0, 0}; }
  double Value(double) const override { return v_; }
  std::unique_ptr<Signal> Clone() const override { return std::make_unique<Constant>(*this); }
  bool IsConstant() const override { return true; }

 private:
  double v_;
};

class Sine final : public Signal {
 public:
  Sine(double a, double f, double ph, double off) : a_(a), f_(f), ph_(ph), off_(off) {}
  SignalSample Eval(double t) const override {
    const double w = kTwoPi * f_;
    const double s = std::sin(w * t + ph_), c = std::cos(w * t + ph_);
    // d^k/dt^k sin = w^k sin(. + k pi/2): the cycle s, c, -s, -c.
    const double cyc[4] = {s, c, -s, -c};
    SignalSample out{};
    double wk = 1.0;
    for (int k = 0; k < kSignalOrder; ++k, wk *= w) out[k] = a_ * wk * cyc[k % 4];
    out[0] += off_;
    return out;
  }
  double Value(double t) const override { return off_ + a_ * std::sin(kTwoPi * f_ * t + ph_); }
  std::unique_ptr<Signal> Clone() const override { return std::make_unique<Sine>(*this); }
  std::optional<double> SineFrequency() const override {
    return a_ != 0.0 ? std::optional<double>(f_) : std::nullopt;
  }
  bool IsConstant() const override { return a_ == 0.0; }

 private:
  double a_, f_, ph_, off_;
};

// Step response of (w/(s+w))^n: y = A (1 - e^{-w tau} sum_{k<n} (w tau)^k / k!), tau = t - t0.
// Its derivative is A times the Erlang density w^n tau^{n-1} e^{-w tau}/(n-1)!; higher derivatives
// follow from d/dt [e^{-w tau} P(tau)] = e^{-w tau} (P' - w P) on the polynomial P.
class SmoothStep final : public Signal {
 public:
  SmoothStep(double t0, double a, double w, int n) : t0_(t0), a_(a), w_(w), n_(n) {
    std::vector<double> p(n, 0.0);  // P(tau) coefficients, ascending powers
    double fact = 1.0;
    for (int k = 1; k < n; ++k) fact *= k;
    p[n - 1] = std::pow(w, n) / fact;
    for (int j = 1; j < kSignalOrder; ++j) {
      polys_.push_back(p);
      std::vector<double> q(p.size(), 0.0);
      for (std::size_t i = 0; i < p.size(); ++i) {
        q[i] -= w * p[i];
        if (i > 0) q[i - 1] += i * p[i];
      }
      p = std::move(q);
    }
  }
  SignalSample Eval(double t) const override {
    SignalSample out{};
    const double tau = t - t0_;
    if (tau <= 0.0) return out;
    const double x = w_ * tau, e = std::exp(-x);
    double sum = 0.0, term = 1.0;
    for (int k = 0; k < n_; ++k) {
      sum += term;
      term *= x / (k + 1);
    }
    out[0] = a_ * (1.0 - e * sum);
    for (int j = 1; j < kSignalOrder; ++j) {
      const auto& p = polys_[j - 1];
      double v = 0.0;
      for (std::size_t i = p.size(); i-- > 0;) v = v * tau + p[i];
      out[j] = a_ * e * v;
    }
    return out;
  }
  std::unique_ptr<Signal> Clone() const override { return std::make_unique<SmoothStep>(*this); }

 private:
  double t0_, a_, w_;
  int n_;
  std::vector<std::vector<double>> polys_;  // P for derivatives 1..5
};

class Held final : public Signal {
 public:
  Held(std::vector<double> t, std::vector<double> v) : t_(std::move(t)), v_(std::move(v)) {}
  double Value(double t) const override {
    auto it = std::upper_bound(t_.begin(), t_.end(), t);
    const std::size_t i = it == t_.begin() ? 0 : static_cast<std::size_t>(it - t_.begin()) - 1;
    return v_[i];
  }
  SignalSample Eval(double t) const override { return {Value(t), 0, 0, 0, 0, 0}; }
  std::unique_ptr<Signal> Clone() const override { return std::make_unique<Held>(*this); }

 private:
  std::vector<double> t_, v_;
};

// Linear interpolation of a sampled column; first derivative from the segment slope.
class Interpolated final : public Signal {
 public:
  Interpolated(std::vector<double> t, std::vector<double> v) : t_(std::move(t)), v_(std::move(v)) {}
  SignalSample Eval(double t) const override {
    if (t <= t_.front()) return {v_.front(), 0, 0, 0, 0, 0};
    if (t >= t_.back()) return {v_.back(), 0, 0, 0, 0, 0};
    const std::size_t i =
        static_cast<std::size_t>(std::upper_bound(t_.begin(), t_.end(), t) - t_.begin()) - 1;
    const double slope = (v_[i + 1] - v_[i]) / (t_[i + 1] - t_[i]);
    return {v_[i] + slope * (t - t_[i]), slope, 0, 0, 0, 0};
  }
  std::unique_ptr<Signal> Clone() const override { return std::make_unique<Interpolated>(*this); }

 private:
  std::vector<double> t_, v_;
};

// Derivatives 0..5 of a templated scalar function of time through five nested duals.
template <int N>
struct Nest {
  using type = Dual<typename Nest<N - 1>::type>;
};
template <>
struct Nest<0> {
  using type = double;
};
template <int N>
typename Nest<N>::type SeedTime(double t) {
  if constexpr (N == 0) {
    return t;
  } else {
    return typename Nest<N>::type(SeedTime<N - 1>(t), typename Nest<N - 1>::type(1.0));
  }
}
// The k-th derivative is the coefficient of any k distinct epsilons: take .d at the k outer
// levels and .v below them.
template <int N>
double Coefficient(const typename Nest<N>::type& x, int k) {
  if constexpr (N == 0) {
    return x;
  } else {
    return k > 0 ? Coefficient<N - 1>(x.d, k - 1) : Coefficient<N - 1>(x.v, 0);
  }
}

// Linear chirp from f0 to f1 over [0, T], continuing at f1 afterwards.
class Chirp final : public Signal {
 public:
  Chirp(double a, double f0, double f1, double T, double off) : a_(a), f0_(f0), f1_(f1), T_(T), off_(off) {}
  SignalSample Eval(double t) const override {
    if (t > T_) {
      const double ph = kTwoPi * (f0_ * T_ + 0.5 * (f1_ - f0_) * T_);
      return Sine(a_, f1_, ph - kTwoPi * f1_ * T_, off_).Eval(t);
    }
    using std::sin;
    const auto tt = SeedTime<5>(t);
    const auto y = sin(kTwoPi * (f0_ * tt + (0.5 * (f1_ - f0_) / T_) * tt * tt));
    SignalSample out;
    for (int k = 0; k < kSignalOrder; ++k) out[k] = a_ * Coefficient<5>(y, k);
    out[0] += off_;
    return out;
  }
  double Value(double t) const override {
    if (t > T_) return Eval(t)[0];
    return off_ + a_ * std::sin(kTwoPi * (f0_ * t + 0.5 * (f1_ - f0_) / T_ * t * t));
  }
  std::unique_ptr<Signal> Clone() const override { return std::make_unique<Chirp>(*this); }

 private:
  double a_, f0_, f1_, T_, off_;
};

class Sum final : public Signal {
 public:
  explicit Sum(std::vector<std::unique_ptr<Signal>> terms) : terms_(std::move(terms)) {}
  SignalSample Eval(double t) const override {
    SignalSample out{};
    for (const auto& s : terms_) {
      const SignalSample v = s->Eval(t);
      for (int k = 0; k < kSignalOrder; ++k) out[k] += v[k];
    }
    return out;
  }
  double Value(double t) const override {
    double v = 0.0;
    for (const auto& s : terms_) v += s->Value(t);
    return v;
  }
  std::unique_ptr<Signal> Clone() const override {
    std::vector<std::unique_ptr<Signal>> c;
    for (const auto& s : terms_) c.push_back(s->Clone());
    return std::make_unique<Sum>(std::move(c));
  }
  bool IsConstant() const override {
    for (const auto& s : terms_)
      if (!s->IsConstant()) return false;
    return true;
  }
  std::optional<double> SineFrequency() const override {
    // A sine plus constants is still a single sinusoid.
    std::optional<double> f;
    for (const auto& s : terms_) {
      if (auto g = s->SineFrequency()) {
        if (f) return std::nullopt;
        f = g;
      } else if (!s->IsConstant()) {
        return std::nullopt;
      }
    }
    return f;
  }

 private:
  std::vector<std::unique_ptr<Signal>> terms_;
};

}  // namespace

std::unique_ptr<Signal> MakeConstant(double value) { return std::make_unique<Constant>(value); }
std::unique_ptr<Signal> MakeSine(double a, double f, double ph, double off) {
  return std::make_unique<Sine>(a, f, ph, off);
}
std::unique_ptr<Signal> MakeSmoothStep(double t0, double a, double w, int order) {
  return std::make_unique<SmoothStep>(t0, a, w, order);
}
std::unique_ptr<Signal> MakeHeld(std::vector<double> t, std::vector<double> v) {
  return std::make_unique<Held>(std::move(t), std::move(v));
}
std::unique_ptr<Signal> MakeSum(std::vector<std::unique_ptr<Signal>> terms) {
  return std::make_unique<Sum>(std::move(terms));
}
std::unique_ptr<Signal> MakeChirp(double a, double f0, double f1, double duration, double off) {
  return std::make_unique<Chirp>(a, f0, f1, duration, off);
}
std::unique_ptr<Signal> MakeInterpolated(std::vector<double> t, std::vector<double> v) {
  return std::make_unique<Interpolated>(std::move(t), std::move(v));
}

}  // namespace hydtune
