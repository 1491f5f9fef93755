// The plant's one field list, in the spirit of Drake's Serialize(Archive*): every field of
// PlantParams (plant.h) with its plant-file key, dimension, SI unit, physical bound, and whether a
// plant file must give it. Reading and writing plant files, their validation, PlantParams::Cast,
// identification's free parameters and tune's plant variations all walk this list, so a field is
// added here (and in PlantParams) and nowhere else, and a name means the same everywhere.
//
//   VisitFields(params, v)     calls v(info, field) for every field, in file order
//   VisitFields(a, b, v)       calls v(info, a_field, b_field): two plants side by side (Cast)
//   VisitFieldInfo(v)          calls v(info), no plant needed
//
// `field` is a T& (const T& for a const plant), except for the one flag, end_stops.modelled,
// which is a bool&: a visitor tells them apart with IsFlag<decltype(field)>.
#pragma once

#include <optional>
#include <string_view>
#include <type_traits>

#include "hydtune/dimension.h"

namespace hydtune {

template <class T>
struct PlantParams;

// What the physics needs of a value on its own. Relations between fields are FieldInfo::below
// and FieldInfo::above.
enum class Bound {
  kFinite,       // any finite number
  kNonNegative,  // finite and >= 0
  kPositive,     // finite and > 0
};

// Values that are physically possible but would be unusual for a hydraulic servo rig, in SI.
struct PlausibleRange {
  double lo;
  double hi;
};

struct FieldInfo {
  std::string_view name;            // dotted plant-file key: "mass", "friction.viscous"
  Dimension dimension{Dimension::kDimensionless};  // which units the file may give it in
  std::string_view unit;            // SI unit, as messages print it ("" for the flag)
  Bound bound{Bound::kFinite};
  bool required{false};             // false: a missing key means PlantParams' default
  bool variable{false};             // an uncertain physical parameter: tune may scale it
  std::string_view below;           // if set: must be < the value of the field of this name
  std::string_view above;           // if set: must be > the value of the field of this name
  // Not enforced yet (that would refuse plant files that load today); a later issue fills it.
  std::optional<PlausibleRange> plausible;

  // "valve" for "valve.damping", "" for a top-level key.
  constexpr std::string_view group() const {
    const auto dot = name.find('.');
    return dot == std::string_view::npos ? std::string_view() : name.substr(0, dot);
  }
  // The key inside its group: "damping" for "valve.damping".
  constexpr std::string_view leaf() const {
    const auto dot = name.find('.');
    return dot == std::string_view::npos ? name : name.substr(dot + 1);
  }

