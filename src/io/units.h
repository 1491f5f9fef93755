// Physical quantities at the edge of hydtune: a JSON number is SI; a string "<number> <unit>" is
// converted to SI once, here, with the unit's dimension checked against the key's.
#pragma once

#include <string>

namespace hydtune {

enum class Dimension {
  kDimensionless,
  kPressure,         // Pa, kPa, MPa, bar, psi
  kLength,           // m, cm, mm, µm, um
  kArea,             // m^2, cm^2, mm^2
  kVolume,           // m^3, L, cm^3
  kFlow,             // m^3/s, L/min
  kMass,             // kg
  kTime,             // s, ms
  kFrequency,        // angular: rad/s, Hz (stored as rad/s: 1 Hz = 2 pi rad/s)
  kCyclicFrequency,  // cyclic: Hz, rad/s (stored as Hz; signal and reference frequencies)
  kForce,            // N
  kViscousFriction,  // N*s/m, N.s/m, N s/m, Ns/m
  kVelocity,         // m/s, mm/s
  kAcceleration,     // m/s^2
};

const char* DimensionName(Dimension d);

// "<number> <unit>" -> SI value. Throws std::invalid_argument with a message saying what was
// expected (the caller adds file and key). Rejects NaN, inf, overflow, unknown units, and units
// of another dimension.
double ParseQuantity(const std::string& text, Dimension dim);

}  // namespace hydtune
