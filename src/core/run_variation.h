// Run settings that a Monte Carlo draw varies beside the plant's fields (a tune file's "ranges"):
// each sensor channel's bias and the sampling jitter's amplitude, named by their keys in a run
// ("sensors.pc.bias", "jitter.amplitude"). A drawn sample's values carry them (DrawnPlant), and
// every scenario run on that sample takes them (ApplyRunValues): the same rig in each.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "core/plant_check.h"
#include "core/plant_variation.h"
#include "core/simulate.h"
#include "hydtune/dimension.h"

namespace hydtune::tune {

struct RunFieldInfo {
  std::string_view name;  // run key: "sensors.x.bias", "jitter.amplitude"
  Dimension dimension;
  std::string_view unit;  // SI
  bool non_negative;      // else any finite value
  bool four_way_only;     // the chamber channels pa, pb
};

// Every run field, in the order messages list them.
const std::vector<RunFieldInfo>& RunFields();
std::optional<RunFieldInfo> FindRunField(std::string_view name);
// The SI unit of a plant field or run field `name`, "" if it is neither.
std::string VariationUnit(std::string_view name);

// Why `value` cannot be run field `name`'s on a plant of configuration c, or nothing (its sign;
// a chamber channel on a three-way plant). Key: the name.
std::optional<PlantIssue> CheckRunValue(const std::string& name, double value, Configuration c);

// Each value of `values` that names a run field set in *s (a chamber channel not set yet starts
// from the pc channel's config); the plant fields among them are left alone.
void ApplyRunValues(const std::vector<FieldValue>& values, RunSettings* s);

}  // namespace hydtune::tune
