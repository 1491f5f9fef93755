// Identification when the model is wrong, on logs from a generator written here,
// independently of models/hydtune/plant.h, with effects the model does not have: a bulk modulus
// that falls at low pressure, beta(p) = beta0 (1 - 0.5 exp(-p / 1 MPa)), and Stribeck friction.
// The guess is wrong in the mass (+10 % in the rig) and the valve (the rig's is 10 % slower).
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "core/log_data.h"
#include "identify/identify.h"

namespace hydtune {
namespace {

// The rig: a three-way valve on a single-rod cylinder, rod side at supply (as the paper's).
struct Rig {
  double A = 11.4e-4, a = 6.33e-4, L = 1.37, beta0 = 1e9, c = 1.2e-4, d = 55.4e-6;
  double m = 33.0, g = 9.81, b = 600.0, fc = 40.0, fs = 40.0, vs = 0.01, veps = 1e-3;
  double wv = 229.5, zv = 0.6, umax = 5e-3, plam = 1e4;
  double beta_drop = 0.5;  // of beta(p) at p = 0
  double Beta(double p) const { return beta0 * (1.0 - beta_drop * std::exp(-p / 1e6)); }
};

double Root(double dp, double plam) { return dp / std::pow(dp * dp + plam * plam, 0.25); }

// State (x, v, pc, xv, xv') under spool command u and supply ps.
std::array<double, 5> Field(const Rig& r, const std::array<double, 5>& s, double u, double ps) {
  const double x = s[0], v = s[1], pc = s[2], xv = s[3], xvd = s[4];
  const double q = r.c * std::max(xv + r.d, 0.0) * Root(ps - pc, r.plam) -
                   r.c * std::max(r.d - xv, 0.0) * Root(pc, r.plam);
  const double ff = r.b * v + (r.fc + r.fs * std::exp(-(v / r.vs) * (v / r.vs))) *
                                  std::tanh(v / r.veps);
  const double uc = std::clamp(u, -r.umax, r.umax);
  return {v, (pc * r.A - ps * r.a - ff + r.m * r.g) / r.m,
          r.Beta(pc) / (r.A * (x - r.L)) * (q - r.A * v), xvd,
          r.wv * r.wv * (uc - xv) - 2.0 * r.zv * r.wv * xvd};
}

// A 20 s closed-loop PD log at 1 kHz as a rig records it: steps and a multisine, a spool
// dither, supply ripple, sensor noise. Also returns the time average of beta(p_c), the constant
// bulk modulus that describes this log best.
LogData Generate(const Rig& r, unsigned seed, double* mean_beta) {
  constexpr double kT = 1e-3, kDuration = 20.0;
  constexpr int kSub = 20;
  const double pi = std::numbers::pi;
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n01(0.0, 1.0);
  auto ps_at = [&](double t) { return 10.342e6 + 0.15e6 * std::sin(2 * pi * 0.7 * t); };
  auto ref = [&](double t) {
    double x = r.L + 0.15 + (t > 4 ? 0.02 : 0.0) - (t > 12 ? 0.03 : 0.0);
    x += 5e-3 * std::sin(2 * pi * 0.7 * t) + 3e-3 * std::sin(2 * pi * 1.9 * t + 0.8) +
         2e-3 * std::sin(2 * pi * 4.3 * t + 1.6);
    return x;
  };
  auto dither = [&](double t) {
    return 1e-4 * std::sin(2 * pi * 23 * t) + 7e-5 * std::sin(2 * pi * 41 * t + 1.05) +
           5e-5 * std::sin(2 * pi * 67 * t + 2.1);
  };
  const double ps0 = ps_at(0.0);
  std::array<double, 5> s = {r.L + 0.15, 0.0, (ps0 * r.a - r.m * r.g) / r.A, 0.0, 0.0};
  LogData log;
  log.path = "generated";
  double xm_prev = s[0], v_f = 0.0, beta_sum = 0.0;
  for (int k = 0; k <= static_cast<int>(kDuration / kT); ++k) {
    const double t = k * kT;
    const double xm = s[0] + 5e-6 * n01(rng);
    const double vm = k == 0 ? 0.0 : (xm - xm_prev) / kT;
    v_f += 0.05 * (vm - v_f);  // a rig's filtered backward difference
    xm_prev = xm;
    const double u = 0.44 * (ref(t) - xm) - 0.0018 * v_f + dither(t);
    log.t.push_back(t);
    log.x.push_back(xm);
    log.xv.push_back(s[3] + 1e-6 * n01(rng));
    log.pc.push_back(s[2] + 2e4 * n01(rng));
    log.ps.push_back(ps_at(t) + 2e4 * n01(rng));
    log.u.push_back(u);
    log.line.push_back(k + 2);
    beta_sum += r.Beta(s[2]);
    const double h = kT / kSub;
    for (int j = 0; j < kSub; ++j) {  // RK4, command held over the sample
      const double tj = t + j * h;
      auto add = [](std::array<double, 5> y, const std::array<double, 5>& k, double f) {
        for (int i = 0; i < 5; ++i) y[i] += f * k[i];
        return y;
      };
      const auto k1 = Field(r, s, u, ps_at(tj));
      const auto k2 = Field(r, add(s, k1, h / 2), u, ps_at(tj + h / 2));
      const auto k3 = Field(r, add(s, k2, h / 2), u, ps_at(tj + h / 2));
      const auto k4 = Field(r, add(s, k3, h), u, ps_at(tj + h));
      for (int i = 0; i < 5; ++i) s[i] += h / 6 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]);
    }
  }
  *mean_beta = beta_sum / static_cast<double>(log.rows());
  return log;
}

