// The rate of a sampled signal: an alpha-beta filter (predict, then correct with the residual)
// or a backward difference. One class for the sensors' velocity estimates and the backstepping
// law's numerical derivatives (the paper's Section 4). The first sample initialises the state
// at rest: its rate is 0.
#pragma once

#include <cmath>

namespace hydtune {

class RateEstimator {
 public:
  RateEstimator(bool alpha_beta, double alpha, double beta)
      : ab_(alpha_beta), a_(alpha), b_(beta) {}
  void Reset() { first_ = true; }
  // z: the sample [unit]; dt: the sample period [s]. Returns the rate [unit/s].
  double Update(double z, double dt) {
    if (first_) {
      first_ = false;
      x_ = z;
      v_ = 0.0;
      return 0.0;
    }
    if (!ab_) {
      v_ = (z - x_) / dt;
      x_ = z;
      return v_;
    }
    x_ += v_ * dt;
    const double r = z - x_;
    x_ += a_ * r;
    v_ += b_ / dt * r;
    return v_;
  }
  double x() const { return x_; }
  double v() const { return v_; }
  void Set(double x, double v) {  // the filter's state, as after an Update
    x_ = x;
    v_ = v;
    first_ = false;
  }

 private:
  bool ab_;
  double a_, b_, x_ = 0.0, v_ = 0.0;
  bool first_ = true;
};

}  // namespace hydtune

namespace hydtune {

// A signal's first two rates by a third-order tracking filter (alpha-beta-gamma): predict the
// value, rate and acceleration one sample ahead as a parabola, then correct all three with the
// residual r = z - value through the gains (alpha, beta / T, 2 gamma / T^2). In the scaled state
// [value, T rate, T^2 acceleration / 2] the error dynamics' characteristic polynomial is
//   w^3 + (alpha + beta + gamma) w^2 + (beta + 3 gamma) w + 2 gamma,  w = z - 1,
// so a triple pole at z = exp(-omega T) (sigma = 1 - exp(-omega T)) gives
//   alpha = 1 - (1 - sigma)^3,  beta = 3 sigma^2 - 1.5 sigma^3,  gamma = sigma^3 / 2.
// It tracks a parabola without error; a sine at omega_s with an error of about (omega_s/omega)^3.
// The first sample initialises it at rest; the value is kept relative to that first sample, so
// that the state a linearisation perturbs is small (a supply pressure of 1e7 Pa would put the
// residual's rounding, 2e-9 Pa, into a finite difference of the rate).
class RateTracker {
 public:
  explicit RateTracker(double bandwidth) : omega_(bandwidth) {}
  void Reset() { first_ = true; }
  void Update(double z, double dt) {
    if (first_) {
      first_ = false;
      z0_ = z;
      x_ = v_ = a_ = 0.0;
      return;
    }
    if (dt != dt_) SetGains(dt);
    x_ += v_ * dt + 0.5 * a_ * dt * dt;
    v_ += a_ * dt;
    const double r = (z - z0_) - x_;
    x_ += ka_ * r;
    v_ += kb_ * r;
    a_ += kc_ * r;
  }
  double rate() const { return v_; }
  double acceleration() const { return a_; }
  // The filter's state [value less the first sample's, rate, acceleration], as after an Update.
  void Set(double x, double v, double a) {
    x_ = x;
    v_ = v;
    a_ = a;
    first_ = false;
  }
  double x() const { return x_; }

 private:
  void SetGains(double dt) {
    dt_ = dt;
    const double s = 1.0 - std::exp(-omega_ * dt), s3 = s * s * s;
    ka_ = 1.0 - (1.0 - s) * (1.0 - s) * (1.0 - s);
    kb_ = (3.0 * s * s - 1.5 * s3) / dt;
    kc_ = s3 / (dt * dt);  // 2 gamma / T^2
  }
  double omega_;
  double dt_ = 0.0, ka_ = 0.0, kb_ = 0.0, kc_ = 0.0;
  double z0_ = 0.0, x_ = 0.0, v_ = 0.0, a_ = 0.0;
  bool first_ = true;
};

}  // namespace hydtune
