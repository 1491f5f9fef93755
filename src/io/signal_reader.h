// The signal object of an experiment, tune or controller file -> a core Signal.
#pragma once

#include <memory>
#include <string>

#include "core/excitation.h"
#include "core/signals.h"
#include "io/json_reader.h"
#include "io/units.h"

namespace hydtune {

// {"type": "constant"|"sine"|"multisine"|"step"|"chirp"|"sum"|"csv", ...}. `dim` is the dimension
// of the signal's values (length for a reference, pressure for p_s). A CSV path is resolved
// relative to `base_dir`.
// A "file" excitation is refused here (it drives the spool too): ExcitationFromJson reads it.
std::unique_ptr<Signal> SignalFromJson(ObjectReader r, Dimension dim, const std::string& base_dir);

// An experiment's (or run's) reference {"type": "file", "path": "EXCITE.csv"}: the columns t,
// reference (extension x - L [m]) and dither (spool [m], added to the controller's command) of
// `hydtune excite`'s CSV, played as PlayExcitation does (core/excitation.h). The path is
// relative to `base_dir`. InputError naming the file and key (or the CSV and its line).
PlayedExcitation ExcitationFromJson(ObjectReader r, const std::string& base_dir);
// Whether a signal object is such a file excitation.
bool IsExcitationFile(const Json& signal);

}  // namespace hydtune