// The guess: the paper's rig with beta +50 %, c +30 %, viscous 1000, no Coulomb or Stribeck,
// mass 30 kg and the valve at 255 rad/s.
PlantParams<double> Guess() {
  PlantParams<double> p;
  p.piston_area = 11.4e-4;
  p.annulus_area = 6.33e-4;
  p.retracted_length = 1.37;
  p.stroke = 0.3;
  p.supply_pressure = 10.342e6;
  p.bulk_modulus = 1.5e9;
  p.flow_coefficient = 1.56e-4;
  p.underlap = 55.4e-6;
  p.mass = 30.0;
  p.valve.natural_frequency = 255.0;
  p.valve.damping = 0.6;
  p.valve.spool_limit = 5e-3;
  p.friction.viscous = 1000.0;
  p.friction.coulomb = 0.0;
  return p;
}

const ParamEstimate& Estimate(const Identification& id, const std::string& key) {
  for (const ParamEstimate& p : id.params)
    if (p.key == key) return p;
  throw std::runtime_error("no estimate " + key);
}

bool Contains(const std::vector<std::string>& v, const std::string& s) {
  return std::find(v.begin(), v.end(), s) != v.end();
}

// The record behind a failure: the scores and --free auto's steps.
void Print(const Identification& id) {
  for (const ScoreTest& s : id.diagnostics.scores)
    std::printf("  score %-24s step %11.4g sigma %10.4g z %7.2f%s\n", s.key.c_str(), s.step,
                s.step_sigma, s.z, s.significant ? " significant" : "");
  for (const AutoStep& s : id.auto_steps) {
    std::printf("  auto: +%s (z %.2f) cost %.6g %s\n", s.added.c_str(), s.z, s.final_cost,
                s.consistent ? "consistent" : "");
    for (const std::string& w : s.rejected) std::printf("    rejected %s\n", w.c_str());
  }
  for (const std::string& w : id.diagnostics.warnings) std::printf("  %s\n", w.c_str());
}

class WrongModelTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { log_ = new LogData(Generate(Rig{}, 1301, &mean_beta_)); }
  static void TearDownTestSuite() { delete log_; }
  static LogData* log_;
  static double mean_beta_;
};
LogData* WrongModelTest::log_ = nullptr;
double WrongModelTest::mean_beta_ = 0.0;

// With the default free set the fit is flagged and the score tests name the wrong parameters.
TEST_F(WrongModelTest, DefaultFreeSetIsNotConsistentAndNamesTheWrongParameters) {
  const Identification id = Identify(Guess(), {*log_}, std::nullopt, IdentifyOptions{});
  const Diagnostics& d = id.diagnostics;
  Print(id);
  EXPECT_FALSE(d.consistent);
  ASSERT_FALSE(d.warnings.empty());
  EXPECT_NE(d.warnings.front().find("sigma covers the measurement noise only"),
            std::string::npos);
  EXPECT_TRUE(Contains(d.suggested_free, "mass"));
  EXPECT_TRUE(Contains(d.suggested_free, "valve.natural_frequency"));
  EXPECT_TRUE(Contains(d.suggested_free, "friction.stribeck"));
  EXPECT_GT(d.validation_nrmse, 3.0 * d.validation_noise_floor);
  // The score tests' one-step estimates point the right way.
  for (const ScoreTest& s : d.scores) {
    if (s.key == "mass") {
      EXPECT_GT(s.step, 0.0);
    } else if (s.key == "valve.natural_frequency") {
      EXPECT_LT(s.step, 0.0);
    } else if (s.key == "friction.stribeck") {
      EXPECT_GT(s.step, 0.0);
    }
  }
}

