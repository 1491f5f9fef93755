#include "core/controller.h"

#include "core/backstepping.h"
#include "core/errors.h"

#include <utility>

namespace hydtune {
namespace {

class Pd final : public Controller {
 public:
  explicit Pd(const PdGains& g) : g_(g) {}
  std::string type() const override { return "pd"; }
  void Reset() override {}
  double Step(double, const Measurement& m, const SignalSample& ref, double) override {
    return g_.kp * (ref[0] - m.x) + g_.kd * (ref[1] - m.v);
  }
  std::unique_ptr<Controller> Clone() const override { return std::make_unique<Pd>(*this); }

 private:
  PdGains g_;
};

class OpenLoop final : public Controller {
 public:
  explicit OpenLoop(std::unique_ptr<Signal> s) : s_(std::move(s)) {}
  std::string type() const override { return "open_loop"; }
  void Reset() override {}
  double Step(double t, const Measurement&, const SignalSample&, double) override {
    return s_->Value(t);
  }
  std::unique_ptr<Controller> Clone() const override {
    return std::make_unique<OpenLoop>(s_->Clone());
  }

 private:
  std::unique_ptr<Signal> s_;
};

}  // namespace

std::unique_ptr<Controller> MakePd(const PdGains& g) { return std::make_unique<Pd>(g); }
std::unique_ptr<Controller> MakeOpenLoop(std::unique_ptr<Signal> command) {
  return std::make_unique<OpenLoop>(std::move(command));
}

}  // namespace hydtune
