// Sampled-data stability check: eigenvalues of the Jacobian of the one-sample closed-loop map
// z_{k+1} = F(z_k): the controller's Step on the true state, its command held (zero-order hold)
// through the RK4 plant over one period, with the controller's filter states appended to z.
// Adaptive estimates are frozen (Controller::InternalState excludes them).
//
// A point passes only with spectral radius <= 1 - margin AND every discrete mode damped at least
// `min_damping`, zeta from s = log(z) / T: a radius alone passes a zeta = 0.05 mode.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "core/controller.h"
#include "core/signals.h"
#include "hydtune/plant.h"

namespace hydtune::tune {

struct StabilityOptions {
  double margin = 0.005;     // spectral radius <= 1 - margin (per sample)
  double min_damping = 0.1;  // zeta floor on every discrete mode
  int substeps = 4;          // RK4 steps per sample in the map (the scenarios' RK4/4)
  double fd_step = 1e-4;     // central-difference step, relative to each state's scale
  int frozen_points = 12;    // along a reference: frozen Jacobians over the second half
};

struct PointReport {
  std::string name;
  double spectral_radius = 0.0;  // per sample (monodromy: its N-th root)
  double min_damping = 1.0;      // over the modes (frozen points only)
  double radius_margin = 0.0;    // (1 - margin) - radius: >= 0 passes
  double damping_margin = 0.0;   // min_damping - floor: >= 0 passes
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
