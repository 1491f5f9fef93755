// identify on a four-way plant: beta, c, friction and, freed, the internal leakage c_i
// from a log with the chamber pressures pa and pb, by the three-way plant's method.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <stdlib.h>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "hydtune/four_way.h"
#include "hydtune/rk.h"
#include "io/identified_plant.h"
#include "identify/identify.h"
#include "io/plant_config.h"
#include "test_util.h"
#include "test_paths.h"

namespace hydtune {
namespace {

using testing::Contains;
using testing::FailureOf;

PlantParams<double> Example() {
  return LoadPlantFile(hydtune::test::Source("/models/four_way_example.json")).params;
}

// A rig-like four-way log (10 s, 1 kHz) from the plant itself: PD (kp 0.25, as
// experiments/examples/four_way_pd.json) on a multisine with two steps, a spool dither
// (23/41/67 Hz), supply ripple of +-1.5 bar at 0.7 Hz, and seeded sensor noise: x 5 um, x_v
// 0.2 um (a fifth of the three-way tests' 1 um: this spool's limit is 1 mm, not 5 mm), p_a, p_b
// and p_s 20 kPa.
LogData FourWayLog(const PlantParams<double>& p, double duration, std::uint64_t seed) {
  const double two_pi = 2 * std::numbers::pi, dt = 1e-3, x0 = p.retracted_length + 0.15;
  auto supply = [&](double t) { return p.supply_pressure + 1.5e5 * std::sin(two_pi * 0.7 * t); };
  FourWayState<double> y = FourWayEquilibrium(p, x0, supply(0.0));
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n(0.0, 1.0);
  LogData log;
  log.path = "four_way_simulated.csv";
  for (int k = 0; k * dt < duration; ++k) {
    const double t = k * dt;
    const double ref = x0 + 0.01 * std::sin(two_pi * 0.7 * t) +
                       0.004 * std::sin(two_pi * 1.9 * t + 0.8) +
                       0.002 * std::sin(two_pi * 4.3 * t + 1.6) + (t > 2.0 ? 0.02 : 0.0) -
                       (t > 6.0 ? 0.03 : 0.0);
    const double xm = y[kFwX] + 5e-6 * n(rng);
    const double u = 0.25 * (ref - xm) + 5e-5 * std::sin(two_pi * 23 * t) +
                     3.5e-5 * std::sin(two_pi * 41 * t + 1.0) +
                     2.5e-5 * std::sin(two_pi * 67 * t + 2.1);
    log.t.push_back(t);
    log.x.push_back(xm);
    log.xv.push_back(y[kFwXv] + 2e-7 * n(rng));
    log.pa.push_back(y[kPa] + 2e4 * n(rng));
    log.pb.push_back(y[kPb] + 2e4 * n(rng));
    log.ps.push_back(supply(t) + 2e4 * n(rng));
    log.u.push_back(u);
    log.line.push_back(k + 2);
    auto f = [&](double tt, const FourWayState<double>& s) {
      return FourWayDerivatives(p, s, u, supply(tt));
    };
    y = Rk4Integrate(f, t, t + dt, y, 10);
  }
  return log;
}

// The guess the three-way tests start from: beta +50 %, c +30 %, viscous doubled.
PlantParams<double> Guess(const PlantParams<double>& truth) {
  PlantParams<double> g = truth;
  g.bulk_modulus *= 1.5;
  g.flow_coefficient *= 1.3;
  g.friction.viscous *= 2.0;
  return g;
}

const ParamEstimate& Estimate(const Identification& id, const std::string& key) {
  for (const ParamEstimate& p : id.params)
    if (p.key == key) return p;
  throw std::runtime_error("no estimate of " + key);
}

void Print(const Identification& id, const PlantParams<double>& truth) {
  PlantParams<double> t = truth;
  for (const ParamEstimate& p : id.params) {
    if (!p.free) continue;
    const double v = ParamRef(t, FindParam(p.key)->id);
    std::printf("  %-20s true %-12.6g fitted %-12.6g error %+8.3f %%  sigma %.3g (%.3f %%), "
                "error/sigma %+.2f\n",
                p.key.c_str(), v, p.value, 100.0 * (p.value / v - 1.0), p.std,
                100.0 * p.std / std::fabs(p.value), (p.value - v) / p.std);
  }
  for (const NoiseRatio& r : id.diagnostics.noise)
    std::printf("  %-3s residual / noise %.3f\n", r.channel.c_str(), r.ratio);
  std::printf("  validation x NRMSE %.3g %% (floor %.3g %%), pa %.3g %%, pb %.3g %%\n",
              id.diagnostics.validation_nrmse, id.diagnostics.validation_noise_floor,
              id.diagnostics.validation_pa_nrmse, id.diagnostics.validation_pb_nrmse);
}

// The default free set (beta, c, viscous and Coulomb friction) from the three-way tests' guess,
// to their tolerances: beta 5 %, c 3 %, viscous 10 %; every channel is fitted to its noise and
// the held-out quarter is replayed. identified.json names the chambers.
TEST(IdentifyFourWay, RecoversBetaFlowCoefficientAndFriction) {
  const PlantParams<double> truth = Example();
  LogData log = FourWayLog(truth, 10.0, 21);
  // identified.json records the log's SHA-256: the same rows as a file.
  std::string dir = ::testing::TempDir() + "hydtune_identify_four_way_XXXXXX";
  ASSERT_NE(mkdtemp(dir.data()), nullptr);
  log.path = dir + "/four_way.csv";
  {
    std::ofstream f(log.path);
    f << "t,x,xv,pa,pb,ps,u\n";
    char buf[256];
    for (std::size_t k = 0; k < log.rows(); ++k) {
      std::snprintf(buf, sizeof buf, "%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g\n", log.t[k],
                    log.x[k], log.xv[k], log.pa[k], log.pb[k], log.ps[k], log.u[k]);
      f << buf;
    }
  }
  IdentifyOptions o;
  const Identification id = Identify(Guess(truth), {log}, std::nullopt, o);
  Print(id, truth);
  EXPECT_TRUE(id.fit.converged) << id.fit.termination;
  EXPECT_NEAR(id.plant.bulk_modulus / truth.bulk_modulus, 1.0, 0.05);
  EXPECT_NEAR(id.plant.flow_coefficient / truth.flow_coefficient, 1.0, 0.03);
  EXPECT_NEAR(id.plant.friction.viscous / truth.friction.viscous, 1.0, 0.10);
  for (const char* key : {"bulk_modulus", "flow_coefficient", "friction.viscous"}) {
    const ParamEstimate& e = Estimate(id, key);
    EXPECT_TRUE(e.free) << key;
    EXPECT_TRUE(std::isfinite(e.std) && e.std > 0.0) << key;
    // The truth within 4 sigma: the sigma is not wildly small.
    EXPECT_LT(std::fabs(e.value - ParamRef(const_cast<PlantParams<double>&>(truth),
                                           FindParam(key)->id)),
              4.0 * e.std)
        << key;
  }
  // x, pa, pb, and xv from the valve check (the fixed valve pair's score tests).
  ASSERT_EQ(id.diagnostics.noise.size(), 4u);
  EXPECT_EQ(id.diagnostics.noise[1].channel, "pa");
  EXPECT_EQ(id.diagnostics.noise[2].channel, "pb");
  EXPECT_EQ(id.diagnostics.noise[3].channel, "xv");
  for (const NoiseRatio& r : id.diagnostics.noise) EXPECT_LT(r.ratio, 1.6) << r.channel;
  ASSERT_TRUE(id.validation.ok) << id.validation.error;
  EXPECT_LT(id.validation.replay.fit.x_nrmse_percent, 2.0);
  EXPECT_TRUE(std::isfinite(id.validation.pa_noise_floor_percent));
  // Score tests ran over the four-way parameters: no dead_volume or leakage (three-way only),
  // nor the p_c sensor's bias (the chambers have their own sensors); the supply's bias is one.
  bool ps_bias = false;
  for (const ScoreTest& s : id.diagnostics.scores) {
    EXPECT_NE(s.key, "dead_volume");
    EXPECT_NE(s.key, "leakage");
    EXPECT_NE(s.key, "sensors.pc.bias");
    ps_bias = ps_bias || s.key == "sensors.ps.bias";
    EXPECT_EQ(s.channel, FindParam(s.key)->valve ? "xv" : "x, pa, pb") << s.key;
  }
  EXPECT_TRUE(ps_bias);
  const Json j = IdentificationJson(Record(id, o, ""));
  EXPECT_TRUE(j["residual_rms"].contains("pa_Pa"));
  EXPECT_TRUE(j["residual_rms"].contains("pb_Pa"));
  EXPECT_FALSE(j["residual_rms"].contains("pc_Pa"));
  EXPECT_TRUE(j["validation"].contains("pa_nrmse_percent"));
  EXPECT_TRUE(j["parameters"].contains("leakage_internal"));
  EXPECT_FALSE(j["parameters"].contains("dead_volume"));
  EXPECT_FALSE(j["parameters"].contains("leakage"));
  EXPECT_TRUE(j["diagnostics"].contains("validation_pb_noise_floor"));
  EXPECT_FALSE(j["diagnostics"].contains("validation_pc_nrmse"));
  std::system(("rm -rf '" + dir + "'").c_str());
}

// --free leakage_internal: c_i from a plant that leaks (1e-12 m^3/(s Pa), 0.4 L/min at the
// 70 bar between the chambers at rest), from a guess without leakage.
TEST(IdentifyFourWay, RecoversInternalLeakageWhenFreed) {
  PlantParams<double> truth = Example();
  truth.leakage_internal = 1e-12;
  const LogData log = FourWayLog(truth, 10.0, 22);
  IdentifyOptions o;
  o.free = ParseFreeParams({"bulk_modulus", "flow_coefficient", "friction.viscous",
                            "friction.coulomb", "leakage_internal"},
                           Configuration::kFourWay);
  PlantParams<double> guess = Guess(truth);
  guess.leakage_internal = 0.0;
  const Identification id = Identify(guess, {log}, std::nullopt, o);
  Print(id, truth);
  EXPECT_TRUE(id.fit.converged) << id.fit.termination;
  EXPECT_NEAR(id.plant.bulk_modulus / truth.bulk_modulus, 1.0, 0.05);
  EXPECT_NEAR(id.plant.flow_coefficient / truth.flow_coefficient, 1.0, 0.03);
  EXPECT_NEAR(id.plant.friction.viscous / truth.friction.viscous, 1.0, 0.10);
  EXPECT_NEAR(id.plant.leakage_internal / truth.leakage_internal, 1.0, 0.10);
  const ParamEstimate& ci = Estimate(id, "leakage_internal");
  EXPECT_TRUE(ci.free);
  EXPECT_LT(std::fabs(ci.value - truth.leakage_internal), 4.0 * ci.std);
}

// --free dead_volume_a,dead_volume_b with beta, c and friction: each chamber's dead volume from
// a guess 30 % off (V_a0 high, V_b0 low). They enter only through beta / (V_0 + area * travel),
// so they are told from beta by how the pressure rates' gain changes along the travel
// (0.12-0.18 m of extension here: V_a 260-380 cm^3 around V_a0 = 20 cm^3, V_b 120-180 cm^3
// around V_b0 = 20 cm^3); the sigmas say how weakly.
TEST(IdentifyFourWay, RecoversDeadVolumesWhenFreed) {
  const PlantParams<double> truth = Example();
  const LogData log = FourWayLog(truth, 10.0, 24);
  IdentifyOptions o;
  o.free = ParseFreeParams({"bulk_modulus", "flow_coefficient", "friction.viscous",
                            "friction.coulomb", "dead_volume_a", "dead_volume_b"},
                           Configuration::kFourWay);
  PlantParams<double> guess = Guess(truth);
  guess.dead_volume_a *= 1.3;
  guess.dead_volume_b *= 0.7;
  const Identification id = Identify(guess, {log}, std::nullopt, o);
  Print(id, truth);
  EXPECT_TRUE(id.fit.converged) << id.fit.termination;
  // Measured: V_a0 -0.61 % (sigma 6.3 %), V_b0 -0.53 % (sigma 2.9 %), beta -0.04 % (sigma
  // 0.36 %, against 0.013 % with the dead volumes fixed); corr(beta, V_a0) 0.995,
  // corr(beta, V_b0) 0.994, corr(V_a0, V_b0) 0.981.
  EXPECT_NEAR(id.plant.dead_volume_a / truth.dead_volume_a, 1.0, 0.05);
  EXPECT_NEAR(id.plant.dead_volume_b / truth.dead_volume_b, 1.0, 0.05);
  EXPECT_NEAR(id.plant.bulk_modulus / truth.bulk_modulus, 1.0, 0.02);
  EXPECT_NEAR(id.plant.flow_coefficient / truth.flow_coefficient, 1.0, 0.03);
  PlantParams<double> t = truth;
  for (const char* key : {"dead_volume_a", "dead_volume_b", "bulk_modulus"}) {
    const ParamEstimate& e = Estimate(id, key);
    EXPECT_TRUE(e.free) << key;
    ASSERT_TRUE(std::isfinite(e.std) && e.std > 0.0) << key;
    EXPECT_LT(std::fabs(e.value - ParamRef(t, FindParam(key)->id)), 4.0 * e.std) << key;
  }
  // Weakly identifiable: each dead volume is nearly beta's shadow (the sigmas above carry it).
  std::printf("  correlation (free_keys order):\n");
  for (Eigen::Index i = 0; i < id.correlation.rows(); ++i) {
    std::printf("   ");
    for (Eigen::Index j = 0; j < id.correlation.cols(); ++j)
      std::printf(" %+.3f", id.correlation(i, j));
    std::printf("\n");
  }
  ASSERT_EQ(id.free_keys.size(), 6u);
  ASSERT_EQ(id.free_keys[0], "bulk_modulus");
  ASSERT_EQ(id.free_keys[4], "dead_volume_a");
  ASSERT_EQ(id.free_keys[5], "dead_volume_b");
  EXPECT_GT(std::fabs(id.correlation(0, 4)), 0.9);
  EXPECT_GT(std::fabs(id.correlation(0, 5)), 0.9);
}

// The valve pair on request: the u -> x_v fit, as on a three-way plant.
TEST(IdentifyFourWay, RecoversTheValvePairWhenFreed) {
  const PlantParams<double> truth = Example();
  const LogData log = FourWayLog(truth, 10.0, 23);
  IdentifyOptions o;
  o.free = ParseFreeParams({"bulk_modulus", "flow_coefficient", "friction.viscous",
                            "valve.natural_frequency", "valve.damping"},
                           Configuration::kFourWay);
  PlantParams<double> guess = Guess(truth);
  guess.valve.natural_frequency *= 1.2;
  guess.valve.damping *= 0.8;
  const Identification id = Identify(guess, {log}, std::nullopt, o);
  Print(id, truth);
  ASSERT_TRUE(id.valve_fitted);
  EXPECT_NEAR(id.plant.valve.natural_frequency / truth.valve.natural_frequency, 1.0, 0.02);
  EXPECT_NEAR(id.plant.valve.damping / truth.valve.damping, 1.0, 0.05);
  EXPECT_NEAR(id.plant.bulk_modulus / truth.bulk_modulus, 1.0, 0.05);
  ASSERT_EQ(id.diagnostics.noise.size(), 4u);
  EXPECT_EQ(id.diagnostics.noise[3].channel, "xv");
}

// A three-way-only parameter on a four-way plant, and the reverse, is an InputError naming the
// key and the configuration; the three-way default parse is unchanged.
TEST(IdentifyFourWay, OtherConfigurationsParametersAreRefused) {
  const std::string dv = FailureOf(
      [] { ParseFreeParams({"bulk_modulus", "dead_volume"}, Configuration::kFourWay, "g.json"); });
  EXPECT_TRUE(Contains(dv, "--free: 'dead_volume' is a parameter of a \"three_way\" plant only"))
      << dv;
  EXPECT_TRUE(Contains(dv, "g.json is \"four_way\" (key 'configuration')")) << dv;
  const std::string lk =
      FailureOf([] { ParseFreeParams({"leakage"}, Configuration::kFourWay, "g.json"); });
  EXPECT_TRUE(Contains(lk, "did you mean 'leakage_internal'?")) << lk;
  const std::string ci = FailureOf([] { ParseFreeParams({"leakage_internal"}); });
  EXPECT_TRUE(Contains(ci, "a parameter of a \"four_way\" plant only")) << ci;
  EXPECT_EQ(ParseFreeParams({}).size(), DefaultFreeParams().size());
  // leakage_internal, dead_volume_a and dead_volume_b are four-way only.
  EXPECT_EQ(ParamsOf(Configuration::kThreeWay).size(), AllParams().size() - 3);
  const std::string dva =
      FailureOf([] { ParseFreeParams({"dead_volume_a"}, Configuration::kThreeWay, "g.json"); });
  EXPECT_TRUE(Contains(dva, "a parameter of a \"four_way\" plant only")) << dva;
  EXPECT_TRUE(Contains(dva, "did you mean 'dead_volume'?")) << dva;
  EXPECT_TRUE(Contains(dv, "did you mean 'dead_volume_a' or 'dead_volume_b'?")) << dv;
  EXPECT_EQ(ParseFreeParams({"dead_volume_a", "dead_volume_b"}, Configuration::kFourWay).size(),
            2u);
}

}  // namespace
}  // namespace hydtune
