// Scalar-type helpers shared by the plant and the dual numbers.
#pragma once

#include <type_traits>

namespace hydtune {

// True only where v is zero with all its derivative parts (so a term multiplied by it can be
// skipped without changing values or derivatives). Dual overloads this; for other AD types
// (Ceres Jets) it is conservatively false.
template <class T>
bool IsStructurallyZero(const T& v) {
  if constexpr (std::is_floating_point_v<T>) {
    return v == 0;
  } else {
    return false;
  }
}

}  // namespace hydtune
