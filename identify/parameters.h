// The plant parameters identification can free, by their plant-file key (the dotted names of the
// plant's field list, models/hydtune/plant_fields.h), with what identification adds to them.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "hydtune/plant.h"

namespace hydtune {

// In the order of AllParams(); identification's equation-error stage names them directly.
enum class ParamId {
  kBulkModulus, kFlowCoefficient, kViscous, kCoulomb, kStribeck, kUnderlap, kLeakage, kMass,
  kValveFrequency, kValveDamping, kDeadVolume, kLeakageInternal, kDeadVolumeA, kDeadVolumeB
};

struct ParamInfo {
  ParamId id;
  const char* key;         // dotted plant-file key
  double typical;          // scale when the guess is 0 (SI)
  bool valve;              // fitted from the u -> x_v channel, not the x, p_c channels
  int field;               // position in the plant's field list (FieldIndex(key))
  bool strictly_positive;  // the field's bound is Bound::kPositive (beta, c, m, w_e, z_e); the
                           // others may reach 0
};

// Every parameter of either configuration, indexed by ParamId.
const std::vector<ParamInfo>& AllParams();
// The parameters of a plant of configuration c (its fields, plant_fields.h's AppliesTo), in
// AllParams() order: a three-way plant's are AllParams() without leakage_internal,
// dead_volume_a and dead_volume_b; a four-way plant's have those three in place of dead_volume
// and leakage.
const std::vector<ParamInfo>& ParamsOf(Configuration c);
std::optional<ParamInfo> FindParam(const std::string& key);
const std::vector<std::string>& DefaultFreeParams();

// The field of `p` that `id` names (every key is a scalar field: checked at compile time).
template <class T>
T& ParamRef(PlantParams<T>& p, ParamId id) {
  return *ScalarFieldAt(p, AllParams()[static_cast<int>(id)].field);
}

}  // namespace hydtune
