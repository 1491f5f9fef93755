#include "core/backstepping.h"

#include <algorithm>
#include <cmath>

#include "core/rate_estimator.h"

namespace hydtune {
namespace {

class Backstepping : public Controller {
 public:
  explicit Backstepping(const BacksteppingConfig& c)
      : derivatives_(c.derivatives),
        r3_(c.filter == "alpha_beta", c.alpha, c.beta),
        r4_(r3_), r5_(r3_) {
    m_.SetPlant(c.model);
    m_.g = c.gains;
    m_.flow = c.flow;
    m_.guard = c.guard;
  }
  std::string type() const override { return "backstepping"; }
  void Reset() override {
    m_.Unshare();  // a run's clones then share with this one only (no allocation if unshared)
    r3_.Reset();
    r4_.Reset();
    r5_.Reset();
  }
  double Step(double, const Measurement& me, const SignalSample& ref, double dt) override {
    LawInput<double> in;
    in.x = {me.x, me.v, me.pc, me.xv, me.xv_dot};
    for (int k = 0; k < 6; ++k) in.r[k] = ref[k];
    in.ps = me.ps;
    if (derivatives_ == DerivativeMode::kAnalytic) {
      out_ = AnalyticLaw(m_, in);
    } else {
      const double x3d = DesiredPressure(m_, in);
      const Stage4<double> s4 = SpoolDemand(m_, in, x3d, r3_.Update(x3d, dt));
      const Stage5<double> s5 = SpoolRateDemand(m_, in, s4, r4_.Update(s4.x4d, dt));
      out_ = ControlFrom(m_, in, s5, r5_.Update(s5.x5d, dt));
    }
    last_in_ = in;
    return out_.u;
  }
  std::unique_ptr<Controller> Clone() const override {
    return std::make_unique<Backstepping>(*this);
  }
  std::vector<std::string> LogColumns() const override {
    return {"force_desired", "pc_desired", "xv_desired", "xv_dot_desired"};
  }
  // Analytic mode is static; numerical mode carries the three rate estimators.
  std::vector<double> InternalState() const override {
    if (derivatives_ == DerivativeMode::kAnalytic) return {};
    return {r3_.x(), r3_.v(), r4_.x(), r4_.v(), r5_.x(), r5_.v()};
  }
  void SetInternalState(const std::vector<double>& s) override {
    if (derivatives_ == DerivativeMode::kAnalytic) return;
    r3_.Set(s.at(0), s.at(1));
    r4_.Set(s.at(2), s.at(3));
    r5_.Set(s.at(4), s.at(5));
  }
  void LogValues(double* o) const override {
    const auto& p = m_.P<double>();
    o[0] = p.piston_area * out_.x3d - p.annulus_area * last_in_.ps;
    o[1] = out_.x3d;
    o[2] = out_.x4d;
    o[3] = out_.x5d;
  }

 protected:
  // The config lives on in m_ (gains, flow, guard, the model's casts) and the estimators: a
  // clone (the tuner makes ~10^4 per candidate) copies no plant parameters.
  DerivativeMode derivatives_;
  LawModel m_;
  RateEstimator r3_, r4_, r5_;
  LawOutput out_{};
  LawInput<double> last_in_{};
};

class AdaptiveBackstepping final : public Backstepping {
 public:
  AdaptiveBackstepping(const BacksteppingConfig& c, const AdaptiveConfig& a)
      : Backstepping(c), a_(a) {
    const double t1 = c.model.bulk_modulus, t2 = c.model.bulk_modulus * c.model.flow_coefficient;
    if (a_.theta1_initial <= 0.0) a_.theta1_initial = t1;
    if (a_.theta2_initial <= 0.0) a_.theta2_initial = t2;
    if (a_.theta1_min <= 0.0) a_.theta1_min = 0.1 * t1;
    if (a_.theta1_max <= 0.0) a_.theta1_max = 10.0 * t1;
    if (a_.theta2_min <= 0.0) a_.theta2_min = 0.1 * t2;
    if (a_.theta2_max <= 0.0) a_.theta2_max = 10.0 * t2;
    Reset();
  }
  std::string type() const override { return "adaptive_backstepping"; }
  void Reset() override {
    Backstepping::Reset();
    th1_ = std::clamp(a_.theta1_initial, a_.theta1_min, a_.theta1_max);
    th2_ = std::clamp(a_.theta2_initial, a_.theta2_min, a_.theta2_max);
    m_.SetHydraulics(th1_, th2_);
  }
  double Step(double t, const Measurement& me, const SignalSample& ref, double dt) override {
    th1_used_ = th1_;
    th2_used_ = th2_;
    const double u = Backstepping::Step(t, me, ref, dt);
    // Regressors of eq. (24): p_c' = theta1 Y1 + theta2 Y2 (exact eq. (3) flow when the law uses
    // it, else the paper's approximation, matching the law's own model).
    const auto& p = m_.P<double>();
    const double V = ControlVolume(p, me.x);
    const double y1 = (p.leakage * (me.ps - me.pc) - p.piston_area * me.v) / V;
    double q_per_c;
    if (m_.flow == FlowVariant::kExact) {
      q_per_c = Flow(p, me.pc, me.xv, me.ps) / p.flow_coefficient;
    } else {
      const double span = me.ps - p.tank_pressure;
      const double pcg =
          std::clamp(me.pc, p.tank_pressure + m_.guard * span, me.ps - m_.guard * span);
      q_per_c = SpoolGainPerC(p, SignedRoot(me.ps - pcg, p.laminar_pressure),
                              SignedRoot(pcg - p.tank_pressure, p.laminar_pressure), me.xv) *
                me.xv;
    }
    const double y2 = q_per_c / V;
    const double e3 = me.pc - out_.x3d;
    const double g3 = m_.g.gamma3;
    if (a_.adapt_theta1) th1_ = std::clamp(th1_ + dt * g3 / a_.gamma_theta1 * e3 * y1, a_.theta1_min, a_.theta1_max);
    if (a_.adapt_theta2) th2_ = std::clamp(th2_ + dt * g3 / a_.gamma_theta2 * e3 * y2, a_.theta2_min, a_.theta2_max);
    m_.SetHydraulics(th1_, th2_);
    return u;
  }
  std::unique_ptr<Controller> Clone() const override {
    return std::make_unique<AdaptiveBackstepping>(*this);
  }
  std::vector<std::string> LogColumns() const override {
    auto c = Backstepping::LogColumns();
    c.push_back("theta1_hat");
    c.push_back("theta2_hat");
    return c;
  }
  void LogValues(double* o) const override {
    Backstepping::LogValues(o);
    // Estimates used for this sample's command (before this sample's update).
    o[4] = th1_used_;
    o[5] = th2_used_;
  }

 private:
  AdaptiveConfig a_;
  double th1_ = 0.0, th2_ = 0.0, th1_used_ = 0.0, th2_used_ = 0.0;
};

}  // namespace

std::unique_ptr<Controller> MakeBackstepping(const BacksteppingConfig& c) {
  return std::make_unique<Backstepping>(c);
}
std::unique_ptr<Controller> MakeAdaptiveBackstepping(const BacksteppingConfig& c,
                                                     const AdaptiveConfig& a) {
  return std::make_unique<AdaptiveBackstepping>(c, a);
}

}  // namespace hydtune
