#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <stdlib.h>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "hydtune/plant.h"
#include "hydtune/rk.h"
#include "identify/equation_error.h"
#include "io/identified_plant.h"
#include "identify/identify.h"
#include "identify/output_error.h"
#include "core/errors.h"
#include "identify/savitzky_golay.h"
#include "io/log.h"

namespace hydtune {
namespace {

// FIPS 180-4 / NIST example vectors, including the two-block padding case (56 bytes).

// A cubic is reproduced exactly by an order-3 SG fit, at irregular times and at the record's
// ends, derivatives included.
TEST(SavitzkyGolayTest, ExactOnCubicWithIrregularSampling) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> jitter(0.5e-3, 1.5e-3);
  std::vector<double> t = {0.0}, y;
  for (int i = 1; i < 300; ++i) t.push_back(t.back() + jitter(rng));
  auto f = [](double s) { return 2.0 - 3.0 * s + 40.0 * s * s - 90.0 * s * s * s; };
  for (double s : t) y.push_back(f(s));
  const SgResult r = SavitzkyGolay(t, y, 7, 3);
  for (std::size_t i = 0; i < t.size(); ++i) {
    const double s = t[i];
    EXPECT_NEAR(r.value[i], f(s), 1e-9);
    EXPECT_NEAR(r.d1[i], -3.0 + 80.0 * s - 270.0 * s * s, 1e-6);
    EXPECT_NEAR(r.d2[i], 80.0 - 540.0 * s, 1e-3);
  }
}

TEST(SavitzkyGolayTest, SineDerivativesAndNoiseLevel) {
  const double w = 2 * std::numbers::pi * 5.0, sigma = 1e-3;
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, sigma);
  std::vector<double> t, y, clean;
  for (int i = 0; i < 4000; ++i) {
    t.push_back(i * 1e-3);
    clean.push_back(std::sin(w * t.back()));
    y.push_back(clean.back() + noise(rng));
  }
  const SgResult c = SavitzkyGolay(t, clean, 7, 3);
  for (std::size_t i = 20; i + 20 < t.size(); ++i)
    EXPECT_NEAR(c.d1[i], w * std::cos(w * t[i]), 2e-3 * w);
  // The leverage-corrected residual gives the noise level (4000 samples: ~2 % scatter).
  const SgResult n = SavitzkyGolay(t, y, 7, 3);
  EXPECT_NEAR(SgNoiseStd(y, n), sigma, 0.06 * sigma);
}

// Noise-free closed-loop data from the plant itself (PD on a multisine, dithered spool).
FitRecord SimulatedRecord(const PlantParams<double>& p, double duration) {
  FitRecord r;
  r.source = "simulated";
  State<double> y = Equilibrium(p, p.retracted_length + 0.15, p.supply_pressure);
  const double dt = 1e-3;
  const double two_pi = 2 * std::numbers::pi;
  for (int k = 0; k * dt < duration; ++k) {
    const double t = k * dt;
    const double ref = p.retracted_length + 0.15 + 0.01 * std::sin(two_pi * 0.7 * t) +
                       0.004 * std::sin(two_pi * 2.3 * t + 1.0);
    const double ps = p.supply_pressure + 1.5e5 * std::sin(two_pi * 0.7 * t);
    const double u = 0.44 * (ref - y[kX]) - 0.0018 * y[kV] + 1e-4 * std::sin(two_pi * 23 * t) +
                     7e-5 * std::sin(two_pi * 41 * t);
    r.t.push_back(t);
    r.x.push_back(y[kX]);
    r.xv.push_back(y[kXv]);
    r.pc.push_back(y[kPc]);
    r.ps.push_back(ps);
    r.u.push_back(u);
    auto f = [&](double tt, const State<double>& s) {
      return Derivatives(p, s, u, p.supply_pressure + 1.5e5 * std::sin(two_pi * 0.7 * tt));
    };
    y = Rk4Integrate(f, t, t + dt, y, 10);
  }
  return r;
}

