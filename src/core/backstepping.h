// Backstepping (eqs. 9, 13, 17, 21) and adaptive backstepping (eqs. 24-34, corrected) behind the
// Controller interface.
#pragma once

#include <memory>
#include <optional>
#include <string>

#include "core/backstepping_law.h"
#include "core/controller.h"
#include "core/observer.h"

namespace hydtune {

// How x3d', x4d', x5d' are obtained.
//   analytic : exact, by nested forward-mode AD of the law along the model's vector field.
//   numerical: as in the paper's experiment, alpha-beta filters (or backward differences) on
//              the sampled virtual controls, at the sample rate.
enum class DerivativeMode { kAnalytic, kNumerical };

struct BacksteppingConfig {
  BacksteppingGains gains;
  DerivativeMode derivatives = DerivativeMode::kAnalytic;
  FlowVariant flow = FlowVariant::kExact;
  double guard = 0.02;
  // Smoothing length of the exact flow model's metering edges [m] (LawModel::flow_smoothing):
  // 0: the default (the underlap d), < 0: off (piecewise eq. (3); u jumps at x4d = +-d).
  double flow_smoothing = 0.0;
  std::string filter = "alpha_beta";  // numerical mode: "alpha_beta" | "difference"
  double alpha = 0.5, beta = 0.1;     // alpha-beta filter constants
  PlantParams<double> model;          // the law's model (default: the experiment's plant)
  // Output feedback: with an observer (an EKF over `model`, core/observer.h) the law reads no
  // velocity channel. Each Step updates it with the measured x, p_c, x_v, p_s, runs the law on
  // the posterior estimate [x, v, p_c, x_v, x_v'] (the law's p_s stays the measured one), and
  // predicts with the applied command (saturated at model.valve.spool_limit). The observer
  // starts from the first measurement after Reset, at rest (v = x_v' = 0, d = 0).
  std::optional<ObserverConfig> observer;
  // With an observer: the estimated disturbance force d [N] enters the law's model as a
  // constant external force, for offset-free holding under unmodelled load or friction.
  bool disturbance_compensation = true;
  // The law's own friction smoothing velocity v_eps [m/s] (tanh width of the Coulomb and
  // Stribeck terms in eq. 9, which x3d', x4d', x5d' differentiate three times: a narrow tanh
  // turns a small velocity error into large spool demands). 0: the model's
  // friction.smoothing_velocity. The observer keeps the model's.
  double friction_smoothing = 0.0;
  // The supply's rates fed forward: a third-order tracking filter on the measured p_s
  // (RateTracker, core/rate_estimator.h, triple pole at supply_rate_bandwidth [rad/s]) gives the
  // law dp_s/dt and d2p_s/dt2 (the third rate stays 0), so that supply ripple and sag enter
  // x3d', x4d' instead of showing up as pressure errors. Off: the law takes the rates as 0.
  bool supply_rate = false;
  double supply_rate_bandwidth = 2.0 * 3.141592653589793 * 150.0;
};

// Adaptation of theta1 = beta and theta2 = beta c, eqs. (33)-(34) in gradient form
// (docs/paper_corrections.md#eq-32-34):
//   theta_i' = (gamma3 / gamma_theta_i) e3 Y_i,  Y_i = d(p_c')/d(theta_i)  (the regressor of
// eq. 24, f3' = -x2/(x1 - L): docs/paper_corrections.md#eq-24-25), projected onto [min_i, max_i].
// Completing the design past the e3 stage is certainty-equivalent: x4d' and x5d' contain x3',
// which depends on the unknown theta, so the theta~ terms left in V'3 and V'4 (the paper's
// numbering) are not cancelled by (33)-(34), and the paper's convergence claim is not proven for
// the full design (docs/paper_corrections.md#adaptive-completion). Tuning functions
// (Krstic-Kanellakopoulos-Kokotovic) would give a proof; not implemented.
struct AdaptiveConfig {
  double gamma_theta1 = 0.25e-14, gamma_theta2 = 0.25e-6;  // paper Section 4.2
  bool adapt_theta1 = true, adapt_theta2 = true;
  double theta1_initial = 0.0, theta2_initial = 0.0;  // 0: the model's values
  double theta1_min = 0.0, theta1_max = 0.0;          // 0: [0.1, 10] x the model's values
  double theta2_min = 0.0, theta2_max = 0.0;
};

// computation_delay 0 or 1 sample (CommandHold). With 1 and an observer, the law is computed
// one sample ahead: the observer predicts with the command being applied now (u_{k-1}) to
// t_{k+1}, and the law runs at that predicted state with the reference at t_{k+1}
// (ShiftReference); its command is applied at t_{k+1}. Without an observer the command is
// just held one sample.
// InternalState: [rate estimators (numerical mode, 6)] [observer z: the plant's states and d,
// then x_q and u_0 when on] [the observer's delay line (observer.delay > 0)] [the supply-rate
// tracker (3, supply_rate)] [held command (1)], each part present only when configured. Log columns after the law's (and the adaptive
// estimates): with an observer x_hat, v_hat, pc_hat, xv_hat, xv_dot_hat, d_hat (the estimate
// the law used), with a delay u_computed (the command computed at this sample).
// On a four-way model (c.model.configuration) MakeBackstepping builds the force law of
// core/four_way_law.h (MakeFourWayBackstepping): log columns force_desired, xv_desired,
// xv_dot_desired (and u_computed with a delay); "paper" flow and the adaptive law are not
// implemented for it.
std::unique_ptr<Controller> MakeBackstepping(const BacksteppingConfig& c,
                                             int computation_delay = 0);
std::unique_ptr<Controller> MakeFourWayBackstepping(const BacksteppingConfig& c,
                                                    int computation_delay = 0);
std::unique_ptr<Controller> MakeAdaptiveBackstepping(const BacksteppingConfig& c,
                                                     const AdaptiveConfig& a,
                                                     int computation_delay = 0);

}  // namespace hydtune
