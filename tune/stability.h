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

// Along a reference (absolute length) from `initial`: the noise-free closed loop is simulated
// for `duration`; Jacobians are frozen at points of the second half; a single-sine reference
// also gets the monodromy matrix over its last full period.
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
