// The physical dimension of a quantity: which units a file may give it in. A plain enum here so
// that the plant's field list (plant_fields.h) can name each field's dimension; unit symbols,
// names and parsing live in src/io/units.h.
#pragma once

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
  kSignal,           // a valve's electrical signal: a current (A, mA) or a voltage (V, mV)
};

}  // namespace hydtune
