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
};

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
  return true;
}());

}  // namespace

const std::vector<ParamInfo>& AllParams() {
  static const std::vector<ParamInfo> kAll = [] {
    std::vector<ParamInfo> all;
    for (const Row& r : kRows) {
      all.push_back({r.id, r.key, r.typical, r.valve, FieldIndex(r.key),
                     FindField(r.key)->bound == Bound::kPositive});
    }
    return all;
  }();
  return kAll;
}

const std::vector<ParamInfo>& ParamsOf(Configuration c) {
  static const std::vector<ParamInfo> kThree = [] {
    std::vector<ParamInfo> out;
    for (const ParamInfo& p : AllParams())
      if (FindField(p.key)->AppliesTo(Configuration::kThreeWay)) out.push_back(p);
    return out;
  }();
  static const std::vector<ParamInfo> kFour = [] {
    std::vector<ParamInfo> out;
    for (const ParamInfo& p : AllParams())
      if (FindField(p.key)->AppliesTo(Configuration::kFourWay)) out.push_back(p);
    return out;
  }();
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
