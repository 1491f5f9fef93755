// Sampled-data stability check: eigenvalues of the Jacobian of the one-sample closed-loop map
// z_{k+1} = F(z_k) that a rig runs. z = [plant state, valve delay line, controller state], the
// plant state of its configuration (State, or FourWayState for a four_way plant):
//   - the controller's Step sees what the runtime gives it: x, p_c (four-way: p_a and p_b),
//     p_s, x_v, and v or x_v'
//     only if it reads them (NaN otherwise); its filters, observer estimate and held command
//     (computation_delay) are its InternalState;
//   - adaptation and an observer's gain are frozen (Controller::FreezeForLinearization);
//   - valve.delay = (d + f) T becomes d (+1 if f > 0) delay states of past commands, and the
//     valve switches command f T into the sample, as SimulateRun does;
//   - the command is held (zero-order hold) through the RK4 plant over one period.
//
// A point passes only if the loop is stable with spectral radius <= exp(-min_decay_rate T)
// (a decay rate, so that it means the same at every sample rate) AND, by `criterion`, a gain and
// delay margin at the law's command (the loop broken between the law's output and the valve's
// delay line; the default, the same for every controller), every discrete mode damped at least
// `min_damping` (zeta from s = log(z) / T), or both. An unstable loop has no margins: they are
// NaN (written null) and the point fails.
#pragma once

#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include "core/controller.h"
#include "core/signals.h"
#include "core/stability_types.h"
#include "hydtune/four_way.h"
#include "hydtune/plant.h"

