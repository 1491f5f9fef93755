// Replay: a log made by SimulateRun of the same plant under an open-loop command is reproduced
// (same integrator: to rounding; another integrator: within 1e-6 m), a wrong plant is not; the
// replay starts from the log's first state (at rest without velocity columns), follows the
// log's p_s column, and reports RMS and NRMSE = 100 ||sim - meas|| / ||meas - mean(meas)||.
#include "core/replay.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "core/controller.h"
#include "core/signals.h"
#include "core/simulate.h"
#include "io/plant_config.h"
#include "test_paths.h"

namespace hydtune {
namespace {

PlantParams<double> Paper() {
  return LoadPlantFile(hydtune::test::Source("/models/paper_rig.json")).params;
}

IntegratorConfig Cvode() {
  IntegratorConfig c;
  c.type = "cvode";
  c.rtol = 1e-10;
  return c;
}

// The open-loop multisine of experiments/examples/open_loop_multisine.json about the null spool,
// from rest at mid-stroke.
RunSettings OpenLoopSettings(const PlantParams<double>& p, double duration = 1.0) {
  RunSettings s;
  s.duration = duration;
  s.sample_rate = 1000.0;
  s.integrator = Cvode();
  s.supply = MakeConstant(p.supply_pressure);
  s.reference = MakeConstant(p.retracted_length + 0.15);
  s.initial = Equilibrium(p, p.retracted_length + 0.15, p.supply_pressure);
  return s;
}

std::unique_ptr<Controller> Multisine() {
  std::vector<std::unique_ptr<Signal>> terms;
  terms.push_back(MakeConstant(1.6e-6));
  terms.push_back(MakeSine(20e-6, 3.0, 0.0, 0.0));
  terms.push_back(MakeSine(10e-6, 11.0, 40.0 * std::numbers::pi / 180, 0.0));
  terms.push_back(MakeSine(5e-6, 37.0, 100.0 * std::numbers::pi / 180, 0.0));
  return MakeOpenLoop(MakeSum(std::move(terms)));
}

// The run as a rig log would hold it: every sample's t, x, x_v, p_c, the applied u, and
// optionally p_s and the velocities.
LogData LogOf(const RunTrace& tr, bool with_ps, bool with_velocities) {
  LogData log;
  const std::size_t t = tr.Column("t"), x = tr.Column("x"), xv = tr.Column("xv"),
                    pc = tr.Column("pc"), u = tr.Column("u"), ps = tr.Column("ps"),
                    v = tr.Column("v"), xvd = tr.Column("xv_dot");
  for (std::size_t i = 0; i < tr.rows(); ++i) {
    log.t.push_back(tr.at(i, t));
    log.x.push_back(tr.at(i, x));
    log.xv.push_back(tr.at(i, xv));
    log.pc.push_back(tr.at(i, pc));
    log.u.push_back(tr.at(i, u));
    if (with_ps) log.ps.push_back(tr.at(i, ps));
    if (with_velocities) {
      log.v.push_back(tr.at(i, v));
      log.xv_dot.push_back(tr.at(i, xvd));
    }
    log.line.push_back(i + 2);
  }
  return log;
}

double MaxDiff(const RunTrace& replayed, const std::vector<double>& logged, const char* col) {
  const std::size_t c = replayed.Column(col);
  double m = 0.0;
  for (std::size_t i = 0; i < replayed.rows(); ++i)
    m = std::max(m, std::abs(replayed.at(i, c) - logged[i]));
  return m;
}

TEST(Replay, SimulatedLogIsReproducedBySamePlantAndIntegrator) {
  const PlantParams<double> p = Paper();
  auto ol = Multisine();
  const RunTrace tr = SimulateRun(p, *ol, OpenLoopSettings(p));
  const LogData log = LogOf(tr, true, true);
  // The run moves (1.5 mm of travel), so NRMSE is relative to a real motion.
  double lo = 1e9, hi = -1e9;
  for (double x : log.x) lo = std::min(lo, x), hi = std::max(hi, x);
  ASSERT_GT(hi - lo, 1e-3);

  const ReplayResult r = Replay(log, p, Cvode());
  ASSERT_EQ(r.trace.rows(), log.rows());
  EXPECT_LT(MaxDiff(r.trace, log.x, "x"), 1e-9);  // 0 measured: the same steps, bit for bit
  EXPECT_LT(MaxDiff(r.trace, log.pc, "pc"), 1e-3);  // [Pa]
  EXPECT_LT(r.fit.x_rms_m, 1e-9);
  EXPECT_LT(r.fit.x_nrmse_percent, 1e-5);
  EXPECT_LT(r.fit.pc_nrmse_percent, 1e-5);
  // The measured x, p_c and x_v are beside the simulated ones; "u" is the applied command.
  EXPECT_EQ(MaxDiff(r.trace, log.x, "x_measured"), 0.0);
  EXPECT_EQ(MaxDiff(r.trace, log.pc, "pc_measured"), 0.0);
  EXPECT_EQ(MaxDiff(r.trace, log.xv, "xv_measured"), 0.0);
  EXPECT_EQ(MaxDiff(r.trace, log.u, "u"), 0.0);
}

// RK4 at 10 substeps replaying a CVODE log: the integrators' own difference (2.8e-9 m measured),
// well within the fast path's 1e-6 m.
TEST(Replay, SimulatedLogIsReproducedByAnotherIntegrator) {
  const PlantParams<double> p = Paper();
  auto ol = Multisine();
  const LogData log = LogOf(SimulateRun(p, *ol, OpenLoopSettings(p)), false, false);
  IntegratorConfig rk;
  rk.type = "rk";
  rk.substeps = 10;
  const ReplayResult r = Replay(log, p, rk);
  EXPECT_LT(MaxDiff(r.trace, log.x, "x"), 1e-7);
  EXPECT_LT(r.fit.x_nrmse_percent, 0.01);
  EXPECT_LT(r.fit.pc_nrmse_percent, 0.1);
}

TEST(Replay, WrongPlantFitsWorse) {
  const PlantParams<double> p = Paper();
  auto ol = Multisine();
  const LogData log = LogOf(SimulateRun(p, *ol, OpenLoopSettings(p)), true, true);
  const ReplayFit right = Replay(log, p, Cvode()).fit;
  PlantParams<double> c = p;
  c.flow_coefficient *= 0.8;  // 20 % less flow per spool opening: 20 % slower
  const ReplayFit wrong_c = Replay(log, c, Cvode()).fit;
  EXPECT_GT(wrong_c.x_nrmse_percent, 10.0);  // 36 % measured
  EXPECT_GT(wrong_c.x_nrmse_percent, 1e4 * right.x_nrmse_percent);
  EXPECT_GT(wrong_c.x_rms_m, 1e-5);
  PlantParams<double> beta = p;
  beta.bulk_modulus *= 0.5;  // softer oil: the pressure response differs
  const ReplayFit wrong_beta = Replay(log, beta, Cvode()).fit;
  EXPECT_GT(wrong_beta.pc_nrmse_percent, 1e3 * right.pc_nrmse_percent);
  EXPECT_GT(wrong_beta.pc_nrmse_percent, 10.0);  // 69 % measured
}

// Replay starts from the log's first row: with v and x_v' columns from them, without them at rest.
TEST(Replay, StartsFromTheFirstLoggedStateAtRestWithoutVelocityColumns) {
  const PlantParams<double> p = Paper();
  RunSettings s = OpenLoopSettings(p, 0.3);
  s.initial[kV] = 0.02;      // moving at t = 0
  s.initial[kXvDot] = 1e-3;
  auto ol = Multisine();
  const RunTrace tr = SimulateRun(p, *ol, s);
  const ReplayResult with = Replay(LogOf(tr, true, true), p, Cvode());
  EXPECT_EQ(with.trace.at(0, with.trace.Column("v")), 0.02);
  EXPECT_EQ(with.trace.at(0, with.trace.Column("xv_dot")), 1e-3);
  EXPECT_LT(with.fit.x_rms_m, 1e-9);
  const ReplayResult without = Replay(LogOf(tr, true, false), p, Cvode());
  EXPECT_EQ(without.trace.at(0, without.trace.Column("v")), 0.0);
  EXPECT_EQ(without.trace.at(0, without.trace.Column("xv_dot")), 0.0);
  // 20 mm/s lost at the start: a visible position error.
  EXPECT_GT(without.fit.x_rms_m, 5e-6);  // 1.4e-5 m measured
}

// The log's p_s column drives the supply (held row to row); without it, the plant's nominal p_s.
TEST(Replay, FollowsTheLoggedSupplyPressure) {
  const PlantParams<double> p = Paper();
  RunSettings s = OpenLoopSettings(p, 0.6);
  s.supply = MakeHeld({0.0, 0.3}, {p.supply_pressure, 0.9 * p.supply_pressure});
  auto ol = Multisine();
  const RunTrace tr = SimulateRun(p, *ol, s);
  const ReplayResult with = Replay(LogOf(tr, true, true), p, Cvode());
  EXPECT_LT(with.fit.x_rms_m, 1e-9);
  EXPECT_EQ(with.trace.at(400, with.trace.Column("ps")), 0.9 * p.supply_pressure);
  const ReplayResult nominal = Replay(LogOf(tr, false, true), p, Cvode());
  EXPECT_EQ(nominal.trace.at(400, nominal.trace.Column("ps")), p.supply_pressure);
  EXPECT_GT(nominal.fit.pc_nrmse_percent, 1e3 * with.fit.pc_nrmse_percent);
  EXPECT_GT(nominal.fit.pc_nrmse_percent, 10.0);  // 138 % measured
}

// Moving every measured x after the first by delta leaves the simulation as it was (it only
// starts from x[0]): RMS = delta sqrt((n-1)/n), NRMSE = 100 delta sqrt(n-1) / ||x' - mean(x')||.
TEST(Replay, FitIsRmsAndNrmseOfTheMeasuredColumn) {
  const PlantParams<double> p = Paper();
  auto ol = Multisine();
  LogData log = LogOf(SimulateRun(p, *ol, OpenLoopSettings(p, 0.4)), true, true);
  const ReplayResult base = Replay(log, p, Cvode());
  const double delta = 1e-4;
  for (std::size_t i = 1; i < log.rows(); ++i) log.x[i] += delta;
  const ReplayResult r = Replay(log, p, Cvode());
  ASSERT_EQ(r.trace.rows(), base.trace.rows());
  for (std::size_t i = 0; i < r.trace.rows(); ++i)
    ASSERT_EQ(r.trace.at(i, r.trace.Column("x")), base.trace.at(i, base.trace.Column("x")));
  const double n = static_cast<double>(log.rows());
  double mean = 0.0, ss = 0.0;
  for (double x : log.x) mean += x / n;
  for (double x : log.x) ss += (x - mean) * (x - mean);
  EXPECT_NEAR(r.fit.x_rms_m, delta * std::sqrt((n - 1) / n), 1e-3 * delta);
  EXPECT_NEAR(r.fit.x_nrmse_percent, 100.0 * delta * std::sqrt(n - 1) / std::sqrt(ss),
              1e-3 * r.fit.x_nrmse_percent);
  // p_c was not touched.
  EXPECT_EQ(r.fit.pc_rms_Pa, base.fit.pc_rms_Pa);
}

}  // namespace
}  // namespace hydtune
