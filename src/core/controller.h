// The one controller interface. The simulator (and the deploy runtime) call Step once per sample;
// the returned spool command u [m] is held over [t, t + dt]. Saturation is not applied here: it
// lives in the plant (valve.spool_limit), so that a controller never needs to know it.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "core/signals.h"
#include "hydtune/plant.h"

namespace hydtune {

// What the sensors report at a sample (SI). Velocities may be estimated (sensors.h).
struct Measurement {
  double x = 0.0;       // actuator length [m]
  double v = 0.0;       // velocity [m/s]
  double pc = 0.0;      // control pressure [Pa]
  double ps = 0.0;      // supply pressure [Pa]
  double xv = 0.0;      // spool position [m]
  double xv_dot = 0.0;  // spool velocity [m/s]
};

class Controller {
 public:
  virtual ~Controller() = default;
  virtual std::string type() const = 0;  // "open_loop", "pd", "backstepping", ...
  // Clears internal state (filters, estimates) before a run.
  virtual void Reset() = 0;
  // ref: the position reference (absolute length x^d [m]) and its derivatives 1..5.
  virtual double Step(double t, const Measurement& m, const SignalSample& ref, double dt) = 0;
  virtual std::unique_ptr<Controller> Clone() const = 0;
  // Extra run-CSV columns and their values after the latest Step. A column named
  // "force_desired" [N] enables the force_rms_error_N metric.
  virtual std::vector<std::string> LogColumns() const { return {}; }
  virtual void LogValues(double* out) const {}
  // Dynamic internal state (filters) as a flat vector, for the sampled-data linearisation in
  // tune/. Adaptive estimates are not part of it, so a linearisation freezes them.
  virtual std::vector<double> InternalState() const { return {}; }
  // Sets what InternalState() returned (same size); marks filters as initialised.
  virtual void SetInternalState(const std::vector<double>& s) {}
};

// PD baseline of the paper: u = kp (x^d - x) + kd (x^d' - v).
struct PdGains {
  double kp = 1.0;   // [m spool / m error]
  double kd = 0.0;   // [m spool / (m/s error)] = [s]
};
std::unique_ptr<Controller> MakePd(const PdGains& g);

// Open loop: u(t) from a signal [m].
std::unique_ptr<Controller> MakeOpenLoop(std::unique_ptr<Signal> command);

}  // namespace hydtune
