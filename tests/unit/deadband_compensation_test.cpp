// Deadband compensation (core/deadband_compensation.h, eq. C1): the valve's deadband (eq. V1)
// gives back the command it compensates; the wrapper tells the inner controller the spool input
// the applied command gives, passes the command through for the linearisation, and is no
// wrapper at all when off.
#include <gtest/gtest.h>

#include <memory>

#include "core/deadband_compensation.h"
#include "hydtune/plant.h"

namespace hydtune {
namespace {

// A controller that returns a fixed command and records what it is told.
class Fixed final : public Controller {
 public:
  explicit Fixed(double u) : u_(u) {}
  std::string type() const override { return "fixed"; }
  void Reset() override {}
  double Step(double, const Measurement&, const SignalSample&, double) override { return u_; }
  std::unique_ptr<Controller> Clone() const override { return std::make_unique<Fixed>(*this); }
  void CommandApplied(double u) override { told = u; }
  double u_, told = -1.0;
};

TEST(DeadbandCompensation, TheValvesDeadbandGivesBackTheCommand) {
  const DeadbandCompensation d{20e-6, 10e-6};
  ValveParams<double> v;
  v.deadband_positive = 20e-6;
  v.deadband_negative = 10e-6;
  for (double u : {-3e-3, -10e-6, -1e-9, 0.0, 1e-9, 5e-6, 20e-6, 4e-3})
    EXPECT_NEAR(ValveDeadband(v, CompensateDeadband(d, u)), u, 1e-18) << u;
  EXPECT_DOUBLE_EQ(CompensateDeadband(d, 1e-6), 21e-6);
  EXPECT_DOUBLE_EQ(CompensateDeadband(d, -1e-6), -11e-6);
}

TEST(DeadbandCompensation, TheInnerControllerHearsTheSpoolInput) {
  auto inner = std::make_unique<Fixed>(3e-6);
  Fixed* raw = inner.get();
  auto c = MakeDeadbandCompensated(std::move(inner), DeadbandCompensation{20e-6, 10e-6});
  EXPECT_EQ(c->type(), "fixed");
  const Measurement m{};
  EXPECT_DOUBLE_EQ(c->Step(0.0, m, SignalSample{}, 1e-3), 23e-6);
  c->CommandApplied(15e-6);  // inside the band: the spool input is 0
  EXPECT_EQ(raw->told, 0.0);
  c->CommandApplied(-12e-6);
  EXPECT_NEAR(raw->told, -2e-6, 1e-18);
  c->FreezeForLinearization(true);  // the check linearises the compensated loop as identity
  EXPECT_EQ(c->Step(0.0, m, SignalSample{}, 1e-3), 3e-6);
  c->CommandApplied(5e-6);
  EXPECT_EQ(raw->told, 5e-6);
  EXPECT_EQ(c->Clone()->Step(0.0, m, SignalSample{}, 1e-3), 3e-6);  // the mode survives Clone
}

TEST(DeadbandCompensation, OffIsNoWrapper) {
  auto inner = std::make_unique<Fixed>(3e-6);
  Controller* raw = inner.get();
  EXPECT_EQ(MakeDeadbandCompensated(std::move(inner), DeadbandCompensation{}).get(), raw);
}

}  // namespace
}  // namespace hydtune
