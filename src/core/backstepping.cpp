#include "core/backstepping.h"

#include <algorithm>
#include <cmath>

#include "core/backstepping_wrapper.h"
#include "core/errors.h"
#include "core/rate_estimator.h"

namespace hydtune {
namespace {

struct ThreeWayWrap {
  using Input = LawInput<double>;
  using Obs = Observer;
  static constexpr std::size_t kObsSize = kObserverStateSize;
  static void Measured(const Measurement& me, Input& in) {
    in.x = {me.x, me.v, me.pc, me.xv, me.xv_dot};
  }
  static void Update(Obs& o, const Measurement& me) { o.Update(me.x, me.pc, me.xv, me.ps); }
  static State<double> Rest(const Measurement& me) { return {me.x, 0.0, me.pc, me.xv, 0.0}; }
  static LawOutput Compute(const BacksteppingConfig& c, const LawModel& m, RateEstimator& r3,
                           RateEstimator& r4, RateEstimator& r5, const Input& in, double dt) {
    if (c.derivatives == DerivativeMode::kAnalytic) return AnalyticLaw(m, in);
    const double x3d = DesiredPressure(m, in);
    const Stage4<double> s4 = SpoolDemand(m, in, x3d, r3.Update(x3d, dt));
    const Stage5<double> s5 = SpoolRateDemand(m, in, s4, r4.Update(s4.x4d, dt));
    return ControlFrom(m, in, s5, r5.Update(s5.x5d, dt));
  }
};

class Backstepping : public detail::BacksteppingWrapper<ThreeWayWrap> {
 public:
  using BacksteppingWrapper::BacksteppingWrapper;
  std::string type() const override { return "backstepping"; }
  std::unique_ptr<Controller> Clone() const override {
    return std::make_unique<Backstepping>(*this);
  }
  std::vector<std::string> LogColumns() const override {
    std::vector<std::string> c = {"force_desired", "pc_desired", "xv_desired", "xv_dot_desired"};
    for (auto& a : AdaptiveColumns()) c.push_back(a);
    if (has_observer())
      for (const char* e : {"x_hat", "v_hat", "pc_hat", "xv_hat", "xv_dot_hat", "d_hat"})
        c.push_back(e);
    if (hold_.on()) c.push_back("u_computed");
    return c;
  }
  void LogValues(double* o) const override {
    const auto& p = m_.P<double>();
    o[0] = p.piston_area * out_.x3d - p.annulus_area * last_in_.ps;
    o[1] = out_.x3d;
    o[2] = out_.x4d;
    o[3] = out_.x5d;
    std::size_t i = 4 + AdaptiveValues(o + 4);
    if (has_observer()) {
      for (std::size_t k = 0; k < kStateSize; ++k) o[i++] = last_in_.x[k];
      o[i++] = d_used_;
    }
    if (hold_.on()) o[i++] = hold_.held();
  }

 protected:
  virtual std::vector<std::string> AdaptiveColumns() const { return {}; }
  virtual std::size_t AdaptiveValues(double*) const { return 0; }
};

class AdaptiveBackstepping final : public Backstepping {
 public:
  AdaptiveBackstepping(const BacksteppingConfig& c, const AdaptiveConfig& a, int computation_delay)
      : Backstepping(c, computation_delay), a_(a) {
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
    if (frozen_) return u;  // linearisation: the estimates stay exactly where they are
    // Regressors of eq. (24): p_c' = theta1 Y1 + theta2 Y2 (exact eq. (3) flow when the law uses
    // it, else the paper's approximation, matching the law's own model), at the state the law
    // used (the measurements, or the observer's estimate).
    const auto& p = m_.P<double>();
    const State<double>& s = last_in_.x;
    const double ps = last_in_.ps;
    const double V = ControlVolume(p, s[kX]);
    const double y1 = (p.leakage * (ps - s[kPc]) - p.piston_area * s[kV]) / V;
    double q_per_c;
    if (c_.flow == FlowVariant::kExact) {
      q_per_c = LawFlow(m_, s[kPc], s[kXv], ps) / p.flow_coefficient;
    } else {
      const double span = ps - p.tank_pressure;
      const double pcg = std::clamp(s[kPc], p.tank_pressure + c_.guard * span, ps - c_.guard * span);
      q_per_c = SpoolGainPerC(p, SignedRoot(ps - pcg, p.laminar_pressure),
                              SignedRoot(pcg - p.tank_pressure, p.laminar_pressure), s[kXv]) *
                s[kXv];
    }
    const double y2 = q_per_c / V;
    const double e3 = s[kPc] - out_.x3d;
    const double g3 = c_.gains.gamma3;
    if (a_.adapt_theta1) th1_ = std::clamp(th1_ + dt * g3 / a_.gamma_theta1 * e3 * y1, a_.theta1_min, a_.theta1_max);
    if (a_.adapt_theta2) th2_ = std::clamp(th2_ + dt * g3 / a_.gamma_theta2 * e3 * y2, a_.theta2_min, a_.theta2_max);
    m_.SetHydraulics(th1_, th2_);
    return u;
  }
  std::unique_ptr<Controller> Clone() const override {
    return std::make_unique<AdaptiveBackstepping>(*this);
  }

 private:
  std::vector<std::string> AdaptiveColumns() const override { return {"theta1_hat", "theta2_hat"}; }
  // Estimates used for this sample's command (before this sample's update).
  std::size_t AdaptiveValues(double* o) const override {
    o[0] = th1_used_;
    o[1] = th2_used_;
    return 2;
  }

  AdaptiveConfig a_;
  double th1_ = 0.0, th2_ = 0.0, th1_used_ = 0.0, th2_used_ = 0.0;
};

}  // namespace

std::unique_ptr<Controller> MakeBackstepping(const BacksteppingConfig& c, int computation_delay) {
  if (c.model.configuration == Configuration::kFourWay)
    return MakeFourWayBackstepping(c, computation_delay);
  return std::make_unique<Backstepping>(c, computation_delay);
}
std::unique_ptr<Controller> MakeAdaptiveBackstepping(const BacksteppingConfig& c,
                                                     const AdaptiveConfig& a,
                                                     int computation_delay) {
  HYDTUNE_CHECK(c.model.configuration == Configuration::kThreeWay,
                "adaptive backstepping is not implemented for four_way");
  return std::make_unique<AdaptiveBackstepping>(c, a, computation_delay);
}

}  // namespace hydtune
