#include "core/pd_ff.h"

#include <algorithm>
#include <cmath>

#include "core/errors.h"
#include "hydtune/four_way.h"

namespace hydtune {
namespace {

double Clamp(const PlantParams<double>& p, double guard, double pressure, double ps) {
  const double span = ps - p.tank_pressure;
  return std::clamp(pressure, p.tank_pressure + guard * span, ps - guard * span);
}

// The measured hydraulic force on the load [N] (eq. 5's left side, or (F6)'s).
double MeasuredForce(const PlantParams<double>& p, const Measurement& m) {
  if (p.configuration == Configuration::kFourWay) return FourWayForce(p, m.pa, m.pb);
  return HydraulicForce(p, m.pc, m.ps);
}

class PdFf final : public Controller {
 public:
  PdFf(const PdFfConfig& c, int computation_delay) : c_(c), hold_(computation_delay) {
    const PdFfGains& g = c_.gains;
    HYDTUNE_CHECK(g.velocity_filter > 0.0, "pd_ff velocity_filter must be > 0");
    HYDTUNE_CHECK(g.integral_limit > 0.0, "pd_ff integral_limit must be > 0");
    HYDTUNE_CHECK(c_.guard > 0.0 && c_.guard < 0.5, "pd_ff guard must be in (0, 0.5)");
  }
  std::string type() const override { return "pd_ff"; }
  void Reset() override {
    primed_ = false;
    w_ = 0.0;
    hold_.Reset();
  }
  double Step(double, const Measurement& m, const SignalSample& ref, double dt) override {
    const PdFfGains& g = c_.gains;
    const PlantParams<double>& p = c_.model;
    if (!primed_) {
      x_prev_ = m.x;
      v_prev_ = 0.0;
      primed_ = true;
    }
    const double den = 2.0 * g.velocity_filter + dt;
    v_prev_ = (2.0 * g.velocity_filter - dt) / den * v_prev_ + 2.0 / den * (m.x - x_prev_);
    x_prev_ = m.x;
    const double e = ref[0] - m.x;
    double v_c = g.ff_velocity * ref[1] + g.ff_acceleration * ref[2] + g.ff_jerk * ref[3] +
                 g.kp * e + g.kd * (ref[1] - v_prev_) + w_;
    if (g.pressure_feedback) {
      const double f_d = p.mass * ref[2] + p.friction.viscous * ref[1] - p.mass * p.gravity;
      v_c -= g.kf * (MeasuredForce(p, m) - f_d);
    }
    const double u = PdFfSpool(c_, v_c, m);
    // Conditional integration: not while the spool is at its limit and e pushes it further.
    const bool at_limit = std::abs(u) >= p.valve.spool_limit && e * u > 0.0;
    if (!at_limit) w_ = std::clamp(w_ + g.ki * e * dt, -g.integral_limit, g.integral_limit);
    if (!hold_.on()) return u;
    const double applied = hold_.Current(m.xv);
    hold_.Hold(u);
    return applied;
  }
  std::unique_ptr<Controller> Clone() const override { return std::make_unique<PdFf>(*this); }
  unsigned ReadsChannels() const override { return 0u; }
  std::vector<std::string> LogColumns() const override {
    if (!hold_.on()) return {"integral_velocity"};
    return {"integral_velocity", "u_computed"};
  }
  void LogValues(double* out) const override {
    out[0] = w_;
    if (hold_.on()) out[1] = hold_.held();
  }
  std::vector<double> InternalState() const override {
    std::vector<double> s = {x_prev_, v_prev_, w_};
    if (hold_.on()) s.push_back(hold_.held());
    return s;
  }
  void SetInternalState(const std::vector<double>& s) override {
    x_prev_ = s.at(0);
    v_prev_ = s.at(1);
    w_ = s.at(2);
    primed_ = true;
    if (hold_.on()) hold_.Set(s.at(3));
  }

 private:
  PdFfConfig c_;
  CommandHold hold_;
  bool primed_ = false;
  double x_prev_ = 0.0, v_prev_ = 0.0, w_ = 0.0;
};

}  // namespace

double PdFfSpool(const PdFfConfig& c, double v_c, const Measurement& m) {
  const PlantParams<double>& p = c.model;
  const double ps = m.ps;
  if (p.configuration == Configuration::kFourWay) {
    const double pa = Clamp(p, c.guard, m.pa, ps), pb = Clamp(p, c.guard, m.pb, ps);
    const double leak = p.leakage_internal * (pa - pb);
    const double ua = SpoolForFlow(p, pa, ps, p.piston_area * v_c + leak);
    // (F2): B's edges see -(x_v + x_0), and SpoolForFlow gives x_v for A's (less x_0).
    const double ub =
        -SpoolForFlow(p, pb, ps, -p.annulus_area * v_c - leak) - 2.0 * p.valve.null_offset;
    return (p.piston_area * ua + p.annulus_area * ub) / (p.piston_area + p.annulus_area);
  }
  const double pc = Clamp(p, c.guard, m.pc, ps);
  return SpoolForFlow(p, pc, ps, p.piston_area * v_c - p.leakage * (ps - pc));
}

std::unique_ptr<Controller> MakePdFf(const PdFfConfig& c, int computation_delay) {
  return std::make_unique<PdFf>(c, computation_delay);
}

}  // namespace hydtune
