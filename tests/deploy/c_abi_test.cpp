// The C ABI (hydtune_runtime.h, libhydtune_runtime.so) against the C++ deploy::Runtime: a closed
// loop on a simulated rig (RK4 on the paper's plant, sensor noise, set-point steps, a NaN burst,
// a position spike) drives both with the same measurements; every command and fault mask must
// be bit-identical. Load's errors come back as a message and NULL, never as an exception.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>
#include <string>

#include "deploy/runtime.h"
#include "hydtune/hydtune_runtime.h"
#include "hydtune/plant.h"
#include "hydtune/rk.h"
#include "io/plant_config.h"

namespace hydtune::deploy {
namespace {

const char* const kController = HYDTUNE_SOURCE_DIR "/tests/data/deploy_observer.controller.json";

bool SameBits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

// Runs both for n samples, by set-point (setpoint) or by full reference (else); returns the
// number of samples compared. use: "controller" or "pd_baseline".
int CompareClosedLoop(const char* use, bool setpoint, const RuntimeOptions& o,
                      const hydtune_runtime_options& co) {
  const auto p = LoadPlantFile(HYDTUNE_SOURCE_DIR "/models/paper_rig.json").params;
  Runtime cpp = Runtime::Load(kController, use, o);
  char err[512];
  hydtune_runtime* c = hydtune_runtime_load_with_options(kController, use, &co, err, sizeof err);
  EXPECT_NE(c, nullptr) << err;
  if (!c) return 0;
  EXPECT_TRUE(SameBits(cpp.sample_period(), hydtune_runtime_sample_period(c)));
  EXPECT_TRUE(SameBits(cpp.safe_command(), hydtune_runtime_safe_command(c)));
  const double dt = cpp.sample_period(), ps = p.supply_pressure;
  State<double> y = Equilibrium(p, p.retracted_length + 0.1, ps);
  std::mt19937 gen(7);
  std::normal_distribution<double> noise(0.0, 1.0);
  auto measure = [&](int k) {
    RigMeasurement m{y[kX] + 1e-6 * noise(gen), y[kPc] + 1e4 * noise(gen), ps + 1e4 * noise(gen),
                     y[kXv] + 1e-7 * noise(gen)};
    if (k >= 700 && k < 710) m.pc = std::nan("");  // a NaN burst
    if (k == 900) m.x += 0.005;                    // a spike
    return m;
  };
  RigMeasurement m0 = measure(0);
  cpp.Start(m0);
  const hydtune_measurement c0{m0.x, m0.pc, m0.ps, m0.xv, m0.pa, m0.pb};
  hydtune_runtime_start(c, &c0);
  int n = 0;
  for (int k = 0; k < 2000; ++k) {
    const double t = k * dt, sp = p.retracted_length + (k < 300 ? 0.1 : k < 1200 ? 0.15 : 0.08);
    const RigMeasurement m = measure(k);
    const hydtune_measurement cm{m.x, m.pc, m.ps, m.xv, m.pa, m.pb};
    Command a;
    hydtune_command b;
    if (setpoint) {
      a = cpp.StepSetpoint(t, m, sp);
      b = hydtune_runtime_step_setpoint(c, t, &cm, sp);
    } else {
      const double w = 2 * M_PI * 2.0, r = 0.02;
      const SignalSample ref{sp + r * std::sin(w * t),
                             r * w * std::cos(w * t),
                             -r * w * w * std::sin(w * t),
                             -r * std::pow(w, 3) * std::cos(w * t),
                             r * std::pow(w, 4) * std::sin(w * t),
                             r * std::pow(w, 5) * std::cos(w * t)};
      a = cpp.Step(t, m, ref);
      b = hydtune_runtime_step(c, t, &cm, ref.data());
    }
    EXPECT_TRUE(SameBits(a.u, b.u)) << "sample " << k << ": " << a.u << " vs " << b.u;
    EXPECT_EQ(a.faults, b.faults) << "sample " << k;
    if (!SameBits(a.u, b.u)) break;
    ++n;
    auto rhs = [&](double, const State<double>& s) { return Derivatives(p, s, a.u, ps); };
    y = Rk4Integrate(rhs, t, t + dt, y, 10);
  }
  if (setpoint) {
    double ref[6];
    hydtune_runtime_last_reference(c, ref);
    for (int k = 0; k < 6; ++k) EXPECT_TRUE(SameBits(ref[k], cpp.last_reference()[k]));
  }
  hydtune_runtime_free(c);
  return n;
}

TEST(CAbi, BacksteppingWithObserverGivesTheCppCommandsBitForBit) {
  const hydtune_runtime_options co = hydtune_runtime_options_default();
  EXPECT_EQ(CompareClosedLoop("controller", true, {}, co), 2000);
  EXPECT_EQ(CompareClosedLoop("controller", false, {}, co), 2000);
}

TEST(CAbi, PdBaselineAndOptionsGiveTheCppCommandsBitForBit) {
  RuntimeOptions o;
  o.rate_limit = 0.05;
  o.prefilter_bandwidth = 40.0;
  o.prefilter_order = 8;
  hydtune_runtime_options co = hydtune_runtime_options_default();
  co.rate_limit = 0.05;
  co.prefilter_bandwidth = 40.0;
  co.prefilter_order = 8;
  EXPECT_EQ(CompareClosedLoop("pd_baseline", true, o, co), 2000);
  EXPECT_EQ(CompareClosedLoop("controller", true, o, co), 2000);
}

TEST(CAbi, DefaultOptionsAreTheCppDefaults) {
  const RuntimeOptions d;
  const hydtune_runtime_options c = hydtune_runtime_options_default();
  EXPECT_EQ(c.rate_limit, d.rate_limit);
  EXPECT_EQ(c.prefilter_bandwidth, d.prefilter_bandwidth);
  EXPECT_EQ(c.prefilter_order, d.prefilter_order);
  EXPECT_EQ(c.max_position_step, d.max_position_step);
  EXPECT_EQ(c.frozen_samples, d.frozen_samples);
  EXPECT_EQ(c.frozen_spool_open, d.frozen_spool_open);
  EXPECT_EQ(c.min_supply_fraction, d.min_supply_fraction);
}

TEST(CAbi, LoadErrorsAreAMessageAndNull) {
  char err[256] = "unchanged";
  EXPECT_EQ(hydtune_runtime_load("/nonexistent/ctl.json", "controller", err, sizeof err), nullptr);
  EXPECT_NE(std::string(err).find("/nonexistent/ctl.json"), std::string::npos) << err;
  EXPECT_EQ(hydtune_runtime_load(kController, "bogus", err, sizeof err), nullptr);
  EXPECT_NE(std::string(err).find("use 'bogus'"), std::string::npos) << err;
  char tiny[8];
  EXPECT_EQ(hydtune_runtime_load(kController, "bogus", tiny, sizeof tiny), nullptr);
  EXPECT_EQ(std::strlen(tiny), 7u);  // truncated, NUL-terminated
  EXPECT_EQ(hydtune_runtime_load(nullptr, nullptr, nullptr, 0), nullptr);
  hydtune_runtime_options bad = hydtune_runtime_options_default();
  bad.prefilter_order = 3;
  EXPECT_EQ(hydtune_runtime_load_with_options(kController, nullptr, &bad, err, sizeof err),
            nullptr);
  EXPECT_NE(std::string(err).find("prefilter_order"), std::string::npos) << err;
}

TEST(CAbi, NullHandlesAndInputsAreFaultsNotCrashes) {
  const hydtune_command a = hydtune_runtime_step(nullptr, 0.0, nullptr, nullptr);
  EXPECT_TRUE(std::isnan(a.u));
  EXPECT_EQ(a.faults, HYDTUNE_FAULT_NO_RUNTIME);
  EXPECT_TRUE(std::isnan(hydtune_runtime_sample_period(nullptr)));
  EXPECT_EQ(hydtune_runtime_configuration(nullptr), 0);
  hydtune_runtime_free(nullptr);
  hydtune_runtime* c = hydtune_runtime_load(kController, nullptr, nullptr, 0);
  ASSERT_NE(c, nullptr);
  EXPECT_EQ(hydtune_runtime_configuration(c), 3);
  hydtune_runtime_start(c, nullptr);
  const hydtune_command b = hydtune_runtime_step(c, 0.0, nullptr, nullptr);
  EXPECT_EQ(b.faults & HYDTUNE_FAULT_NONFINITE, HYDTUNE_FAULT_NONFINITE);
  EXPECT_TRUE(SameBits(b.u, hydtune_runtime_safe_command(c)));
  hydtune_runtime_free(c);
  char names[64];
  EXPECT_EQ(
      hydtune_fault_names(HYDTUNE_FAULT_NONFINITE | HYDTUNE_FAULT_SUPPLY_LOSS, names, sizeof names),
      std::strlen("nonfinite,supply_loss"));
  EXPECT_STREQ(names, "nonfinite,supply_loss");
  EXPECT_STREQ(hydtune_version(), HYDTUNE_VERSION);
}

}  // namespace
}  // namespace hydtune::deploy
