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

// Which rig a plant file describes ("configuration" in the file; plant.h has the equations):
//   kThreeWay  the paper's: a three-way valve on the cap side, the rod side held at supply.
//   kFourWay   a four-way (4/3) valve driving both chambers of a differential or double-rod
//              cylinder.
enum class Configuration : unsigned char { kThreeWay = 1, kFourWay = 2 };

// What a valve's rated signal is (ValveParams::signal_unit, set with valve.rated_signal): its
// electrical input is a current (a servo valve's torque motor, "10 mA", "40 mA") or a voltage (a
// proportional valve's on-board electronics, "10 V"). kNone: the plant gives no rated signal.
enum class SignalUnit : unsigned char { kNone = 0, kAmpere = 1, kVolt = 2 };

// What the physics needs of a value on its own. Relations between fields are FieldInfo::below
// and FieldInfo::above.
enum class Bound {
  kFinite,       // any finite number
  kNonNegative,  // finite and >= 0
  kPositive,     // finite and > 0
};

// Where a user's value for a field is believable for any real servo rig, from a small lab rig to
// a large press, in SI: [lo, hi]. A value outside is most often a unit slip (a plain number is
// SI: `bulk_modulus: 12000` is 12 kPa, `stroke: 300` is 300 m), so a plant file with one is
// refused naming the range and the unit that would bring the value into it (plant_config.cpp).
// Only what a user writes is checked: the plant variations of tune and check (corners, draws,
// parameter samples) are held to the physical bounds alone. `typical` picks among several units
// that would all fit (the one landing nearest it); `what` names the quantity in messages.
struct PlausibleRange {
  double lo;
  double hi;
  double typical;
  std::string_view what;
};

