// Valve compensation (core/valve_compensation.h, eqs. C1, C2): the valve's deadband (eq. V1)
// and play (eq. V2) give back the command they compensate; the wrapper tells the inner
// controller the spool input the applied command gives, passes the command through for the
// linearisation, and is no wrapper at all when off.
#include <gtest/gtest.h>

#include <memory>

#include "core/valve_compensation.h"
#include "hydtune/plant.h"
#include "test_util.h"

namespace hydtune {
namespace {

using testing::FixedCommand;  // a fixed command; records what it is told was applied

TEST(ValveCompensation, TheValvesDeadbandGivesBackTheCommand) {
  const ValveCompensation d{20e-6, 10e-6, 0.0};
  ValveParams<double> v;
  v.deadband_positive = 20e-6;
  v.deadband_negative = 10e-6;
  for (double u : {-3e-3, -10e-6, -1e-9, 0.0, 1e-9, 5e-6, 20e-6, 4e-3})
    EXPECT_NEAR(ValveDeadband(v, CompensateDeadband(d, u)), u, 1e-18) << u;
  EXPECT_DOUBLE_EQ(CompensateDeadband(d, 1e-6), 21e-6);
  EXPECT_DOUBLE_EQ(CompensateDeadband(d, -1e-6), -11e-6);
}

TEST(ValveCompensation, TheInnerControllerHearsTheSpoolInput) {
  auto inner = std::make_unique<FixedCommand>(3e-6);
  FixedCommand* raw = inner.get();
  auto c = MakeValveCompensated(std::move(inner), ValveCompensation{20e-6, 10e-6, 0.0});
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

// Commands that reverse every few samples, through the compensation and then the valve's
// deadband and play as the simulator applies them (rig_effects.h ValveInput): the spool's input
// is the law's command, sample for sample.
TEST(ValveCompensation, TheValvesPlayAndDeadbandGiveBackTheCommand) {
  auto inner = std::make_unique<FixedCommand>(0.0);
  FixedCommand* raw = inner.get();
  auto c = MakeValveCompensated(std::move(inner), ValveCompensation{20e-6, 10e-6, 25e-6});
  ValveParams<double> v;
  v.deadband_positive = 20e-6;
  v.deadband_negative = 10e-6;
  v.backlash = 25e-6;
  double play = 0.0;
  const double u[] = {3e-6, 8e-6, 8e-6, 2e-6, -5e-6, -1e-6, 40e-6, 39e-6, -2e-3, 0.0, 1e-7};
  for (double uk : u) {
    raw->u = uk;
    const double out = c->Step(0.0, Measurement{}, SignalSample{}, 1e-3);
    play = ValveBacklash(v, ValveDeadband(v, out), play);
    EXPECT_NEAR(play, uk, 1e-15) << uk;
    c->CommandApplied(out);
    EXPECT_NEAR(raw->told, uk, 1e-15) << uk;
  }
}

TEST(ValveCompensation, OffIsNoWrapper) {
  auto inner = std::make_unique<FixedCommand>(3e-6);
  Controller* raw = inner.get();
  EXPECT_EQ(MakeValveCompensated(std::move(inner), ValveCompensation{}).get(), raw);
}

}  // namespace
}  // namespace hydtune
