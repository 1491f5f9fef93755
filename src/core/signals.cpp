#include "core/signals.h"

#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>
#include <Eigen/SparseLU>

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <string>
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
  std::optional<double> Period() const override {
    return a_ != 0.0 ? std::optional<double>(1.0 / f_) : std::nullopt;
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

// Natural spline of odd degree p = 2m - 1 (m = 4: septic) with knots at the samples, in the
// normalised time s = (t - t0) / h (h the mean spacing, so the system is well scaled),
// interpolating or smoothing, stored per interval as the derivatives 0..p at its left end.
//   Interpolating: through every sample, with the natural end conditions g^(m..2m-2) = 0; of all
//   interpolants it minimises the integral of (f'''')^2.
//   Smoothing (tau > 0): minimises sum_i (y_i - f(t_i))^2 + (tau^8 / h) integral (f'''')^2 dt,
//   i.e. (tau / h)^8 integral (g'''')^2 ds; on uniform samples it is the zero-phase low-pass
//   1 / (1 + (w tau)^8) (-3 dB at w = 1/tau). The minimiser over all functions is a natural
//   spline with these knots, so the spline space holds it.
// Fewer than 4 samples: m = n (degree 2n - 1), which leaves the polynomial of degree n - 1
// through them (n = 2: the straight line).
class Spline final : public Signal {
 public:
  Spline(std::vector<double> t, std::vector<double> v, double tau) : t_(std::move(t)) {
    const std::size_t n = t_.size();
    if (n == 0 || n != v.size())
      throw InputError("spline signal: needs as many times as values, at least one");
    for (std::size_t i = 1; i < n; ++i)
      if (!(t_[i] > t_[i - 1]))
        throw InputError("spline signal: times must be strictly increasing (sample " +
                         std::to_string(i) + ")");
    if (n == 1) {
      d_.assign(1, {});
      d_[0][0] = v[0];
      return;
    }
    const int m = static_cast<int>(std::min<std::size_t>(4, n));
    p_ = 2 * m - 1;
    h_ = (t_.back() - t_.front()) / static_cast<double>(n - 1);
    std::vector<double> s(n);
    for (std::size_t i = 0; i < n; ++i) s[i] = (t_[i] - t_.front()) / h_;
    // Clamped knots: s0 and s_{n-1} p+1 times, the interior samples once; n + p - 1 B-splines.
    knots_.assign(p_ + 1, s.front());
    knots_.insert(knots_.end(), s.begin() + 1, s.end() - 1);
    knots_.insert(knots_.end(), p_ + 1, s.back());
    const int nb = static_cast<int>(n) + p_ - 1;
    const Eigen::VectorXd c = tau > 0.0 ? Smooth(s, v, nb, m, std::pow(tau / h_, 2 * m))
                                        : Interpolate(s, v, nb, m);
    // Each interval's polynomial as its derivatives at the left end.
    d_.resize(n - 1);
    Basis b;
    for (std::size_t j = 0; j + 1 < n; ++j) {
      const int span = p_ + static_cast<int>(j);
      Derivatives(span, s[j], p_, b);
      for (int k = 0; k <= p_; ++k) {
        double acc = 0.0;
        for (int r = 0; r <= p_; ++r) acc += b[k][r] * c[span - p_ + r];
        d_[j][k] = acc;
      }
    }
    s_ = std::move(s);
    knots_ = {};  // only the construction needs them
  }

  SignalSample Eval(double t) const override {
    SignalSample out{};
    if (s_.empty()) {  // one sample
      out[0] = d_[0][0];
      return out;
    }
    if (t <= t_.front()) return {d_.front()[0], 0, 0, 0, 0, 0};
    if (t >= t_.back()) return {End(), 0, 0, 0, 0, 0};
    const std::size_t j =
        static_cast<std::size_t>(std::upper_bound(t_.begin(), t_.end(), t) - t_.begin()) - 1;
    const double ds = (t - t_.front()) / h_ - s_[j];
    const auto& d = d_[j];
    double scale = 1.0;
    for (int k = 0; k < kSignalOrder; ++k, scale /= h_) {
      double acc = 0.0;  // sum_{i >= k} d_i ds^(i-k) / (i-k)!, by Horner
      for (int i = p_; i >= k; --i) acc = acc * ds / (i - k + 1) + d[i];
      out[k] = acc * scale;
    }
    return out;
  }
  double Value(double t) const override {
    if (s_.empty()) return d_[0][0];
    if (t <= t_.front()) return d_.front()[0];
    if (t >= t_.back()) return End();
    const std::size_t j =
        static_cast<std::size_t>(std::upper_bound(t_.begin(), t_.end(), t) - t_.begin()) - 1;
    const double ds = (t - t_.front()) / h_ - s_[j];
    double acc = 0.0;
    for (int i = p_; i >= 0; --i) acc = acc * ds / (i + 1) + d_[j][i];
    return acc;
  }
  std::unique_ptr<Signal> Clone() const override { return std::make_unique<Spline>(*this); }

 private:
  static constexpr int kMaxDegree = 7;
  using Basis = std::array<std::array<double, kMaxDegree + 1>, kMaxDegree + 1>;  // [deriv][fn]

  // The value at the last sample (the last interval's polynomial at its right end).
  double End() const {
    const auto& d = d_.back();
    const double ds = s_.back() - s_[s_.size() - 2];
    double acc = 0.0;
    for (int i = p_; i >= 0; --i) acc = acc * ds / (i + 1) + d[i];
    return acc;
  }

  int Span(double x) const {
    const int nb = static_cast<int>(knots_.size()) - p_ - 1;
    if (x >= knots_[nb]) return nb - 1;
    const auto it = std::upper_bound(knots_.begin() + p_, knots_.begin() + nb, x);
    return static_cast<int>(it - knots_.begin()) - 1;
  }

  // The p+1 B-splines nonzero on knot span `span` (N_{span-p} .. N_span) and their derivatives
  // 0..nd at x: Piegl & Tiller, The NURBS Book, algorithm A2.3.
  void Derivatives(int span, double x, int nd, Basis& ders) const {
    const int p = p_;
    const auto& U = knots_;
    double ndu[kMaxDegree + 1][kMaxDegree + 1], left[kMaxDegree + 1], right[kMaxDegree + 1];
    double a[2][kMaxDegree + 1];
    ndu[0][0] = 1.0;
    for (int j = 1; j <= p; ++j) {
      left[j] = x - U[span + 1 - j];
      right[j] = U[span + j] - x;
      double saved = 0.0;
      for (int r = 0; r < j; ++r) {
        ndu[j][r] = right[r + 1] + left[j - r];
        const double temp = ndu[r][j - 1] / ndu[j][r];
        ndu[r][j] = saved + right[r + 1] * temp;
        saved = left[j - r] * temp;
      }
      ndu[j][j] = saved;
    }
    for (auto& row : ders) row.fill(0.0);
    for (int j = 0; j <= p; ++j) ders[0][j] = ndu[j][p];
    for (int r = 0; r <= p; ++r) {
      int s1 = 0, s2 = 1;
      a[0][0] = 1.0;
      for (int k = 1; k <= nd; ++k) {
        double d = 0.0;
        const int rk = r - k, pk = p - k;
        if (r >= k) {
          a[s2][0] = a[s1][0] / ndu[pk + 1][rk];
          d = a[s2][0] * ndu[rk][pk];
        }
        const int j1 = rk >= -1 ? 1 : -rk;
        const int j2 = r - 1 <= pk ? k - 1 : p - r;
        for (int j = j1; j <= j2; ++j) {
          a[s2][j] = (a[s1][j] - a[s1][j - 1]) / ndu[pk + 1][rk + j];
          d += a[s2][j] * ndu[rk + j][pk];
        }
        if (r <= pk) {
          a[s2][k] = -a[s1][k - 1] / ndu[pk + 1][r];
          d += a[s2][k] * ndu[r][pk];
        }
        ders[k][r] = d;
        std::swap(s1, s2);
      }
    }
    double f = p;
    for (int k = 1; k <= nd; ++k) {
      for (int j = 0; j <= p; ++j) ders[k][j] *= f;
      f *= p - k;
    }
  }

  // Through every sample, with g^(m..2m-2) = 0 at both ends.
  Eigen::VectorXd Interpolate(const std::vector<double>& s, const std::vector<double>& v, int nb,
                              int m) const {
    std::vector<Eigen::Triplet<double>> a;
    Eigen::VectorXd rhs = Eigen::VectorXd::Zero(nb);
    Basis b;
    int row = 0;
    auto end_conditions = [&](double x) {
      const int span = Span(x);
      Derivatives(span, x, p_, b);
      for (int k = m; k <= 2 * m - 2; ++k, ++row)
        for (int r = 0; r <= p_; ++r) a.emplace_back(row, span - p_ + r, b[k][r]);
    };
    end_conditions(s.front());
    for (std::size_t i = 0; i < s.size(); ++i, ++row) {
      const int span = Span(s[i]);
      Derivatives(span, s[i], 0, b);
      for (int r = 0; r <= p_; ++r) a.emplace_back(row, span - p_ + r, b[0][r]);
      rhs[row] = v[i];
    }
    end_conditions(s.back());
    Eigen::SparseMatrix<double> A(nb, nb);
    A.setFromTriplets(a.begin(), a.end());
    A.makeCompressed();
    Eigen::SparseLU<Eigen::SparseMatrix<double>> lu(A);
    if (lu.info() != Eigen::Success)
      throw InputError("spline signal: the interpolation system is singular");
    return lu.solve(rhs);
  }

  // (B'B + lambda G) c = B'y, G the Gram matrix of the m-th derivatives (4-point Gauss-Legendre
  // per interval: exact for the degree 2 (p - m) integrand).
  Eigen::VectorXd Smooth(const std::vector<double>& s, const std::vector<double>& v, int nb, int m,
                         double lambda) const {
    std::vector<Eigen::Triplet<double>> a;
    Eigen::VectorXd rhs = Eigen::VectorXd::Zero(nb);
    Basis b;
    for (std::size_t i = 0; i < s.size(); ++i) {
      const int span = Span(s[i]);
      Derivatives(span, s[i], 0, b);
      for (int r = 0; r <= p_; ++r) {
        rhs[span - p_ + r] += b[0][r] * v[i];
        for (int q = 0; q <= p_; ++q) a.emplace_back(span - p_ + r, span - p_ + q, b[0][r] * b[0][q]);
      }
    }
    static constexpr double kNode[4] = {-0.8611363115940526, -0.3399810435848563,
                                        0.3399810435848563, 0.8611363115940526};
    static constexpr double kWeight[4] = {0.3478548451374538, 0.6521451548625461,
                                          0.6521451548625461, 0.3478548451374538};
    for (std::size_t j = 0; j + 1 < s.size(); ++j) {
      const int span = p_ + static_cast<int>(j);
      const double mid = 0.5 * (s[j] + s[j + 1]), half = 0.5 * (s[j + 1] - s[j]);
      for (int g = 0; g < 4; ++g) {
        Derivatives(span, mid + half * kNode[g], m, b);
        const double w = lambda * half * kWeight[g];
        for (int r = 0; r <= p_; ++r)
          for (int q = 0; q <= p_; ++q)
            a.emplace_back(span - p_ + r, span - p_ + q, w * b[m][r] * b[m][q]);
      }
    }
    Eigen::SparseMatrix<double> A(nb, nb);
    A.setFromTriplets(a.begin(), a.end());
    Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt(A);
    if (ldlt.info() != Eigen::Success)
      throw InputError("spline signal: the smoothing system is singular");
    return ldlt.solve(rhs);
  }

  std::vector<double> t_, s_, knots_;
  int p_ = 0;
  double h_ = 1.0;
  std::vector<std::array<double, kMaxDegree + 1>> d_;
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
  // The least common multiple of the terms' periods: the smallest multiple m of the longest
  // one (m <= kMaxPeriodRatio) that is a whole number of every other, to 1e-9 relative.
  std::optional<double> Period() const override {
    std::vector<double> periods;
    for (const auto& s : terms_) {
      if (s->IsConstant()) continue;
      const auto p = s->Period();
      if (!p) return std::nullopt;
      periods.push_back(*p);
    }
    if (periods.empty()) return std::nullopt;
    const double longest = *std::max_element(periods.begin(), periods.end());
    for (int m = 1; m <= kMaxPeriodRatio; ++m) {
      const double P = m * longest;
      bool whole = true;
      for (double p : periods) {
        const double q = P / p;
        whole = whole && q <= kMaxPeriodRatio && std::abs(q - std::round(q)) < 1e-9 * q;
      }
      if (whole) return P;
    }
    return std::nullopt;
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
namespace {
double ErlangCdf(double wt, int order) {
  double term = 1.0, sum = 1.0;
  for (int k = 1; k < order; ++k) sum += (term *= wt / k);
  return 1.0 - std::exp(-wt) * sum;
}
// The wt at which the step response reaches `level` (bisection; the CDF rises monotonically).
double ErlangQuantile(double level, int order) {
  double lo = 0.0, hi = 10.0 * order + 50.0;
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    (ErlangCdf(mid, order) < level ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}
}  // namespace

double SmoothStepRiseTime(double w, int order) {
  return (ErlangQuantile(0.9, order) - ErlangQuantile(0.1, order)) / w;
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
std::unique_ptr<Signal> MakeSpline(std::vector<double> t, std::vector<double> v,
                                   double smoothing_time) {
  return std::make_unique<Spline>(std::move(t), std::move(v), smoothing_time);
}
std::unique_ptr<Signal> MakeInterpolated(std::vector<double> t, std::vector<double> v) {
  return MakeSpline(std::move(t), std::move(v), 0.0);
}

}  // namespace hydtune
