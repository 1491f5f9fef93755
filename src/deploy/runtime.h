// Deploy runtime: runs a tuned controller (CONTROLLER.json, "hydtune.controller/1") on a rig.
// JSON is read once, in Load; Step and StepSetpoint have no heap allocation and throw nothing.
// It shares the controller code with `simulate` (the same Controller objects).
#pragma once

#include <array>
#include <limits>
#include <memory>
#include <string>

#include "core/controller.h"
#include "core/signals.h"

namespace hydtune {
class ObjectReader;  // io/json_reader.h
}  // namespace hydtune

namespace hydtune::deploy {

enum Fault : unsigned {
  kFaultNone = 0,
  kFaultNonFinite = 1u << 0,    // a NaN/inf measurement, reference or set-point
  kFaultOutOfRange = 1u << 1,   // x outside the stroke, p_c or p_s outside [p_cav, 2 p_s]
  kFaultBadCommand = 1u << 2,   // the law returned a non-finite command
  // x jumped further in one sample than the actuator can move (RuntimeOptions::
  // max_position_step): a spike or a dropped encoder count. The sample is skipped.
  kFaultPositionJump = 1u << 3,
  // x has not changed for RuntimeOptions::frozen_samples samples while the measured spool was
  // open: a frozen sensor. Latched until Reset or Start.
  kFaultFrozenPosition = 1u << 4,
  // p_s below RuntimeOptions::min_supply_fraction of the model's supply: the law's model (and
  // its authority) is gone. Clears when the supply recovers.
  kFaultSupplyLoss = 1u << 5,
  // A pressure the plant needs is NaN while the other configuration's is given: a three-way
  // rig's measurement (p_c) for a four-way law (p_a, p_b), or the reverse. Set with
  // kFaultNonFinite; the command is the safe null until the rig sends the right channels.
  kFaultMissingChannel = 1u << 6,
};
// "nonfinite", "out_of_range", "bad_command", "position_jump", "frozen_position",
// "supply_loss", "missing_channel", comma-separated, for a fault mask.
std::string FaultNames(unsigned faults);

// What a rig measures at a sample (SI). No velocities: a deployable law estimates them (an
// "observer"), and Load refuses one that reads v or x_v'. A three-way rig gives pc (pa, pb
// NaN); a four-way rig pa and pb (pc NaN).
struct RigMeasurement {
  double x = 0.0;   // actuator length [m]
  double pc = 0.0;  // control pressure [Pa] (three-way)
  double ps = 0.0;  // supply pressure [Pa]
  double xv = 0.0;  // spool position [m]
  double pa = std::numeric_limits<double>::quiet_NaN();  // chamber A [Pa] (four-way)
  double pb = std::numeric_limits<double>::quiet_NaN();  // chamber B [Pa] (four-way)
};

struct Command {
  double u = 0.0;          // spool command [m], saturated at the spool limit, rate-limited
  unsigned faults = kFaultNone;
};

struct RuntimeOptions {
  // |du/dt| bound [m/s] from the last command (after Reset the safe null, after Start the
  // measured spool); 0 = none.
  double rate_limit = 0.0;
  // StepSetpoint's prefilter (w/(s+w))^order: the filter of a "step" reference (MakeSmoothStep).
  double prefilter_bandwidth = kSmoothStepBandwidth;  // w [rad/s], > 0
  int prefilter_order = kSmoothStepOrder;             // 6..12 (C^5 reference)
  // Sensor-fault detection (0 switches a check off).
  // Largest plausible |x_k - x_{k-1}| [m]; < 0: 1.25 v_max T, with v_max the model's no-load
  // speed at full spool into the smaller area (c x_max sqrt(p_s - p_t) / a).
  double max_position_step = -1.0;
  // Samples of bit-identical x while |x_v - null| > frozen_spool_open before a frozen sensor
  // is declared (20: 20 ms at 1 kHz, in which an open spool moves the load millimetres);
  // frozen_spool_open < 0: 2 % of the spool limit.
  int frozen_samples = 20;
  double frozen_spool_open = -1.0;
  double min_supply_fraction = 0.5;  // p_s below this fraction of the model's: supply loss
};

class Runtime {
 public:
  // InputError (naming the file and key, or the option) on a bad file or bad options, or a
  // controller that reads v or x_v' (a rig does not measure them: backstepping needs an
  // "observer", pd "velocity": "filter"). `use`: "controller" | "baseline" (the industrial
  // pd_ff) | "pd_baseline". The rig's
  // configuration (which pressures Step needs) is the file's "plant" (written for a four_way
  // tune), else the law's model, else three-way.

