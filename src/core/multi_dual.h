// Forward-mode dual numbers carrying N derivative directions at once: one pass of a function
// gives its value and its whole gradient, with each sqrt, exp or tanh evaluated once (N passes
// of hydtune::Dual would evaluate it N times). Not nestable; hydtune::Dual is. The observer's
// transition Jacobian runs the plant's RK4 step on MultiDual<6>.
//
// Same conventions as models/hydtune/dual.h: comparisons look at the value only, and the
// overloads are found by argument-dependent lookup from the plant's templates.
#pragma once

#include <Eigen/Core>
#include <cmath>

#include "hydtune/scalar.h"

namespace hydtune {

template <int N>
struct MultiDual {
  using Grad = Eigen::Matrix<double, N, 1>;
  double v = 0.0;          // value
  Grad d = Grad::Zero();   // derivatives along the N seeded directions

  MultiDual() = default;
  MultiDual(double value) : v(value) {}  // NOLINT: implicit constants
  MultiDual(double value, const Grad& deriv) : v(value), d(deriv) {}

  MultiDual& operator+=(const MultiDual& o) { v += o.v; d += o.d; return *this; }
  MultiDual& operator-=(const MultiDual& o) { v -= o.v; d -= o.d; return *this; }
  MultiDual& operator*=(const MultiDual& o) { d = d * o.v + v * o.d; v *= o.v; return *this; }
  MultiDual& operator/=(const MultiDual& o) { *this = *this / o; return *this; }

  friend MultiDual operator+(const MultiDual& a, const MultiDual& b) {
    return {a.v + b.v, a.d + b.d};
  }
  friend MultiDual operator+(const MultiDual& a, double b) { return {a.v + b, a.d}; }
  friend MultiDual operator+(double a, const MultiDual& b) { return {a + b.v, b.d}; }
  friend MultiDual operator-(const MultiDual& a, const MultiDual& b) {
    return {a.v - b.v, a.d - b.d};
  }
  friend MultiDual operator-(const MultiDual& a, double b) { return {a.v - b, a.d}; }
  friend MultiDual operator-(double a, const MultiDual& b) { return {a - b.v, -b.d}; }
  friend MultiDual operator*(const MultiDual& a, const MultiDual& b) {
    return {a.v * b.v, a.d * b.v + a.v * b.d};
  }
  friend MultiDual operator*(const MultiDual& a, double b) { return {a.v * b, a.d * b}; }
  friend MultiDual operator*(double a, const MultiDual& b) { return {a * b.v, a * b.d}; }
  friend MultiDual operator/(const MultiDual& a, const MultiDual& b) {
    const double inv = 1.0 / b.v;
    const double q = a.v * inv;
    return {q, (a.d - q * b.d) * inv};
  }
  friend MultiDual operator/(const MultiDual& a, double b) {
    const double inv = 1.0 / b;
    return {a.v * inv, a.d * inv};
  }
  friend MultiDual operator/(double a, const MultiDual& b) {
    const double inv = 1.0 / b.v;
    const double q = a * inv;
    return {q, (-q * inv) * b.d};
  }
  friend MultiDual operator-(const MultiDual& a) { return {-a.v, -a.d}; }
  friend MultiDual operator+(const MultiDual& a) { return a; }
  friend bool operator<(const MultiDual& a, const MultiDual& b) { return a.v < b.v; }
  friend bool operator>(const MultiDual& a, const MultiDual& b) { return a.v > b.v; }
  friend bool operator<=(const MultiDual& a, const MultiDual& b) { return a.v <= b.v; }
  friend bool operator>=(const MultiDual& a, const MultiDual& b) { return a.v >= b.v; }
  friend bool operator==(const MultiDual& a, const MultiDual& b) { return a.v == b.v; }
  friend bool operator!=(const MultiDual& a, const MultiDual& b) { return a.v != b.v; }
};

template <int N>
MultiDual<N> sqrt(const MultiDual<N>& a) {
  const double s = std::sqrt(a.v);
  return {s, a.d * (0.5 / s)};
}
template <int N>
MultiDual<N> exp(const MultiDual<N>& a) {
  const double e = std::exp(a.v);
  return {e, a.d * e};
}
template <int N>
MultiDual<N> tanh(const MultiDual<N>& a) {
  const double t = std::tanh(a.v);
  return {t, a.d * (1.0 - t * t)};
}
template <int N>
MultiDual<N> abs(const MultiDual<N>& a) {
  return a.v < 0.0 ? -a : a;
}
template <int N>
MultiDual<N> fabs(const MultiDual<N>& a) {
  return abs(a);
}
template <int N>
bool isfinite(const MultiDual<N>& a) {
  return std::isfinite(a.v) && a.d.allFinite();
}
template <int N>
bool IsStructurallyZero(const MultiDual<N>& a) {
  return a.v == 0.0 && (a.d.array() == 0.0).all();
}

}  // namespace hydtune
