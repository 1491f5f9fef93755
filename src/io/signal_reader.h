// The signal object of an experiment, tune or controller file -> a core Signal.
#pragma once

#include <memory>
#include <string>

#include "core/signals.h"
#include "io/json_reader.h"
#include "io/units.h"

namespace hydtune {

// {"type": "constant"|"sine"|"multisine"|"step"|"chirp"|"sum"|"csv", ...}. `dim` is the dimension
// of the signal's values (length for a reference, pressure for p_s). A CSV path is resolved
// relative to `base_dir`.
std::unique_ptr<Signal> SignalFromJson(ObjectReader r, Dimension dim, const std::string& base_dir);

}  // namespace hydtune
