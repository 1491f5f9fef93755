// Validation of an identified plant on data its fit did not see: the held-out tail of the last
// log, or a separate validation log, replayed open loop through CVODE (core/replay.h) from the
// data's first state.
#pragma once

#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>

#include "core/log_data.h"
#include "core/replay.h"
#include "hydtune/plant.h"
#include "identify/output_error.h"

namespace hydtune {

struct Validation {
  std::string source;    // what was replayed, for the report
  std::string log_path;  // the separate validation log; "" when held out of a fitted log
  bool ok = false;       // false: the replay left the model's domain or failed
  std::string error;     // the NumericalError's message when !ok
  ReplayResult replay;   // trace and fit figures (NRMSE, RMS) when ok
  // What a perfect model would get from the noise alone [%] (NoiseFloor); NaN until computed
  // or when its replay fails.
  double x_noise_floor_percent = std::numeric_limits<double>::quiet_NaN();
  double pc_noise_floor_percent = std::numeric_limits<double>::quiet_NaN();
  // A four-way plant's chambers (pc's is NaN there, and these are NaN for a three-way plant).
  double pa_noise_floor_percent = std::numeric_limits<double>::quiet_NaN();
  double pb_noise_floor_percent = std::numeric_limits<double>::quiet_NaN();
};

// Replays `log` from row `begin` on with `plant`. The initial velocity (and, without a logged
// x_v', the spool state, from the commands held and delayed by valve.delay; the slice's first
// command stands for the ones before it) come from short fits with the plant fixed, using
// `options`' shooting settings. Sets ok, error and replay; Interrupted passes through.
Validation ReplayHoldout(const LogData& log, std::size_t begin, const PlantParams<double>& plant,
                         const OutputErrorOptions& options);

}  // namespace hydtune

namespace hydtune {

// The validation's noise floor: a synthetic copy of the replayed data, the identified model's
// own replay plus Gaussian noise at each channel's noise level (DifferenceNoise) (x, p_c or
// p_a and p_b, x_v, p_s), replayed by the same procedure (initial state fit, CVODE). The model
// is exact for it, so its NRMSE is what the noise and the procedure alone leave. Seeded; needs v.ok.
void NoiseFloor(const LogData& log, std::size_t begin, const PlantParams<double>& plant,
                const OutputErrorOptions& options, std::uint64_t seed, Validation* v);

}  // namespace hydtune