  static constexpr FieldInfo Required(std::string_view name, Dimension d, std::string_view unit,
                                      Bound b) {
    FieldInfo f = Defaulted(name, d, unit, b);
    f.required = true;
    return f;
  }
  static constexpr FieldInfo Defaulted(std::string_view name, Dimension d, std::string_view unit,
                                       Bound b) {
    FieldInfo f = Flag(name);
    f.dimension = d;
    f.unit = unit;
    f.bound = b;
    return f;
  }
  static constexpr FieldInfo Flag(std::string_view name) {
    FieldInfo f;
    f.name = name;
    return f;
  }
  constexpr FieldInfo Variable() const {
    FieldInfo f = *this;
    f.variable = true;
    return f;
  }
  constexpr FieldInfo Below(std::string_view other) const {
    FieldInfo f = *this;
    f.below = other;
    return f;
  }
  constexpr FieldInfo Above(std::string_view other) const {
    FieldInfo f = *this;
    f.above = other;
    return f;
  }
};

// True for the type of a flag field (bool&, const bool&), false for a scalar one.
template <class F>
inline constexpr bool IsFlag = std::is_same_v<std::remove_cvref_t<F>, bool>;

namespace plant_fields_internal {

template <class P>
inline constexpr bool kIsPlant = false;
template <class T>
inline constexpr bool kIsPlant<PlantParams<T>> = true;

// THE list. Order: as in PlantParams and plant files (errors while reading come in this order).
// Each line: key, dimension, SI unit, bound; then what else holds. Zero, one or two plants.
template <class Visitor, class... P>
constexpr void Visit(Visitor& v, P&... p) {
  static_assert((kIsPlant<std::remove_cv_t<P>> && ...), "VisitFields walks PlantParams");
  using enum Dimension;
  using enum Bound;
  using F = FieldInfo;
  v(F::Required("piston_area", kArea, "m^2", kPositive), p.piston_area...);
  v(F::Required("annulus_area", kArea, "m^2", kPositive).Below("piston_area"), p.annulus_area...);
  v(F::Required("retracted_length", kLength, "m", kNonNegative), p.retracted_length...);
  v(F::Required("stroke", kLength, "m", kPositive).Above("end_stops.cushion"), p.stroke...);
  v(F::Defaulted("dead_volume", kVolume, "m^3", kNonNegative).Variable(), p.dead_volume...);
  v(F::Required("supply_pressure", kPressure, "Pa", kPositive).Variable(), p.supply_pressure...);
  v(F::Defaulted("tank_pressure", kPressure, "Pa", kFinite).Below("supply_pressure"),
    p.tank_pressure...);
  v(F::Required("bulk_modulus", kPressure, "Pa", kPositive).Variable(), p.bulk_modulus...);
  // m^2/(s sqrt(Pa)), m^3/(s Pa) and N/m have no unit strings: plain SI numbers in a file.
  v(F::Required("flow_coefficient", kDimensionless, "m^2/(s sqrt(Pa))", kPositive).Variable(),
    p.flow_coefficient...);
  v(F::Required("underlap", kLength, "m", kNonNegative).Variable(), p.underlap...);
  v(F::Defaulted("leakage", kDimensionless, "m^3/(s Pa)", kNonNegative).Variable(), p.leakage...);
  v(F::Required("mass", kMass, "kg", kPositive).Variable(), p.mass...);
  v(F::Defaulted("gravity", kAcceleration, "m/s^2", kFinite), p.gravity...);
  v(F::Defaulted("laminar_pressure", kPressure, "Pa", kPositive), p.laminar_pressure...);
  v(F::Defaulted("cavitation_pressure", kPressure, "Pa", kFinite).Below("tank_pressure"),
    p.cavitation_pressure...);
  v(F::Defaulted("cavitation_width", kPressure, "Pa", kPositive), p.cavitation_width...);
  v(F::Required("valve.natural_frequency", kFrequency, "rad/s", kPositive).Variable(),
    p.valve.natural_frequency...);
  v(F::Required("valve.damping", kDimensionless, "-", kPositive).Variable(), p.valve.damping...);
  v(F::Required("valve.spool_limit", kLength, "m", kPositive), p.valve.spool_limit...);
  v(F::Defaulted("valve.delay", kTime, "s", kNonNegative).Variable(), p.valve.delay...);
  v(F::Required("friction.viscous", kViscousFriction, "N s/m", kNonNegative).Variable(),
    p.friction.viscous...);
  v(F::Defaulted("friction.coulomb", kForce, "N", kNonNegative).Variable(), p.friction.coulomb...);
  v(F::Defaulted("friction.stribeck", kForce, "N", kNonNegative).Variable(),
    p.friction.stribeck...);
  v(F::Defaulted("friction.stribeck_velocity", kVelocity, "m/s", kPositive),
    p.friction.stribeck_velocity...);
  v(F::Defaulted("friction.smoothing_velocity", kVelocity, "m/s", kPositive),
    p.friction.smoothing_velocity...);
  v(F::Flag("end_stops.modelled"), p.end_stops.modelled...);
  v(F::Defaulted("end_stops.stiffness", kDimensionless, "N/m", kNonNegative),
    p.end_stops.stiffness...);
  v(F::Defaulted("end_stops.damping", kViscousFriction, "N s/m", kNonNegative),
    p.end_stops.damping...);
  v(F::Defaulted("end_stops.cushion", kLength, "m", kNonNegative), p.end_stops.cushion...);
}

}  // namespace plant_fields_internal

template <class Visitor>
constexpr void VisitFieldInfo(Visitor&& v) {
  plant_fields_internal::Visit(v);
}

template <class P, class Visitor>
constexpr void VisitFields(P& params, Visitor&& v) {
  plant_fields_internal::Visit(v, params);
}

template <class P, class Q, class Visitor>
constexpr void VisitFields(P& a, Q& b, Visitor&& v) {
  plant_fields_internal::Visit(v, a, b);
}

// Number of fields, the flag included.
inline constexpr int kFieldCount = [] {
  int n = 0;
  VisitFieldInfo([&](const FieldInfo&) { ++n; });
  return n;
}();

// Position of the field `name` in visiting order, or -1 if the plant has no field of that name.
constexpr int FieldIndex(std::string_view name) {
  int i = 0, found = -1;
  VisitFieldInfo([&](const FieldInfo& f) {
    if (f.name == name) found = i;
    ++i;
  });
  return found;
}

constexpr std::optional<FieldInfo> FindField(std::string_view name) {
  std::optional<FieldInfo> found;
  VisitFieldInfo([&](const FieldInfo& f) {
    if (f.name == name) found = f;
  });
  return found;
}

// The list is checked where it is written: unique names, relations to a field of the same unit,
// and a flag (the one field without a unit) that is neither required, variable nor bounded.
static_assert([] {
  bool ok = true;
  int i = 0;
  VisitFieldInfo([&](const FieldInfo& f) {
    ok &= FieldIndex(f.name) == i++;
    ok &= f.below.empty() || (FieldIndex(f.below) >= 0 && FindField(f.below)->unit == f.unit);
    ok &= f.above.empty() || (FieldIndex(f.above) >= 0 && FindField(f.above)->unit == f.unit);
    ok &= !f.unit.empty() || (!f.required && !f.variable && f.bound == Bound::kFinite);
  });
  return ok;
}());

// The scalar field at `index` (FieldIndex) of a plant (const or not), or nullptr for the flag or
// an index out of range.
template <class P>
constexpr auto* ScalarFieldAt(P& params, int index) {
  using Scalar = std::remove_reference_t<decltype((params.mass))>;  // const T for a const plant
  Scalar* out = nullptr;
  int i = 0;
  VisitFields(params, [&](const FieldInfo&, auto& field) {
    if constexpr (!IsFlag<decltype(field)>) {
      if (i == index) out = &field;
    }
    ++i;
  });
  return out;
}

// The scalar field named `name`, or nullptr if there is none of that name (or it is the flag).
template <class P>
constexpr auto* ScalarField(P& params, std::string_view name) {
  return ScalarFieldAt(params, FieldIndex(name));
}

}  // namespace hydtune