// --free auto frees what is wrong and then meets the accuracy asked of it. The truth for
// beta is the log's time average of beta(p_c), the best constant for these data.
TEST_F(WrongModelTest, FreeAutoRecoversTheParameters) {
  const Identification id = IdentifyAuto(Guess(), {*log_}, std::nullopt, IdentifyOptions{});
  Print(id);
  ASSERT_GE(id.auto_steps.size(), 2u);
  EXPECT_TRUE(Contains(id.free_keys, "mass"));
  EXPECT_TRUE(Contains(id.free_keys, "valve.natural_frequency"));
  const Rig rig;
  auto rel = [&](const std::string& k, double truth) {
    return std::abs(Estimate(id, k).value - truth) / truth;
  };
  auto z = [&](const std::string& k, double truth) {
    const ParamEstimate& e = Estimate(id, k);
    return (e.value - truth) / e.std;
  };
  EXPECT_LT(rel("bulk_modulus", mean_beta_), 0.03);
  EXPECT_LT(rel("flow_coefficient", rig.c), 0.01);
  EXPECT_LT(rel("mass", rig.m), 0.03);
  EXPECT_LT(rel("valve.natural_frequency", rig.wv), 0.02);
  EXPECT_LE(std::abs(z("bulk_modulus", mean_beta_)), 3.0);
  EXPECT_LE(std::abs(z("flow_coefficient", rig.c)), 3.0);
  EXPECT_LE(std::abs(z("mass", rig.m)), 3.0);
  std::printf("--free auto: %s after %zu steps; beta %.4g (truth %.4g, z %.2f), c %.4g (z %.2f), "
              "mass %.4g (z %.2f), w_v %.5g, Stribeck %.3g\n",
              id.auto_stop.c_str(), id.auto_steps.size(), Estimate(id, "bulk_modulus").value,
              mean_beta_, z("bulk_modulus", mean_beta_), Estimate(id, "flow_coefficient").value,
              z("flow_coefficient", rig.c), Estimate(id, "mass").value, z("mass", rig.m),
              Estimate(id, "valve.natural_frequency").value,
              Estimate(id, "friction.stribeck").value);
}

// One step of --free auto, cheap enough for the sanitizer suite (which leaves out the full run):
// the step adds the largest significant candidate it refitted, records it, and stops at the
// limit.
TEST_F(WrongModelTest, FreeAutoOneStepRecordsTheSequence) {
  IdentifyOptions o;
  o.max_auto_steps = 1;
  o.auto_trials = 1;
  const Identification start = Identify(Guess(), {*log_}, std::nullopt, o);
  const Identification id = IdentifyAuto(Guess(), {*log_}, std::nullopt, o);
  ASSERT_EQ(id.auto_steps.size(), 2u);
  ASSERT_FALSE(start.diagnostics.suggested_free.empty());
  EXPECT_EQ(id.auto_steps[1].added, start.diagnostics.suggested_free.front());
  EXPECT_EQ(id.auto_steps[1].tried.size(), 1u);
  EXPECT_EQ(id.free_keys.size(), DefaultFreeParams().size() + 1);
  EXPECT_EQ(id.free_keys.back(), id.auto_steps[1].added);
  EXPECT_NE(id.auto_stop.find("limit of 1"), std::string::npos) << id.auto_stop;
}

// A right model (the generator without beta(p) and Stribeck, with the guess's mass and valve)
// is consistent and no fixed parameter tests significant.
TEST(RightModelTest, ConsistentAndNothingSuggested) {
  Rig r;
  r.beta_drop = 0.0;
  r.fs = 0.0;
  r.m = 30.0;
  r.wv = 255.0;
  double mean_beta = 0.0;
  const LogData log = Generate(r, 1302, &mean_beta);
  const Identification id = Identify(Guess(), {log}, std::nullopt, IdentifyOptions{});
  const Diagnostics& d = id.diagnostics;
  for (const std::string& w : d.warnings) ADD_FAILURE() << w;
  EXPECT_TRUE(d.consistent);
  EXPECT_TRUE(d.suggested_free.empty());
  for (const NoiseRatio& n : d.noise) EXPECT_LT(n.ratio, 1.45) << n.channel;
  EXPECT_LT(d.validation_nrmse, 1.5 * d.validation_noise_floor);
  for (const ScoreTest& s : d.scores) EXPECT_LT(std::abs(s.z), 3.0) << s.key;
  EXPECT_LT(std::abs(Estimate(id, "bulk_modulus").value - 1e9) / 1e9, 0.01);
}

}  // namespace
}  // namespace hydtune