namespace hydtune::tune {

inline constexpr long kMaxFloquetWindow = 20000;  // samples

// Radius and minimum damping of a square matrix's eigenvalues at sample period dt.
struct ModeSummary {
  double radius, min_damping;
};
ModeSummary SummarizeModes(const std::vector<double>& jacobian, int n, double dt);

// Margins of the discrete loop L(z) = -K (zI - A)^-1 B (negative-feedback convention; A n x n
// row-major, B n, K n), swept over 0 < omega T <= pi at sample period dt.
struct LoopMargins {
  double gain_margin = INFINITY, phase_margin_deg = INFINITY, delay_margin_s = INFINITY;
  double crossover_rad_s = 0.0, modulus_margin = 1.0;
};
LoopMargins ComputeLoopMargins(const std::vector<double>& A, const std::vector<double>& B,
                               const std::vector<double>& K, int n, double dt);

// A loop linearised sample by sample along a trajectory and broken at the law's command u
// [scaled: kCommandScale], in scaled coordinates w = [y (np plant states), c (nc law states)]:
//   u_k = k . [y_k; c_k]
//   y_{k+1} = a y_k + sum_j g_j (the command the valve sees over piece j of the sample)
//   c_{k+1} = c_mat [y_k; c_k]      (the law's filters and observer see the command it computed)
// Piece j spans the fractions (piece_end[j-1], piece_end[j]] of the sample (piece_end[-1] = 0,
// the last 1): the plant's RK4 steps. The valve sees the commands through the loop's pure delay
// (delay_s: the plant's valve.delay, plus the extra delay a margin adds): with
// tau = (W + F) T it sees u_{k-W-1} until F T into sample k and u_{k-W} after (u_k for W = 0), and
// a piece that F splits is shared in proportion.
struct LoopSample {
  std::vector<double> a;          // np x np, row-major
  std::vector<double> g;          // np x pieces, row-major
  std::vector<double> piece_end;  // ascending fractions of the sample, the last 1
  std::vector<double> k;          // np + nc
  std::vector<double> c;          // nc x (np + nc), row-major
};
struct SampledLoop {
  int np = 0, nc = 0;
  double dt = 0.0;       // [s]
  double delay_s = 0.0;  // the loop's own delay from the law's command to the valve [s]
  std::vector<LoopSample> samples;
};

// The spectral radius per sample of the loop's monodromy matrix over all its samples
// (Phi = M_{N-1} ... M_0, the N-th root of rho(Phi)), with the command scaled by `gain` at the
// plant's input and `extra_delay_s` added to the loop's delay. For a periodic loop these are its
// Floquet multipliers: the loop is asymptotically stable iff the result is < 1.
double LoopRadius(const SampledLoop& loop, double gain, double extra_delay_s);
// A single sample as a discrete LTI loop in the state [y, c, delay line of past commands]:
// w+ = A w + B u, u = K w (ComputeLoopMargins' form), at the loop's own delay.
void SampleLoopMatrices(const SampledLoop& loop, std::size_t i, std::vector<double>& A,
                        std::vector<double>& B, std::vector<double>& K, int& n);

// Floquet (periodic) margins of a loop whose samples span whole periods of its trajectory:
//   gain_high, gain_low: the command scalings k > 1 and k < 1 nearest 1 at which the radius of
//     LoopRadius(k, 0) reaches 1 (INFINITY and 0 if none within [1/kFloquetGainLimit,
//     kFloquetGainLimit]); gain_margin = min(gain_high, 1 / gain_low);
//   delay_margin_s: the least extra pure delay (fractional samples included) at which the radius
//     of LoopRadius(1, tau) reaches 1 (INFINITY if none up to kFloquetDelayLimit).
// Each is bracketed on a scan (gain up by factors of 1.5, down by 2; delay in steps of T/2
// growing by 25 %) and refined by regula falsi on ln(radius) to 0.2 % (delay: or T/1000). A
// narrower unstable band between two scan points is not seen. An unstable loop (radius >= 1 at
// k = 1) gets NaN margins.
inline constexpr double kFloquetGainLimit = 100.0;
inline constexpr double kFloquetDelayLimit = 0.2;  // [s]
struct FloquetMargins {
  double radius = 0.0;  // LoopRadius(1, 0)
  double gain_low = 0.0, gain_high = INFINITY, gain_margin = INFINITY;
  double delay_margin_s = INFINITY;
};
// `gain_limit` and `delay_limit` end the scans (the check's search evaluations end them where
// the violation stops changing: twice the floors).
FloquetMargins ComputeFloquetMargins(const SampledLoop& loop, double gain_limit = kFloquetGainLimit,
                                     double delay_limit = kFloquetDelayLimit);

// At rest at extension (x - L) with a constant reference there: the fixed point of F is found
// by Newton's method (it moves when the plant differs from the controller's model).
PointReport CheckEquilibrium(const PlantParams<double>& plant, const Controller& controller,
                             double extension, double sample_rate, const StabilityOptions& o,
                             const std::string& name);

// CheckEquilibrium's fixed point with its linearisations, for `hydtune analyze`. In scaled
// coordinates w = z / scale (z = [plant (5, four-way 6), valve delay line, controller state]
// in SI):
//   w+ = A w + B r,  r = [x^d, x^d', ..., x^d(5)] (the reference's value and derivatives at the
//   sample [m, m/s, ..., m/s^5]), true position x - x_rest = scale[0] w[0];
//   the loop broken at the law's command u [m]: w+ = loop_a w + loop_b u, u = loop_k w
//   (ComputeLoopMargins' negative-feedback L = -loop_k (zI - loop_a)^-1 loop_b).
// With for_analysis false it is CheckEquilibrium (matrices left empty).
// (RestLinearization: core/stability_types.h.)
RestLinearization LinearizeAtRest(const PlantParams<double>& plant, const Controller& controller,
                                  double extension, double sample_rate, const StabilityOptions& o,
                                  const std::string& name, bool for_analysis);

// Along a reference (absolute length) from `initial`, on the noise-free closed loop:
//   - a periodic reference (Signal::Period, whole periods spanning a whole number of samples,
//     at most kMaxFloquetWindow samples): Floquet margins (ComputeFloquetMargins) and radius of
//     the loop over one window that starts at a fixed phase of the reference, the first whole
//     number of windows at or after o.settle_time. The run is simulated to the window's end,
//     whatever `duration` is: the result does not depend on the scenario's length;
//   - any other reference: frozen-time margins and radius at every sample from
//     min(o.settle_time, duration / 2) to the end of `duration` (the worst of them); with a
//     constant reference, a sample whose linearisation point moved less than 1e-3 of every
//     state's scale (0.1 um, 1 um/s, 10 Pa, ...) since the last one computed repeats it.
// The map's RK4 substeps are raised above o.substeps to the stiffest time constant of the
// plant (MapSubsteps).
PointReport CheckAlongReference(const PlantParams<double>& plant, const Controller& controller,
                                const Signal& reference, const State<double>& initial,
                                double duration, double sample_rate, const StabilityOptions& o,
                                const std::string& name);
// The same on a four_way plant (`initial` a FourWayState). Each overload refuses (logic_error)
// the other configuration's plant.
PointReport CheckAlongReference(const PlantParams<double>& plant, const Controller& controller,
                                const Signal& reference, const FourWayState<double>& initial,
                                double duration, double sample_rate, const StabilityOptions& o,
                                const std::string& name);

}  // namespace hydtune::tune
