// The four-way backstepping law (four_way_law.h) behind the Controller interface: the
// three-way wrapper's options (analytic or numerical derivatives, computation delay, the
// observer with disturbance compensation), reading p_a and p_b from the Measurement. With an
// observer (FourWayObserver) it reads no velocity channel; the rest is as backstepping.h says
// for the three-way law, with [x, v, p_a, p_b, x_v, x_v', d] for its 6.
#include "core/backstepping.h"
#include "core/backstepping_wrapper.h"
#include "core/errors.h"
#include "core/four_way_law.h"
#include "core/observer.h"
#include "core/rate_estimator.h"

namespace hydtune {
namespace {

struct FourWayWrap {
  using Input = FourWayLawInput<double>;
  using Obs = FourWayObserver;
  static constexpr std::size_t kObsSize = kFourWayObserverStateSize;
  static void Measured(const Measurement& me, Input& in) {
    in.x = {me.x, me.v, me.pa, me.pb, me.xv, me.xv_dot};
  }
  static void Update(Obs& o, const Measurement& me) {
    o.Update(me.x, me.pa, me.pb, me.xv, me.ps);
  }
  static FourWayState<double> Rest(const Measurement& me) {
    return {me.x, 0.0, me.pa, me.pb, me.xv, 0.0};
  }
  static LawOutput Compute(const BacksteppingConfig& c, const LawModel& m, RateEstimator& r3,
                           RateEstimator& r4, RateEstimator& r5, const Input& in, double dt) {
    if (c.derivatives == DerivativeMode::kAnalytic) return FourWayAnalyticLaw(m, in);
    const double fd = DesiredForce(m, in);
    const Stage4<double> s4 = FourWaySpoolDemand(m, in, fd, r3.Update(fd, dt));
    const LawInput<double> vin = ValveStageInput(m, in);
    const Stage5<double> s5 = SpoolRateDemand(m, vin, s4, r4.Update(s4.x4d, dt));
    return ControlFrom(m, vin, s5, r5.Update(s5.x5d, dt));
  }
};

class FourWayBackstepping final : public detail::BacksteppingWrapper<FourWayWrap> {
 public:
  FourWayBackstepping(const BacksteppingConfig& c, int computation_delay)
      : BacksteppingWrapper(Checked(c), computation_delay) {}
  std::string type() const override { return "backstepping"; }
  std::unique_ptr<Controller> Clone() const override {
    return std::make_unique<FourWayBackstepping>(*this);
  }
  // force_desired F^d [N], then the three-way law's spool stages, the estimate the law used.
  std::vector<std::string> LogColumns() const override {
    std::vector<std::string> c = {"force_desired", "xv_desired", "xv_dot_desired"};
    if (has_observer())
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
    if (has_observer()) {
      for (std::size_t k = 0; k < kFourWayStateSize; ++k) o[i++] = last_in_.x[k];
      o[i++] = d_used_;
    }
    if (hold_.on()) o[i++] = hold_.held();
  }

 private:
  static const BacksteppingConfig& Checked(const BacksteppingConfig& c) {
    HYDTUNE_CHECK(c.model.configuration == Configuration::kFourWay,
                  "the four-way law needs a four-way model");
    HYDTUNE_CHECK(c.flow == FlowVariant::kExact, "the four-way law has no \"paper\" flow");
    return c;
  }
};

}  // namespace

std::unique_ptr<Controller> MakeFourWayBackstepping(const BacksteppingConfig& c,
                                                    int computation_delay) {
  return std::make_unique<FourWayBackstepping>(c, computation_delay);
}

}  // namespace hydtune