PlantParams<double> TruePlant() {
  PlantParams<double> p;
  p.bulk_modulus = 1.0e9;
  p.flow_coefficient = 1.2e-4;
  p.friction.viscous = 600.0;
  p.friction.coulomb = 40.0;
  return p;
}

const std::vector<ParamId> kDefaultFree = {ParamId::kBulkModulus, ParamId::kFlowCoefficient,
                                           ParamId::kViscous, ParamId::kCoulomb};

// The equation-error start does not depend on the guess (linear least squares) and is close on
// noise-free data; beta is its weakest estimate (it enters only through -A x').
TEST(EquationErrorTest, NoiseFreeRecoversParametersFromAPoorGuess) {
  const PlantParams<double> truth = TruePlant();
  const FitRecord rec = SimulatedRecord(truth, 4.0);
  PlantParams<double> guess = truth;
  guess.bulk_modulus *= 1.5;
  guess.flow_coefficient *= 1.3;
  guess.friction.viscous = 1000.0;
  guess.friction.coulomb = 0.0;
  const EquationErrorResult r = EquationErrorFit({rec}, guess, kDefaultFree, {});
  EXPECT_NEAR(r.plant.flow_coefficient / truth.flow_coefficient, 1.0, 0.01);
  EXPECT_NEAR(r.plant.bulk_modulus / truth.bulk_modulus, 1.0, 0.10);
  // Friction is the loosest (measured: viscous +13 %, Coulomb -22 %): x'' from a 15 ms cubic
  // misses the dither's acceleration, and b and F_c are strongly correlated. It is a start only.
  EXPECT_NEAR(r.plant.friction.viscous / truth.friction.viscous, 1.0, 0.25);
  EXPECT_NEAR(r.plant.friction.coulomb / truth.friction.coulomb, 1.0, 0.40);
  // Another, worse guess gives the same estimates: the fit is linear in the unknowns.
  PlantParams<double> guess2 = guess;
  guess2.bulk_modulus = 3e8;
  guess2.flow_coefficient = 5e-4;
  const EquationErrorResult r2 = EquationErrorFit({rec}, guess2, kDefaultFree, {});
  EXPECT_NEAR(r2.plant.bulk_modulus / r.plant.bulk_modulus, 1.0, 1e-9);
  EXPECT_NEAR(r2.plant.flow_coefficient / r.plant.flow_coefficient, 1.0, 1e-9);
}

// Multiple shooting on noise-free data converges to the true values from 20-30 % off.
TEST(OutputErrorTest, NoiseFreeConvergesToTruth) {
  const PlantParams<double> truth = TruePlant();
  const FitRecord rec = SimulatedRecord(truth, 3.0);
  PlantParams<double> start = truth;
  start.bulk_modulus *= 1.3;
  start.flow_coefficient *= 0.8;
  start.friction.viscous *= 1.3;
  start.friction.coulomb *= 0.7;
  const OutputErrorResult r = OutputErrorFit({rec}, start, kDefaultFree, {});
  EXPECT_TRUE(r.converged) << r.termination;
  EXPECT_NEAR(r.plant.bulk_modulus / truth.bulk_modulus, 1.0, 2e-3);
  EXPECT_NEAR(r.plant.flow_coefficient / truth.flow_coefficient, 1.0, 1e-3);
  EXPECT_NEAR(r.plant.friction.viscous / truth.friction.viscous, 1.0, 1e-2);
  EXPECT_NEAR(r.plant.friction.coulomb / truth.friction.coulomb, 1.0, 3e-2);
  EXPECT_TRUE(r.covariance_ok);
}

