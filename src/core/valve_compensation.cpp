#include "core/valve_compensation.h"

#include <utility>

#include "hydtune/plant.h"

namespace hydtune {
namespace {

// The compensated valve maps as a valve's parameters, for eqs. (V1) and (V2) themselves
// (ValveDeadband, ValveBacklash in models/hydtune/plant.h).
ValveParams<double> CompensatedValve(const ValveCompensation& d) {
  ValveParams<double> v;
  v.deadband_positive = d.deadband_positive;
  v.deadband_negative = d.deadband_negative;
  v.backlash = d.backlash;
  return v;
}

class ValveCompensated final : public Controller {
 public:
  ValveCompensated(std::unique_ptr<Controller> inner, const ValveCompensation& d)
      : inner_(std::move(inner)), d_(d), valve_(CompensatedValve(d)) {}
  std::string type() const override { return inner_->type(); }
  void Reset() override {
    inner_->Reset();
    y_ = y_before_ = v_ = 0.0;
  }
  double Step(double t, const Measurement& m, const SignalSample& ref, double dt) override {
    const double u = inner_->Step(t, m, ref, dt);
    if (frozen_) return u;
    y_before_ = y_;
    const double half = 0.5 * d_.backlash;  // eq. (C2)
    if (u > y_) v_ = u + half;
    else if (u < y_) v_ = u - half;
    y_ = u;
    return CompensateDeadband(d_, v_);
  }
  std::unique_ptr<Controller> Clone() const override {
    auto c = std::make_unique<ValveCompensated>(inner_->Clone(), d_);
    c->frozen_ = frozen_, c->y_ = y_, c->y_before_ = y_before_, c->v_ = v_;
    return c;
  }
  std::vector<std::string> LogColumns() const override { return inner_->LogColumns(); }
  void LogValues(double* out) const override { inner_->LogValues(out); }
  std::vector<double> InternalState() const override { return inner_->InternalState(); }
  void SetInternalState(const std::vector<double>& s) override { inner_->SetInternalState(s); }
  unsigned ReadsChannels() const override { return inner_->ReadsChannels(); }
  void FreezeForLinearization(bool frozen) override {
    frozen_ = frozen;
    inner_->FreezeForLinearization(frozen);
  }
  void CommandApplied(double u_out) override {
    if (frozen_) return inner_->CommandApplied(u_out);
    // The spool input the applied command gives when the play's output was y_before_.
    y_ = ValveBacklash(valve_, ValveDeadband(valve_, u_out), y_before_);
    inner_->CommandApplied(y_);
  }

 private:
  std::unique_ptr<Controller> inner_;
  ValveCompensation d_;
  ValveParams<double> valve_;  // d_ as the valve's maps
  bool frozen_ = false;
  double y_ = 0.0;         // the compensated play's output: the spool input [m]
  double y_before_ = 0.0;  // y_ before the latest Step
  double v_ = 0.0;         // the play's input the latest Step chose [m]
};

}  // namespace

std::unique_ptr<Controller> MakeValveCompensated(std::unique_ptr<Controller> inner,
                                                 const ValveCompensation& d) {
  if (!d.on()) return inner;
  return std::make_unique<ValveCompensated>(std::move(inner), d);
}

}  // namespace hydtune
