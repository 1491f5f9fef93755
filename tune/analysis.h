// `hydtune analyze`: frequency responses of the one-sample closed-loop map that the stability
// check linearises (LinearizeAtRest: plant, valve delay line, observer and law), at rest.
//   closed loop  T = x / x^d: the reference enters with its derivatives, r^(k) = (jw)^k x^d,
//                so T(w) = C (e^{jwT} I - A)^-1 sum_k (jw)^k B_k, x the true position;
//   loop         L at the valve command (ComputeLoopMargins' convention) and the
//                sensitivity 1 / (1 + L).
// Phases are unwrapped from the lowest frequency; negative is lag. The results are plain values
// (core/analysis_types.h); their files are written by io/analysis_file.h.
#pragma once

#include <complex>
#include <string>
#include <vector>

#include "core/analysis_types.h"
#include "core/controller.h"
#include "hydtune/plant.h"
#include "tune/stability.h"

namespace hydtune::tune {

// `count` log-spaced frequencies from 0.1 Hz to Nyquist, merged with `extra` (sorted) [Hz].
std::vector<double> AnalysisFrequencies(double sample_rate, const std::vector<double>& extra = {},
                                        int count = 240);

AnalysisPoint AnalyzeAtRest(const PlantParams<double>& plant, const Controller& controller,
                            double extension, double sample_rate, const StabilityOptions& o,
                            const std::string& plant_name, const std::vector<double>& hz);

// T at one frequency [Hz] (complex, m/m), for tests.
// `orders`: how many of the reference's terms [x^d, x^d', ...] drive the loop (1: the position
// alone, as a sampled set-point with no derivative feedforward).
std::complex<double> ClosedLoopAt(const RestLinearization& lin, double frequency_hz,
                                  int orders = kSignalOrder);

}  // namespace hydtune::tune