// The valve's null offset and the p_c and p_s sensors' biases as free parameters: on noise-free
// data from a plant with a 5 um null offset, logged through sensors reading p_c 50 kPa high and
// p_s 30 kPa low, they come back from 0 with the default set (the biases are signed: no bound).
TEST(OutputErrorTest, NoiseFreeRecoversNullOffsetAndSensorBiases) {
  PlantParams<double> truth = TruePlant();
  truth.valve.null_offset = 5e-6;
  FitRecord rec = SimulatedRecord(truth, 3.0);
  for (double& p : rec.pc) p += 5e4;
  for (double& p : rec.ps) p -= 3e4;
  PlantParams<double> start = truth;
  start.valve.null_offset = 0.0;
  start.bulk_modulus *= 1.2;
  start.flow_coefficient *= 0.9;
  std::vector<ParamId> free = kDefaultFree;
  free.insert(free.end(), {ParamId::kNullOffset, ParamId::kPcBias, ParamId::kPsBias});
  const OutputErrorResult r = OutputErrorFit({rec}, start, free, {});
  EXPECT_TRUE(r.converged) << r.termination;
  EXPECT_NEAR(r.plant.valve.null_offset, 5e-6, 0.05e-6);
  EXPECT_NEAR(r.bias.pc, 5e4, 2e3);
  EXPECT_NEAR(r.bias.ps, -3e4, 3e3);
  EXPECT_NEAR(r.plant.bulk_modulus / truth.bulk_modulus, 1.0, 5e-3);
  EXPECT_NEAR(r.plant.flow_coefficient / truth.flow_coefficient, 1.0, 2e-3);
  // Held at 0, the biases leave the fit far from the data.
  std::vector<ParamId> no_bias = kDefaultFree;
  no_bias.push_back(ParamId::kNullOffset);
  const OutputErrorResult wrong = OutputErrorFit({rec}, start, no_bias, {});
  EXPECT_GT(wrong.pc.rms, 20.0 * r.pc.rms);
}

// The supply's measurement noise in the model of the data: with 10 kPa of noise on the logged
// p_s only (the plant driven by the true supply, every other channel exact), the residuals of a
// right model are that noise's response, and the fit's simulated response to a fresh draw of it
// (ChannelStats::supply_response) predicts their RMS; on a log with no p_s noise it is nil.
TEST(OutputErrorTest, SupplyNoiseResponsePredictsTheResiduals) {
  const PlantParams<double> truth = TruePlant();
  FitRecord rec = SimulatedRecord(truth, 3.0);
  const OutputErrorResult clean = OutputErrorFit({rec}, truth, kDefaultFree, {});
  EXPECT_LT(clean.pc.supply_response, 1.0);  // [Pa]: the smooth supply has no noise
  std::mt19937 rng(11);
  std::normal_distribution<double> noise(0.0, 1e4);
  for (double& p : rec.ps) p += noise(rng);
  const OutputErrorResult r = OutputErrorFit({rec}, truth, kDefaultFree, {});
  ASSERT_TRUE(r.converged) << r.termination;
  EXPECT_GT(r.pc.rms, 1e3);  // the supply noise shows in p_c
  EXPECT_NEAR(r.pc.supply_response / r.pc.rms, 1.0, 0.25);
  EXPECT_NEAR(r.x.supply_response / r.x.rms, 1.0, 0.35);
  EXPECT_GT(r.pc.expected_acf_sum, 0.5);  // the response is coloured, unlike sensor noise
}

