#include "core/controller.h"

#include <utility>

#include "core/backstepping.h"
#include "core/errors.h"

namespace hydtune {
namespace {

class Pd final : public Controller {
 public:
  Pd(const PdGains& g, int computation_delay) : g_(g), hold_(computation_delay) {
    HYDTUNE_CHECK(g_.velocity == PdVelocity::kMeasured || g_.velocity_filter > 0.0,
                  "pd velocity_filter must be > 0");
  }
  std::string type() const override { return "pd"; }
  void Reset() override {
    primed_ = false;
    hold_.Reset();
  }
  double Step(double, const Measurement& m, const SignalSample& ref, double dt) override {
    double v = m.v;
    if (g_.velocity == PdVelocity::kFilter) {
      if (!primed_) {
        x_prev_ = m.x;
        v_prev_ = 0.0;
        primed_ = true;
      }
      const double den = 2.0 * g_.velocity_filter + dt;
      v_prev_ = (2.0 * g_.velocity_filter - dt) / den * v_prev_ + 2.0 / den * (m.x - x_prev_);
      x_prev_ = m.x;
      v = v_prev_;
    }
    const double u = g_.kp * (ref[0] - m.x) + g_.kd * (ref[1] - v);
    if (!hold_.on()) return u;
    const double applied = hold_.Current(m.xv);
    hold_.Hold(u);
    return applied;
  }
  std::unique_ptr<Controller> Clone() const override { return std::make_unique<Pd>(*this); }
  unsigned ReadsChannels() const override {
    return g_.velocity == PdVelocity::kMeasured ? kChannelV : 0u;
  }
  std::vector<std::string> LogColumns() const override {
    if (!hold_.on()) return {};
    return {"u_computed"};
  }
  void LogValues(double* out) const override {
    if (hold_.on()) out[0] = hold_.held();
  }
  // [x_{k-1} [m], v_{k-1} [m/s]] with the filter, then the held command [m] with a delay.
  std::vector<double> InternalState() const override {
    std::vector<double> s;
    if (g_.velocity == PdVelocity::kFilter) s = {x_prev_, v_prev_};
    if (hold_.on()) s.push_back(hold_.held());
    return s;
  }
  void SetInternalState(const std::vector<double>& s) override {
    std::size_t i = 0;
    if (g_.velocity == PdVelocity::kFilter) {
      x_prev_ = s.at(0);
      v_prev_ = s.at(1);
      primed_ = true;
      i = 2;
    }
    if (hold_.on()) hold_.Set(s.at(i));
  }

 private:
  PdGains g_;
  CommandHold hold_;
  bool primed_ = false;
  double x_prev_ = 0.0, v_prev_ = 0.0;
};

class OpenLoop final : public Controller {
 public:
  OpenLoop(std::unique_ptr<Signal> s, int computation_delay)
      : s_(std::move(s)), hold_(computation_delay) {}
  OpenLoop(const OpenLoop& o) : Controller(o), s_(o.s_->Clone()), hold_(o.hold_) {}
  std::string type() const override { return "open_loop"; }
  void Reset() override { hold_.Reset(); }
  double Step(double t, const Measurement& m, const SignalSample&, double) override {
    const double u = s_->Value(t);
    if (!hold_.on()) return u;
    const double applied = hold_.Current(m.xv);
    hold_.Hold(u);
    return applied;
  }
  std::unique_ptr<Controller> Clone() const override { return std::make_unique<OpenLoop>(*this); }
  unsigned ReadsChannels() const override { return 0u; }
  std::vector<std::string> LogColumns() const override {
    if (!hold_.on()) return {};
    return {"u_computed"};
  }
  void LogValues(double* out) const override {
    if (hold_.on()) out[0] = hold_.held();
  }
  std::vector<double> InternalState() const override {
    if (!hold_.on()) return {};
    return {hold_.held()};
  }
  void SetInternalState(const std::vector<double>& s) override {
    if (hold_.on()) hold_.Set(s.at(0));
  }

 private:
  std::unique_ptr<Signal> s_;
  CommandHold hold_;
};

}  // namespace

std::string ChannelNames(unsigned channels) {
  const bool v = channels & kChannelV, xd = channels & kChannelXvDot;
  if (v && xd) return "v and xv_dot";
  if (v) return "v";
  if (xd) return "xv_dot";
  return "";
}

std::string ChannelRemedy(const std::string& type) {
  if (type == "pd") return "set \"velocity\": \"filter\" (the PD then differentiates x itself)";
  if (type == "backstepping" || type == "adaptive_backstepping")
    return "give it an \"observer\" (the law then runs on its estimates)";
  return "provide the channel";
}

void RequireChannels(const Controller& c, unsigned provided, const std::string& where) {
  const unsigned missing = c.ReadsChannels() & ~provided;
  if (missing == 0) return;
  const bool law = c.type() == "backstepping" || c.type() == "adaptive_backstepping";
  const bool both = missing == (kChannelV | kChannelXvDot);
  throw NumericalError("the " + c.type() + (law ? " law" : " controller") + " reads " +
                           ChannelNames(missing) + ", which " + where +
                           (both ? " do not provide: " : " does not provide: ") +
                           ChannelRemedy(c.type()),
                       0.0);
}

SignalSample ShiftReference(const SignalSample& ref, double dt) {
  SignalSample out{};
  for (int j = 0; j < kSignalOrder; ++j) {
    // Horner in dt: sum_{i >= j} r_i dt^(i-j) / (i-j)!.
    double acc = ref[kSignalOrder - 1];
    for (int i = kSignalOrder - 2; i >= j; --i) acc = ref[i] + acc * dt / (i - j + 1);
    out[j] = acc;
  }
  return out;
}

std::unique_ptr<Controller> MakePd(const PdGains& g, int computation_delay) {
  return std::make_unique<Pd>(g, computation_delay);
}
std::unique_ptr<Controller> MakeOpenLoop(std::unique_ptr<Signal> command, int computation_delay) {
  return std::make_unique<OpenLoop>(std::move(command), computation_delay);
}

}  // namespace hydtune
