// A discrete extended Kalman filter for output feedback: from the rig's measurements x, p_c, x_v
// (and p_s, an input) and the controller's applied commands u, it estimates the plant state
// {x, v, p_c, x_v, x_v'} and three lumped disturbances, each a random walk, so that a law using
// them holds offset-free whatever kind of constant error the rig has:
//   d   [N]  a force on the load (v' gains d/m): unmodelled load, friction, mass, and a pressure
//            sensor's bias (the force balance then holds at the biased pressure);
//   x_q [m]  a flow offset, as a spool displacement at the metering edges (the model's null
//            offset plus x_q): a valve null offset, leakage, a flow-coefficient error at rest;
//   u_0 [m]  a command offset at the valve's input (the spool is driven by sat(u) + u_0): a
//            valve's electrical null, a command deadband or backlash, seen on the measured x_v.
// x_q and u_0 are off unless their process intensities are set (flow_offset_process,
// command_offset_process); off, they stay 0 and the filter is the six-state one it was.
//
// z = [x, v, p_c, x_v, x_v', d, x_q, u_0]. Predict integrates the model's vector field (models/hydtune
// plant.h, plus d/m) over one sample with the command held (RK4, `substeps` steps); its Jacobian
// F = dz_{k+1}/dz_k is exact, by forward-mode duals (MultiDual<6>, one pass for all columns)
// through the same RK4 steps. Update is the
// linear measurement y = [x, p_c, x_v] with a Joseph-form covariance update. The covariance is
// kept in nondimensional states (kObserverScale), since p_c ~ 1e7 Pa while x_v ~ 1e-3 m.
//
// The four-way plant (models/hydtune/four_way.h) has its own instantiation, FourWayObserver:
// z = [x, v, p_a, p_b, x_v, x_v', d] and y = [x, p_a, p_b, x_v], over FourWayDerivatives. The
// same ObserverConfig tunes it: pc_noise, pc_process and pc_initial serve each chamber, pc_min,
// pc_max bound each, and x is also kept below the rod-side volume's end
// (L + stroke + V_b0 / a - min_extension).
//
// The valve's pure command delay `delay` (ObserverConfig) is modelled: the observer keeps the
// commands of the last samples and, over each sample, drives its model with the one the valve
// sees at each instant (two pieces of the sample when the delay is not a whole number of
// samples). PredictAhead gives the estimate `delay` ahead, where the command being computed
// will act, for a law to compensate the delay. At most kMaxDelaySamples samples of delay.
//
// Anti-windup: the disturbance states are not corrected while the latest command was saturated
// or the estimated piston is past an end stop (its contact force is not a disturbance to learn),
// and |d| is kept within disturbance_limit when set.
//
// Fixed-size Eigen only: Reset, Update and Predict allocate nothing and throw nothing.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <string>

#include "core/multi_dual.h"
#include "hydtune/four_way.h"
#include "hydtune/plant.h"