// A fit Ceres cannot start (a 20 Hz log: RK4 at 2 substeps over 50 ms diverges) is a
// NumericalError in hydtune's words with the log time where the model left its domain, and
// nothing of Ceres or glog reaches stderr (it printed "WARNING: Logging before
// InitGoogleLogging()" and "trust_region_minimizer.cc:71] Terminating: ...").
TEST(OutputErrorTest, CeresFailureIsAHydtuneErrorWithoutGlogOutput) {
  const PlantParams<double> truth = TruePlant();
  const FitRecord fine = SimulatedRecord(truth, 10.0);
  FitRecord coarse;
  coarse.source = "coarse";
  for (std::size_t k = 0; k < fine.rows(); k += 50) {
    coarse.t.push_back(fine.t[k]);
    coarse.x.push_back(fine.x[k]);
    coarse.xv.push_back(fine.xv[k]);
    coarse.pc.push_back(fine.pc[k]);
    coarse.ps.push_back(fine.ps[k]);
    coarse.u.push_back(fine.u[k]);
  }
  ::testing::internal::CaptureStderr();
  std::string what;
  try {
    OutputErrorFit({coarse}, truth, kDefaultFree, {});
  } catch (const NumericalError& e) {
    what = e.what();
  }
  const std::string err = ::testing::internal::GetCapturedStderr();
  EXPECT_EQ(err, "");
  EXPECT_NE(what.find("identify: the output-error fit failed: "), std::string::npos) << what;
  EXPECT_NE(what.find("check the logs' units (--columns)"), std::string::npos) << what;
  EXPECT_NE(what.find("(at simulated t = "), std::string::npos) << what;
  EXPECT_EQ(what.find("Ceres"), std::string::npos) << what;
  EXPECT_EQ(what.find("Jacobian"), std::string::npos) << what;
}

// The same log in rig units (ms, mm, um, psi, a command logged in volts with gain and offset)
// through a column map gives the same estimates as the SI log.
TEST(IdentifyTest, RigUnitsThroughColumnMapGiveTheSameEstimates) {
  std::string dir = ::testing::TempDir() + "hydtune_identify_XXXXXX";
  ASSERT_NE(mkdtemp(dir.data()), nullptr);
  const PlantParams<double> truth = TruePlant();
  FitRecord rec = SimulatedRecord(truth, 4.0);
  std::mt19937 rng(11);
  std::normal_distribution<double> n(0.0, 1.0);
  for (std::size_t k = 0; k < rec.rows(); ++k) {
    rec.x[k] += 5e-6 * n(rng);
    rec.xv[k] += 1e-6 * n(rng);
    rec.pc[k] += 2e4 * n(rng);
    rec.ps[k] += 2e4 * n(rng);
  }
  const double psi = 6894.757293168361;
  {
    std::ofstream si(dir + "/si.csv"), rig(dir + "/rig.csv");
    si << "t,x,xv,pc,ps,u\n";
    rig << "time_ms,length_mm,spool_um,p_control_psi,p_supply_psi,cmd_V\n";
    char buf[512];
    for (std::size_t k = 0; k < rec.rows(); ++k) {
      std::snprintf(buf, sizeof buf, "%.17g,%.17g,%.17g,%.17g,%.17g,%.17g\n", rec.t[k], rec.x[k],
                    rec.xv[k], rec.pc[k], rec.ps[k], rec.u[k]);
      si << buf;
      // Command logged as volts: u [mm] = 0.5 V + 0.25.
      std::snprintf(buf, sizeof buf, "%.17g,%.17g,%.17g,%.17g,%.17g,%.17g\n", 1e3 * rec.t[k],
                    1e3 * rec.x[k], 1e6 * rec.xv[k], rec.pc[k] / psi, rec.ps[k] / psi,
                    (1e3 * rec.u[k] - 0.25) / 0.5);
      rig << buf;
    }
    std::ofstream map(dir + "/map.json");
    map << R"({"t": {"column": "time_ms", "unit": "ms"}, "x": {"column": "length_mm", "unit": "mm"},
      "xv": {"column": "spool_um", "unit": "um"}, "pc": {"column": "p_control_psi", "unit": "psi"},
      "ps": {"column": "p_supply_psi", "unit": "psi"},
      "u": {"column": "cmd_V", "unit": "mm", "gain": 0.5, "offset": 0.25}})";
  }
  PlantConfig guess;
  guess.name = "guess";
  guess.params = truth;
  guess.params.bulk_modulus *= 1.5;
  guess.params.flow_coefficient *= 1.3;
  const std::vector<LogData> si = {ReadLog(dir + "/si.csv", {}, &guess.params)};
  const std::vector<LogData> rig = {
      ReadLog(dir + "/rig.csv", LoadColumnMap(dir + "/map.json"), &guess.params)};
  const Identification a = Identify(guess.params, si, std::nullopt, {});
  const Identification b = Identify(guess.params, rig, std::nullopt, {});
  ASSERT_EQ(a.params.size(), b.params.size());
  for (std::size_t i = 0; i < a.params.size(); ++i) {
    if (!a.params[i].free) continue;
    // Unit conversion changes the data by rounding only: far below one sigma.
    EXPECT_NEAR(a.params[i].value, b.params[i].value, 1e-3 * a.params[i].std) << a.params[i].key;
    EXPECT_NEAR(a.params[i].std, b.params[i].std, 1e-3 * a.params[i].std) << a.params[i].key;
  }
  EXPECT_NEAR(a.plant.flow_coefficient / truth.flow_coefficient, 1.0, 0.03);
  EXPECT_NEAR(a.plant.bulk_modulus / truth.bulk_modulus, 1.0, 0.05);
  ASSERT_TRUE(a.validation.ok && b.validation.ok);
  EXPECT_NEAR(a.validation.replay.fit.x_nrmse_percent, b.validation.replay.fit.x_nrmse_percent,
              1e-3);
  std::system(("rm -rf '" + dir + "'").c_str());
}

