// The parameters identification can free: the plant's, by their plant-file key (the dotted names
// of the plant's field list, models/hydtune/plant_fields.h), with what identification adds to
// them, and the two pressure sensors' biases, which are parameters of the measurement rather than
// of the plant (SensorBias: what the log's column reads is the true pressure plus the bias), keyed
// as an experiment's sensors are ("sensors.pc.bias", "sensors.ps.bias").
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "hydtune/plant.h"

namespace hydtune {

// In the order of AllParams(); identification's equation-error stage names them directly.
enum class ParamId {
  kBulkModulus, kFlowCoefficient, kViscous, kCoulomb, kStribeck, kUnderlap, kLeakage, kMass,
  kValveFrequency, kValveDamping, kDeadVolume, kLeakageInternal, kDeadVolumeA, kDeadVolumeB,
  kValveDelay, kNullOffset, kPcBias, kPsBias
};

// A pressure sensor's constant offset [Pa]: the log's column reads the true pressure + bias. The
// p_c sensor's (three-way plants) and the supply's.
template <class T>
struct SensorBias {
  T pc{0.0};
  T ps{0.0};
};

// Which sensor a parameter is the bias of (ParamInfo::sensor).
enum class Sensor : signed char { kNone = -1, kPc = 0, kPs = 1 };

struct ParamInfo {
  ParamId id;
  const char* key;         // dotted plant-file key
  double typical;          // scale when the guess is 0 (SI)
  bool valve;              // fitted from the u -> x_v channel, not the x, p_c channels
  int field;               // position in the plant's field list (FieldIndex(key)); -1 for a
                           // sensor's bias
  bool strictly_positive;  // the field's bound is Bound::kPositive (beta, c, m, w_e, z_e); the
                           // others may reach 0
  bool may_be_negative;    // the field's bound is Bound::kFinite (the null offset, the biases)
  Sensor sensor;           // the sensor whose bias it is, or kNone for a plant field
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

// The field of `p` that `id` names (every plant key is a scalar field: checked at compile
// time); `id` must be a plant parameter (field >= 0).
template <class T>
T& ParamRef(PlantParams<T>& p, ParamId id) {
  return *ScalarFieldAt(p, AllParams()[static_cast<int>(id)].field);
}
// The plant field or the sensor bias that `id` names.
template <class T>
T& ParamRef(PlantParams<T>& p, SensorBias<T>& b, ParamId id) {
  switch (AllParams()[static_cast<int>(id)].sensor) {
    case Sensor::kPc:
      return b.pc;
    case Sensor::kPs:
      return b.ps;
    case Sensor::kNone:
      break;
  }
  return ParamRef(p, id);
}

}  // namespace hydtune