namespace hydtune {

inline constexpr std::size_t kObserverStateSize = 8;
inline constexpr std::size_t kObserverMeasurementSize = 3;  // x, p_c, x_v
// z's indices 0..4 are StateIndex (kX .. kXvDot); the disturbances follow.
inline constexpr std::size_t kDisturbance = 5;
inline constexpr std::size_t kFlowOffset = 6;
inline constexpr std::size_t kCommandOffset = 7;
// Typical magnitudes of z [m, m/s, Pa, m, m/s, N, m, m]: the covariance's units.
inline constexpr std::array<double, kObserverStateSize> kObserverScale = {
    0.1, 0.1, 1e7, 1e-3, 0.1, 1e3, 1e-5, 1e-5};
// The longest valve delay the observer models, in samples.
inline constexpr int kMaxDelaySamples = 8;

// Defaults: the paper's plant sampled at 1 kHz with a rig's sensors.
struct ObserverConfig {
  // Measurement noise, standard deviation of one sample.
  double x_noise = 1e-6;   // [m]
  double pc_noise = 1e4;   // [Pa]
  double xv_noise = 1e-7;  // [m]
  // Process noise: continuous-time white noise on each state's rate, given as the square root of
  // its spectral density [unit/sqrt(s)] (a state's random walk grows by q sqrt(t)). Per sample,
  // Q = diag(q^2) dt. d is a pure random walk: disturbance_process sets how fast it follows
  // (a 200 N load step to within 10 N in about 40 ms). pc_process is the trust in the flow
  // model: 5e5 tolerates a 10 % flow-coefficient error; 1e4 gives a 4x better velocity with an
  // exact model but a biased, drifting estimate under that error (tests/unit/observer_test.cpp).
  double x_process = 1e-6;              // [m/sqrt(s)]
  double v_process = 1e-3;              // [m/s/sqrt(s)]
  double pc_process = 5e5;              // [Pa/sqrt(s)]
  double xv_process = 1e-6;             // [m/sqrt(s)]
  double xv_dot_process = 1e-3;         // [m/s/sqrt(s)]
  double disturbance_process = 30.0;    // [N/sqrt(s)]
  double flow_offset_process = 0.0;     // [m/sqrt(s)]; 0: x_q off
  double command_offset_process = 0.0;  // [m/sqrt(s)]; 0: u_0 off
  // Initial standard deviations (Reset's P0).
  double x_initial = 1e-5;              // [m]
  double v_initial = 0.1;               // [m/s]
  double pc_initial = 1e6;              // [Pa]
  double xv_initial = 1e-4;             // [m]
  double xv_dot_initial = 0.05;         // [m/s]
  double disturbance_initial = 500.0;   // [N]
  double flow_offset_initial = 1e-5;    // [m] (used only when x_q is on)
  double command_offset_initial = 1e-5; // [m] (used only when u_0 is on)
  // The valve's pure command delay the observer models [s] (<= kMaxDelaySamples samples).
  double delay = 0.0;
  // |d| <= disturbance_limit [N]; 0: no limit.
  double disturbance_limit = 0.0;
  int substeps = 2;                     // RK4 steps per sample
  // The observer's own friction smoothing velocity [m/s] (tanh width of the model's Coulomb and
  // Stribeck terms); 0 keeps the model's friction.smoothing_velocity. A 1 mm/s width turns an
  // identified 40 N Coulomb term into 40 kN s/m of damping at rest, and a plant with less
  // friction than the model then destabilises the observer-based loop (docs/getting-started.md,
  // worked example 2).
  double friction_smoothing = 0.0;
  // Guards on the estimate (the model's domain needs V = V0 + A (x - L) > 0).
  double min_extension = 1e-3;  // [m]: x is kept >= L + min_extension
  double pc_min = -1e6;         // [Pa]
  double pc_max = 5e7;          // [Pa]
};

// "" if valid, else what is wrong (positive finite stds, substeps >= 1, pc_min < pc_max, ...).
std::string ValidateObserverConfig(const ObserverConfig& c);

// Flags returned by Update and Predict (a bit set).
enum ObserverFlag : unsigned {
  kObserverOk = 0,
  kObserverRejected = 1u << 0,  // non-finite input: the step was skipped, state unchanged
  kObserverClamped = 1u << 1,   // the estimate left [L + min_extension, inf) x [pc_min, pc_max]
  kObserverDiverged = 1u << 2,  // non-finite prediction or covariance: state kept, P reset to P0
};

// The plant an observer runs on: the sizes, the measured rows, the scales and the augmented
// vector field (observer.cpp).
struct ThreeWayObserverModel {
  static constexpr std::size_t kN = kObserverStateSize, kM = kObserverMeasurementSize;
  static constexpr std::size_t kD = kDisturbance, kQ = kFlowOffset, kU = kCommandOffset;
  using PlantState = State<double>;
};
inline constexpr std::size_t kFourWayObserverStateSize = 9;
inline constexpr std::size_t kFourWayObserverMeasurementSize = 4;  // x, p_a, p_b, x_v
inline constexpr std::size_t kFourWayDisturbance = 6;
inline constexpr std::size_t kFourWayFlowOffset = 7;
inline constexpr std::size_t kFourWayCommandOffset = 8;
struct FourWayObserverModel {
  static constexpr std::size_t kN = kFourWayObserverStateSize;
  static constexpr std::size_t kM = kFourWayObserverMeasurementSize;
  static constexpr std::size_t kD = kFourWayDisturbance, kQ = kFourWayFlowOffset;
  static constexpr std::size_t kU = kFourWayCommandOffset;
  using PlantState = FourWayState<double>;
};

template <class Model>
class BasicObserver {
 public:
  static constexpr std::size_t kN = Model::kN, kM = Model::kM;
  using PlantState = typename Model::PlantState;
  using Vector = Eigen::Matrix<double, kN, 1>;
  using Matrix = Eigen::Matrix<double, kN, kN>;
  using Gain = Eigen::Matrix<double, kN, kM>;
  using Measured = Eigen::Matrix<double, kM, 1>;  // y [m, Pa (, Pa), m]

