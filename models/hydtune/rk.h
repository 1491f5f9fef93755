// Fixed-step explicit Runge-Kutta over any state array, templated on the scalar type so that the
// same step runs in double (the fast simulation path) and in ceres::Jet (multiple shooting in
// identification). The only hand-written integrator in hydtune: adaptive ones come from SUNDIALS.
#pragma once

#include <array>
#include <cstddef>

namespace hydtune {

// One classical RK4 step of y' = f(t, y) over [t, t + h].
template <class T, std::size_t N, class F>
std::array<T, N> Rk4Step(const F& f, double t, const std::array<T, N>& y, double h) {
  std::array<T, N> tmp;
  const std::array<T, N> k1 = f(t, y);
  for (std::size_t i = 0; i < N; ++i) tmp[i] = y[i] + (0.5 * h) * k1[i];
  const std::array<T, N> k2 = f(t + 0.5 * h, tmp);
  for (std::size_t i = 0; i < N; ++i) tmp[i] = y[i] + (0.5 * h) * k2[i];
  const std::array<T, N> k3 = f(t + 0.5 * h, tmp);
  for (std::size_t i = 0; i < N; ++i) tmp[i] = y[i] + h * k3[i];
  const std::array<T, N> k4 = f(t + h, tmp);
  std::array<T, N> out;
  for (std::size_t i = 0; i < N; ++i)
    out[i] = y[i] + (h / 6.0) * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
  return out;
}

// n equal RK4 steps over [t0, t1].
template <class T, std::size_t N, class F>
std::array<T, N> Rk4Integrate(const F& f, double t0, double t1, std::array<T, N> y, int n) {
  const double h = (t1 - t0) / n;
  for (int i = 0; i < n; ++i) y = Rk4Step(f, t0 + i * h, y, h);
  return y;
}

}  // namespace hydtune
