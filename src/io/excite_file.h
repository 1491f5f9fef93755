// `hydtune excite`'s files, from its typed record (core/excitation.h): EXCITE.csv, the columns
// t,reference,dither at the controller's sample period from t = 0 (reference in extension
// x - L [m], dither a spool position [m] added to the command; an experiment plays it as
// {"type": "file", "path": "EXCITE.csv"}), and EXCITE.json ("hydtune.excitation/1": the design,
// the limits it kept, what the simulation saw and the predicted sigma of each free parameter,
// beside a hand-made multisine's).
#pragma once

#include <string>

#include "core/excitation.h"
#include "io/json_reader.h"

namespace hydtune {

// Atomically (CsvFileWriter), round-trip precision.
void WriteExcitationCsv(const std::string& path, const ExcitationSamples& samples);
Json ExcitationJson(const ExcitationRecord& record, const std::string& csv_file);

}  // namespace hydtune