  // std::invalid_argument with ValidateObserverConfig's message on a bad config. The observer
  // starts at the model's equilibrium at mid-stroke under its nominal supply (call Reset).
  BasicObserver(const PlantParams<double>& model, const ObserverConfig& config);

  // Estimate := initial (and d := disturbance [N]), P := P0 (a frozen gain becomes P0's); ps
  // [Pa] is the supply pressure used until a finite one is given.
  void Reset(const PlantState& initial, double ps, double disturbance = 0.0);
  // Measurement update at a sample instant: x [m], p_c [Pa], x_v [m], p_s [Pa] (p_s is kept
  // for Predict). A non-finite value is kObserverRejected and changes nothing.
  // Member templates (M = kM), so that the explicit instantiation of the class does not
  // instantiate the other plant's overload (clang 14 does, despite the constraint).
  template <std::size_t M = kM>
  unsigned Update(double x, double pc, double xv, double ps)
    requires(M == kObserverMeasurementSize)
  {
    return UpdateMeasured(Measured(x, pc, xv), ps);
  }
  // The four-way plant's: x [m], p_a [Pa], p_b [Pa], x_v [m], p_s [Pa].
  template <std::size_t M = kM>
  unsigned Update(double x, double pa, double pb, double xv, double ps)
    requires(M == kFourWayObserverMeasurementSize)
  {
    return UpdateMeasured(Measured(x, pa, pb, xv), ps);
  }
  // y in the order above.
  unsigned UpdateMeasured(const Measured& y, double ps);
  // Propagates to the next sample, dt [s] later, with the applied command u [m] held (zero-order
  // hold) under supply ps [Pa]. A non-finite or non-positive dt or non-finite u is
  // kObserverRejected; a non-finite ps falls back to the last finite one (no flag).
  unsigned Predict(double u, double ps, double dt);

  // Repeats the latest Predict from the same posterior (estimate and covariance) with another
  // applied command u [m] and supply ps [Pa] over dt [s]: for when the command actually applied
  // differed from the one predicted with (a rig's rate limit). kObserverRejected, changing
  // nothing, without a Predict since the latest Reset or SetInternalState, or when the latest
  // Predict was rejected (the estimate is then still the posterior: call Predict).
  unsigned RedoPredict(double u, double ps, double dt);
  // Brings the covariance to its steady state for the current estimate held fixed: iterates the
  // discrete Riccati recursion (Update, then Predict's propagation with the transition Jacobian
  // at the current estimate, command u [m] and supply ps [Pa] over dt [s]) until the largest
  // change is below 1e-12 of the largest entry, or max_iterations. The estimate does not move.
  // The covariance is left as a prior (what the next Update uses), so FreezeCovariance(true)
  // right after it freezes the steady-state gain. Returns false (covariance unchanged) on bad
  // arguments, a non-finite recursion, or no convergence. Not allowed while frozen.
  bool SettleCovariance(double u, double ps, double dt, int max_iterations = 20000);