// --skip-bad-rows: NaN, a repeated time and x <= L are dropped, the log is split there and the
// count is reported; without it the first bad row is an InputError naming file and line.
TEST(IdentifyTest, SkipBadRowsSplitsTheLog) {
  std::string dir = ::testing::TempDir() + "hydtune_identify_XXXXXX";
  ASSERT_NE(mkdtemp(dir.data()), nullptr);
  const PlantParams<double> truth = TruePlant();
  const FitRecord rec = SimulatedRecord(truth, 3.0);
  {
    std::ofstream f(dir + "/bad.csv");
    f << "t,x,xv,pc,ps,u\n";
    char buf[512];
    for (std::size_t k = 0; k < rec.rows(); ++k) {
      double t = rec.t[k], x = rec.x[k], pc = rec.pc[k];
      if (k == 500) pc = NAN;
      if (k == 1200) t = rec.t[k - 1];
      if (k == 1700) x = 1.0;  // below L = 1.37 m
      std::snprintf(buf, sizeof buf, "%.17g,%.17g,%.17g,%.17g,%.17g,%.17g\n", t, x, rec.xv[k],
                    pc, rec.ps[k], rec.u[k]);
      f << buf;
    }
  }
  PlantConfig guess;
  guess.name = "guess";
  guess.params = truth;
  guess.params.bulk_modulus *= 1.5;
  try {
    ReadLog(dir + "/bad.csv", {}, &guess.params);
    ADD_FAILURE() << "a NaN row was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("bad.csv:502"), std::string::npos) << e.what();
  }
  LogLimits skip;
  skip.skip_bad_rows = true;
  const IdentifyOptions o;
  const Identification r =
      Identify(guess.params, {ReadLog(dir + "/bad.csv", {}, &guess.params, skip)}, std::nullopt, o);
  // As identified.json records it.
  const Json log = IdentificationJson(Record(r, o, ""))["logs"][0];
  EXPECT_EQ(log["skipped_rows"], 3);
  EXPECT_EQ(log["rows"], rec.rows() - 3);
  EXPECT_EQ(log["pieces"], 4);  // all three bad rows lie in the fitted first 75 %
  EXPECT_NEAR(r.plant.bulk_modulus / truth.bulk_modulus, 1.0, 0.01);
  std::system(("rm -rf '" + dir + "'").c_str());
}

}  // namespace
}  // namespace hydtune
