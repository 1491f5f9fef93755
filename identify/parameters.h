// The plant parameters identification can free, by their plant-file key.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "hydtune/plant.h"

namespace hydtune {

enum class ParamId {
  kBulkModulus, kFlowCoefficient, kViscous, kCoulomb, kStribeck, kUnderlap, kLeakage, kMass,
  kValveFrequency, kValveDamping
};

struct ParamInfo {
  ParamId id;
  const char* key;         // plant-file key
  double typical;          // scale when the guess is 0 (SI)
  bool strictly_positive;  // beta, c, m, w_e, z_e must stay > 0; the others may reach 0
  bool valve;              // fitted from the u -> x_v channel, not the x, p_c channels
};

const std::vector<ParamInfo>& AllParams();
std::optional<ParamInfo> FindParam(const std::string& key);
const std::vector<std::string>& DefaultFreeParams();

template <class T>
T& ParamRef(PlantParams<T>& p, ParamId id) {
  switch (id) {
    case ParamId::kBulkModulus: return p.bulk_modulus;
    case ParamId::kFlowCoefficient: return p.flow_coefficient;
    case ParamId::kViscous: return p.friction.viscous;
    case ParamId::kCoulomb: return p.friction.coulomb;
    case ParamId::kStribeck: return p.friction.stribeck;
    case ParamId::kUnderlap: return p.underlap;
    case ParamId::kLeakage: return p.leakage;
    case ParamId::kMass: return p.mass;
    case ParamId::kValveFrequency: return p.valve.natural_frequency;
    case ParamId::kValveDamping: return p.valve.damping;
  }
  return p.mass;  // unreachable
}

}  // namespace hydtune
