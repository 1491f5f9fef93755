// `hydtune analyze`: frequency responses of the one-sample closed-loop map that the stability
// check linearises (LinearizeAtRest: plant, valve delay line, observer and law), at rest.
//   closed loop  T = x / x^d: the reference enters with its derivatives, r^(k) = (jw)^k x^d,
//                so T(w) = C (e^{jwT} I - A)^-1 sum_k (jw)^k B_k, x the true position;
//   loop         L at the valve command (ComputeLoopMargins' convention) and the
//                sensitivity 1 / (1 + L).
// Phases are unwrapped from the lowest frequency; negative is lag.
#pragma once

#include <complex>
#include <string>
#include <vector>

#include "core/controller.h"
#include "hydtune/plant.h"
#include "io/json_reader.h"
#include "tune/stability.h"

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

// `count` log-spaced frequencies from 0.1 Hz to Nyquist, merged with `extra` (sorted) [Hz].
std::vector<double> AnalysisFrequencies(double sample_rate, const std::vector<double>& extra = {},
                                        int count = 240);

AnalysisPoint AnalyzeAtRest(const PlantParams<double>& plant, const Controller& controller,
                            double extension, double sample_rate, const StabilityOptions& o,
                            const std::string& plant_name, const std::vector<double>& hz);

// T at one frequency [Hz] (complex, m/m), for tests.
std::complex<double> ClosedLoopAt(const RestLinearization& lin, double frequency_hz);

// DIR/analysis.json ("hydtune.analysis/1") and one point's state-space export
// ("hydtune.statespace/1": A, B, C, D, sample time; inputs the reference and its derivatives).
Json AnalysisJson(const std::string& use, double sample_rate,
                  const std::vector<AnalysisPoint>& points);
Json StateSpaceJson(const AnalysisPoint& p);
// A file-name-safe label for a point: "x0.150_nominal".
std::string PointLabel(const AnalysisPoint& p);

}  // namespace hydtune::tune
