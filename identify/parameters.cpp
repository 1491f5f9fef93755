#include "identify/parameters.h"

#include "hydtune/plant_fields.h"

namespace hydtune {
namespace {

// What identification adds to the plant's field list, keyed by the field's name.
struct Row {
  ParamId id;
  const char* key;
  double typical;
  bool valve;
};

constexpr Row kRows[] = {
    {ParamId::kBulkModulus, "bulk_modulus", 1e9, false},
    {ParamId::kFlowCoefficient, "flow_coefficient", 1e-4, false},
    {ParamId::kViscous, "friction.viscous", 1e3, false},
    {ParamId::kCoulomb, "friction.coulomb", 100.0, false},
    {ParamId::kStribeck, "friction.stribeck", 100.0, false},
    {ParamId::kUnderlap, "underlap", 1e-5, false},
    {ParamId::kLeakage, "leakage", 1e-12, false},
    {ParamId::kMass, "mass", 10.0, false},
    {ParamId::kValveFrequency, "valve.natural_frequency", 300.0, true},
    {ParamId::kValveDamping, "valve.damping", 0.7, true},
    {ParamId::kDeadVolume, "dead_volume", 1e-5, false},
    {ParamId::kLeakageInternal, "leakage_internal", 1e-12, false},
    {ParamId::kDeadVolumeA, "dead_volume_a", 1e-5, false},
    {ParamId::kDeadVolumeB, "dead_volume_b", 1e-5, false},
    // The valve's pure command delay is fitted in the u -> x_v fit (valve_fit.h); the null offset
    // shifts the metering edges (plant.h's Flow), which the piston fit sees through the measured
    // x_v.
    {ParamId::kValveDelay, "valve.delay", 1e-3, true},
    {ParamId::kNullOffset, "valve.null_offset", 1e-5, false},
};

// The sensors' biases, after the plant rows in ParamId order: parameters of the piston fit's
// measurement (the p_c channel it matches, the p_s that drives it). Scale 10 kPa.
struct SensorRow {
  ParamId id;
  const char* key;
  Sensor sensor;
  bool four_way;  // a four-way plant has p_a, p_b in place of p_c: no p_c bias there
};
constexpr SensorRow kSensorRows[] = {
    {ParamId::kPcBias, "sensors.pc.bias", Sensor::kPc, false},
    {ParamId::kPsBias, "sensors.ps.bias", Sensor::kPs, true},
};
constexpr double kBiasScale = 1e4;

// Rows in ParamId order, each naming a scalar field that tune may vary too (the same names and
// the same parameters on both sides of an identified plant file). A four-way-only field is
// exempt from the `variable` requirement.
static_assert([] {
  int i = 0;
  for (const Row& r : kRows) {
    const auto f = FindField(r.key);
    if (static_cast<int>(r.id) != i++ || !f || f->unit.empty()) return false;
    if (!f->variable && f->AppliesTo(Configuration::kThreeWay)) return false;
  }
  for (const SensorRow& r : kSensorRows)
    if (static_cast<int>(r.id) != i++) return false;
  return true;
}());

}  // namespace

const std::vector<ParamInfo>& AllParams() {
  static const std::vector<ParamInfo> kAll = [] {
    std::vector<ParamInfo> all;
    for (const Row& r : kRows) {
      const Bound b = FindField(r.key)->bound;
      all.push_back({r.id, r.key, r.typical, r.valve, FieldIndex(r.key), b == Bound::kPositive,
                     b == Bound::kFinite, Sensor::kNone});
    }
    for (const SensorRow& r : kSensorRows)
      all.push_back({r.id, r.key, kBiasScale, false, -1, false, true, r.sensor});
    return all;
  }();
  return kAll;
}

namespace {

bool AppliesTo(const ParamInfo& p, Configuration c) {
  if (p.sensor == Sensor::kNone) return FindField(p.key)->AppliesTo(c);
  for (const SensorRow& r : kSensorRows)
    if (r.id == p.id) return c == Configuration::kThreeWay || r.four_way;
  return false;
}

std::vector<ParamInfo> Of(Configuration c) {
  std::vector<ParamInfo> out;
  for (const ParamInfo& p : AllParams())
    if (AppliesTo(p, c)) out.push_back(p);
  return out;
}

}  // namespace

const std::vector<ParamInfo>& ParamsOf(Configuration c) {
  static const std::vector<ParamInfo> kThree = Of(Configuration::kThreeWay);
  static const std::vector<ParamInfo> kFour = Of(Configuration::kFourWay);
  return c == Configuration::kFourWay ? kFour : kThree;
}

std::optional<ParamInfo> FindParam(const std::string& key) {
  for (const auto& p : AllParams())
    if (key == p.key) return p;
  return std::nullopt;
}

const std::vector<std::string>& DefaultFreeParams() {
  static const std::vector<std::string> kDefault = {"bulk_modulus", "flow_coefficient",
                                                     "friction.viscous", "friction.coulomb"};
  return kDefault;
}

}  // namespace hydtune
