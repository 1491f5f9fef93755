#include "core/backstepping.h"

#include <algorithm>
#include <cmath>
#include <tuple>

#include "core/errors.h"
#include "core/rate_estimator.h"

namespace hydtune {
namespace {

class Backstepping : public Controller {
 public:
  Backstepping(const BacksteppingConfig& c, int computation_delay)
      : c_(c),
        r3_(c.filter == "alpha_beta", c.alpha, c.beta),
        r4_(r3_), r5_(r3_), hold_(computation_delay) {
    PlantParams<double> law = c.model;
    if (c.friction_smoothing > 0.0) law.friction.smoothing_velocity = c.friction_smoothing;
    m_.SetPlant(law);
    m_.g = c.gains;
    m_.flow = c.flow;
    m_.guard = c.guard;
    m_.flow_smoothing = c.flow_smoothing;
    if (c.observer) observer_.emplace(c.model, *c.observer);
  }
  std::string type() const override { return "backstepping"; }
  void Reset() override {
    r3_.Reset();
    r4_.Reset();
    r5_.Reset();
    hold_.Reset();
    primed_ = false;
    if (observer_) SetDisturbance(0.0);
  }
  double Step(double, const Measurement& me, const SignalSample& ref, double dt) override {
    LawInput<double> in;
    for (int k = 0; k < 6; ++k) in.r[k] = ref[k];
    in.ps = me.ps;
    if (!observer_) {
      in.x = {me.x, me.v, me.pc, me.xv, me.xv_dot};
      const double u = Law(in, dt);
      if (!hold_.on()) return u;
      const double applied = hold_.Current(me.xv);
      hold_.Hold(u);
      return applied;
    }
    Observer& o = *observer_;
    if (!primed_) Prime(me, dt);
    ps_ = me.ps;
    dt_ = dt;
    o.Update(me.x, me.pc, me.xv, me.ps);
    if (hold_.on()) {
      // The command computed last sample is applied over [t_k, t_{k+1}]: predict with it, then
      // compute the law where its own command will take effect, at t_{k+1}.
      const double now = hold_.Current(me.xv);
      applied_ = SaturateCommand(m_.P<double>(), now);
      o.Predict(applied_, me.ps, dt);
      in.x = o.state();
      in.r = ShiftReference(ref, dt);
      SetDisturbance(o.disturbance());
      hold_.Hold(Law(in, dt));
      return now;
    }
    in.x = o.state();
    SetDisturbance(o.disturbance());
    const double u = Law(in, dt);
    applied_ = SaturateCommand(m_.P<double>(), u);
    o.Predict(applied_, me.ps, dt);
    return u;
  }
  std::unique_ptr<Controller> Clone() const override {
    return std::make_unique<Backstepping>(*this);
  }
  unsigned ReadsChannels() const override {
    return observer_ ? 0u : (kChannelV | kChannelXvDot);
  }
  void FreezeForLinearization(bool frozen) override {
    frozen_ = frozen;
    if (!observer_) return;
    observer_->FreezeCovariance(false);
    // Before the first Step the gain is settled at the first measurement (Prime).
    if (frozen && primed_) FreezeObserverAt(applied_, ps_, dt_);
  }
  void CommandApplied(double u) override {
    if (!observer_ || !primed_) return;
    const double sat = SaturateCommand(m_.P<double>(), u);
    if (sat == applied_ && std::isfinite(applied_)) return;
    applied_ = sat;
    if (observer_->RedoPredict(applied_, ps_, dt_) & kObserverRejected)
      observer_->Predict(applied_, ps_, dt_);  // the law's own command was not finite
  }
  std::vector<std::string> LogColumns() const override {
    std::vector<std::string> c = {"force_desired", "pc_desired", "xv_desired", "xv_dot_desired"};
    for (auto& a : AdaptiveColumns()) c.push_back(a);
    if (observer_)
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
    if (observer_) {
      for (std::size_t k = 0; k < kStateSize; ++k) o[i++] = last_in_.x[k];
      o[i++] = d_used_;
    }
    if (hold_.on()) o[i++] = hold_.held();
  }
  std::vector<double> InternalState() const override {
    std::vector<double> s;
    if (c_.derivatives == DerivativeMode::kNumerical)
      s = {r3_.x(), r3_.v(), r4_.x(), r4_.v(), r5_.x(), r5_.v()};
    if (observer_) {
      const Observer::Vector& z = observer_->InternalState();
      s.insert(s.end(), z.data(), z.data() + z.size());
    }
    if (hold_.on()) s.push_back(hold_.held());
    return s;
  }
  void SetInternalState(const std::vector<double>& s) override {
    std::size_t i = 0;
    if (c_.derivatives == DerivativeMode::kNumerical) {
      r3_.Set(s.at(0), s.at(1));
      r4_.Set(s.at(2), s.at(3));
      r5_.Set(s.at(4), s.at(5));
      i = 6;
    }
    if (observer_) {
      HYDTUNE_CHECK(s.size() >= i + kObserverStateSize, "short internal state");
      Observer::Vector z;
      for (std::size_t k = 0; k < kObserverStateSize; ++k) z[k] = s[i + k];
      observer_->SetInternalState(z);
      i += kObserverStateSize;
      primed_ = true;
    }
    if (hold_.on()) hold_.Set(s.at(i));
  }

 protected:
  // The law at `in` (analytic or numerical derivatives); remembers its input and output.
  // flatten: the nested-dual law inlined whole (the same operations, so the same bits).
  __attribute__((flatten)) double Law(const LawInput<double>& in, double dt) {
    if (c_.derivatives == DerivativeMode::kAnalytic) {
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
  virtual std::vector<std::string> AdaptiveColumns() const { return {}; }
  virtual std::size_t AdaptiveValues(double*) const { return 0; }

  BacksteppingConfig c_;
  LawModel m_;
  RateEstimator r3_, r4_, r5_;
  CommandHold hold_;
  LawOutput out_{};
  LawInput<double> last_in_{};
  bool frozen_ = false;  // FreezeForLinearization

 private:
  // The observer starts at the first measurement, at rest and without disturbance.
  void Prime(const Measurement& me, double dt) {
    Observer& o = *observer_;
    o.FreezeCovariance(false);
    o.Reset(State<double>{me.x, 0.0, me.pc, me.xv, 0.0}, me.ps, 0.0);
    applied_ = SaturateCommand(m_.P<double>(), me.xv);
    ps_ = me.ps;
    dt_ = dt;
    primed_ = true;
    if (frozen_) FreezeObserverAt(applied_, ps_, dt_);
  }
  void FreezeObserverAt(double u, double ps, double dt) {
    observer_->SettleCovariance(u, ps, dt);
    observer_->FreezeCovariance(true);
  }
  // d [N] along +x enters the law's model exactly as the weight m g does: eq. (9)'s -m g and
  // the model acceleration's +m g (Lift) both become m g + d with g_eff = g + d / m. d is held
  // over the law's derivatives, as the observer models it (d' = 0), so x3d', x4d', x5d'
  // differentiate it as the constant it is.
  void SetDisturbance(double d) {
    d_used_ = c_.disturbance_compensation ? d : 0.0;
    const double g = c_.model.gravity + d_used_ / c_.model.mass;
    std::apply([&](auto&... p) { ((p.gravity = g), ...); }, m_.params);
  }

  std::optional<Observer> observer_;
  bool primed_ = false;  // the observer has seen a measurement since Reset
  double applied_ = 0.0, ps_ = 0.0, dt_ = 0.0;  // latest predicted-with command [m], p_s, dt
  double d_used_ = 0.0;  // the disturbance force in the law's model [N]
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
