// The identified plant file (hydtune.plant/1): the guess's plant file with the fitted values,
// plus its "identification" block, the record of the fit: every estimate with its sigmas, the
// correlation, costs and residual statistics, the method's settings, the validation figures,
// each input log with its SHA-256, and the notes. Written from the typed record identify
// returns (core/identification_record.h), so io needs nothing of identify.
#pragma once

#include <string>
#include <vector>

#include <string>

#include "core/identification_record.h"
#include "io/json_reader.h"
#include "io/plant_config.h"

namespace hydtune {

// The "identification" block. Reads the logs (and the column map) again for their SHA-256.
Json IdentificationJson(const IdentificationRecord& record);

// The name of the plant identified from `guess`: "<guess's name>_identified" (the guess's name
// if it ends so already: a plant identified again).
std::string IdentifiedName(const std::string& guess);

// The guess with record.plant's values, the identification block and its own `name`.
// `priors` ({"mass": "5 %"}, empty: none) becomes identification.priors: the uncertainty of
// parameters that were not fitted (PlantConfig::priors).
PlantConfig IdentifiedPlant(const PlantConfig& guess, const IdentificationRecord& record,
                            const std::string& name, const Json& priors = Json::object());

// The identified plant's priors from the guess: the guess's identification.priors, less those of
// the parameters now fitted (`fitted`, plant keys), whose names go to `dropped` (may be null).
Json GuessPriors(const PlantConfig& guess, const std::vector<std::string>& fitted,
                 std::vector<std::string>* dropped);

// A fitted value no rig has (beta = 10 Pa from a log in bar) is the logs' units or a guess far
// off, not a result; a plant file holding it would be refused when read back. InputError naming
// the field and the guess file `model`.
void RequirePlausibleFit(const PlantParams<double>& fitted, const std::string& model);

// Writes IdentifiedPlant atomically to `path`, as a plant file (PlantFileJson).
void WriteIdentifiedPlant(const std::string& path, const PlantConfig& guess,
                          const IdentificationRecord& record, const std::string& name,
                          const Json& priors = Json::object());

}  // namespace hydtune
