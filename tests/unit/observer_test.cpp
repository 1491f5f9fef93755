// The output-feedback observer (EKF with a disturbance force) against the paper's plant simulated
// finely: convergence from a wrong start, velocity error under rig noise against a backward
// difference, the disturbance estimate under an unmodelled force, the exact Jacobian, and NaN
// measurements.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <vector>

#include "core/observer.h"
#include "hydtune/plant.h"
#include "hydtune/rk.h"

namespace hydtune {
namespace {

constexpr double kDt = 1e-3;  // 1 kHz
constexpr double kPi = 3.14159265358979323846;

struct Scenario {
  PlantParams<double> truth;      // the true plant
  double load = 0.0;              // unmodelled external force on the true load [N], along +x
  double load_time = 0.0;         // the load acts from this time on [s]
  State<double> initial{};        // the true initial state
  double null = 0.0;              // spool command's offset [m]
  double amplitude = 2e-4;        // spool sine [m]
  double frequency = 3.0;         // [Hz]
  double duration = 1.0;          // [s]
  bool noisy = false;             // the rig's sensor noise (ObserverConfig's defaults)
  std::uint64_t seed = 1;
};

// Per sample k (t = k dt): the posterior estimate's errors against the truth at t.
struct Trace {
  std::vector<double> t, v_err, xv_dot_err, pc_err, d, bd_err;  // bd: backward difference of x
};

Trace Simulate(const Scenario& sc, Observer& obs) {
  const ObserverConfig noise;  // the rig's noise is the observer's default measurement noise
  std::mt19937_64 rng(sc.seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  auto sense = [&](double value, double std) {
    return sc.noisy ? value + std * normal(rng) : value;
  };
  const double ps = sc.truth.supply_pressure;
  State<double> s = sc.initial;
  Trace tr;
  double x_prev = std::numeric_limits<double>::quiet_NaN();
  const int n = static_cast<int>(std::lround(sc.duration / kDt));
  for (int k = 0; k <= n; ++k) {
    const double t = k * kDt;
    const double x = sense(s[kX], noise.x_noise), pc = sense(s[kPc], noise.pc_noise),
                 xv = sense(s[kXv], noise.xv_noise);
    obs.Update(x, pc, xv, ps);
    const State<double> e = obs.state();
    tr.t.push_back(t);
    tr.v_err.push_back(e[kV] - s[kV]);
    tr.xv_dot_err.push_back(e[kXvDot] - s[kXvDot]);
    tr.pc_err.push_back(e[kPc] - s[kPc]);
    tr.d.push_back(obs.disturbance());
    tr.bd_err.push_back(k == 0 ? 0.0 : (x - x_prev) / kDt - s[kV]);
    x_prev = x;
    const double u = sc.null + sc.amplitude * std::sin(2.0 * kPi * sc.frequency * t);
    obs.Predict(u, ps, kDt);
    auto f = [&](double, const State<double>& y) {
      State<double> d = Derivatives(sc.truth, y, u, ps);
      if (t >= sc.load_time) d[kV] += sc.load / sc.truth.mass;
      return d;
    };
    s = Rk4Integrate(f, t, t + kDt, s, 50);
  }
  return tr;
}

Scenario MidStroke(const PlantParams<double>& p) {
  Scenario sc;
  sc.truth = p;
  sc.initial = Equilibrium(p, p.retracted_length + 0.15, p.supply_pressure);
  sc.null = sc.initial[kXv];
  return sc;
}

// The first time after which |e| stays below bound (end of trace if never).
double SettlingTime(const Trace& tr, const std::vector<double>& e, double bound) {
  double t = tr.t.back();
  for (std::size_t i = e.size(); i-- > 0;) {
    if (std::abs(e[i]) >= bound) break;
    t = tr.t[i];
  }
  return t;
}

double Rms(const Trace& tr, const std::vector<double>& e, double from) {
  double sum = 0.0;
  int n = 0;
  for (std::size_t i = 0; i < e.size(); ++i)
    if (tr.t[i] >= from) {
      sum += e[i] * e[i];
      ++n;
    }
  return std::sqrt(sum / n);
}

double MaxAbs(const Trace& tr, const std::vector<double>& e, double from) {
  double m = 0.0;
  for (std::size_t i = 0; i < e.size(); ++i)
    if (tr.t[i] >= from) m = std::max(m, std::abs(e[i]));
  return m;
}

// Noise-free measurements of the exact model: the filter still weighs them with the rig's noise.
TEST(Observer, ConvergesFromWrongInitialState) {
  const PlantParams<double> p;
  const Scenario sc = MidStroke(p);
  Observer obs(p, ObserverConfig{});
  State<double> wrong = sc.initial;
  wrong[kV] += 0.05;
  wrong[kPc] += 0.5e6;
  wrong[kXv] += 5e-5;
  wrong[kXvDot] += 0.01;
  obs.Reset(wrong, p.supply_pressure);
  const Trace tr = Simulate(sc, obs);
  const double tv = SettlingTime(tr, tr.v_err, 1e-5);
  const double txvd = SettlingTime(tr, tr.xv_dot_err, 1e-5);
  const double tpc = SettlingTime(tr, tr.pc_err, 100.0);
  const double td = SettlingTime(tr, tr.d, 0.1);
  std::printf("convergence: |v err| < 10 um/s after %.1f ms, |xv' err| < 10 um/s after %.1f ms, "
              "|pc err| < 100 Pa after %.1f ms, |d| < 0.1 N after %.1f ms\n",
              1e3 * tv, 1e3 * txvd, 1e3 * tpc, 1e3 * td);
  EXPECT_LT(tv, 0.05);
  EXPECT_LT(txvd, 0.05);
  EXPECT_LT(tpc, 0.05);
  EXPECT_LT(td, 0.05);  // true plant = model: no disturbance
}

// The velocity is as good as the trust in the pressure model: the defaults (pc_process 5e5
// Pa/sqrt(s)) tolerate a 10 % flow-coefficient error (next test) and gain about 3.4x over a
// backward difference; trusting the exact model (1e4) gains about 13x but fails under that error.
// Measured over seeds 1, 2, 3, 99, 20240611: 3.26..3.62x and 13.2..14.4x.
TEST(Observer, VelocityBeatsBackwardDifferenceUnderRigNoise) {
  const PlantParams<double> p;
  Scenario sc = MidStroke(p);
  sc.noisy = true;
  sc.seed = 20240611;
  for (double pc_process : {ObserverConfig{}.pc_process, 1e4}) {
    ObserverConfig c;
    c.pc_process = pc_process;
    Observer obs(p, c);
    obs.Reset(sc.initial, p.supply_pressure);
    const Trace tr = Simulate(sc, obs);
    const double rms_obs = Rms(tr, tr.v_err, 0.2), rms_bd = Rms(tr, tr.bd_err, 0.2);
    std::printf("pc_process %g: v RMS error over [0.2, 1] s: observer %.3g m/s, backward "
                "difference %.3g m/s, ratio %.2f; d RMS %.3g N\n",
                pc_process, rms_obs, rms_bd, rms_bd / rms_obs, Rms(tr, tr.d, 0.2));
    EXPECT_GT(rms_bd / rms_obs, pc_process == 1e4 ? 10.0 : 2.8) << pc_process;
  }
}

// The true flow coefficient 10 % below the model's: the defaults still beat the backward
// difference and keep d bounded (measured: ratio 2.56..2.79, max |d| 22..24 N).
TEST(Observer, DefaultsTolerateAFlowModelError) {
  const PlantParams<double> model;
  PlantParams<double> truth = model;
  truth.flow_coefficient *= 0.9;
  Scenario sc = MidStroke(truth);
  sc.noisy = true;
  sc.seed = 20240611;
  Observer obs(model, ObserverConfig{});
  obs.Reset(sc.initial, model.supply_pressure);
  const Trace tr = Simulate(sc, obs);
  const double rms_obs = Rms(tr, tr.v_err, 0.2), rms_bd = Rms(tr, tr.bd_err, 0.2);
  const double d_max = MaxAbs(tr, tr.d, 0.2);
  std::printf("flow -10 %%: v RMS observer %.3g m/s, backward difference %.3g m/s, ratio %.2f; "
              "max |d| %.3g N, pc RMS error %.3g Pa\n",
              rms_obs, rms_bd, rms_bd / rms_obs, d_max, Rms(tr, tr.pc_err, 0.2));
  EXPECT_GT(rms_bd / rms_obs, 2.2);
  EXPECT_LT(d_max, 40.0);
}

// A 200 N load step at 0.3 s, after the filter has settled (so P0 does not help).
TEST(Observer, DisturbanceConvergesToAnUnmodelledLoad) {
  const PlantParams<double> p;
  Scenario sc = MidStroke(p);
  sc.load = 200.0;  // N
  sc.load_time = 0.3;
  Observer obs(p, ObserverConfig{});
  obs.Reset(sc.initial, p.supply_pressure);
  const Trace tr = Simulate(sc, obs);
  std::vector<double> e(tr.d);
  for (double& v : e) v -= sc.load;
  const double t_settle = SettlingTime(tr, e, 10.0) - sc.load_time;
  const double t_fine = SettlingTime(tr, e, 1.0) - sc.load_time;
  const double worst = MaxAbs(tr, e, 0.5);
  std::printf("200 N load step: d within 10 N after %.1f ms, within 1 N after %.1f ms; "
              "max |d - load| over [0.5, 1] s %.3g N\n",
              1e3 * t_settle, 1e3 * t_fine, worst);
  EXPECT_LT(t_settle, 0.1);
  EXPECT_LT(worst, 1.0);
}

TEST(Observer, DisturbanceConvergesToAMassMismatchAtRest) {
  const PlantParams<double> model;
  PlantParams<double> truth = model;
  truth.mass = 1.1 * model.mass;  // holding: d = (m_true - m) g
  Scenario sc;
  sc.truth = truth;
  sc.initial = Equilibrium(truth, truth.retracted_length + 0.15, truth.supply_pressure);
  sc.null = sc.initial[kXv];
  sc.amplitude = 0.0;
  Observer obs(model, ObserverConfig{});
  obs.Reset(Equilibrium(model, model.retracted_length + 0.15, model.supply_pressure),
            model.supply_pressure);
  const Trace tr = Simulate(sc, obs);
  const double expected = (truth.mass - model.mass) * model.gravity;
  const double final_d = tr.d.back();
  std::printf("mass +10 %% at rest: d %.3f N, expected %.3f N\n", final_d, expected);
  EXPECT_NEAR(final_d, expected, 0.5);
}

TEST(Observer, TransitionMatchesFiniteDifferences) {
  const PlantParams<double> p;
  Observer obs(p, ObserverConfig{});
  State<double> s = Equilibrium(p, p.retracted_length + 0.1, p.supply_pressure);
  s[kV] = 0.03;
  s[kXv] += 1e-4;
  s[kXvDot] = 0.02;
  const double u = 3e-4, ps = p.supply_pressure;
  obs.Reset(s, ps, 40.0);
  const Observer::Vector z0 = obs.InternalState();
  obs.Predict(u, ps, kDt);
  const Observer::Matrix f = obs.Transition();
  Observer frozen(p, ObserverConfig{});
  frozen.FreezeCovariance(true);
  auto step = [&](const Observer::Vector& z) {
    frozen.SetInternalState(z);
    frozen.Predict(u, ps, kDt);
    return Observer::Vector(frozen.InternalState());
  };
  double worst = 0.0;  // nondimensional
  for (std::size_t j = 0; j < kObserverStateSize; ++j) {
    const double h = 1e-6 * kObserverScale[j];
    Observer::Vector zp = z0, zm = z0;
    zp[j] += h;
    zm[j] -= h;
    const Observer::Vector col = (step(zp) - step(zm)) / (2.0 * h);
    for (std::size_t i = 0; i < kObserverStateSize; ++i) {
      const double tol = 1e-5 * kObserverScale[i] / kObserverScale[j] + 1e-6 * std::abs(f(i, j));
      EXPECT_NEAR(f(i, j), col[i], tol) << i << "," << j;
      worst = std::max(worst, std::abs(f(i, j) - col[i]) * kObserverScale[j] / kObserverScale[i]);
    }
  }
  std::printf("max |F - central difference| %.3g (nondimensional, |F| up to order 1)\n", worst);
}

TEST(Observer, NanMeasurementIsRejectedWithoutPoisoningTheState) {
  const PlantParams<double> p;
  const Scenario sc = MidStroke(p);
  Observer obs(p, ObserverConfig{});
  obs.Reset(sc.initial, p.supply_pressure);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const auto& s = sc.initial;
  ASSERT_EQ(obs.Update(s[kX], s[kPc], s[kXv], p.supply_pressure), kObserverOk);
  obs.Predict(s[kXv], p.supply_pressure, kDt);
  const Observer::Vector z = obs.InternalState();
  const Observer::Vector pd = obs.CovarianceDiagonal();
  EXPECT_EQ(obs.Update(nan, s[kPc], s[kXv], p.supply_pressure), kObserverRejected);
  EXPECT_EQ(obs.Update(s[kX], nan, s[kXv], p.supply_pressure), kObserverRejected);
  EXPECT_EQ(obs.Update(s[kX], s[kPc], std::numeric_limits<double>::infinity(), p.supply_pressure),
            kObserverRejected);
  EXPECT_EQ(obs.Update(s[kX], s[kPc], s[kXv], nan), kObserverRejected);
  EXPECT_EQ(obs.Predict(nan, p.supply_pressure, kDt), kObserverRejected);
  EXPECT_EQ(obs.Predict(s[kXv], p.supply_pressure, nan), kObserverRejected);
  EXPECT_TRUE((obs.InternalState().array() == z.array()).all());
  EXPECT_TRUE((obs.CovarianceDiagonal().array() == pd.array()).all());
  // A non-finite p_s in Predict falls back to the last finite one.
  EXPECT_EQ(obs.Predict(s[kXv], nan, kDt), kObserverOk);
  EXPECT_TRUE(obs.InternalState().allFinite());
  EXPECT_TRUE(obs.Covariance().allFinite());
  EXPECT_EQ(obs.Update(s[kX], s[kPc], s[kXv], p.supply_pressure), kObserverOk);
  EXPECT_NEAR(obs.state()[kV], 0.0, 1e-6);
}

TEST(Observer, EstimateStaysInTheModelsDomain) {
  const PlantParams<double> p;
  Observer obs(p, ObserverConfig{});
  obs.Reset(Equilibrium(p, p.retracted_length + 0.15, p.supply_pressure), p.supply_pressure);
  // A rig fault reports x behind the retracted stop and an absurd pressure.
  const unsigned flags = obs.Update(p.retracted_length - 0.05, 1e9, 0.0, p.supply_pressure);
  EXPECT_TRUE(flags & kObserverClamped);
  EXPECT_GE(obs.state()[kX], p.retracted_length + obs.config().min_extension);
  EXPECT_LE(obs.state()[kPc], obs.config().pc_max);
  obs.Predict(0.0, p.supply_pressure, kDt);
  EXPECT_TRUE(obs.InternalState().allFinite());
}

TEST(Observer, FrozenGainIsTheCurrentGainAndHoldsTheCovariance) {
  const PlantParams<double> p;
  Observer obs(p, ObserverConfig{});
  const State<double> s = Equilibrium(p, p.retracted_length + 0.15, p.supply_pressure);
  obs.Reset(s, p.supply_pressure);
  for (int k = 0; k < 200; ++k) {
    obs.Update(s[kX], s[kPc], s[kXv], p.supply_pressure);
    obs.Predict(s[kXv], p.supply_pressure, kDt);
  }
  const Observer::Gain k = obs.KalmanGain();
  const Observer::Matrix pcov = obs.Covariance();
  obs.FreezeCovariance(true);
  EXPECT_TRUE((obs.KalmanGain().array() == k.array()).all());
  const Observer::Vector z = obs.InternalState();
  const Eigen::Vector3d y(s[kX] + 1e-5, s[kPc] + 2e3, s[kXv]);
  obs.Update(y[0], y[1], y[2], p.supply_pressure);  // z += K (y - H z)
  const Eigen::Vector3d innovation(y[0] - z[kX], y[1] - z[kPc], y[2] - z[kXv]);
  const Observer::Vector expected = z + k * innovation;
  for (std::size_t i = 0; i < kObserverStateSize; ++i)
    EXPECT_NEAR(obs.InternalState()[i], expected[i], 1e-12 * kObserverScale[i]) << i;
  obs.Predict(s[kXv], p.supply_pressure, kDt);
  EXPECT_TRUE((obs.Covariance().array() == pcov.array()).all());
}

TEST(Observer, ConfigValidationNamesTheProblem) {
  EXPECT_EQ(ValidateObserverConfig(ObserverConfig{}), "");
  ObserverConfig c;
  c.pc_noise = 0.0;
  EXPECT_NE(ValidateObserverConfig(c).find("pc_noise"), std::string::npos);
  c = {};
  c.substeps = 0;
  EXPECT_NE(ValidateObserverConfig(c).find("substeps"), std::string::npos);
  c = {};
  c.disturbance_process = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(ValidateObserverConfig(c).find("disturbance_process"), std::string::npos);
  EXPECT_THROW(Observer(PlantParams<double>{}, c), std::invalid_argument);
  c = {};
  c.friction_smoothing = -1e-3;
  EXPECT_NE(ValidateObserverConfig(c).find("friction_smoothing"), std::string::npos);
}

// friction_smoothing replaces the model's tanh width in the observer's own model only; 0 keeps
// the model's. Near rest the wider tanh gives the observer a much smaller friction slope.
TEST(Observer, FrictionSmoothingSetsTheObserversOwnWidth) {
  PlantParams<double> p;
  p.friction.coulomb = 40.0;
  p.friction.smoothing_velocity = 1e-3;
  ObserverConfig c;
  EXPECT_EQ(Observer(p, c).model().friction.smoothing_velocity, 1e-3);
  c.friction_smoothing = 0.05;
  const Observer wide(p, c);
  EXPECT_EQ(wide.model().friction.smoothing_velocity, 0.05);
  EXPECT_EQ(wide.model().friction.coulomb, 40.0);
  EXPECT_EQ(p.friction.smoothing_velocity, 1e-3);
}

}  // namespace
}  // namespace hydtune
