// Sampled-data stability check: eigenvalues of the Jacobian of the one-sample closed-loop map
// z_{k+1} = F(z_k): the controller's Step on the true state, its command held (zero-order hold)
// through the RK4 plant over one period, with the controller's filter states appended to z.
// Adaptive estimates are frozen (Controller::InternalState excludes them).
//
// A point passes only with spectral radius <= 1 - margin AND, by `criterion`, every discrete mode
// damped at least `min_damping` (zeta from s = log(z) / T: a radius alone passes a zeta = 0.05
// mode), or a gain and delay margin at the valve command (the loop broken between the law's
// command and the valve), or both. A plant whose own hydraulic mode is under-damped cannot meet
// a damping floor under output feedback that adds no pressure damping (PD): margins suit it.
#pragma once

#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include "core/controller.h"
#include "core/signals.h"
#include "hydtune/plant.h"

namespace hydtune::tune {

enum class Criterion { kDamping, kMargins, kBoth };
const char* CriterionName(Criterion c);

struct StabilityOptions {
  double margin = 0.005;     // spectral radius <= 1 - margin (per sample)
  Criterion criterion = Criterion::kDamping;
  double min_damping = 0.1;  // zeta floor on every discrete mode
  double min_gain_margin = 2.0;   // factor (6 dB), either direction
  double min_delay_margin = 0.0;  // [s]; 0 = one sample period
  int substeps = 4;          // RK4 steps per sample in the map (the scenarios' RK4/4)
  double fd_step = 1e-4;     // central-difference step, relative to each state's scale
  int frozen_points = 12;    // along a reference: frozen Jacobians over the second half
  // Compute the loop margins for the report even when the criterion does not judge them.
  bool report_loop = false;
};

struct PointReport {
  std::string name;
  double spectral_radius = 0.0;  // per sample (monodromy: its N-th root)
  double min_damping = 1.0;      // over the modes (frozen points only)
  double radius_margin = 0.0;    // (1 - margin) - radius: >= 0 passes
  double damping_margin = 0.0;   // min_damping - floor: >= 0 passes
  // Loop at the valve command (worst over the point's linearisations), when the criterion
  // asks for it. No crossing: infinite (written as null).
  bool has_loop = false;
  double gain_margin = INFINITY;    // factor: exp(min |ln |L|| over phase crossings)
  double phase_margin_deg = INFINITY;
  double delay_margin_s = INFINITY;  // extra loop delay that reaches -1 [s]
  double crossover_rad_s = 0.0;      // gain crossover of the worst delay margin
  double modulus_margin = 1.0;       // min |1 + L| (inverse peak sensitivity)
  double gain_margin_margin = 0.0;   // relative: gm / floor - 1, >= 0 passes
  double delay_margin_margin = 0.0;  // relative: dm / floor - 1, >= 0 passes
  Criterion criterion = Criterion::kDamping;  // which margins decide `pass`
  bool pass = false;
  std::string error;             // a failed linearisation (non-finite, no equilibrium, ...)
  // Constraint value for the optimizer: <= 0 passes; finite and clamped to [-1, 10].
  double violation() const;
};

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

// Along a reference (absolute length) from `initial`: the noise-free closed loop is simulated
// for `duration`; Jacobians are frozen at points of the second half; a single-sine reference
// also gets the monodromy matrix over its last full period.
PointReport CheckAlongReference(const PlantParams<double>& plant, const Controller& controller,
                                const Signal& reference, const State<double>& initial,
                                double duration, double sample_rate, const StabilityOptions& o,
                                const std::string& name);

}  // namespace hydtune::tune
