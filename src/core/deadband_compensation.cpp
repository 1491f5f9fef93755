#include "core/deadband_compensation.h"

#include <utility>

namespace hydtune {
namespace {

// The spool input the compensated deadband gives for a command u_out (eq. V1 with d_+, d_-).
double SpoolInput(const DeadbandCompensation& d, double u_out) {
  if (u_out > d.positive) return u_out - d.positive;
  if (u_out < -d.negative) return u_out + d.negative;
  return 0.0;
}

class DeadbandCompensated final : public Controller {
 public:
  DeadbandCompensated(std::unique_ptr<Controller> inner, const DeadbandCompensation& d)
      : inner_(std::move(inner)), d_(d) {}
  std::string type() const override { return inner_->type(); }
  void Reset() override { inner_->Reset(); }
  double Step(double t, const Measurement& m, const SignalSample& ref, double dt) override {
    const double u = inner_->Step(t, m, ref, dt);
    return frozen_ ? u : CompensateDeadband(d_, u);
  }
  std::unique_ptr<Controller> Clone() const override {
    auto c = std::make_unique<DeadbandCompensated>(inner_->Clone(), d_);
    c->frozen_ = frozen_;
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
  void CommandApplied(double u) override {
    inner_->CommandApplied(frozen_ ? u : SpoolInput(d_, u));
  }

 private:
  std::unique_ptr<Controller> inner_;
  DeadbandCompensation d_;
  bool frozen_ = false;
};

}  // namespace

std::unique_ptr<Controller> MakeDeadbandCompensated(std::unique_ptr<Controller> inner,
                                                    const DeadbandCompensation& d) {
  if (!d.on()) return inner;
  return std::make_unique<DeadbandCompensated>(std::move(inner), d);
}

}  // namespace hydtune
