// The plant parameter file, "schema": "hydtune.plant/1" <-> PlantParams<double>.
#pragma once

#include <string>
#include <vector>

#include "io/json_reader.h"
#include "hydtune/plant.h"

namespace hydtune {

struct PlantConfig {
  std::string name;
  PlantParams<double> params;
  Json identification;  // optional "identification" block written by `hydtune identify`; kept as is
  std::string source;   // file it was read from ("" if inline)
  std::vector<std::string> notes;  // conversions made while reading (e.g. a valve datasheet)
};

// Parses a plant object (the whole file, or an inline "plant" object of an experiment at `path`).
// Validates right after parsing; every error is an InputError naming file and key.
PlantConfig PlantFromJson(const Json& j, const std::string& file, const std::string& path);
PlantConfig LoadPlantFile(const std::string& path);
// A config's plant reference `j` at `key` of `file`: a path (relative to base_dir unless
// absolute; `source` is the resolved path) or an inline plant object (`source` "").
PlantConfig PlantFromReference(const Json& j, const std::string& base_dir,
                               const std::string& file, const std::string& key);
// Plain SI numbers, every key, "schema" first.
Json PlantToJson(const PlantConfig& plant);
// Non-physical values -> InputError (file, key, expected range).
void ValidatePlant(const PlantParams<double>& p, const std::string& file, const std::string& path);

}  // namespace hydtune
