// The valve's pure command delay (valve.delay): each held command takes effect `delay` after the
// sample that issued it. One queue for every place that plays a delayed valve against a plant
// (SimulateRun, the deploy demo's rig); the check's linear form of it is tune/stability's
// DelayLine.
#pragma once

#include <algorithm>
#include <deque>
#include <utility>

namespace hydtune {

class ValveDelay {
 public:
  // Until the first delayed command arrives, the valve is commanded to `initial` [m].
  ValveDelay(double delay, double initial) : delay_(delay), applied_(initial) {}

  // One sample [t, t1] of period dt with the command u issued at t: calls advance(ta, tb, u_v)
  // for each piece over which the valve's command u_v is constant, in order.
  template <class Advance>
  void Sample(double t, double t1, double dt, double u, Advance&& advance) {
    if (delay_ <= 0.0) {
      advance(t, t1, u);
      return;
    }
    pending_.emplace_back(t + delay_, u);
    double ta = t;
    while (!pending_.empty() && pending_.front().first < t1 - 1e-12 * dt) {
      const double ts = std::max(pending_.front().first, t);
      if (ts > ta + 1e-12 * dt) {
        advance(ta, ts, applied_);
        ta = ts;
      }
      applied_ = pending_.front().second;
      pending_.pop_front();
    }
    advance(ta, t1, applied_);
  }

 private:
  double delay_, applied_;
  std::deque<std::pair<double, double>> pending_;  // (time it takes effect, u)
};

}  // namespace hydtune
