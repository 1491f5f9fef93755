// The rate of a sampled signal: an alpha-beta filter (predict, then correct with the residual)
// or a backward difference. One class for the sensors' velocity estimates and the backstepping
// law's numerical derivatives (the paper's Section 4). The first sample initialises the state
// at rest: its rate is 0.
#pragma once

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
