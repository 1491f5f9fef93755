// The Controller wrapper that the three-way (backstepping.cpp) and four-way
// (four_way_backstepping.cpp) backstepping laws share: analytic or numerical derivatives, a
// computation delay (CommandHold), and the output-feedback observer with disturbance
// compensation (backstepping.h states the contract). Internal to src/core.
//
// Wrap supplies what differs by configuration:
//   Input, Obs                      the law's input and the observer type;
//   kObsSize                        the observer's state size;
//   Measured(me, in)                in.x from the measured channels (no observer);
//   Update(o, me)                   the observer's measurement update;
//   Rest(me)                        the plant state at rest at the first measurement;
//   Compute(c, m, r3, r4, r5, in, dt)  the law's output at `in`.
#pragma once

#include <cmath>
#include <optional>
#include <tuple>
#include <vector>

#include "core/backstepping.h"
#include "core/errors.h"
#include "core/rate_estimator.h"

namespace hydtune::detail {

template <class Wrap>
class BacksteppingWrapper : public Controller {
 public:
  using Input = typename Wrap::Input;
  using Obs = typename Wrap::Obs;

  BacksteppingWrapper(const BacksteppingConfig& c, int computation_delay)
      : c_(c),
        r3_(c.filter == "alpha_beta", c.alpha, c.beta),
        r4_(r3_), r5_(r3_), ps_rate_(c.supply_rate_bandwidth),
        hold_(computation_delay) {
    m_.SetPlant(WithFrictionSmoothing(c.model, c.friction_smoothing));
    m_.g = c.gains;
    m_.flow = c.flow;
    m_.guard = c.guard;
    m_.flow_smoothing = c.flow_smoothing;
    if (c.observer) observer_.emplace(c.model, *c.observer);
  }
  void Reset() override {
    r3_.Reset();
    r4_.Reset();
    r5_.Reset();
    ps_rate_.Reset();
    hold_.Reset();
    primed_ = false;
    nominal_dt_ = 0.0;
    if (observer_) SetDisturbances(0.0, 0.0, 0.0);
  }
  double Step(double, const Measurement& me, const SignalSample& ref, double dt) override {
    Input in;
    for (int k = 0; k < 6; ++k) in.r[k] = ref[k];
    in.ps = me.ps;
    if (c_.supply_rate && std::isfinite(me.ps)) {
      ps_rate_.Update(me.ps, dt);
      in.dps = {ps_rate_.rate(), ps_rate_.acceleration(), 0.0};
    }
    if (!observer_) {
      Wrap::Measured(me, in);
      const double u = Law(in, dt);
      if (!hold_.on()) return u;
      const double applied = hold_.Current(me.xv);
      hold_.Hold(u);
      return applied;
    }
    Obs& o = *observer_;
    if (!primed_) Prime(me, dt);
    if (!(nominal_dt_ > 0.0)) nominal_dt_ = dt;
    if (dt != dt_) RedoElapsed(dt);
    ps_ = me.ps;
    // The next interval is not known yet: predict over the nominal one (the first interval
    // seen); with measured timestamps the next Step redoes it over the one that passed.
    dt_ = nominal_dt_;
    Wrap::Update(o, me);
    if (hold_.on()) {
      // The command computed last sample is applied over [t_k, t_{k+1}]: predict with it, then
      // compute the law where its own command will take effect, at t_{k+1}.
      const double now = hold_.Current(me.xv);
      applied_ = SaturateCommand(m_.P<double>(), now);
      o.Predict(applied_, me.ps, dt_);
      Ahead(o, ref, dt_, in);
      hold_.Hold(Law(in, dt) - u0_used_);
      return now;
    }
    Ahead(o, ref, 0.0, in);
    const double u = Law(in, dt) - u0_used_;
    applied_ = SaturateCommand(m_.P<double>(), u);
    o.Predict(applied_, me.ps, dt_);
    return u;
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
  std::vector<double> InternalState() const override {
    std::vector<double> s;
    if (c_.derivatives == DerivativeMode::kNumerical)
      s = {r3_.x(), r3_.v(), r4_.x(), r4_.v(), r5_.x(), r5_.v()};
    if (observer_) {
      const typename Obs::Vector& z = observer_->InternalState();
      for (const std::size_t k : ActiveObserverStates()) s.push_back(z[k]);
      for (int k = 0; k < observer_->HistorySize(); ++k) s.push_back(observer_->History(k));
    }
    if (c_.supply_rate)
      s.insert(s.end(), {ps_rate_.x(), ps_rate_.rate(), ps_rate_.acceleration()});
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
      const std::vector<std::size_t> active = ActiveObserverStates();
      HYDTUNE_CHECK(s.size() >= i + active.size(), "short internal state");
      typename Obs::Vector z = observer_->InternalState();
      for (const std::size_t k : active) z[k] = s[i++];
      observer_->SetInternalState(z);
      for (int k = 0; k < observer_->HistorySize(); ++k) observer_->SetHistory(k, s.at(i++));
      primed_ = true;
    }
    if (c_.supply_rate) {
      ps_rate_.Set(s.at(i), s.at(i + 1), s.at(i + 2));
      i += 3;
    }
    if (hold_.on()) hold_.Set(s.at(i));
  }

