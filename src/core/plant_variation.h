// Plants around a nominal one: multiplicative variations of its variable fields (a tune file's
// plant_scale and stability corners), and draws from the identification covariance (stability
// corners and on_samples scenarios). Typed and JSON-free: the tune file's JSON is read in
// io/plant_variation_reader.h.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "core/identified_covariance.h"
#include "core/plant_check.h"
#include "hydtune/plant.h"

namespace hydtune::tune {

// Field `name` (a dotted plant-file key the field list marks variable) times `factor` (> 0).
struct FieldScale {
  std::string name;
  double factor;
};

// The plant-file keys of the variable fields of a plant of configuration c, in field-list order.
const std::vector<std::string>& VariableFieldNames(Configuration c);

// Why `name` cannot vary on `nominal`: not a variable field, or one of the other configuration
// (naming the plant's); nothing if it can.
std::optional<PlantIssue> CheckVariableField(const std::string& name,
                                             const PlantParams<double>& nominal);

// `nominal` with each named field multiplied by its factor, into *out; or what is wrong: a name
// that is not a variable field or a factor that is not positive (key: that name), or the scaled
// plant's CheckPlant issue.
std::optional<PlantIssue> ScalePlant(const PlantParams<double>& nominal,
                                     const std::vector<FieldScale>& scales,
                                     PlantParams<double>* out);

// Field `name` set to `value` [SI]: an absolute variation, for a parameter whose nominal value
// may be 0 (valve.delay, friction.coulomb), which no factor moves.
struct FieldValue {
  std::string name;
  double value;
};
// `nominal` with each named field set, into *out; or the issue (as ScalePlant).
std::optional<PlantIssue> SetPlant(const PlantParams<double>& nominal,
                                   const std::vector<FieldValue>& values, PlantParams<double>* out);

// One axis of the stability corners: a variable field and its low and high factors, or with
// `absolute` its low and high values [SI].
struct CornerAxis {
  std::string name;
  double low;
  double high;
  bool absolute = false;
};
using NamedPlant = std::pair<std::string, PlantParams<double>>;

// Every combination of low and high factors over the axes (2^n plants, axis 0 alternating
// fastest), named "bulk_modulus x0.8, friction.coulomb 60 N", into *out; or the first corner's
// issue.
std::optional<PlantIssue> CornerPlants(const PlantParams<double>& nominal,
                                       const std::vector<CornerAxis>& axes,
                                       std::vector<NamedPlant>* out);

// `count` plants drawn from N(theta, sigma_scale^2 Sigma) over the identified parameters,
// centred on `nominal`'s own values of them. Deterministic in `seed` (std::mt19937_64). A draw
// that leaves the physical domain (CheckPlant) is drawn again. InputError "file: key 'key': ..."
// if the correlation is not positive definite, a name is not a scalar field of the plant, or
// 100 draws in a row leave the domain.
std::vector<PlantParams<double>> DrawParameterSamples(const IdentifiedCovariance& covariance,
                                                      const PlantParams<double>& nominal,
                                                      int count, std::uint64_t seed,
                                                      double sigma_scale, const std::string& file,
                                                      const std::string& key);

// One parameter of a Monte Carlo run (a tune file's "ranges"): a variable field drawn uniformly
// between its low and high bound, each either relative to the nominal value (a fraction:
// -0.2 for "-20 %") or absolute [SI]; or a run setting (core/run_variation.h: a sensor bias, the
// jitter amplitude), absolute only.
struct RangeBound {
  double value = 0.0;
  bool relative = false;
};
struct ParameterRange {
  std::string name;  // a variable plant-file key ("valve.natural_frequency")
  RangeBound low, high;
};
// The bound's value [SI] on `nominal`.
double RangeValue(const ParameterRange& r, const RangeBound& b, const PlantParams<double>& nominal);

// The ranges check uses without a tune file (a rig's usual spread): valve natural frequency
// -20..+20 %, mass 0..+10 %, bulk modulus -20..0 %, Coulomb friction 0..60 N, valve delay
// 0..0.5 ms.
std::vector<ParameterRange> DefaultRanges();

// What is wrong with `r` on `nominal`, or nothing: not a variable field; a percentage of a
// nominal 0 (which no percentage moves); low above high; a bound the plant cannot take alone
// (CheckPlant with only that field moved). The issue's key is the range's name.
std::optional<PlantIssue> CheckRange(const ParameterRange& r, const PlantParams<double>& nominal);

// A drawn plant and the values its drawn fields took [SI], in the order of the ranges (or of
// the identified parameters). The values of run settings are in `values` only: a sample's
// scenarios take them (ApplyRunValues).
struct DrawnPlant {
  PlantParams<double> plant;
  std::vector<FieldValue> values;
};

// `count` plants, every range's field drawn uniformly and independently in [low, high] (a
// 53-bit uniform from std::mt19937_64). Plant k has its own generator, seeded from `seed` and k
// only, so plant k is the same whatever the count (and the thread count of its use). A plant
// CheckPlant refuses is drawn again; InputError "file: key 'key': ..." after 100 in a row, or if
// a range fails CheckRange.
std::vector<DrawnPlant> DrawRangeSamples(const std::vector<ParameterRange>& ranges,
                                         const PlantParams<double>& nominal, int count,
                                         std::uint64_t seed, const std::string& file,
                                         const std::string& key);

// A well-mixed 64-bit seed for stream `k` of `seed` (SplitMix64 of both): the per-sample
// generators of DrawRangeSamples and the per-sample, per-scenario sensor noise of a Monte Carlo
// run.
std::uint64_t StreamSeed(std::uint64_t seed, std::uint64_t k);

}  // namespace hydtune::tune
