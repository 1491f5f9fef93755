// `hydtune excite`: a closed-loop identification experiment designed for a rig under a given
// controller (docs/identification.md#designed-experiments). A design is a reference (a faded
// multisine in extension) and a spool dither (a faded band-limited multisine added to the
// command); it is scored by simulating the closed loop on the guess with the sensors' noise
// (core's SimulateRun) and computing the Fisher information of the simulated outputs (x and p_c,
// or p_a and p_b) about the free parameters from finite-difference sensitivities, weighted by
// the sensors' noise variances. The search over designs (NLopt) is in excite_search.cpp.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "core/controller_config.h"
#include "core/excitation.h"
#include "core/integrators.h"
#include "core/sensors.h"
#include "hydtune/plant.h"

namespace hydtune::tune {

struct ExciteSetup {
  PlantParams<double> plant;  // the guess
  ControllerConfig controller;
  double sample_rate = 1000.0;  // [Hz], the controller file's
  SensorsConfig sensors;
  IntegratorConfig integrator;
  std::vector<std::string> free;
  double duration_s = 20.0;
  std::uint64_t seed = 1;
  ExcitationLimits limits;
  std::function<void(const std::string&)> progress;  // optional, one line per stage
};

// The default free set: bulk modulus, flow coefficient, viscous and Coulomb friction, mass.
std::vector<std::string> DefaultExciteFree();
// The free names checked against the plant: each a scalar, variable field of the plant's
// configuration, no repeats. InputError naming `flag` and the key.
void CheckExciteFree(const std::vector<std::string>& free, const PlantParams<double>& plant,
                     const std::string& flag);
// The limits a design keeps on `plant`: extension within 10 % of the stroke of either end, the
// command and spool within 80 % of the spool limit, every chamber pressure within 5 % of the
// supply-to-tank span of tank and supply, tracking error at most 5 % of the stroke. A design's
// reference amplitudes sum to at most the extension band's half-width, its dither peak to at
// most half the spool limit.
ExcitationLimits DefaultExciteLimits(const PlantParams<double>& plant);
// The output channels the information is computed from and their noise sigma: "x", "pc" (or
// "pa", "pb"). InputError naming `sensors_what` when a channel has no noise (its weight 1/sigma^2
// would be infinite).
struct ExciteOutputs {
  std::vector<std::string> names;
  std::vector<double> sigma;
};
ExciteOutputs ExciteOutputChannels(const ExciteSetup& s, const std::string& sensors_what);

// The hand-made comparison: the README's multisine shape (reference 0.7, 1.9, 4.3 Hz in
// amplitudes 5 : 3 : 2; dither 23, 41, 67 Hz in 10 : 7 : 5), scaled so that the reference
// amplitudes sum to scale * max_reference_amplitude and the dither's to scale *
// max_dither_amplitude, faded in as a design is.
ExcitationDesign HandMadeDesign(const ExciteSetup& s, double scale);

// The design sampled at the sample rate from t = 0 over `duration_s`: what EXCITE.csv holds.
ExcitationSamples SampleDesign(const ExcitationDesign& d, double sample_rate, double duration_s);

// One design simulated over `duration_s` (analytic signals, or `played` from the samples as
// simulate plays EXCITE.csv): the check against the limits and, when `sensitivities` is not
// kNone, the Fisher information. Forward differences cost one run per free parameter, central
// two. NumericalError (with the simulated time) when the nominal run fails; a perturbed run that
// fails is one too.
enum class Differences { kNone, kForward, kCentral };
struct ExciteEvaluation {
  ExcitationCheck check;
  std::vector<std::vector<double>> fisher;  // relative: d y / d ln(scale_i), weighted by 1/sigma^2
  double log_det = 0.0;                     // -inf when F is singular
  std::vector<double> sigma;                // absolute, per free parameter (inf when singular)
};
ExciteEvaluation EvaluateDesign(const ExciteSetup& s, const ExcitationDesign& d,
                                double duration_s, Differences differences, bool played = false);

// The scale of each free parameter the relative information uses: |value|, or the field's
// typical value when the guess holds 0 (a Coulomb friction of 0).
std::vector<double> FreeScales(const ExciteSetup& s);

// The search (excite_search.cpp, NLopt): screens the candidate frequency sets at a start point,
// refines the amplitudes of the best ones with COBYLA under the limits as constraints, checks
// the winner over the whole duration (scaling it down if a limit breaks there), and evaluates
// the hand-made comparison at the largest of a few scales that keeps the limits.
ExcitationRecord DesignExcitation(const ExciteSetup& s);

}  // namespace hydtune::tune
