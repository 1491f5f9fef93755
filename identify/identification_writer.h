// The identified plant file (hydtune.plant/1): the guess's plant file with the fitted values,
// plus its "identification" block, the record of the fit: every estimate with its sigmas, the
// correlation, costs and residual statistics, the method's settings, the validation figures,
// each input log with its SHA-256, and the notes.
#pragma once

#include <string>

#include "io/json_reader.h"
#include "io/plant_config.h"
#include "identify/identify.h"

namespace hydtune {

// `options` are those Identify ran with; `columns_file` is the column map the logs were read
// through ("" = canonical SI columns). Reads the logs again for their SHA-256.
Json IdentificationJson(const Identification& id, const IdentifyOptions& options,
                        const std::string& columns_file);

// `priors` ({"mass": "5 %"}, empty: none) becomes identification.priors: the uncertainty of
// parameters that were not fitted (PlantConfig::priors).
PlantConfig IdentifiedPlant(const PlantConfig& guess, const Identification& id,
                            const IdentifyOptions& options, const std::string& columns_file,
                            const Json& priors = Json::object());

// Writes IdentifiedPlant atomically to `path`.
void WriteIdentifiedPlant(const std::string& path, const PlantConfig& guess,
                          const Identification& id, const IdentifyOptions& options,
                          const std::string& columns_file, const Json& priors = Json::object());

}  // namespace hydtune
