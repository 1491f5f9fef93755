// The plant's physical domain: CheckPlant says which field (or the plant as a whole) leaves it.
// Typed and JSON-free, so that the plant file's reader (io/plant_config.h) and the plant
// variations of tune and check (core/plant_variation.h) hold a plant to the same rules.
#pragma once

#include <optional>
#include <string>

#include "hydtune/plant.h"
#include "hydtune/plant_fields.h"

namespace hydtune {

// A plant outside the physical domain: the first field (in field-list order) that breaks its own
// bound, else the first that breaks a relation to another field (annulus_area below
// piston_area, ...), else the plant as a whole (key "") when it cannot hold its load.
struct PlantIssue {
  std::string key;      // dotted plant-file key, "" for the whole plant
  std::string message;  // what was expected, and the value found
};
std::optional<PlantIssue> CheckPlant(const PlantParams<double>& p);
// "file: key 'path.key': message", as InputError messages read.
std::string PlantIssueText(const PlantIssue& issue, const std::string& file,
                           const std::string& path);

// "three_way" or "four_way", as a plant file's "configuration" names it.
const char* ConfigurationName(Configuration c);
// Why field f, of the other configuration, is no key of a `plant` plant, and what this one calls
// it: 'is no key of a "four_way" plant ("configuration"); did you mean ...'.
std::string OtherConfigurationKey(const FieldInfo& f, Configuration plant);

}  // namespace hydtune
