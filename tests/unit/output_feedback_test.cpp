// Output feedback: the measurement contract (sensors "none", ReadsChannels, the refusal at
// t = 0), the PD's own velocity filter (Tustin, its phase lag), backstepping on an observer
// (tracking without velocity sensors, offset-free holding under an unmodelled load), the
// one-sample computation delay, the linearisation freeze, and the config-dependent gain names.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <memory>
#include <numbers>
#include <string>
#include <vector>

#include "core/backstepping.h"
#include "core/controller.h"
#include "core/controller_config.h"
#include "core/errors.h"
#include "core/observer.h"
#include "core/sensors.h"
#include "core/signals.h"
#include "core/simulate.h"
#include "io/controller_reader.h"
#include "io/plant_config.h"
#include "tune/stability.h"
#include "test_paths.h"

namespace hydtune {
namespace {

PlantParams<double> Paper() {
  return LoadPlantFile(hydtune::test::Source("/models/paper_rig.json")).params;
}

// The rig's sensors: noisy x, p_c, x_v; no velocity channels.
RunSettings SineRun(const PlantParams<double>& p, double amplitude, double hz, double duration,
                double start_offset = 0.0) {
  RunSettings s;
  s.duration = duration;
  s.sample_rate = 1000.0;
  s.integrator.substeps = 10;
  s.supply = MakeConstant(p.supply_pressure);
  const double x0 = p.retracted_length + 0.15;
  std::vector<std::unique_ptr<Signal>> terms;
  terms.push_back(MakeSine(amplitude, hz, 0.0, 0.0));
  terms.push_back(MakeConstant(x0));
  s.reference = MakeSum(std::move(terms));
  s.initial = Equilibrium(p, x0 + start_offset, p.supply_pressure);
  return s;
}

// RMS of x - ref over the second half.
double RmsError(const RunTrace& tr) {
  const std::size_t cx = tr.Column("x"), cr = tr.Column("ref");
  double se = 0.0;
  std::size_t n = 0;
  for (std::size_t i = tr.rows() / 2; i < tr.rows(); ++i, ++n)
    se += std::pow(tr.at(i, cx) - tr.at(i, cr), 2);
  return std::sqrt(se / n);
}

BacksteppingConfig ObserverLaw(const PlantParams<double>& model) {
  BacksteppingConfig c;
  c.model = model;
  c.observer = ObserverConfig{};
  return c;
}

// The committed tuned gains (tuned with measured velocities and noise-free sensors) on an
// observer: the paper's gains saturate under the rig's noise (k4, k5 and gamma4 amplify the
// x_v noise), the tuned ones do not.
BacksteppingConfig TunedObserverLaw(const PlantParams<double>& p) {
  const Json spec = {
      {"file", hydtune::test::Source("/experiments/tuned/tune_backstepping_ideal.controller.json")}};
  ControllerConfig c = ControllerConfigFromJson(ObjectReader(spec, "test", "controller"), p, ".");
  c.backstepping.observer = ObserverConfig{};
  return c.backstepping;
}

TEST(OutputFeedback, SensorsNoneGiveNaNAndTheOtherChannelsAsBefore) {
  const auto p = Paper();
  SensorsConfig with = RigSensors(), without = RigSensors();
  without.v.source = "true";
  without.xv_dot.source = "true";
  Sensors a(with, 7), b(without, 7);
  const State<double> y = Equilibrium(p, p.retracted_length + 0.1, p.supply_pressure);
  for (int k = 0; k < 5; ++k) {
    const Measurement ma = a.Measure(y, p.supply_pressure, 1e-3);
    const Measurement mb = b.Measure(y, p.supply_pressure, 1e-3);
    EXPECT_TRUE(std::isnan(ma.v));
    EXPECT_TRUE(std::isnan(ma.xv_dot));
    EXPECT_FALSE(std::isnan(mb.v));
    // "none" draws no noise, so x, p_c, x_v see the same sequence as the first channels of b
    // (b draws for v and xv_dot after them, so only the first sample is comparable).
    if (k == 0) {
      EXPECT_EQ(ma.x, mb.x);
      EXPECT_EQ(ma.pc, mb.pc);
      EXPECT_EQ(ma.xv, mb.xv);
    }
  }
  EXPECT_EQ(ProvidedChannels(with), 0u);
  EXPECT_EQ(ProvidedChannels(without), unsigned{kChannelV | kChannelXvDot});
}

TEST(OutputFeedback, ControllersDeclareTheChannelsTheyRead) {
  const auto p = Paper();
  BacksteppingConfig full;
  full.model = p;
  EXPECT_EQ(MakeBackstepping(full)->ReadsChannels(), unsigned{kChannelV | kChannelXvDot});
  EXPECT_EQ(MakeAdaptiveBackstepping(full, {})->ReadsChannels(),
            unsigned{kChannelV | kChannelXvDot});
  EXPECT_EQ(MakeBackstepping(ObserverLaw(p))->ReadsChannels(), 0u);
  EXPECT_EQ(MakeAdaptiveBackstepping(ObserverLaw(p), {})->ReadsChannels(), 0u);
  PdGains pd{0.1, 1e-4};
  EXPECT_EQ(MakePd(pd)->ReadsChannels(), unsigned{kChannelV});
  pd.velocity = PdVelocity::kFilter;
  EXPECT_EQ(MakePd(pd)->ReadsChannels(), 0u);
  EXPECT_EQ(MakeOpenLoop(MakeConstant(0.0))->ReadsChannels(), 0u);
}

TEST(OutputFeedback, ALawReadingAMissingChannelIsRefusedAtTimeZero) {
  const auto p = Paper();
  RunSettings s = SineRun(p, 0.01, 6.0, 0.1);
  s.sensors = RigSensors();
  BacksteppingConfig full;
  full.model = p;
  auto law = MakeBackstepping(full);
  try {
    SimulateRun(p, *law, s);
    FAIL() << "ran a backstepping law without v";
  } catch (const NumericalError& e) {
    const std::string w = e.what();
    EXPECT_EQ(e.time(), 0.0);
    EXPECT_NE(w.find("reads v and xv_dot"), std::string::npos) << w;
    EXPECT_NE(w.find("sensors.v.source \"none\""), std::string::npos) << w;
    EXPECT_NE(w.find("give it an \"observer\""), std::string::npos) << w;
  }
  s.sensors.xv_dot.source = "true";  // only v missing
  try {
    SimulateRun(p, *law, s);
    FAIL() << "ran a backstepping law without v";
  } catch (const NumericalError& e) {
    const std::string w = e.what();
    EXPECT_NE(w.find("reads v, which sensors.v.source \"none\" does not provide"),
              std::string::npos) << w;
  }
  auto pd = MakePd({0.1, 1e-4});
  try {
    SimulateRun(p, *pd, s);
    FAIL() << "ran a measured-velocity PD without v";
  } catch (const NumericalError& e) {
    EXPECT_NE(std::string(e.what()).find("\"velocity\": \"filter\""), std::string::npos)
        << e.what();
  }
  PdGains filtered{0.1, 1e-4};
  filtered.velocity = PdVelocity::kFilter;
  EXPECT_NO_THROW(SimulateRun(p, *MakePd(filtered), s));
  EXPECT_NO_THROW(SimulateRun(p, *MakeBackstepping(ObserverLaw(p)), s));
}

// The filter's response to x = A sin(w t) after the transient: its phase lag behind the true
// derivative is atan(w' tau), w' = (2/T) tan(w T / 2) (controller.h).
TEST(OutputFeedback, PdVelocityFilterIsTustinWithTheDocumentedPhaseLag) {
  const double T = 1e-3, A = 1e-3, w = 2.0 * std::numbers::pi * 6.0;
  for (double tau : {1e-3, 2e-3, 5e-3}) {
    PdGains g{0.0, 1.0};  // u = kd (ref' - v) with ref' = 0: u = -v
    g.velocity = PdVelocity::kFilter;
    g.velocity_filter = tau;
    auto pd = MakePd(g);
    pd->Reset();
    // Fit v_k = a sin(w t_k) + b cos(w t_k) over whole periods after 2 s.
    double ss = 0, sc = 0, cc = 0, vs = 0, vc = 0;
    for (int k = 0; k < 4000; ++k) {
      const double t = k * T;
      Measurement m;
      m.x = A * std::sin(w * t);
      const double v = -pd->Step(t, m, SignalSample{}, T);
      if (k < 2000) continue;
      const double s = std::sin(w * t), c = std::cos(w * t);
      ss += s * s;
      sc += s * c;
      cc += c * c;
      vs += v * s;
      vc += v * c;
    }
    const double det = ss * cc - sc * sc;
    const double a = (vs * cc - vc * sc) / det, b = (vc * ss - vs * sc) / det;
    // True derivative: A w cos(w t), phase +90 deg; the filter's: atan2(b, a).
    const double lag = std::numbers::pi / 2 - std::atan2(b, a);
    const double ww = 2.0 / T * std::tan(w * T / 2.0);
    EXPECT_NEAR(lag, std::atan(ww * tau), 1e-6) << tau;
    EXPECT_NEAR(std::hypot(a, b), A * ww / std::hypot(1.0, ww * tau), 1e-6 * A * w) << tau;
    std::printf("tau %.0f ms: phase lag at 6 Hz %.3f deg\n", 1e3 * tau, lag * 180 / std::numbers::pi);
  }
}

TEST(OutputFeedback, PdFilterStateRoundTripsThroughInternalState) {
  PdGains g{0.2, 1e-3};
  g.velocity = PdVelocity::kFilter;
  auto a = MakeController(ControllerConfig{"pd", g, nullptr, {}, {}, 1, {}, {}});
  a->Reset();
  SignalSample ref{};
  ref[0] = 1.5;
  Measurement m;
  m.xv = 1e-5;
  for (int k = 0; k < 10; ++k) {
    m.x = 1.5 + 1e-4 * k * k;
    a->Step(k * 1e-3, m, ref, 1e-3);
  }
  const std::vector<double> s = a->InternalState();
  ASSERT_EQ(s.size(), 3u);  // x_{k-1}, v_{k-1}, held command
  auto b = a->Clone();
  b->Reset();
  b->SetInternalState(s);
  m.x = 1.5 + 0.0123;
  EXPECT_EQ(a->Step(0.01, m, ref, 1e-3), b->Step(0.01, m, ref, 1e-3));
  EXPECT_EQ(a->InternalState(), b->InternalState());
}

TEST(OutputFeedback, ShiftReferenceIsExactForAFifthDegreePolynomial) {
  // r(t) = sum c_i t^i / i!: every derivative is a polynomial too.
  const double c[6] = {1.3, -0.2, 0.7, 3.0, -11.0, 40.0};
  auto eval = [&](double t) {
    SignalSample s{};
    for (int j = 0; j < 6; ++j)
      for (int i = j; i < 6; ++i) s[j] += c[i] * std::pow(t, i - j) / std::tgamma(i - j + 1);
    return s;
  };
  const SignalSample got = ShiftReference(eval(0.25), 1e-3), want = eval(0.251);
  for (int j = 0; j < 6; ++j) EXPECT_NEAR(got[j], want[j], 1e-12 * (1 + std::abs(want[j]))) << j;
}

// With computation_delay 1 the command applied over sample k is the one computed at k - 1.
TEST(OutputFeedback, ComputationDelayAppliesLastSamplesCommand) {
  const auto p = Paper();
  RunSettings s = SineRun(p, 0.01, 6.0, 0.3);
  s.sensors = RigSensors();
  PdGains pd{0.2, 1e-4};
  pd.velocity = PdVelocity::kFilter;
  std::vector<std::unique_ptr<Controller>> laws;
  laws.push_back(MakePd(pd, 1));
  laws.push_back(MakeBackstepping(ObserverLaw(p), 1));
  laws.push_back(MakeAdaptiveBackstepping(ObserverLaw(p), {}, 1));
  for (auto& law : laws) {
    const RunTrace tr = SimulateRun(p, *law, s);
    const std::size_t cc = tr.Column("u_computed"), cxv = tr.Column("xv");
    // The first sample applies the measured spool (the true one plus 0.1 um of noise).
    EXPECT_NEAR(tr.u_raw[0], tr.at(0, cxv), 1e-6) << law->type();
    long mismatches = 0;
    for (std::size_t k = 1; k < tr.rows(); ++k) mismatches += tr.u_raw[k] != tr.at(k - 1, cc);
    EXPECT_EQ(mismatches, 0) << law->type();
    // ... and the delayed command is not trivially the same as the undelayed one.
    double spread = 0.0;
    for (std::size_t k = 1; k < tr.rows(); ++k)
      spread = std::max(spread, std::abs(tr.at(k, cc) - tr.at(k - 1, cc)));
    EXPECT_GT(spread, 0.0) << law->type();
  }
}

// Without velocity sensors, under rig noise: the observer-based law (tuned gains) tracks the
// paper's 6 Hz sine about as well as the same law on the true velocities, and with one sample
// of computation delay still does (it predicts one sample ahead), where the law on the true
// velocities with the same delay limit-cycles.
TEST(OutputFeedback, ObserverLawTracksWithoutVelocitySensorsAndThroughADelay) {
  const auto p = Paper();
  RunSettings s = SineRun(p, 0.01, 6.0, 1.0);
  SensorsConfig truth;
  truth.x.noise = 1e-6;
  truth.pc.noise = 1e4;
  truth.xv.noise = 1e-7;
  s.sensors = truth;
  BacksteppingConfig full = TunedObserverLaw(p);
  full.observer.reset();
  const double measured = RmsError(SimulateRun(p, *MakeBackstepping(full), s));
  const double measured_delayed = RmsError(SimulateRun(p, *MakeBackstepping(full, 1), s));
  s.sensors = RigSensors();
  const BacksteppingConfig obs = TunedObserverLaw(p);
  const double observed = RmsError(SimulateRun(p, *MakeBackstepping(obs), s));
  const double observed_delayed = RmsError(SimulateRun(p, *MakeBackstepping(obs, 1), s));
  std::printf("6 Hz RMS error: true v %.3g m, observer %.3g m; 1-sample delay: true v %.3g m, "
              "observer %.3g m\n", measured, observed, measured_delayed, observed_delayed);
  EXPECT_LT(observed, 2.0 * measured);
  EXPECT_LT(observed_delayed, 2.0 * measured);
  EXPECT_LT(observed_delayed, 0.1 * measured_delayed);
}

// 10 kg of payload the law's model does not have: 98 N more weight (and more inertia). With
// disturbance compensation the hold is offset-free. Without it there is an offset (larger than
// the k1 balance alone, 98 N / k1 = 16 um: the unmodelled force also enters x3d' through the
// model's acceleration, which is not zero at the true rest).
TEST(OutputFeedback, DisturbanceCompensationHoldsOffsetFree) {
  const auto p = Paper();
  PlantParams<double> truth = p;
  truth.mass = 40.0;  // 10 kg of unmodelled payload: 98 N more weight, and more inertia
  RunSettings s = SineRun(truth, 0.0, 1.0, 2.0);
  s.sensors = RigSensors();
  BacksteppingConfig with = TunedObserverLaw(p), without = TunedObserverLaw(p);
  without.disturbance_compensation = false;
  const RunTrace a = SimulateRun(truth, *MakeBackstepping(with), s);
  const RunTrace b = SimulateRun(truth, *MakeBackstepping(without), s);
  auto mean_error = [](const RunTrace& tr) {
    const std::size_t cx = tr.Column("x"), cr = tr.Column("ref");
    double e = 0.0;
    std::size_t n = 0;
    for (std::size_t i = tr.rows() / 2; i < tr.rows(); ++i, ++n) e += tr.at(i, cx) - tr.at(i, cr);
    return e / n;
  };
  const double ea = mean_error(a), eb = mean_error(b);
  const double d_hat = a.at(a.rows() - 1, a.Column("d_hat"));
  std::printf("hold under 98 N: mean error %.3g m with compensation (d_hat %.1f N), %.3g m "
              "without\n", ea, d_hat, eb);
  const double load = (truth.mass - p.mass) * p.gravity;
  EXPECT_GT(eb, load / with.gains.k1);  // heavier: it sags along +x
  EXPECT_LT(std::abs(ea), 0.05 * eb);
  EXPECT_NEAR(d_hat, load, 0.05 * load);
}

TEST(OutputFeedback, InternalStateRoundTripsWithObserverAndDelay) {
  const auto p = Paper();
  for (bool adaptive : {false, true}) {
    BacksteppingConfig c = ObserverLaw(p);
    c.derivatives = DerivativeMode::kNumerical;
    auto a = adaptive ? MakeAdaptiveBackstepping(c, {}, 1) : MakeBackstepping(c, 1);
    a->FreezeForLinearization(true);  // so the clone's gain equals a's (covariance not in z)
    a->Reset();
    const State<double> y = Equilibrium(p, p.retracted_length + 0.15, p.supply_pressure);
    SignalSample ref{};
    ref[0] = y[kX] + 1e-4;
    const double nan = std::numeric_limits<double>::quiet_NaN();
    Measurement m{y[kX], nan, y[kPc], p.supply_pressure, y[kXv], nan};
    for (int k = 0; k < 20; ++k) a->Step(k * 1e-3, m, ref, 1e-3);
    const std::vector<double> z = a->InternalState();
    ASSERT_EQ(z.size(), 6u + kObserverStateSize - 2u + 1u);  // x_q, u_0 off
    auto b = a->Clone();
    b->Reset();
    b->SetInternalState(z);
    m.x += 2e-6;
    EXPECT_EQ(a->Step(0.02, m, ref, 1e-3), b->Step(0.02, m, ref, 1e-3)) << adaptive;
    EXPECT_EQ(a->InternalState(), b->InternalState()) << adaptive;
  }
}

// Frozen for linearisation: the adaptive estimates do not move, and the observer's gain is its
// steady-state one, whatever the number of settling steps.
TEST(OutputFeedback, FreezeStopsAdaptationAndFixesTheObserverGain) {
  const auto p = Paper();
  PlantParams<double> truth = p;
  truth.bulk_modulus *= 0.8;  // something to adapt to
  RunSettings s = SineRun(truth, 0.01, 6.0, 0.5);
  s.sensors = RigSensors();
  auto free_law = MakeAdaptiveBackstepping(ObserverLaw(p), {});
  auto frozen = free_law->Clone();
  frozen->FreezeForLinearization(true);
  const RunTrace tf = SimulateRun(truth, *free_law, s), tz = SimulateRun(truth, *frozen, s);
  const std::size_t c1 = tf.Column("theta1_hat");
  EXPECT_NE(tf.at(tf.rows() - 1, c1), tf.at(0, c1));  // adapts when free
  for (std::size_t k = 0; k < tz.rows(); ++k) ASSERT_EQ(tz.at(k, c1), tz.at(0, c1)) << k;

  // The frozen gain is the steady state of the covariance recursion at the point: running the
  // unfrozen filter long enough at rest reaches the same gain.
  const State<double> y = Equilibrium(p, p.retracted_length + 0.15, p.supply_pressure);
  Observer settled(p, ObserverConfig{}), run(p, ObserverConfig{});
  settled.Reset(y, p.supply_pressure);
  run.Reset(y, p.supply_pressure);
  ASSERT_TRUE(settled.SettleCovariance(y[kXv], p.supply_pressure, 1e-3));
  for (int k = 0; k < 20000; ++k) {
    run.Update(y[kX], y[kPc], y[kXv], p.supply_pressure);
    run.SetInternalState((Observer::Vector() << y[kX], 0, y[kPc], y[kXv], 0, 0, 0, 0).finished());
    run.Predict(y[kXv], p.supply_pressure, 1e-3);
    run.SetInternalState((Observer::Vector() << y[kX], 0, y[kPc], y[kXv], 0, 0, 0, 0).finished());
  }
  const Observer::Gain ks = settled.KalmanGain(), kr = run.KalmanGain();
  for (int i = 0; i < ks.rows(); ++i)
    for (int j = 0; j < ks.cols(); ++j)
      EXPECT_NEAR(ks(i, j), kr(i, j), 1e-6 * ks.cwiseAbs().col(j).maxCoeff()) << i << "," << j;
}

// The sampled-data check linearises the observer-based map (plant, observer z, held command)
// with the frozen steady-state gain: finite and stable at rest. The loop through the observer
// has more delay margin at the valve command than the same gains on measured velocities (the
// committed tune: 0.62 ms against 0.44 ms, so the 0.5 ms valve delay of
// tests/cases/output_feedback_paper_rig.json is inside it, barely), and the one-sample
// computation delay costs gain margin (2.19 -> 1.48).
TEST(OutputFeedback, StabilityCheckLinearisesTheObserverLoop) {
  const auto p = Paper();
  tune::StabilityOptions o;
  o.report_loop = true;
  BacksteppingConfig measured = TunedObserverLaw(p);
  measured.observer.reset();
  const tune::PointReport rm = tune::CheckEquilibrium(p, *MakeBackstepping(measured), 0.15,
                                                      1000.0, o, "rest, measured v");
  std::printf("measured v: radius %.4f, GM %.2f, DM %.2f ms\n", rm.spectral_radius,
              rm.gain_margin, 1e3 * rm.delay_margin_s);
  tune::PointReport r[2];
  for (int delay : {0, 1}) {
    auto law = MakeBackstepping(TunedObserverLaw(p), delay);
    law->FreezeForLinearization(true);
    r[delay] = tune::CheckEquilibrium(p, *law, 0.15, 1000.0, o, "rest");
    std::printf("observer, delay %d: radius %.4f, min damping %.3f, GM %.2f, DM %.2f ms\n",
                delay, r[delay].spectral_radius, r[delay].min_damping, r[delay].gain_margin,
                1e3 * r[delay].delay_margin_s);
    EXPECT_TRUE(r[delay].error.empty()) << r[delay].error;
    EXPECT_LT(r[delay].spectral_radius, 1.0) << delay;
    EXPECT_GT(r[delay].gain_margin, 1.3) << delay;
  }
  EXPECT_TRUE(rm.error.empty()) << rm.error;
  EXPECT_GT(r[0].delay_margin_s, 1.2 * rm.delay_margin_s);
  EXPECT_GT(r[0].delay_margin_s, 0.5e-3);
  EXPECT_LT(r[1].gain_margin, r[0].gain_margin);
}

TEST(OutputFeedback, RedoPredictEqualsAPredictWithTheOtherCommand) {
  const auto p = Paper();
  const State<double> y = Equilibrium(p, p.retracted_length + 0.15, p.supply_pressure);
  Observer a(p, ObserverConfig{});
  a.Reset(y, p.supply_pressure);
  a.Update(y[kX] + 1e-5, y[kPc], y[kXv], p.supply_pressure);
  Observer b = a;
  a.Predict(1e-4, p.supply_pressure, 1e-3);
  a.RedoPredict(-2e-4, p.supply_pressure, 1e-3);
  b.Predict(-2e-4, p.supply_pressure, 1e-3);
  EXPECT_TRUE((a.InternalState().array() == b.InternalState().array()).all());
  EXPECT_TRUE((a.Covariance().array() == b.Covariance().array()).all());
  Observer c(p, ObserverConfig{});
  EXPECT_EQ(c.RedoPredict(0.0, p.supply_pressure, 1e-3), unsigned{kObserverRejected});
}

TEST(OutputFeedback, GainNamesFollowTheConfiguredOptions) {
  ControllerConfig pd;
  pd.type = "pd";
  EXPECT_EQ(GainNames(pd), (std::vector<std::string>{"kp", "kd"}));
  EXPECT_EQ(GainByName(pd, "velocity_filter"), nullptr);
  pd.pd.velocity = PdVelocity::kFilter;
  EXPECT_EQ(GainNames(pd).back(), "velocity_filter");
  ASSERT_NE(GainByName(pd, "velocity_filter"), nullptr);
  *GainByName(pd, "velocity_filter") = 4e-3;
  EXPECT_EQ(pd.pd.velocity_filter, 4e-3);

  ControllerConfig bs;
  bs.type = "adaptive_backstepping";
  EXPECT_EQ(GainNames(bs), GainNames("adaptive_backstepping"));
  EXPECT_EQ(GainByName(bs, "observer.pc_process"), nullptr);
  bs.backstepping.observer = ObserverConfig{};
  const auto names = GainNames(bs);
  EXPECT_EQ(names.size(), GainNames("adaptive_backstepping").size() + 8);
  for (const auto& n : names) EXPECT_NE(GainByName(bs, n), nullptr) << n;
  *GainByName(bs, "observer.disturbance_process") = 77.0;
  EXPECT_EQ(bs.backstepping.observer->disturbance_process, 77.0);
}

// The JSON keys: observer (with units), disturbance_compensation, friction_smoothing,
// velocity/velocity_filter and computation_delay; misuse is an InputError naming the key.
TEST(OutputFeedback, ReaderKeys) {
  const auto p = Paper();
  const Json bs = Json::parse(R"({"type": "backstepping", "computation_delay": 1,
      "friction_smoothing": "20 mm/s", "disturbance_compensation": false,
      "observer": {"x_noise": "2 um", "pc_noise": "20 kPa", "pc_process": 1e5, "substeps": 3}})");
  const ControllerConfig c = ControllerConfigFromJson(ObjectReader(bs, "f.json", "controller"), p, ".");
  EXPECT_EQ(c.computation_delay, 1);
  EXPECT_DOUBLE_EQ(c.backstepping.friction_smoothing, 0.02);
  EXPECT_FALSE(c.backstepping.disturbance_compensation);
  ASSERT_TRUE(c.backstepping.observer.has_value());
  EXPECT_DOUBLE_EQ(c.backstepping.observer->x_noise, 2e-6);
  EXPECT_DOUBLE_EQ(c.backstepping.observer->pc_noise, 2e4);
  EXPECT_EQ(c.backstepping.observer->pc_process, 1e5);
  EXPECT_EQ(c.backstepping.observer->substeps, 3);
  const Json pd = Json::parse(R"({"type": "pd", "kp": 0.1, "velocity": "filter", "velocity_filter": "3 ms"})");
  const ControllerConfig d = ControllerConfigFromJson(ObjectReader(pd, "f.json", "controller"), p, ".");
  EXPECT_EQ(d.pd.velocity, PdVelocity::kFilter);
  EXPECT_DOUBLE_EQ(d.pd.velocity_filter, 3e-3);
  for (const char* bad : {R"({"type": "pd", "velocity_filter": "3 ms"})",
                          R"({"type": "pd", "computation_delay": 2})",
                          R"({"type": "backstepping", "disturbance_compensation": true})",
                          R"({"type": "backstepping", "observer": {"x_noise": 0}})",
                          R"({"type": "backstepping", "observer": {"typo": 1}})"}) {
    EXPECT_THROW(ControllerConfigFromJson(ObjectReader(Json::parse(bad), "f.json", "controller"),
                                          p, "."),
                 InputError)
        << bad;
  }
}

}  // namespace
}  // namespace hydtune
