// One description of each plant configuration for the code that is generic over them (the
// integrators, the stability map, the deploy demo's simulated rig): the state, the vector field
// (plant.h eqs. (1)-(4); four_way.h (F1)-(F6)), the rest point and the model's domain.
// PlantOf<Y> finds the configuration of a double state type.
#pragma once

#include <cstddef>

#include "hydtune/four_way.h"
#include "hydtune/plant.h"

namespace hydtune {

// The paper's three-way valve on a single-rod cylinder: [x, v, p_c, x_v, x_v'].
struct ThreeWayPlant {
  static constexpr std::size_t kN = kStateSize;
  static constexpr std::size_t kPosition = kX, kSpool = kXv;
  template <class T>
  using StateT = State<T>;
  template <class T>
  static State<T> Rate(const PlantParams<T>& p, const State<T>& s, const T& u, const T& ps) {
    return Derivatives(p, s, u, ps);
  }
  // At rest at extension x [m] with supply ps [Pa].
  template <class T>
  static State<T> Rest(const PlantParams<T>& p, const T& x, const T& ps) {
    return Equilibrium(p, x, ps);
  }
  template <class T>
  static DomainStatus Domain(const PlantParams<T>& p, const State<T>& s) {
    return CheckDomain(p, s);
  }
};

// A four-way valve on both chambers: [x, v, p_a, p_b, x_v, x_v'].
struct FourWayPlant {
  static constexpr std::size_t kN = kFourWayStateSize;
  static constexpr std::size_t kPosition = kFwX, kSpool = kFwXv;
  template <class T>
  using StateT = FourWayState<T>;
  template <class T>
  static FourWayState<T> Rate(const PlantParams<T>& p, const FourWayState<T>& s, const T& u,
                              const T& ps) {
    return FourWayDerivatives(p, s, u, ps);
  }
  template <class T>
  static FourWayState<T> Rest(const PlantParams<T>& p, const T& x, const T& ps) {
    return FourWayEquilibrium(p, x, ps);
  }
  template <class T>
  static DomainStatus Domain(const PlantParams<T>& p, const FourWayState<T>& s) {
    return CheckFourWayDomain(p, s);
  }
};

template <class Y>
struct PlantOf;
template <>
struct PlantOf<State<double>> {
  using type = ThreeWayPlant;
};
template <>
struct PlantOf<FourWayState<double>> {
  using type = FourWayPlant;
};

}  // namespace hydtune
