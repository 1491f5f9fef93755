// The u -> x_v channel alone: eq. (4) (natural frequency, damping) by the same multiple
// shooting as the output-error fit (multiple_shooting.h), with shooting states (x_v, x_v') per
// segment and the measured command held over each sample as the simulator holds it, delayed by
// the plant's valve.delay. Residuals on the measured x_v. The x, p_c fit is driven by the
// measured x_v and does not involve the valve, so the two fits are separate.
#pragma once

#include <vector>

#include "identify/fit_record.h"
#include "identify/output_error.h"
#include "identify/parameters.h"

namespace hydtune {

// `free` holds only valve parameters. The result's `x` channel statistics describe x_v; `pc`
// stays zero and `first_states` empty. NumericalError if Ceres fails; InputError if no record
// is long enough.
OutputErrorResult ValveFit(const std::vector<FitRecord>& records,
                           const PlantParams<double>& start, const std::vector<ParamId>& free,
                           const OutputErrorOptions& options);

}  // namespace hydtune
