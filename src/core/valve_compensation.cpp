#include "core/valve_compensation.h"

#include <utility>

namespace hydtune {
namespace {

// The compensated valve maps, eq. (V1) then (V2) with the compensation's d± and b: the spool
// input a command u_out gives when the play's output was y.
double SpoolInput(const ValveCompensation& d, double u_out, double y) {
  double v = u_out;
  if (u_out > d.deadband_positive) v = u_out - d.deadband_positive;
  else if (u_out < -d.deadband_negative) v = u_out + d.deadband_negative;
  else v = 0.0;
  const double half = 0.5 * d.backlash;
  if (v > y + half) return v - half;
  if (v < y - half) return v + half;
  return y;
}

class ValveCompensated final : public Controller {
 public:
  ValveCompensated(std::unique_ptr<Controller> inner, const ValveCompensation& d)
      : inner_(std::move(inner)), d_(d) {}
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
    y_ = SpoolInput(d_, u_out, y_before_);
    inner_->CommandApplied(y_);
  }

 private:
  std::unique_ptr<Controller> inner_;
  ValveCompensation d_;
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
