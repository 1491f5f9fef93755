// The four-way backstepping law (four_way_law.h) behind the Controller interface: the
// three-way wrapper's options (analytic or numerical derivatives, computation delay, the
// observer with disturbance compensation), reading p_a and p_b from the Measurement. With an
// observer (FourWayObserver) it reads no velocity channel; the rest is as backstepping.h says
// for the three-way law, with [x, v, p_a, p_b, x_v, x_v', d] for its 6.
#include <cmath>
#include <optional>
#include <tuple>

#include "core/backstepping.h"
#include "core/errors.h"
#include "core/four_way_law.h"
#include "core/observer.h"
#include "core/rate_estimator.h"

namespace hydtune {
namespace {

class FourWayBackstepping final : public Controller {
 public:
  FourWayBackstepping(const BacksteppingConfig& c, int computation_delay)
      : c_(c),
        r3_(c.filter == "alpha_beta", c.alpha, c.beta),
        r4_(r3_), r5_(r3_), hold_(computation_delay) {
    HYDTUNE_CHECK(c.model.configuration == Configuration::kFourWay,
                  "the four-way law needs a four-way model");
    HYDTUNE_CHECK(c.flow == FlowVariant::kExact, "the four-way law has no \"paper\" flow");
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
    FourWayLawInput<double> in;
    for (int k = 0; k < 6; ++k) in.r[k] = ref[k];
    in.ps = me.ps;
    if (!observer_) {
      in.x = {me.x, me.v, me.pa, me.pb, me.xv, me.xv_dot};
      const double u = Law(in, dt);
      if (!hold_.on()) return u;
      const double applied = hold_.Current(me.xv);
      hold_.Hold(u);
      return applied;
    }
    FourWayObserver& o = *observer_;
    if (!primed_) Prime(me, dt);
    ps_ = me.ps;
    dt_ = dt;
    o.Update(me.x, me.pa, me.pb, me.xv, me.ps);
    if (hold_.on()) {
      // As the three-way law: predict with the command applied now, compute the law at t_{k+1}.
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
    return std::make_unique<FourWayBackstepping>(*this);
  }
  unsigned ReadsChannels() const override {
    return observer_ ? 0u : (kChannelV | kChannelXvDot);
  }
  void FreezeForLinearization(bool frozen) override {
    frozen_ = frozen;
    if (!observer_) return;
    observer_->FreezeCovariance(false);
    if (frozen && primed_) FreezeObserverAt(applied_, ps_, dt_);
  }
  void CommandApplied(double u) override {
    if (!observer_ || !primed_) return;
    const double sat = SaturateCommand(m_.P<double>(), u);
    if (sat == applied_ && std::isfinite(applied_)) return;
    applied_ = sat;
    if (observer_->RedoPredict(applied_, ps_, dt_) & kObserverRejected)
      observer_->Predict(applied_, ps_, dt_);
  }
  // force_desired F^d [N], then the three-way law's spool stages, the estimate the law used.
  std::vector<std::string> LogColumns() const override {
    std::vector<std::string> c = {"force_desired", "xv_desired", "xv_dot_desired"};
    if (observer_)
      for (const char* e : {"x_hat", "v_hat", "pa_hat", "pb_hat", "xv_hat", "xv_dot_hat", "d_hat"})
        c.push_back(e);
    if (hold_.on()) c.push_back("u_computed");
    return c;
  }
  void LogValues(double* o) const override {
    o[0] = out_.x3d;
    o[1] = out_.x4d;
    o[2] = out_.x5d;
    std::size_t i = 3;
    if (observer_) {
      for (std::size_t k = 0; k < kFourWayStateSize; ++k) o[i++] = last_in_.x[k];
      o[i++] = d_used_;
    }
    if (hold_.on()) o[i++] = hold_.held();
  }
  std::vector<double> InternalState() const override {
    std::vector<double> s;
    if (c_.derivatives == DerivativeMode::kNumerical)
      s = {r3_.x(), r3_.v(), r4_.x(), r4_.v(), r5_.x(), r5_.v()};
    if (observer_) {
      const FourWayObserver::Vector& z = observer_->InternalState();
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
      HYDTUNE_CHECK(s.size() >= i + kFourWayObserverStateSize, "short internal state");
      FourWayObserver::Vector z;
      for (std::size_t k = 0; k < kFourWayObserverStateSize; ++k) z[k] = s[i + k];
      observer_->SetInternalState(z);
      i += kFourWayObserverStateSize;
      primed_ = true;
    }
    if (hold_.on()) hold_.Set(s.at(i));
  }

 private:
  __attribute__((flatten)) double Law(const FourWayLawInput<double>& in, double dt) {
    if (c_.derivatives == DerivativeMode::kAnalytic) {
      out_ = FourWayAnalyticLaw(m_, in);
    } else {
      const double fd = DesiredForce(m_, in);
      const Stage4<double> s4 = FourWaySpoolDemand(m_, in, fd, r3_.Update(fd, dt));
      const LawInput<double> vin = ValveStageInput(m_, in);
      const Stage5<double> s5 = SpoolRateDemand(m_, vin, s4, r4_.Update(s4.x4d, dt));
      out_ = ControlFrom(m_, vin, s5, r5_.Update(s5.x5d, dt));
    }
    last_in_ = in;
    return out_.u;
  }
  void Prime(const Measurement& me, double dt) {
    FourWayObserver& o = *observer_;
    o.FreezeCovariance(false);
    o.Reset(FourWayState<double>{me.x, 0.0, me.pa, me.pb, me.xv, 0.0}, me.ps, 0.0);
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
  // d [N] enters the law's model as the weight does (g_eff = g + d / m), as the three-way law's.
  void SetDisturbance(double d) {
    d_used_ = c_.disturbance_compensation ? d : 0.0;
    const double g = c_.model.gravity + d_used_ / c_.model.mass;
    std::apply([&](auto&... p) { ((p.gravity = g), ...); }, m_.params);
  }

  BacksteppingConfig c_;
  LawModel m_;
  RateEstimator r3_, r4_, r5_;
  CommandHold hold_;
  LawOutput out_{};
  FourWayLawInput<double> last_in_{};
  std::optional<FourWayObserver> observer_;
  bool frozen_ = false, primed_ = false;
  double applied_ = 0.0, ps_ = 0.0, dt_ = 0.0, d_used_ = 0.0;
};

}  // namespace

std::unique_ptr<Controller> MakeFourWayBackstepping(const BacksteppingConfig& c,
                                                    int computation_delay) {
  return std::make_unique<FourWayBackstepping>(c, computation_delay);
}

}  // namespace hydtune
