#include "identify/parameters.h"

namespace hydtune {

const std::vector<ParamInfo>& AllParams() {
  static const std::vector<ParamInfo> kAll = {
      {ParamId::kBulkModulus, "bulk_modulus", 1e9, true, false},
      {ParamId::kFlowCoefficient, "flow_coefficient", 1e-4, true, false},
      {ParamId::kViscous, "friction.viscous", 1e3, false, false},
      {ParamId::kCoulomb, "friction.coulomb", 100.0, false, false},
      {ParamId::kStribeck, "friction.stribeck", 100.0, false, false},
      {ParamId::kUnderlap, "underlap", 1e-5, false, false},
      {ParamId::kLeakage, "leakage", 1e-12, false, false},
      {ParamId::kMass, "mass", 10.0, true, false},
      {ParamId::kValveFrequency, "valve.natural_frequency", 300.0, true, true},
      {ParamId::kValveDamping, "valve.damping", 0.7, true, true},
  };
  return kAll;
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
