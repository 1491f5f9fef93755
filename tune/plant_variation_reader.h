// A tune file's plant variations -> the typed ones of plant_variation.h. Names are the dotted
// plant-file keys of the variable fields ("friction.viscous", "valve.natural_frequency"); any
// other name is an InputError with the nearest variable one suggested.
#pragma once

#include <string>
#include <vector>

#include "io/json_reader.h"
#include "tune/plant_variation.h"

namespace hydtune::tune {

// A scenario's plant_scale {"bulk_modulus": 0.8, "friction.viscous": 1.2, ...} at `r`: the
// nominal plant scaled, validated (InputError naming the file and key otherwise).
PlantParams<double> VaryPlant(const PlantParams<double>& nominal, ObjectReader r);

// The stability block's `key` ("corners": {"bulk_modulus": [0.8, 1.2], ...}): every combination
// of the low and high factors (CornerPlants), validated; none when the key is absent.
std::vector<NamedPlant> ReadCornerPlants(const PlantParams<double>& nominal,
                                         ObjectReader& stability, const std::string& key);

}  // namespace hydtune::tune