  // The estimate in SI units.
  PlantState state() const;
  double disturbance() const { return z_[Model::kD]; }  // [N]
  double flow_offset() const { return z_[Model::kQ]; }   // x_q [m]
  double command_offset() const { return z_[Model::kU]; }  // u_0 [m]
  // The plant state `horizon` [s] ahead of the current estimate (0 <= horizon <= the modelled
  // delay): the model driven by the commands already applied, as the valve will see them, with
  // the disturbances held. For a law that computes the command for the instant it will act.
  PlantState PredictAhead(double horizon) const;
  // The commands of the latest samples (newest first) that the modelled delay still holds: part
  // of the observer's dynamic state when delay > 0 (empty otherwise), for a linearisation.
  int HistorySize() const { return c_.delay > 0.0 ? delay_samples_ + 1 : 0; }
  double History(int i) const { return hist_[static_cast<std::size_t>(i)]; }
  void SetHistory(int i, double u) { hist_[static_cast<std::size_t>(i)] = u; }
  // z = [x, v, p_c, x_v, x_v', d] [m, m/s, Pa, m, m/s, N]: the observer's whole dynamic state
  // for a sampled-data linearisation. SetInternalState leaves the covariance (or frozen gain).
  const Vector& InternalState() const { return z_; }
  void SetInternalState(const Vector& z) {
    z_ = z;
    has_before_ = false;
  }
  // Covariance of z in SI units (squares of the units above).
  Matrix Covariance() const;
  Vector CovarianceDiagonal() const;
  // The gain the next Update applies, from the current covariance [z units per m, Pa, m]:
  // K = P H' (H P H' + R)^-1 (or the frozen one).
  Gain KalmanGain() const;
  // Freezing keeps the current gain and stops covariance propagation: Update applies the frozen
  // K, Predict skips the Jacobian. The filter is then a fixed nonlinear map of (z, y, u, p_s),
  // for a linearisation. Unfreezing resumes from the covariance at the time of freezing.
  void FreezeCovariance(bool frozen);
  bool covariance_frozen() const { return frozen_; }
  // The transition Jacobian of the latest Predict, dz_{k+1}/dz_k in SI units (zero before one,
  // and not refreshed while frozen).
  Matrix Transition() const;

  const ObserverConfig& config() const { return c_; }
  const PlantParams<double>& model() const { return model_; }

 private:
  using Jd = MultiDual<kN>;
  using Measurement3 = Measured;
  using Matrix3 = Eigen::Matrix<double, kM, kM>;
  // Nondimensional gain from the nondimensional covariance pn.
  Gain GainOf(const Matrix& pn) const;
  // One RK4 sample of the augmented field from z_ with u held: the next z and, by duals, the
  // nondimensional transition Jacobian. False if either is not finite.
  // flatten here, on the declaration: GCC drops it from an out-of-class template definition.
  __attribute__((flatten)) bool Propagate(double u, double dt, Vector& next, Matrix& f) const;
  // The pieces of one sample [h, command] the valve sees under the modelled delay, after the
  // history holds the newest command at 0; returns their count (1 or 2).
  int Pieces(double dt, std::array<std::pair<double, double>, 2>& pieces) const;
  // The disturbance rows are not corrected (anti-windup).
  bool HoldDisturbances() const;
  // Shifts the delay line by the command u applied now and sets the delay for period dt.
  void PushCommand(double u, double dt);
  unsigned Clamp(Vector& z) const;
  void ResetCovariance();

  PlantParams<double> model_;
  ObserverConfig c_;
  Vector z_ = Vector::Zero();      // SI
  Vector scale_;                   // kObserverScale
  Matrix p_ = Matrix::Zero();      // nondimensional covariance
  Matrix p0_ = Matrix::Zero();     // nondimensional
  Matrix f_ = Matrix::Zero();      // nondimensional transition of the latest Predict
  Vector q_ = Vector::Zero();      // nondimensional spectral densities (diagonal), per second
  Matrix3 r_ = Matrix3::Zero();    // nondimensional measurement covariance
  Gain k_frozen_ = Gain::Zero();   // nondimensional
  double ps_ = 0.0;                // last finite supply pressure [Pa]
  bool frozen_ = false;
  // Commands applied at the latest samples, newest first (the valve's delay line), and the
  // modelled delay as whole samples plus a fraction, set by the latest Predict's dt.
  std::array<double, kMaxDelaySamples + 2> hist_{};
  int delay_samples_ = 0;
  double dt_ = 0.0;  // the latest Predict's period [s]
  bool saturated_ = false;  // the latest predicted-with command was at the spool limit
  // The posterior before the latest Predict, for RedoPredict.
  Vector z_before_ = Vector::Zero();
  Matrix p_before_ = Matrix::Zero();
  std::array<double, kMaxDelaySamples + 2> hist_before_{};
  bool has_before_ = false;
};

using Observer = BasicObserver<ThreeWayObserverModel>;
using FourWayObserver = BasicObserver<FourWayObserverModel>;
extern template class BasicObserver<ThreeWayObserverModel>;
extern template class BasicObserver<FourWayObserverModel>;

}  // namespace hydtune
