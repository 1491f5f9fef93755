// The four-way backstepping law (four_way_law.h) behind the Controller interface: the
// three-way wrapper's options (analytic or numerical derivatives, computation delay), reading
// p_a and p_b from the Measurement.
#include <cmath>

#include "core/backstepping.h"
#include "core/errors.h"
#include "core/four_way_law.h"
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
  }
  std::string type() const override { return "backstepping"; }
  void Reset() override {
    r3_.Reset();
    r4_.Reset();
    r5_.Reset();
    hold_.Reset();
  }
  double Step(double, const Measurement& me, const SignalSample& ref, double dt) override {
    FourWayLawInput<double> in;
    for (int k = 0; k < 6; ++k) in.r[k] = ref[k];
    in.ps = me.ps;
    in.x = {me.x, me.v, me.pa, me.pb, me.xv, me.xv_dot};
    const double u = Law(in, dt);
    if (!hold_.on()) return u;
    const double applied = hold_.Current(me.xv);
    hold_.Hold(u);
    return applied;
  }
  std::unique_ptr<Controller> Clone() const override {
    return std::make_unique<FourWayBackstepping>(*this);
  }
  unsigned ReadsChannels() const override { return kChannelV | kChannelXvDot; }
  // force_desired F^d [N], then the three-way law's spool stages.
  std::vector<std::string> LogColumns() const override {
    std::vector<std::string> c = {"force_desired", "xv_desired", "xv_dot_desired"};
    if (hold_.on()) c.push_back("u_computed");
    return c;
  }
  void LogValues(double* o) const override {
    o[0] = out_.x3d;
    o[1] = out_.x4d;
    o[2] = out_.x5d;
    if (hold_.on()) o[3] = hold_.held();
  }
  std::vector<double> InternalState() const override {
    std::vector<double> s;
    if (c_.derivatives == DerivativeMode::kNumerical)
      s = {r3_.x(), r3_.v(), r4_.x(), r4_.v(), r5_.x(), r5_.v()};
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
    return out_.u;
  }

  BacksteppingConfig c_;
  LawModel m_;
  RateEstimator r3_, r4_, r5_;
  CommandHold hold_;
  LawOutput out_{};
};

}  // namespace

std::unique_ptr<Controller> MakeFourWayBackstepping(const BacksteppingConfig& c,
                                                    int computation_delay) {
  return std::make_unique<FourWayBackstepping>(c, computation_delay);
}

}  // namespace hydtune