 protected:
  // The law at `in`; remembers its input and output.
  // flatten: the nested-dual law inlined whole (the same operations, so the same bits).
  __attribute__((flatten)) double Law(const Input& in, double dt) {
    out_ = Wrap::Compute(c_, m_, r3_, r4_, r5_, in, dt);
    last_in_ = in;
    return out_.u;
  }
  bool has_observer() const { return observer_.has_value(); }

  BacksteppingConfig c_;
  LawModel m_;
  RateEstimator r3_, r4_, r5_;
  RateTracker ps_rate_;  // p_s's rates from the measured supply (supply_rate)
  CommandHold hold_;
  LawOutput out_{};
  Input last_in_{};
  bool frozen_ = false;    // FreezeForLinearization
  double d_used_ = 0.0;    // the disturbance force in the law's model [N]
  double q_used_ = 0.0;    // the flow offset x_q in the law's model [m]
  double u0_used_ = 0.0;   // the command offset u_0 taken off the command [m]

 private:
  // The observer starts at the first measurement, at rest and without disturbance.
  void Prime(const Measurement& me, double dt) {
    Obs& o = *observer_;
    o.FreezeCovariance(false);
    o.Reset(Wrap::Rest(me), me.ps, 0.0);
    applied_ = SaturateCommand(m_.P<double>(), me.xv);
    ps_ = me.ps;
    dt_ = dt;
    primed_ = true;
    if (frozen_) FreezeObserverAt(applied_, ps_, dt_);
  }
  // Measured timestamps: the interval that passed, `dt`, differs from the one the latest
  // prediction assumed; the prediction is redone over it from the same posterior.
  void RedoElapsed(double dt) {
    if (!(dt > 0.0 && std::isfinite(dt))) return;
    if (!(observer_->RedoPredict(applied_, ps_, dt) & kObserverRejected)) dt_ = dt;
  }
  void FreezeObserverAt(double u, double ps, double dt) {
    observer_->SettleCovariance(u, ps, dt);
    observer_->FreezeCovariance(true);
  }
  // The observer's states that move: the plant's and d, then x_q and u_0 when they are on (off,
  // they stay 0 and would only add eigenvalues at 1 to a linearisation).
  std::vector<std::size_t> ActiveObserverStates() const {
    const ObserverConfig& oc = observer_->config();
    std::vector<std::size_t> k;
    for (std::size_t i = 0; i + 2 < Wrap::kObsSize; ++i) k.push_back(i);
    if (oc.flow_offset_process > 0.0) k.push_back(Wrap::kObsSize - 2);
    if (oc.command_offset_process > 0.0) k.push_back(Wrap::kObsSize - 1);
    return k;
  }
  // The law at the estimate `ahead` [s] after the posterior (plus the modelled valve delay,
  // where the command being computed will act), with the reference shifted as far and the
  // observer's disturbances in its model.
  void Ahead(const Obs& o, const SignalSample& ref, double ahead, Input& in) {
    const double tau = o.config().delay;
    in.x = tau > 0.0 ? o.PredictAhead(tau) : o.state();
    if (ahead + tau > 0.0) in.r = ShiftReference(ref, ahead + tau);
    SetDisturbances(o.disturbance(), o.flow_offset(), o.command_offset());
  }
  // d [N] along +x enters the law's model exactly as the weight m g does: eq. (9)'s -m g and
  // the model acceleration's +m g (Lift) both become m g + d with g_eff = g + d / m. d is held
  // over the law's derivatives, as the observer models it (d' = 0), so x3d', x4d', x5d'
  // differentiate it as the constant it is. The flow offset x_q joins the model's null offset
  // (the law's flow inversion then opens the spool x_q less), and the command offset u_0 is
  // taken off the command (the valve is driven by sat(u) + u_0).
  void SetDisturbances(double d, double x_q, double u_0) {
    const bool on = c_.disturbance_compensation;
    d_used_ = on ? d : 0.0;
    q_used_ = on ? x_q : 0.0;
    u0_used_ = on ? u_0 : 0.0;
    const double g = c_.model.gravity + d_used_ / c_.model.mass;
    const double x0 = c_.model.valve.null_offset + q_used_;
    std::apply([&](auto&... p) { ((p.gravity = g, p.valve.null_offset = x0), ...); }, m_.params);
  }

  std::optional<Obs> observer_;
  bool primed_ = false;  // the observer has seen a measurement since Reset
  double applied_ = 0.0, ps_ = 0.0, dt_ = 0.0;  // latest predicted-with command [m], p_s, dt
  double nominal_dt_ = 0.0;  // the first interval since Reset [s]: what each prediction spans
};

}  // namespace hydtune::detail
