// Plants around a nominal one: a tune file's multiplicative corners, and draws from the
// identification covariance (stability corners and on_samples scenarios).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "io/json_reader.h"
#include "io/plant_config.h"

namespace hydtune::tune {

// Multiplicative variation {"bulk_modulus": 0.8, "mass": 1.2, ...} of a plant, validated.
PlantParams<double> VaryPlant(const PlantParams<double>& p, ObjectReader r);
// `count` plants drawn from N(theta, sigma_scale^2 Sigma) over the identified parameters of
// `plant` (its "identification" block: parameters.<key>.std and the correlation matrix, as
// `hydtune identify` writes them), centred on the plant's own values. Deterministic in `seed`
// (std::mt19937_64). A draw that leaves the physical domain (ValidatePlant) is redrawn.
// InputError naming file and key if the plant has no usable covariance.
std::vector<PlantParams<double>> DrawParameterSamples(const PlantConfig& plant, int count,
                                                      std::uint64_t seed, double sigma_scale,
                                                      const std::string& file,
                                                      const std::string& key);

}  // namespace hydtune::tune
