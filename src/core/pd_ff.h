// "pd_ff": the industrial position controller a hydraulic axis is run with, as the baseline the
// backstepping is measured against. A velocity command from P(D) feedback on the measured x,
// feed-forward of the reference's velocity, acceleration and jerk, an integral (null-offset)
// term with anti-windup and an optional force feedback, turned into a spool command through the
// inverse of the model's static flow curve at the measured pressures, so that the loop gain
// follows the pressure drop (the valve's flow gain c sqrt(dp) is divided out at every sample).
//
// Velocity command [m/s], e = x^d - x:
//   v_c = ff_velocity v^d + ff_acceleration a^d + ff_jerk j^d          (feed-forward)
//       + kp e + kd (v^d - v_hat)                                      (P or PD)
//       + w                                                             (integral, w' = ki e)
//       - kf (F - F^d)                                                  (force feedback, opt.)
// with v_hat from the PD's first-order filtered derivative of x (controller.h, PdGains'
// "filter": Tustin, time constant velocity_filter), F the measured hydraulic force and
// F^d = m a^d + b v^d - m g the force the model's load needs (its static part, - m g, is the
// gravity/load term; the load also enters through the measured pressures below).
//
// Spool command [m], the model's eq. (3) inverted at the measured (clamped) pressures:
//   three-way: u = SpoolForFlow(p_c, p_s, A v_c - c_l (p_s - p_c))     (plant.h)
//              whose q = 0 value is the null spool x_v0(p_c) that holds the load;
//   four-way:  u_A = SpoolForFlow(p_a, p_s, A v_c + c_i (p_a - p_b))   (F1), (F4)
//              u_B = -SpoolForFlow(p_b, p_s, -a v_c - c_i (p_a - p_b)) - 2 x_0   (F2), (F5)
//              u   = (A u_A + a u_B) / (A + a),
//   i.e. each chamber's flow curve at its own pressure drop, averaged by area (in steady motion
//   at the load pressure both give the same spool).
// The feed-forward's physical values on a rigid model are ff_velocity = 1; ff_acceleration
// ~ 2 zeta_e / w_e + b / (m w_h^2) (the valve's lag and the pressure the friction needs);
// ff_jerk ~ 1 / w_e^2 + 1 / w_h^2 (the valve's second order and the oil's compressibility):
// all three are free gains for optimize.
//
// Anti-windup: w is clamped to |w| <= integral_limit [m/s], and does not integrate while the
// command is at the model's spool limit and e would push it further (conditional integration).
// Holding still is then offset-free under a valve null offset, leakage and Coulomb friction:
// any constant spool error is a constant velocity command, which w supplies.
//
// Reads neither optional channel (ReadsChannels() = 0): x, the pressures and (with a
// computation delay, for the first held sample) x_v only. Step allocates nothing.
// InternalState: [x_{k-1} [m], v_hat_{k-1} [m/s], w [m/s]] and, with computation_delay 1, the
// held command [m].
#pragma once

#include <memory>

#include "core/controller.h"
#include "hydtune/plant.h"

namespace hydtune {

struct PdFfGains {
  double kp = 50.0;               // [1/s] position loop gain (velocity per position error)
  double kd = 0.0;                // [-] velocity error gain
  double ki = 0.0;                // [1/s^2] integral gain
  double ff_velocity = 1.0;       // [-]
  double ff_acceleration = 0.0;   // [s]
  double ff_jerk = 0.0;           // [s^2]
  double velocity_filter = 2e-3;  // [s] tau of the filtered derivative of x, > 0
  double integral_limit = 0.05;   // [m/s] |w| bound (anti-windup)
  double kf = 0.0;                // [m/(s N)] force feedback ("pressure_feedback" only)
  bool pressure_feedback = false;
};

struct PdFfConfig {
  PdFfGains gains;
  PlantParams<double> model;  // the law's model: flow curve, areas, load, spool limit
  // Pressure clamp of the inverse, as a fraction of p_s - p_t from either end (the flow curve
  // is invertible only for p_t < p < p_s).
  double guard = 0.02;
};

// The spool for velocity command v_c [m/s] at measured pressures (the equations above).
double PdFfSpool(const PdFfConfig& c, double v_c, const Measurement& m);

std::unique_ptr<Controller> MakePdFf(const PdFfConfig& c, int computation_delay = 0);

}  // namespace hydtune
