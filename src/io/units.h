// Physical quantities at the edge of hydtune: a JSON number is SI; a string "<number> <unit>" is
// converted to SI once, here, with the unit's dimension checked against the key's.
#pragma once

#include <string>
#include <vector>

#include "hydtune/dimension.h"

namespace hydtune {

const char* DimensionName(Dimension d);

// "<number> <unit>" -> SI value. Throws std::invalid_argument with a message saying what was
// expected (the caller adds file and key). Rejects NaN, inf, overflow, unknown units, and units
// of another dimension.
double ParseQuantity(const std::string& text, Dimension dim);
// `v` to `digits` significant digits for messages, with a short exponent: "1.034e7", "1e-5".
std::string ShortNumber(int digits, double v);

// The units a file may give a quantity of `dim` in, one spelling per unit, SI first ("m", "cm",
// "mm", "um"): what a "did you mean" may offer. Empty for a dimensionless number.
std::vector<std::string> UnitSymbols(Dimension dim);

}  // namespace hydtune
