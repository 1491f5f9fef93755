// The one controller interface. The simulator (and the deploy runtime) call Step once per sample;
// the returned spool command u [m] is held over [t, t + dt]. Saturation is not applied here: it
// lives in the plant (valve.spool_limit), so that a controller never needs to know it.
#pragma once

#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "core/signals.h"
#include "hydtune/plant.h"

namespace hydtune {

// What the sensors report at a sample (SI). Velocities may be estimated (sensors.h), or not
// provided at all (sensors "none", the deploy runtime): then they are NaN, and only a controller
// that does not read them (Controller::ReadsChannels) may run.
struct Measurement {
  double x = 0.0;       // actuator length [m]
  double v = 0.0;       // velocity [m/s]
  double pc = 0.0;      // control pressure [Pa]
  double ps = 0.0;      // supply pressure [Pa]
  double xv = 0.0;      // spool position [m]
  double xv_dot = 0.0;  // spool velocity [m/s]
  // A four-way plant's chamber pressures [Pa] (its pc is NaN); NaN on a three-way plant.
  double pa = std::numeric_limits<double>::quiet_NaN();
  double pb = std::numeric_limits<double>::quiet_NaN();
};

// The optional channels of a Measurement, as bits. x, p_c, p_s and x_v are what every rig
// measures and every controller may read.
enum Channel : unsigned {
  kChannelV = 1u << 0,       // Measurement::v
  kChannelXvDot = 1u << 1,   // Measurement::xv_dot
};
// "v", "xv_dot", or "v and xv_dot" for a bit set.
std::string ChannelNames(unsigned channels);
// What makes a controller of `type` read neither optional channel, for error messages:
// 'give it an "observer"' (backstepping types), 'set "velocity": "filter"' (pd).
std::string ChannelRemedy(const std::string& type);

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
  // Dynamic internal state (filters, an observer's estimate, a held command) as a flat vector,
  // for the sampled-data linearisation in tune/: Step maps (measurement, InternalState) to
  // (command, next InternalState). Adaptive estimates and an observer's covariance are not part
  // of it: FreezeForLinearization holds them fixed.
  virtual std::vector<double> InternalState() const { return {}; }
  // Sets what InternalState() returned (same size); marks filters as initialised.
  virtual void SetInternalState(const std::vector<double>& s) {}

  // The optional channels (Channel bits) Step reads. A run or a rig that does not provide one
  // refuses the controller before its first sample. Default: both (a controller that does not
  // say is assumed to need them).
  virtual unsigned ReadsChannels() const { return kChannelV | kChannelXvDot; }
  // Linearisation mode, for tune/stability's sampled-data check; call it after Clone, before
  // or after Reset (the mode survives Reset and Clone). Frozen:
  //   - adaptive estimates do not move at all (Step still returns the law at the current
  //     estimates), so settling steps before a linearisation do not adapt;
  //   - an observer's gain is fixed at its steady-state (Riccati) value at the current estimate
  //     (at the first Step's measurement if called before it), and its covariance stops
  //     propagating (Observer::FreezeCovariance), so Step is a fixed map of (measurement,
  //     InternalState) and does not depend on how many settling steps ran.
  // Unfrozen (the default): everything runs as on a rig. A controller without adaptation or
  // observer ignores it.
  virtual void FreezeForLinearization(bool frozen) {}
  // The command actually applied over the latest Step's sample [m] when it differs from the
  // one Step returned, saturated (the deploy runtime's rate limit): a controller that predicts
  // with its own command (observer) re-predicts with this one. Simulate never calls it.
  virtual void CommandApplied(double u) {}
};

// Refuses a controller that reads a channel not in `provided` (Channel bits): NumericalError
// at t = 0, naming the channel, `where` it is missing (e.g. 'sensors.v.source "none"'; for both
// channels a plural) and the remedy.
void RequireChannels(const Controller& c, unsigned provided, const std::string& where);

// A one-sample computation delay ("computation_delay": 1): the command computed from the
// measurements at t_k is applied over [t_{k+1}, t_{k+2}]. The first sample after Reset applies
// the measured spool position x_v, so that the spool stays where it is (bumpless). Part of a
// controller's InternalState (one value).
class CommandHold {
 public:
  explicit CommandHold(int samples = 0) : on_(samples > 0) {}
  bool on() const { return on_; }
  void Reset() { primed_ = false; }
  // The command applied over this sample: the one computed at the previous sample.
  double Current(double measured_xv) {
    if (!primed_) {
      held_ = measured_xv;
      primed_ = true;
    }
    return held_;
  }
  // Stores the command computed at this sample, to be applied at the next one.
  void Hold(double computed) { held_ = computed; }
  double held() const { return held_; }
  void Set(double held) {
    held_ = held;
    primed_ = true;
  }

 private:
  bool on_ = false, primed_ = false;
  double held_ = 0.0;
};

// The reference one sample ahead, by its Taylor series in the derivatives it carries:
// r^(j)(t + dt) = sum_{i >= j} r^(i)(t) dt^(i-j) / (i-j)!. The highest derivative is held.
// A computation-delayed law evaluates at t_{k+1}, where its command takes effect.
SignalSample ShiftReference(const SignalSample& ref, double dt);

// PD baseline of the paper: u = kp (x^d - x) + kd (x^d' - v).
//
// Its v: "measured" reads Measurement::v; "filter" differentiates the measured x itself through
// a first-order low-pass derivative
//   V(s) / X(s) = s / (tau s + 1),  tau = velocity_filter,
// Tustin-discretised at the sample period T:
//   v_k = a v_{k-1} + b (x_k - x_{k-1}),  a = (2 tau - T) / (2 tau + T),  b = 2 / (2 tau + T).
// Tustin maps the frequency w to w' = (2/T) tan(w T / 2), so the phase lag behind a true
// derivative is exactly atan(w' tau): at 6 Hz and 1 kHz (w' = 37.704 rad/s), 2.16 deg for
// tau = 1 ms, 4.31 deg for 2 ms, 10.7 deg for 5 ms (and a gain of cos of that). Sensor noise
// is amplified by at most 2 / (2 tau + T) ~ 1 / tau (at Nyquist). The first sample after Reset
// starts the filter at rest (v = 0). Its state (x_{k-1}, v_{k-1}) is InternalState.
enum class PdVelocity { kMeasured, kFilter };
struct PdGains {
  double kp = 1.0;   // [m spool / m error]
  double kd = 0.0;   // [m spool / (m/s error)] = [s]
  PdVelocity velocity = PdVelocity::kMeasured;
  double velocity_filter = 1e-3;  // tau [s], > 0 ("filter" only)
};
// computation_delay: 0 or 1 sample (CommandHold): PD holds its command one sample.
std::unique_ptr<Controller> MakePd(const PdGains& g, int computation_delay = 0);

// Open loop: u(t) from a signal [m]; with computation_delay 1, u(t_{k-1}) at t_k.
std::unique_ptr<Controller> MakeOpenLoop(std::unique_ptr<Signal> command,
                                         int computation_delay = 0);

}  // namespace hydtune