  static Runtime Load(const std::string& controller_file, const std::string& use = "controller",
                      const RuntimeOptions& options = {});
  // One sample; reference: x^d [m] (absolute length) and its derivatives 1..5 [m/s^k]. On a
  // fault the command is the safe spool null (the spool position that holds the load at rest
  // under the model's static pressure) and the law's state is not advanced. The law gets NaN
  // velocities; when the rate limit changes its (saturated) command, the law is told the one
  // applied (Controller::CommandApplied), so that its observer predicts with it.
  // t [s]: the sample's time. The interval since the previous Step's t is the one the law,
  // the rate limit use, and the position-jump check allows for the time since the latest
  // accepted x: a late sample after lost periods predicts, limits and compares over the time
  // that actually passed.
  Command Step(double t, const RigMeasurement& m, const SignalSample& reference) noexcept;
  // One sample from a set-point [m] (absolute length, held until the next sample): the
  // prefilter's state at t gives the reference and its derivatives for Step, then the filter
  // advances one sample (zero-order hold, exact). A set-point step at a sample instant gives
  // MakeSmoothStep's reference at the sample times. On any fault (a NaN/inf set-point is
  // kFaultNonFinite) the command is Step's safe one and the prefilter does not advance.
  Command StepSetpoint(double t, const RigMeasurement& m, double setpoint) noexcept;
  // Start from the safe null: the law is reset, the rate limiter starts at the null and the
  // prefilter at rest at the first finite set-point (so a distant set-point is a reference step).
  void Reset() noexcept;
  // Bumpless start from the measured state: Reset, then the prefilter at rest at m.x and the
  // rate limiter's last command at m.xv (saturated). With a NaN/inf or out-of-range m (the
  // checks of Step) this is Reset.
  void Start(const RigMeasurement& m) noexcept;
  // The reference the latest StepSetpoint passed to Step: x^d [m] and derivatives [m/s^k].
  const SignalSample& last_reference() const { return ref_; }
  double sample_period() const { return dt_; }  // [s]
  // The command on a fault [m]: the file's "safe_state" (safe_state_command), by default the
  // spool null.
  double safe_command() const { return safe_u_; }
  // The rig's configuration: kThreeWay needs RigMeasurement::pc, kFourWay pa and pb.
  Configuration configuration() const { return model_.configuration; }
  // The command u [m] in the valve's signal units, A or V (SI: 0.04 for 40 mA): u /
  // rated_opening * rated_signal from the file's "valve_signal" (written from the plant's
  // valve.rated_signal and valve.rated_opening), clamped at the spool limit's signal (so
  // +-rated_signal when the spool limit is the rated opening). NaN when the file has none.
  double CommandSignal(double u) const noexcept;
  // kAmpere or kVolt; kNone when the file gives no "valve_signal" (then CommandSignal is NaN).
  SignalUnit signal_unit() const { return signal_unit_; }
  double rated_signal() const { return rated_signal_; }    // [A] or [V]; 0 when not given
  double rated_opening() const { return rated_opening_; }  // [m]; 0 when not given

