// The checks of a log before identification (identify/log_check.h): each condition is named
// with its column and time, and a clean log passes.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <string>

#include "core/errors.h"
#include "identify/log_check.h"

namespace hydtune {
namespace {

// 4 s at 1 kHz: x mid-stroke with a 1 Hz motion, pc at 5 MPa +- 1 MPa, ps 10 MPa, u a small
// dither; noise 5 um, 20 kPa, 20 kPa.
LogData CleanLog(const PlantParams<double>& p) {
  LogData log;
  log.path = "rig.csv";
  std::mt19937 rng(5);
  std::normal_distribution<double> n(0.0, 1.0);
  for (int k = 0; k < 4000; ++k) {
    const double t = 1e-3 * k, w = 2.0 * std::numbers::pi;
    log.t.push_back(t);
    log.x.push_back(p.retracted_length + 0.15 + 0.02 * std::sin(w * t) + 5e-6 * n(rng));
    log.xv.push_back(1e-4 * std::sin(23.0 * w * t));
    log.u.push_back(1e-4 * std::sin(23.0 * w * t));
    log.pc.push_back(5e6 + 1e6 * std::sin(w * t) + 2e4 * n(rng));
    log.ps.push_back(10e6 + 2e4 * n(rng));
    log.line.push_back(k + 2);
  }
  return log;
}

std::string Message(const LogData& log, const PlantParams<double>& p) {
  try {
    CheckLogConditions(log, p);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(LogCheck, CleanLogPasses) {
  const PlantParams<double> p;
  EXPECT_FALSE(FindLogCondition(CleanLog(p), p).has_value());
  EXPECT_EQ(Message(CleanLog(p), p), "");
}

TEST(LogCheck, NamesCavitationWithColumnAndTime) {
  const PlantParams<double> p;
  LogData log = CleanLog(p);
  for (int k = 2500; k < 2520; ++k) log.pc[k] = -1e5;  // 20 rows at absolute vacuum
  const std::string m = Message(log, p);
  EXPECT_NE(m.find("rig.csv: the log cavitates (column pc, from t = 2.5 s)"), std::string::npos)
      << m;
  // Four rows are an outlier, not a condition.
  LogData short_dip = CleanLog(p);
  for (int k = 2500; k < 2504; ++k) short_dip.pc[k] = -1e5;
  EXPECT_FALSE(FindLogCondition(short_dip, p).has_value());
}

TEST(LogCheck, NamesPressureAboveSupply) {
  const PlantParams<double> p;
  LogData log = CleanLog(p);
  for (int k = 1200; k < 1300; ++k) log.pc[k] = 10.5e6;
  const auto c = FindLogCondition(log, p);
  ASSERT_TRUE(c.has_value());
  EXPECT_EQ(c->condition, "exceeds the supply");
  EXPECT_EQ(c->column, "pc");
  EXPECT_NEAR(c->t, 1.2, 1e-9);
}

TEST(LogCheck, NamesEndStopAndListsLaterConditions) {
  const PlantParams<double> p;
  LogData log = CleanLog(p);
  for (int k = 3000; k < 4000; ++k) log.x[k] = p.retracted_length + p.stroke;
  for (int k = 3500; k < 3510; ++k) log.pc[k] = -2e5;
  const auto c = FindLogCondition(log, p);
  ASSERT_TRUE(c.has_value());
  EXPECT_EQ(c->condition, "hits the extended end stop");
  EXPECT_EQ(c->column, "x");
  EXPECT_NEAR(c->t, 3.0, 1e-9);
  EXPECT_NE(c->also.find("cavitates (column pc, from t = 3.5 s)"), std::string::npos) << c->also;
}

TEST(LogCheck, NamesLimitCycleOnSaturation) {
  const PlantParams<double> p;
  LogData log = CleanLog(p);
  // From 2 s to the end: a 25 Hz square wave between the spool limits.
  for (int k = 2000; k < 4000; ++k)
    log.u[k] = (k / 20) % 2 == 0 ? p.valve.spool_limit : -p.valve.spool_limit;
  const auto c = FindLogCondition(log, p);
  ASSERT_TRUE(c.has_value());
  EXPECT_EQ(c->condition, "limit-cycles");
  EXPECT_EQ(c->column, "u");
  EXPECT_NEAR(c->t, 2.02, 1e-9);
  EXPECT_NE(c->detail.find("about 25 Hz"), std::string::npos) << c->detail;
  // The same swings stopping 1 s before the end are a saturated excitation, not a cycle.
  for (int k = 3000; k < 4000; ++k) log.u[k] = 0.0;
  EXPECT_FALSE(FindLogCondition(log, p).has_value());
}

}  // namespace
}  // namespace hydtune