struct FieldInfo {
  std::string_view name;            // dotted plant-file key: "mass", "friction.viscous"
  Dimension dimension{Dimension::kDimensionless};  // which units the file may give it in
  std::string_view unit;            // SI unit, as messages print it ("" for the flag)
  Bound bound{Bound::kFinite};
  bool required{false};             // false: a missing key means PlantParams' default
  bool variable{false};             // an uncertain physical parameter: tune may scale it
  // A plant file gets the key only when the value is nonzero (a field added after files were
  // written: a plant without it keeps its bytes).
  bool written_if_nonzero{false};
  std::string_view below;           // if set: must be < the value of the field of this name
  std::string_view above;           // if set: must be > the value of the field of this name
  // Configuration bits (Configuration values) the field belongs to. A field of the other
  // configuration is neither read, written nor checked, and its key in a file is an error.
  unsigned configurations{3};
  // Configuration bits in which `below` admits equality (a double-rod cylinder: a = A).
  unsigned below_inclusive_in{0};
  // Every scalar field has one (checked below); plant_config.cpp adds the two ranges that depend
  // on other fields (dead_volume against the cylinder, underlap against the spool limit).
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
  constexpr FieldInfo WrittenIfNonzero() const {
    FieldInfo f = *this;
    f.written_if_nonzero = true;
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
  // The field exists only in configuration c.
  constexpr FieldInfo Only(Configuration c) const {
    FieldInfo f = *this;
    f.configurations = static_cast<unsigned>(c);
    return f;
  }
  constexpr FieldInfo AtMostIn(Configuration c) const {
    FieldInfo f = *this;
    f.below_inclusive_in |= static_cast<unsigned>(c);
    return f;
  }
  constexpr bool AppliesTo(Configuration c) const {
    return (configurations & static_cast<unsigned>(c)) != 0;
  }
  constexpr FieldInfo Plausible(double lo, double hi, double typical,
                                std::string_view what) const {
    FieldInfo f = *this;
    f.plausible = PlausibleRange{lo, hi, typical, what};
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
  using enum Configuration;
  using F = FieldInfo;
  // Plausible ranges (SI; the why after each): wide enough for any real servo rig, from a small
  // lab rig to a large press; a unit slip lands outside by a factor of 100 or more.
  v(F::Required("piston_area", kArea, "m^2", kPositive)
        .Plausible(1e-5, 2.0, 1e-3, "piston area"),  // 0.1 cm^2 (3.6 mm bore) .. 1.6 m bore
    p.piston_area...);
  // Rod side. A four-way plant may be a double-rod cylinder, a = A.
  v(F::Required("annulus_area", kArea, "m^2", kPositive)
        .Below("piston_area")
        .AtMostIn(kFourWay)
        .Plausible(1e-6, 2.0, 6e-4, "annulus area"),  // a rod nearly the bore leaves 0.01 cm^2
    p.annulus_area...);
  v(F::Required("retracted_length", kLength, "m", kNonNegative)
        .Plausible(0.0, 20.0, 1.0, "retracted length L"),  // 0 (x is the extension) .. 20 m
    p.retracted_length...);
  v(F::Required("stroke", kLength, "m", kPositive)
        .Above("end_stops.cushion")
        .Plausible(1e-3, 20.0, 0.3, "stroke"),  // 1 mm (valve test actuator) .. 20 m cylinders
    p.stroke...);
  // Hoses and valve block: also at most 1 L + 10 x the swept volume A * stroke (plant_config.cpp).
  v(F::Defaulted("dead_volume", kVolume, "m^3", kNonNegative)
        .Only(kThreeWay)
        .Variable()
        .Plausible(0.0, 10.0, 1e-4, "dead volume"),
    p.dead_volume...);
  // Four-way: each chamber's hoses and valve-block volume, capped like dead_volume by its own
  // chamber's swept volume (plant_config.cpp).
  v(F::Defaulted("dead_volume_a", kVolume, "m^3", kNonNegative)
        .Only(kFourWay)
        .Variable()
        .Plausible(0.0, 10.0, 1e-4, "dead volume of chamber A"),
    p.dead_volume_a...);
  v(F::Defaulted("dead_volume_b", kVolume, "m^3", kNonNegative)
        .Only(kFourWay)
        .Variable()
        .Plausible(0.0, 10.0, 1e-4, "dead volume of chamber B"),
    p.dead_volume_b...);
  v(F::Required("supply_pressure", kPressure, "Pa", kPositive)
        .Variable()
        .Plausible(1e5, 1e8, 2e7, "supply pressure"),  // 1 bar .. 1000 bar (presses: 700 bar)
    p.supply_pressure...);
  v(F::Defaulted("tank_pressure", kPressure, "Pa", kFinite)
        .Below("supply_pressure")
        .Plausible(-101325.0, 1e7, 1e5, "tank pressure"),  // gauge: vacuum .. 100 bar back pressure
    p.tank_pressure...);
  v(F::Required("bulk_modulus", kPressure, "Pa", kPositive)
        .Variable()
        .Plausible(1e8, 5e9, 1.4e9, "bulk modulus for oil"),  // aerated oil+hoses .. water glycol
    p.bulk_modulus...);
  // m^2/(s sqrt(Pa)), m^3/(s Pa) and N/m have no unit strings: plain SI numbers in a file.
  // c = c_d w sqrt(2/rho) = 0.03 w: a port width w of 3 um .. 1.6 m (a 50 mm spool is 0.16 m).
  v(F::Required("flow_coefficient", kDimensionless, "m^2/(s sqrt(Pa))", kPositive)
        .Variable()
        .Plausible(1e-7, 5e-2, 1.5e-4, "valve flow coefficient"),
    p.flow_coefficient...);
  // Critical to underlapped spools; also below the spool limit (plant_config.cpp).
  v(F::Required("underlap", kLength, "m", kNonNegative)
        .Variable()
        .Plausible(0.0, 1e-3, 2e-5, "valve underlap"),
    p.underlap...);
  v(F::Defaulted("leakage", kDimensionless, "m^3/(s Pa)", kNonNegative)
        .Only(kThreeWay)
        .Variable()
        .Plausible(0.0, 1e-8, 1e-12, "leakage coefficient"),  // 1e-8: 6000 L/min at 100 bar
    p.leakage...);
  // Four-way: laminar leakage across the piston, A -> B; the same range as `leakage`.
  v(F::Defaulted("leakage_internal", kDimensionless, "m^3/(s Pa)", kNonNegative)
        .Only(kFourWay)
        .Variable()
        .Plausible(0.0, 1e-8, 1e-12, "internal leakage coefficient"),
    p.leakage_internal...);
  v(F::Required("mass", kMass, "kg", kPositive)
        .Variable()
        .Plausible(1e-3, 1e6, 30.0, "moving mass"),  // a 1 g spool-like piston .. 1000 t table
    p.mass...);
  v(F::Defaulted("gravity", kAcceleration, "m/s^2", kFinite)
        .Plausible(-11.0, 11.0, 9.81, "gravity along x"),  // any incline on Earth, 9.81 rounded up
    p.gravity...);
  v(F::Defaulted("laminar_pressure", kPressure, "Pa", kPositive)
        .Plausible(1e-2, 2e6, 1e4, "laminar pressure"),  // a regularisation, << supply
    p.laminar_pressure...);
  v(F::Defaulted("cavitation_pressure", kPressure, "Pa", kFinite)
        .Below("tank_pressure")
        .Plausible(-1e6, 1e6, 1e5, "cavitation pressure"),  // gauge -1 bar, or absolute 0
    p.cavitation_pressure...);
  v(F::Defaulted("cavitation_width", kPressure, "Pa", kPositive)
        .Plausible(1.0, 2e6, 5e4, "cavitation width"),
    p.cavitation_width...);
  // Rig effects (docs/model.md#rig-effects): 0 is none, and a plant file gets the key only when
  // it is set. Variable, with absolute variations (the nominal is usually 0).
  // Entrained air, eq. (A1): a few % of free air by volume at most in a working circuit.
  v(F::Defaulted("air_fraction", kDimensionless, "-", kNonNegative)
        .WrittenIfNonzero()
        .Variable()
        .Plausible(0.0, 0.2, 0.01, "free-air volume fraction"),
    p.air_fraction...);
  // Supply sag, eq. (S2): 1e14 Pa s/m^3 drops 100 bar at 6 L/min.
  v(F::Defaulted("supply_droop", kDimensionless, "Pa s/m^3", kNonNegative)
        .WrittenIfNonzero()
        .Variable()
        .Plausible(0.0, 1e14, 1e10, "supply droop"),
    p.supply_droop...);
  v(F::Defaulted("supply_time_constant", kTime, "s", kNonNegative)
        .WrittenIfNonzero()
        .Variable()
        .Plausible(0.0, 100.0, 0.02, "supply time constant"),
    p.supply_time_constant...);
  v(F::Required("valve.natural_frequency", kFrequency, "rad/s", kPositive)
        .Variable()
        .Plausible(10.0, 2e4, 1500.0, "valve natural frequency"),  // 1.6 Hz .. 3.2 kHz
    p.valve.natural_frequency...);
  v(F::Required("valve.damping", kDimensionless, "-", kPositive)
        .Variable()
        .Plausible(0.02, 10.0, 0.7, "valve damping ratio"),  // a ratio: 0.7, not 70 %
    p.valve.damping...);
  v(F::Required("valve.spool_limit", kLength, "m", kPositive)
        .Plausible(1e-5, 5e-2, 1e-3, "spool stroke limit"),  // 10 um .. 50 mm
    p.valve.spool_limit...);
  v(F::Defaulted("valve.delay", kTime, "s", kNonNegative)
        .Variable()
        .Plausible(0.0, 0.2, 1e-3, "valve delay"),  // a loop with more delay is no servo
    p.valve.delay...);
  // A worn or mis-set null: a few % of the spool stroke at most.
  v(F::Defaulted("valve.null_offset", kLength, "m", kFinite)
        .WrittenIfNonzero()
        .Variable()
        .Plausible(-1e-3, 1e-3, 1e-5, "valve null offset"),
    p.valve.null_offset...);
  // Command deadband on each side of null and total backlash, eqs. (V1), (V2) [m of command]:
  // below the spool limit, or the valve never opens.
  v(F::Defaulted("valve.deadband_positive", kLength, "m", kNonNegative)
        .Below("valve.spool_limit")
        .WrittenIfNonzero()
        .Variable()
        .Plausible(0.0, 1e-2, 1e-5, "valve deadband"),
    p.valve.deadband_positive...);
  v(F::Defaulted("valve.deadband_negative", kLength, "m", kNonNegative)
        .Below("valve.spool_limit")
        .WrittenIfNonzero()
        .Variable()
        .Plausible(0.0, 1e-2, 1e-5, "valve deadband"),
    p.valve.deadband_negative...);
  v(F::Defaulted("valve.backlash", kLength, "m", kNonNegative)
        .Below("valve.spool_limit")
        .WrittenIfNonzero()
        .Variable()
        .Plausible(0.0, 1e-2, 1e-5, "valve backlash"),
    p.valve.backlash...);
  // The electrical side (the deploy runtime's command in signal units): the signal that opens
  // the spool by rated_opening. 0: not given (both or neither; plant_config.cpp), and a file gets
  // the keys only when given. rated_signal is a current or a voltage (ValveParams::signal_unit):
  // a file writes it with its unit, "0.04 A" or "10 V".
  v(F::Defaulted("valve.rated_signal", kSignal, "A or V", kNonNegative)
        .WrittenIfNonzero()
        .Plausible(0.0, 100.0, 0.01, "rated valve signal"),  // 1 mA .. 100 mA, 10 V, 24 V
    p.valve.rated_signal...);
  v(F::Defaulted("valve.rated_opening", kLength, "m", kNonNegative)
        .WrittenIfNonzero()
        .Plausible(0.0, 5e-2, 1e-3, "spool opening at the rated signal"),  // as spool_limit
    p.valve.rated_opening...);
  v(F::Required("friction.viscous", kViscousFriction, "N s/m", kNonNegative)
        .Variable()
        .Plausible(0.0, 1e8, 1e3, "viscous friction"),  // seals .. presses of 100 t
    p.friction.viscous...);
  v(F::Defaulted("friction.coulomb", kForce, "N", kNonNegative)
        .Variable()
        .Plausible(0.0, 1e7, 100.0, "Coulomb friction"),  // 1000 t-force: a press' seals
    p.friction.coulomb...);
  v(F::Defaulted("friction.stribeck", kForce, "N", kNonNegative)
        .Variable()
        .Plausible(0.0, 1e7, 100.0, "Stribeck friction"),
    p.friction.stribeck...);
  v(F::Defaulted("friction.stribeck_velocity", kVelocity, "m/s", kPositive)
        .Plausible(1e-5, 1.0, 0.01, "Stribeck velocity"),
    p.friction.stribeck_velocity...);
  v(F::Defaulted("friction.smoothing_velocity", kVelocity, "m/s", kPositive)
        .Plausible(1e-7, 0.1, 1e-3, "friction smoothing velocity"),
    p.friction.smoothing_velocity...);
  v(F::Flag("end_stops.modelled"), p.end_stops.modelled...);
  v(F::Defaulted("end_stops.stiffness", kDimensionless, "N/m", kNonNegative)
        .Plausible(0.0, 1e13, 1e9, "end-stop stiffness"),  // a steel stop on a 2 m^2 ram
    p.end_stops.stiffness...);
  v(F::Defaulted("end_stops.damping", kViscousFriction, "N s/m", kNonNegative)
        .Plausible(0.0, 1e10, 1e5, "end-stop damping"),
    p.end_stops.damping...);
  v(F::Defaulted("end_stops.cushion", kLength, "m", kNonNegative)
        .Plausible(0.0, 1.0, 5e-3, "end-stop cushion"),
    p.end_stops.cushion...);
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
// a flag (the one field without a unit) that is neither required, variable nor bounded, and a
// plausible range for every other field.
static_assert([] {
  bool ok = true;
  int i = 0;
  VisitFieldInfo([&](const FieldInfo& f) {
    ok &= FieldIndex(f.name) == i++;
    ok &= f.below.empty() || (FieldIndex(f.below) >= 0 && FindField(f.below)->unit == f.unit);
    ok &= f.above.empty() || (FieldIndex(f.above) >= 0 && FindField(f.above)->unit == f.unit);
    ok &= f.configurations != 0 && (f.below_inclusive_in & ~f.configurations) == 0;
    ok &= f.below_inclusive_in == 0 || !f.below.empty();
    ok &= !f.unit.empty() || (!f.required && !f.variable && f.bound == Bound::kFinite);
    // Every scalar field has a plausible range that admits what its bound admits near 0.
    ok &= f.unit.empty() == !f.plausible.has_value();
    ok &= !f.plausible || (f.plausible->lo < f.plausible->hi &&
                           f.plausible->typical > 0.0 && !f.plausible->what.empty() &&
                           (f.bound != Bound::kPositive || f.plausible->lo > 0.0) &&
                           (f.bound != Bound::kNonNegative || f.plausible->lo >= 0.0));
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
