// An identification experiment's signals and its record (`hydtune excite`,
// docs/identification.md#designed-experiments): the reference and the spool dither as sums of
// sines faded in from rest, the same pair played back from sampled columns (an experiment's
// `{"type": "file"}` reference), and the plain types the design travels in. No files and no
// JSON here: io reads the columns and writes the record (io/excite_file.h).
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "core/signals.h"

namespace hydtune {

struct SineComponent {
  double amplitude = 0.0;     // [m]
  double frequency_hz = 0.0;  // [Hz]
  double phase_rad = 0.0;
};

// offset + r(t / ramp) * sum_k a_k sin(2 pi f_k t + phi_k), with r the C^5 ramp from 0 at t = 0
// to 1 at t = ramp (r(s) = s^6 (462 - 1980 s + 3465 s^2 - 3080 s^3 + 1386 s^4 - 252 s^5), whose
// derivatives 1..5 vanish at both ends), so a run that starts at rest at `offset` sees no jump in
// the reference or its first five derivatives. Analytic derivatives 1..5. ramp_s > 0.
std::unique_ptr<Signal> MakeFadedMultisine(std::vector<SineComponent> components, double offset,
                                           double ramp_s);

// Schroeder's phases for n components of equal power, phi_k = -pi k (k - 1) / n (k = 1..n): a low
// crest factor, so a multisine's peak stays near sqrt(n/2) times its RMS rather than n times.
std::vector<double> SchroederPhases(int n);

// Sampled excitation columns: t uniform from 0, the reference in extension x - L [m], the dither
// (a spool position [m] added to the controller's command).
struct ExcitationSamples {
  std::vector<double> t, reference, dither;
};

// A played excitation: the reference through the interpolating spline of its samples
// (MakeInterpolated: C^6, so a backstepping law gets derivatives 1..5), the dither held from
// each sample to the next (the command is computed at the sample instants, so a run sees the
// column's values). InputError unless the columns have the same length (at least two samples)
// and t is strictly increasing.
struct PlayedExcitation {
  std::shared_ptr<const Signal> reference_ext, dither;
};
PlayedExcitation PlayExcitation(const ExcitationSamples& samples);

// The limits a design keeps, in SI: extension x - L, the command and spool position, and every
// chamber pressure (p_c, or p_a and p_b), over the whole run; max_error bounds the tracking
// error |x - x_ref| (a loop that limit-cycles or diverges breaks it).
struct ExcitationLimits {
  double min_extension = 0.0, max_extension = 0.0;  // [m]
  double max_spool = 0.0;                           // [m], |u| and |x_v|
  double min_pressure = 0.0, max_pressure = 0.0;    // [Pa]
  double max_error = 0.0;                           // [m]
  // The tracking error's RMS over the run's last quarter against its second quarter: a loop
  // that is losing stability (a growing oscillation) breaks it.
  double max_error_growth = 2.0;
  double max_reference_amplitude = 0.0;             // [m], the sum of a design's amplitudes
  double max_dither_amplitude = 0.0;                // [m], the dither's peak
};

// What a simulated design did against the limits: the extremes seen, and one text per limit
// broken ("min pressure 1.2e5 Pa below 5.2e5 Pa").
struct ExcitationCheck {
  double min_extension = 0.0, max_extension = 0.0, max_spool = 0.0;
  double min_pressure = 0.0, max_pressure = 0.0, max_error = 0.0, error_growth = 0.0;
  std::vector<std::string> violations;
  bool feasible() const { return violations.empty(); }
};

// A design: the reference (extension) and the dither, each a faded multisine.
struct ExcitationDesign {
  double offset = 0.0;   // [m], the reference's centre in extension
  double ramp_s = 0.5;   // [s], the fade-in of both signals
  std::vector<SineComponent> reference, dither;
  double dither_peak = 0.0;  // [m], the dither's largest |value| over one period
};

// A design evaluated over its run: the check and, per free parameter, the predicted standard
// deviation sqrt((F^-1)_ii) of an unbiased estimate from the Fisher information F of the
// simulated outputs (absolute, in the field's SI unit), and log det of F in relative units.
struct ExcitationPrediction {
  ExcitationDesign design;
  ExcitationCheck check;
  std::vector<double> sigma;
  double log_det = 0.0;
  double scale = 1.0;  // the hand-made design's amplitudes as a fraction of the limits
};

struct ExcitationRecord {
  std::string plant_file, controller_file, use, controller_type;
  double sample_rate = 0.0, duration_s = 0.0;
  std::uint64_t seed = 1;
  std::vector<std::string> free, units;
  std::vector<double> values;        // the guess's values of the free parameters
  std::vector<std::string> outputs;  // the channels weighted ("x", "pc" | "pa", "pb")
  std::vector<double> output_noise;  // their sensor noise sigma [SI]
  ExcitationLimits limits;
  ExcitationPrediction designed, handmade;
  int evaluations = 0;
  std::string method;  // one line: how the design was searched
};

}  // namespace hydtune
