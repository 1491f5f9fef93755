// Integrators over the plant of models/hydtune/plant.h between two controller samples, with the
// command held (zero-order hold). All three restart at every sample, where the held command
// makes the vector field discontinuous.
//   cvode  : SUNDIALS CVODE, BDF, dense direct solver, exact Jacobian from the templated plant.
//   arkode : SUNDIALS ARKODE ERKStep, Dormand-Prince 5(4), embedded error control.
//   rk     : fixed-step RK4 with `substeps` steps per sample (the fast path; identification
//            shoots with the same template on Ceres Jets).
#pragma once

#include <memory>
#include <string>

#include "core/signals.h"
#include "hydtune/four_way.h"
#include "hydtune/plant.h"

namespace hydtune {

struct IntegratorConfig {
  std::string type = "rk";  // "cvode" | "arkode" | "rk"
  int substeps = 10;        // rk: RK4 steps per sample
  double rtol = 1e-8;       // cvode, arkode
  // Per-component absolute tolerances: x [m], v [m/s], p_c [Pa], x_v [m], x_v' [m/s]. A
  // four-way plant holds each chamber pressure to the p_c tolerance.
  State<double> atol{1e-10, 1e-8, 1e-1, 1e-10, 1e-8};
  long max_steps = 50000;   // per sample interval: a budget, so a stiff failure cannot hang
  // cvode: carry more across the restart at each sample (the first step from the last
  // interval's first step; for the first Newton setup, a Jacobian at most one sample old).
  // Fewer right-hand sides, another step sequence: results differ from the default's within
  // the tolerances, so bytes differ.
  bool warm_start = false;
};

class PlantIntegrator {
 public:
  virtual ~PlantIntegrator() = default;
  // Advances y from t0 to t1 with command u [m] held and p_s(t) from the supply signal.
  // Throws NumericalError (solver flag name and message, or the domain violation, with the
  // simulated time) on failure. The state is the plant configuration's (State for three_way,
  // FourWayState for four_way); the other overload throws std::logic_error.
  virtual void Advance(double t0, double t1, double u, State<double>& y) = 0;
  virtual void Advance(double t0, double t1, double u, FourWayState<double>& y) = 0;
  // Right-hand-side evaluations so far (for benchmarks).
  virtual long rhs_evaluations() const = 0;
};

// For params.configuration. `supply` must outlive the integrator.
std::unique_ptr<PlantIntegrator> MakeIntegrator(const IntegratorConfig& config,
                                                const PlantParams<double>& params,
                                                const Signal& supply);

}  // namespace hydtune
