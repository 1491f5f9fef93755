// A tune file's plant variations -> the typed ones of core/plant_variation.h. Names are the
// dotted plant-file keys of the variable fields ("friction.viscous", "valve.natural_frequency");
// any other name is an InputError with the nearest variable one suggested.
#pragma once

#include <string>
#include <vector>

#include "core/plant_variation.h"
#include "io/json_reader.h"

namespace hydtune::tune {

// A scenario's plant_scale {"bulk_modulus": 0.8, "friction.viscous": 1.2, ...} at `r`: the
// nominal plant scaled, validated (InputError naming the file and key otherwise).
PlantParams<double> VaryPlant(const PlantParams<double>& nominal, ObjectReader r);

// A scenario's plant_set {"valve.delay": "0.5 ms", "friction.coulomb": "60 N"} at `r`: absolute
// values in the field's units (a plain number is SI), applied to `nominal`, validated.
PlantParams<double> SetPlantFields(const PlantParams<double>& nominal, ObjectReader r);

// The stability block's `key` ("corners": {"bulk_modulus": [0.8, 1.2], "friction.coulomb":
// ["0 N", "60 N"], ...}): every combination of the low and high factors (numbers) or values
// (quantities with units) (CornerPlants), validated; none when the key is absent.
std::vector<NamedPlant> ReadCornerPlants(const PlantParams<double>& nominal,
                                         ObjectReader& stability, const std::string& key);

// The tune file's `key` ("ranges": {"valve.natural_frequency": ["-20 %", "+20 %"],
// "valve.delay": [0, "0.5 ms"], ...}) at `r`: each bound a percentage of the nominal value
// ("<number> %") or an absolute value (a number in SI, or a quantity with the field's units);
// every range checked on `nominal` (CheckRange). None when the key is absent. InputError naming
// the file and key ("ranges.mass") otherwise.
std::vector<ParameterRange> ReadParameterRanges(const PlantParams<double>& nominal, ObjectReader& r,
                                                const std::string& key);

}  // namespace hydtune::tune