 private:
  static constexpr int kMaxOrder = kSmoothStepMaxOrder;
  // kFaultNonFinite for a NaN/inf value, else kFaultOutOfRange outside the model's domain.
  unsigned Check(const RigMeasurement& m, const SignalSample& ref) const noexcept;
  void RestPrefilter(double x) noexcept;
  // Load's parts: the options' checks, the prefilter's exact step, the law from the block
  // `use`, and the sensor-fault thresholds from the law's model.
  static void CheckOptions(const RuntimeOptions& o);
  void BuildPrefilter(double w, int n);
  void LoadLaw(const std::string& file, ObjectReader& root, const std::string& use);
  void SetFaultThresholds(const RuntimeOptions& o);

  // The sensor-fault checks of the sample at t (updates their history). The position-jump
  // bound grows with the time since the last accepted x, so that a stall of the loop while the
  // load moves is not a jump that latches.
  unsigned SensorFaults(const RigMeasurement& m, double t) noexcept;
  // The interval from t0 to t [s]: the sample period when t does not advance past t0 or is not
  // finite, or within 1 ppm of the period (a timestamp's rounding); else t - t0, at most
  // `max_periods` periods.
  double Interval(double t0, double t, double max_periods) const noexcept;
  static constexpr double kMaxElapsedPeriods = 50.0;  // the law's interval after a stall

  std::unique_ptr<Controller> law_;
  PlantParams<double> model_;
  RuntimeOptions o_;
  double dt_ = 1e-3, null_ = 0.0, last_u_ = 0.0;
  // The command that puts the spool at null_: null_ through the law's deadband compensation
  // (eq. C1; the backlash's direction is unknown at a fault, so not through C2).
  double null_command_ = 0.0;
  double compensated_positive_ = 0.0, compensated_negative_ = 0.0;  // the law's d+, d- [m]
  double max_step_ = 0.0, spool_open_ = 0.0;  // resolved fault thresholds [m]
  double last_x_ = 0.0;                        // the latest accepted x [m]
  double last_t_ = 0.0;                        // the previous Step's t [s]
  double last_x_t_ = 0.0;                      // t of the latest accepted x [s]
  bool have_t_ = false;
  bool have_x_ = false, frozen_ = false;
  int same_x_ = 0;                             // samples with x unchanged and the spool open
  // Prefilter state: the gaps d_i = z_{i-1} - z_i between the lag stages z_1..z_n (z_0 the
  // held set-point), then y = z_n. The gaps decay to 0, so late derivatives keep their relative
  // precision instead of being differences of nearly equal lengths.
  int n_ = 0;
  bool primed_ = false;  // false: rest at the first finite set-point
  double held_ = 0.0;    // set-point over the last sample [m]
  std::array<double, kMaxOrder + 1> s_{};                          // d_1..d_n [m], y [m]
  std::array<double, (kMaxOrder + 1) * (kMaxOrder + 1)> phi_{};    // exp(A dt), row-major
  std::array<std::array<double, kMaxOrder>, kSignalOrder> out_{};  // y^(k) = out_[k] . d
  SignalSample ref_{};

 public:
  // The spool null [m]: the open-loop spool position that holds the load at rest under the
  // model's static pressure, as a command (through the law's deadband compensation, eq. C1,
  // when its file has one). On a rig it drifts (leakage, friction, the model's error).
  double null_command() const { return null_command_; }
  // The controller file's "safe_state": {"mode": "null"} (the default: hold at the spool null,
  // which drifts) or {"mode": "spool", "spool": <length>} (a fail-safe spool command, e.g. a
  // retract, within the spool limit). true: the null.
  bool safe_state_is_null() const { return safe_null_; }

 private:
  // The fault command from `root`'s "safe_state" (InputError naming file and key).
  static double ReadSafeState(ObjectReader& root, const PlantParams<double>& model, double null,
                              bool* is_null);
  double safe_u_ = 0.0;  // the command on a fault [m]
  bool safe_null_ = true;
  // The valve's electrical side ("valve_signal") and the signal's clamp [A or V].
  double rated_signal_ = 0.0, rated_opening_ = 0.0, signal_limit_ = 0.0;
  SignalUnit signal_unit_ = SignalUnit::kNone;
  void ReadValveSignal(ObjectReader& root);
};

}  // namespace hydtune::deploy
