// The plant parameter file, "schema": "hydtune.plant/1" <-> PlantParams<double>. Its keys,
// units, bounds and defaults are the plant's field list (models/hydtune/plant_fields.h).
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "core/identified_covariance.h"
#include "core/plant_check.h"
#include "hydtune/plant.h"
#include "io/json_reader.h"

namespace hydtune {

struct PlantConfig {
  std::string name;
  PlantParams<double> params;
  Json identification;  // optional "identification" block written by `hydtune identify`; kept as is
  // Read from `identification` (SetIdentification keeps the two together), or why there is no
  // usable one: a plant that was never identified, or whose fit's covariance failed. Not an error
  // until something needs it (RequireCovariance).
  std::optional<IdentifiedCovariance> covariance;
  std::string no_covariance_reason;
  // "identification": {"priors": {"mass": "5 %", "valve.damping": 0.05}}: the uncertainty of
  // parameters that were not fitted, as sigma [the field's SI unit] (a percentage of the
  // plant's value, a quantity, or a plain SI number). Folded into `covariance` as independent
  // of everything else, so that parameter_samples and check --samples vary them too; with no
  // fit at all they make the covariance alone.
  std::vector<std::pair<std::string, double>> priors;
  std::string source;   // file it was read from ("" if inline)
  std::vector<std::string> notes;  // conversions made while reading (e.g. a valve datasheet)
};

// Who wrote a plant's JSON. A plant file, or an inline plant a user writes into an experiment,
// must give an angular frequency its unit: `valve.natural_frequency: 110` may be a datasheet's
// Hz or rad/s, so a plain number there is refused. A block hydtune wrote itself (a controller
// file's model) holds plain SI numbers by its schema, and a plant file hydtune writes
// (PlantFileJson) gives the unit.
enum class PlantAuthor { kHydtune, kUser };

// Parses a plant object (the whole file, or an inline "plant" object of an experiment at `path`).
// Validates right after parsing; every error is an InputError naming file and key.
PlantConfig PlantFromJson(const Json& j, const std::string& file, const std::string& path,
                          PlantAuthor author = PlantAuthor::kHydtune);
// A plant file (PlantAuthor::kUser).
PlantConfig LoadPlantFile(const std::string& path);
// A config's plant reference `j` at `key` of `file`: a path (relative to base_dir unless
// absolute; `source` is the resolved path; read as a plant file) or an inline plant object
// (`source` "") written by `author`.
PlantConfig PlantFromReference(const Json& j, const std::string& base_dir, const std::string& file,
                               const std::string& key, PlantAuthor author = PlantAuthor::kHydtune);
// Plain SI numbers, every key, "schema" first.
Json PlantToJson(const PlantConfig& plant);
// PlantToJson as a plant file: each angular frequency with its unit ("255 rad/s", the same
// double), so that LoadPlantFile reads it back (PlantAuthor::kUser).
Json PlantFileJson(const PlantConfig& plant);

// The valve's electrical side (valve.rated_signal, valve.rated_opening in a plant file; a
// controller file's "valve_signal" block): a command u [m] is the signal u / rated_opening *
// rated_signal, in A or V. `unit` kNone: not given.
struct ValveSignal {
  double rated_signal = 0.0;   // [A] or [V], SI, > 0 when given
  double rated_opening = 0.0;  // [m], > 0 when given
  SignalUnit unit = SignalUnit::kNone;
};
// `key` of `o` as a rated signal: a string "<number> <unit>" of a current (A, mA) or a voltage
// (V, mV), > 0; a plain number is refused (A or V?). InputError naming file and key.
double ReadRatedSignal(ObjectReader& o, const std::string& key, SignalUnit* unit);
// "rated_signal" and "rated_opening" of `o`, both or neither (InputError naming the missing key).
ValveSignal ReadValveSignal(ObjectReader& o);
// {"rated_opening": x, "rated_signal": "0.04 A"}: the shortest text that reads back to the same
// doubles.
Json ValveSignalJson(const ValveSignal& s);
ValveSignal ValveSignalOf(const PlantParams<double>& p);
const char* SignalUnitSymbol(SignalUnit unit);  // "A", "V"; "" for kNone

// CheckPlant as an InputError (file, key, expected range).
void ValidatePlant(const PlantParams<double>& p, const std::string& file, const std::string& path);

// A physical plant a user would not mean: the first field (in field-list order) outside its
// plausible range (plant_fields.h), else the first outside a range set by other fields
// (dead_volume at most 1 L + 10 x A * stroke, underlap at most valve.spool_limit). With the
// plant's JSON (`raw`, as read by PlantFromJson) the message quotes the value as written and
// offers the unit that brings it into range: "12000 Pa is no plausible bulk modulus for oil (1e8
// to 5e9 Pa); did you mean \"12000 bar\"?". PlantFromJson refuses such a plant; plant variations
// (tune, check) are held to CheckPlant alone.
std::optional<PlantIssue> CheckPlausible(const PlantParams<double>& p, const Json* raw = nullptr);
// The range CheckPlausible holds field `name` of `p` to, with the reason when another field
// narrows it ("" otherwise); nullopt for the flag or an unknown name.
struct PlausibleSpan {
  double lo, hi;
  std::string why;
};
std::optional<PlausibleSpan> PlausibleSpanOf(const PlantParams<double>& p, std::string_view name);

// Sets plant->identification and reads its covariance (or the reason there is none).
void SetIdentification(Json identification, PlantConfig* plant);
// A prior's sigma [SI] for field `name` of `p` from `value` ("5 %" of the value, "2 kg", or a
// plain SI number), or an error message (unknown or not an uncertain parameter, sigma not
// positive and finite, a percentage of 0).
struct PriorSigma {
  double sigma = 0.0;
  std::string error;  // empty if valid
};
PriorSigma ParsePrior(const std::string& name, const Json& value, const PlantParams<double>& p);
// plant.covariance, or InputError "file: key 'key': <why there is none>".
const IdentifiedCovariance& RequireCovariance(const PlantConfig& plant, const std::string& file,
                                              const std::string& key);

}  // namespace hydtune
