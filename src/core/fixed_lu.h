// LU with partial pivoting of a small dense matrix whose size is known at compile time: the
// operations of SUNDIALS' SUNDlsMat_denseGETRF/GETRS in the same order, so the same bits, with
// the loops fixed. CVODE's Newton systems (I - gamma J) x = b over the plant's five states are
// solved with it (core/integrators.cpp); SUNDIALS' generic column loops behind two function
// pointers were about a sixth of a CVODE run.
#pragma once

#include <cmath>
#include <utility>

namespace hydtune {

// In place, column-major a(i, j) = a[j * N + i]: L (unit diagonal, multipliers) below the
// diagonal, U on and above it, the row interchanges in `pivots`. Returns 0, or k + 1 when the
// k-th pivot is zero (the factors are then incomplete).
template <int N>
int FixedLuFactor(double* a, int* pivots) {
  for (int k = 0; k < N; ++k) {
    double* col_k = a + k * N;
    int l = k;
    for (int i = k + 1; i < N; ++i)
      if (std::abs(col_k[i]) > std::abs(col_k[l])) l = i;
    pivots[k] = l;
    if (col_k[l] == 0.0) return k + 1;
    if (l != k)
      for (int j = 0; j < N; ++j) std::swap(a[j * N + l], a[j * N + k]);
    const double mult = 1.0 / col_k[k];
    for (int i = k + 1; i < N; ++i) col_k[i] *= mult;
    for (int j = k + 1; j < N; ++j) {
      double* col_j = a + j * N;
      const double a_kj = col_j[k];
      if (a_kj != 0.0)
        for (int i = k + 1; i < N; ++i) col_j[i] -= a_kj * col_k[i];
    }
  }
  return 0;
}

// Solves A x = b in place (b becomes x) from FixedLuFactor's factors.
template <int N>
void FixedLuSolve(const double* a, const int* pivots, double* b) {
  for (int k = 0; k < N; ++k)
    if (pivots[k] != k) std::swap(b[k], b[pivots[k]]);
  for (int k = 0; k < N - 1; ++k)
    for (int i = k + 1; i < N; ++i) b[i] -= a[k * N + i] * b[k];
  for (int k = N - 1; k > 0; --k) {
    b[k] /= a[k * N + k];
    for (int i = 0; i < k; ++i) b[i] -= a[k * N + i] * b[k];
  }
  b[0] /= a[0];
}

}  // namespace hydtune
