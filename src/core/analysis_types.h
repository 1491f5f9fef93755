// `hydtune analyze`'s results as plain values, below io, so that the analysis (tune/analysis.h)
// fills them and the analysis file's writer (io/analysis_file.h) formats them.
#pragma once

#include <complex>
#include <string>
#include <vector>

#include "core/stability_types.h"

namespace hydtune::tune {

struct ResponsePoint {
  double frequency_hz, magnitude_db, phase_deg;
};

struct AnalysisPoint {
  double extension_m = 0.0;  // x - L at rest [m]
  std::string plant;         // "nominal" or the corner's name
  RestLinearization lin;
  std::vector<ResponsePoint> closed_loop, loop, sensitivity;  // sensitivity: phase unused
  std::vector<std::complex<double>> poles;                    // of A, in the z-plane
  double bandwidth_hz = 0.0;  // first -3 dB crossing of |T| (NaN: none below Nyquist, or unstable)
  std::string error() const { return lin.report.error; }
};

}  // namespace hydtune::tune
