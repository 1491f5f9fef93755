// The covariance of a plant's identified parameters, as typed values: what `hydtune identify`
// estimates (its "identification" block, read in io/plant_config.h) and what the tune's and the
// check's parameter samples are drawn from (core/plant_variation.h).
#pragma once

#include <string>
#include <vector>

namespace hydtune {

// The covariance of identified parameters, from an "identification" block as `hydtune identify`
// writes it: parameters.<name>.std and correlation {parameters: [names], matrix: [[...]]}.
struct IdentifiedCovariance {
  std::vector<std::string> names;   // dotted plant-file keys, in the order of the matrix
  std::vector<double> std_dev;      // sigma of each, >= 0 [the field's SI unit]
  std::vector<double> correlation;  // row-major names.size() x names.size()
};

}  // namespace hydtune
