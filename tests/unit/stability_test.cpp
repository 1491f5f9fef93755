// The sampled-data stability check agrees with simulation (experiments/hold_still.json, PD
// past its stability limit) and its mode summary is right on a known matrix.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>

#include "core/backstepping.h"
#include "core/controller.h"
#include "core/errors.h"
#include "core/metrics.h"
#include "core/sensors.h"
#include "io/plant_config.h"
#include "core/signals.h"
#include "core/simulate.h"
#include "tune/stability.h"
#include "test_paths.h"

namespace hydtune::tune {
namespace {

PlantParams<double> Paper() {
  return LoadPlantFile(hydtune::test::Source("/models/paper_rig.json")).params;
}

std::unique_ptr<Controller> PaperBackstepping(const PlantParams<double>& p,
                                              DerivativeMode mode = DerivativeMode::kAnalytic) {
  BacksteppingConfig c;
  c.model = p;
  c.derivatives = mode;
  return MakeBackstepping(c);
}

std::unique_ptr<Signal> Sine(const PlantParams<double>& p, double hz) {
  std::vector<std::unique_ptr<Signal>> t;
  t.push_back(MakeSine(0.01, hz, 0.0, 0.0));
  t.push_back(MakeConstant(p.retracted_length + 0.15));
  return MakeSum(std::move(t));
}

// Holding still from 1 mm away, 2 s, metrics over the second half; exact sensors unless given.
RunMetrics HoldStill(const PlantParams<double>& p, Controller& c, double ext, double rate,
                     const SensorsConfig& sensors = {}) {
  RunSettings s;
  s.sensors = sensors;
  s.duration = 2.0;
  s.sample_rate = rate;
  s.integrator.substeps = 4;
  s.supply = MakeConstant(p.supply_pressure);
  s.reference = MakeConstant(p.retracted_length + ext);
  s.initial = Equilibrium(p, p.retracted_length + ext + 1e-3, p.supply_pressure);
  const RunTrace tr = SimulateRun(p, c, s);
  return ComputeMetrics("hold", tr, p, s, std::nullopt);
}

// The damping criterion: the check's judgement of the paper's comparisons, which are about
// stability and not robustness (the default, margins, fails most of them on the delay margin).
StabilityOptions Damping() {
  StabilityOptions o;
  o.criterion = Criterion::kDamping;
  return o;
}

void Print(const PointReport& r) {
  std::printf("%-28s radius %.6f  min zeta %.4f  GM %.3g  DM %.3g s  pass %d %s\n",
              r.name.c_str(), r.spectral_radius, r.min_damping, r.gain_margin, r.delay_margin_s,
              r.pass, r.error.c_str());
}

TEST(Stability, ModeSummaryOfAKnownMatrix) {
  const double r = 0.9, w = 0.3;
  const std::vector<double> J = {r * std::cos(w), -r * std::sin(w), r * std::sin(w),
                                 r * std::cos(w)};
  const ModeSummary m = SummarizeModes(J, 2, 1e-3);
  EXPECT_NEAR(m.radius, r, 1e-12);
  EXPECT_NEAR(m.min_damping, -std::log(r) / std::hypot(std::log(r), w), 1e-12);
  // A real negative eigenvalue (Nyquist oscillation) is poorly damped even inside the circle.
  const ModeSummary n = SummarizeModes({-0.95}, 1, 1e-3);
  EXPECT_LT(n.min_damping, 0.02);
}

// Integrator loop x+ = x + T u, u = -k x: L(z) = kT / (z - 1). Closed-loop pole 1 - kT, so
// GM = 2 / (kT); |L| = 1 at theta_c = 2 asin(kT / 2) with phase -(pi/2 + theta_c/2).
TEST(Stability, LoopMarginsOfAnIntegratorLoop) {
  const double T = 1e-3, k = 100.0, kT = k * T;
  const LoopMargins m = ComputeLoopMargins({1.0}, {T}, {-k}, 1, T);
  const double thc = 2.0 * std::asin(kT / 2.0);
  const double pm = 90.0 - thc / 2.0 * 180.0 / std::numbers::pi;
  EXPECT_NEAR(m.gain_margin, 2.0 / kT, 1e-3 * 2.0 / kT);
  EXPECT_NEAR(m.phase_margin_deg, pm, 1e-3 * pm);
  EXPECT_NEAR(m.crossover_rad_s, thc / T, 1e-3 * thc / T);
  EXPECT_NEAR(m.delay_margin_s, (pm * std::numbers::pi / 180.0) / (thc / T), 1e-3 * T);
  // |1 + L| is smallest at theta = pi: 1 - kT/2.
  EXPECT_NEAR(m.modulus_margin, 1.0 - kT / 2.0, 1e-4);
  // Past the limit (kT = 2.5): |L(-1)| = 1.25, a factor 1.25 from -1.
  EXPECT_NEAR(ComputeLoopMargins({1.0}, {T}, {-2.5 / T}, 1, T).gain_margin, 1.25, 1e-9);
}

// Paper simulation gains, exact derivatives, holding still in the underlap: a limit
// cycle at 1 kHz, settles at 5 kHz (experiments/hold_still.json reproduces both).
TEST(Stability, HoldingStillFailsAt1kHzAndPassesAt5kHz) {
  const auto p = Paper();
  auto c = PaperBackstepping(p);
  const StabilityOptions o = Damping();
  const PointReport r1 = CheckEquilibrium(p, *c, 0.15, 1000.0, o, "hold 1 kHz");
  const PointReport r2 = CheckEquilibrium(p, *c, 0.15, 2000.0, o, "hold 2 kHz");
  const PointReport r5 = CheckEquilibrium(p, *c, 0.15, 5000.0, o, "hold 5 kHz");
  Print(r1);
  Print(r2);
  Print(r5);
  EXPECT_TRUE(r1.error.empty()) << r1.error;
  EXPECT_FALSE(r1.pass);
  EXPECT_GT(r1.violation(), 0.0);
  EXPECT_FALSE(r2.pass);
  EXPECT_TRUE(r5.pass) << r5.error;
  EXPECT_LT(r5.violation(), 0.0);
  // Across the stroke at 5 kHz: near full retraction (small volume, stiffer oil column) the
  // check fails, and the simulation agrees (the spool saturates); far out it passes.
  EXPECT_TRUE(CheckEquilibrium(p, *c, 0.25, 5000.0, o, "").pass);
  EXPECT_FALSE(CheckEquilibrium(p, *c, 0.03, 5000.0, o, "").pass);
  EXPECT_GT(HoldStill(p, *c, 0.03, 5000.0).saturation_fraction, 0.5);
  EXPECT_LT(HoldStill(p, *c, 0.15, 5000.0).residual_motion_m, 1e-5);
  EXPECT_GT(HoldStill(p, *c, 0.15, 1000.0).residual_motion_m, 1e-4);
  // Stable at 5 kHz, but not robust: the default criterion fails it on a delay margin below
  // one sample (0.2 ms), and an unstable loop (1 kHz) has no margins at all.
  const PointReport m5 = CheckEquilibrium(p, *c, 0.15, 5000.0, StabilityOptions{}, "");
  EXPECT_FALSE(m5.pass);
  EXPECT_LT(m5.delay_margin_s, 2e-4);
  EXPECT_GT(m5.gain_margin, 2.0);
  const PointReport m1 = CheckEquilibrium(p, *c, 0.15, 1000.0, StabilityOptions{}, "");
  EXPECT_FALSE(m1.pass);
  EXPECT_TRUE(std::isnan(m1.delay_margin_s));
  EXPECT_TRUE(std::isnan(m1.phase_margin_deg));
}

// valve.delay becomes delay states of the sampled map. The undelayed loop's delay margin
// predicts where an added valve delay destabilises it, and simulation with that delay agrees
// on both sides.
TEST(Stability, ValveDelayStatesAgreeWithTheDelayMarginAndSimulation) {
  const auto p = Paper();
  auto c = PaperBackstepping(p);
  const StabilityOptions o = Damping();
  const double rate = 5000.0;
  const PointReport r0 = CheckEquilibrium(p, *c, 0.15, rate, StabilityOptions{}, "no delay");
  Print(r0);
  ASSERT_TRUE(std::isfinite(r0.delay_margin_s));
  for (double f : {0.6, 1.6}) {
    auto q = p;
    q.valve.delay = f * r0.delay_margin_s;
    const PointReport r = CheckEquilibrium(q, *c, 0.15, rate, o, "delayed");
    Print(r);
    EXPECT_TRUE(r.error.empty()) << r.error;
    // A fractional delay: its whole samples plus one state switched within the sample.
    EXPECT_EQ(r.delay_states, static_cast<int>(std::floor(q.valve.delay * rate)) + 1);
    const RunMetrics m = HoldStill(q, *c, 0.15, rate);
    std::printf("  delay %.3g ms: residual motion %.3g m, saturated %.3g\n", 1e3 * q.valve.delay,
                m.residual_motion_m, m.saturation_fraction);
    if (f < 1.0) {
      EXPECT_LT(r.spectral_radius, 1.0);
      EXPECT_LT(m.residual_motion_m, 1e-6);
      EXPECT_LT(m.saturation_fraction, 0.01);
    } else {
      // A limit cycle: the spool bangs between its limits (the smooth law keeps the position
      // cycle to micrometres).
      EXPECT_GT(r.spectral_radius, 1.0);
      EXPECT_GT(m.saturation_fraction, 0.3);
    }
  }
  // Longer than a sample: whole-sample states plus the fractional one.
  auto q = p;
  q.valve.delay = 2.5 / rate;
  EXPECT_EQ(CheckEquilibrium(q, *c, 0.15, rate, o, "").delay_states, 3);
  q.valve.delay = 2.0 / rate;
  EXPECT_EQ(CheckEquilibrium(q, *c, 0.15, rate, o, "").delay_states, 2);
}

// The check agrees with a rig-like simulation in both directions, for an observer law on what a
// rig measures with an unmodelled 0.5 ms valve delay: the gains of the first worked-example tune
// (tuned on true velocities at 0.05-0.25 m) hold still at mid-stroke, where the check finds the
// loop stable; 2 cm from full retraction with a valve 20 % faster and 10 % more mass the check
// finds it unstable, and the simulation saturates the spool.
TEST(Stability, ObserverLawCheckAgreesWithRigSimulationAcrossTheStroke) {
  const auto p = Paper();
  BacksteppingConfig bc;
  bc.model = p;
  bc.gains.k1 = 6.2146e6;
  bc.gains.k2 = 9046.9;
  bc.gains.k3 = 135.59;
  bc.gains.k4 = 996.44;
  bc.gains.k5 = 314.90;
  bc.gains.gamma4 = 5.9907e11;
  bc.gains.gamma5 = 4.4872e7;
  bc.observer = ObserverConfig{};
  auto c = MakeBackstepping(bc);
  auto q = p;
  q.valve.delay = 5e-4;
  const PointReport mid = CheckEquilibrium(q, *c, 0.15, 1000.0, Damping(), "mid");
  const RunMetrics hm = HoldStill(q, *c, 0.15, 1000.0, RigSensors());
  auto end = q;
  end.valve.natural_frequency *= 1.2;
  end.mass *= 1.1;
  const PointReport low = CheckEquilibrium(end, *c, 0.02, 1000.0, Damping(), "2 cm");
  // Unstable there: it limit-cycles or runs into the retracted end (a NumericalError).
  std::string low_run = "held";
  try {
    const RunMetrics hl = HoldStill(end, *c, 0.02, 1000.0, RigSensors());
    if (hl.saturation_fraction > 0.1 || hl.residual_motion_m > 1e-3) low_run = "limit cycle";
  } catch (const NumericalError& e) {
    low_run = e.what();
  }
  Print(mid);
  Print(low);
  std::printf("  mid: residual %.3g m, saturated %.3g; 2 cm: %s\n", hm.residual_motion_m,
              hm.saturation_fraction, low_run.c_str());
  EXPECT_LT(mid.spectral_radius, 1.0);
  EXPECT_LT(hm.residual_motion_m, 2e-5);
  EXPECT_LT(hm.saturation_fraction, 0.01);
  EXPECT_GT(low.spectral_radius, 1.0);
  EXPECT_NE(low_run, "held");
}

// Output feedback: an observer-based law reads no velocity channel, so the check gives it NaN
// there (as the runtime does) and linearises the observer with the law; a law reading v is
// refused nothing and gets the true v.
TEST(Stability, ObserverLawIsLinearisedOnWhatTheRigMeasures) {
  const auto p = Paper();
  BacksteppingConfig bc;
  bc.model = p;
  bc.observer = ObserverConfig{};
  auto c = MakeBackstepping(bc);
  ASSERT_EQ(c->ReadsChannels(), 0u);
  const PointReport r = CheckEquilibrium(p, *c, 0.15, 5000.0, Damping(), "observer 5 kHz");
  Print(r);
  EXPECT_TRUE(r.error.empty()) << r.error;
  EXPECT_TRUE(std::isfinite(r.spectral_radius));
  // The observer's estimate is part of the map: more states than the state-feedback law's.
  auto sf = PaperBackstepping(p);
  EXPECT_GT(c->InternalState().size(), sf->InternalState().size());
}

TEST(Stability, AdaptiveEstimatesAreFrozen) {
  const auto p = Paper();
  BacksteppingConfig bc;
  bc.model = p;
  auto a = MakeAdaptiveBackstepping(bc, AdaptiveConfig{});
  auto b = MakeBackstepping(bc);
  const StabilityOptions o = Damping();
  const PointReport ra = CheckEquilibrium(p, *a, 0.15, 5000.0, o, "adaptive 5 kHz");
  const PointReport rb = CheckEquilibrium(p, *b, 0.15, 5000.0, o, "backstepping 5 kHz");
  Print(ra);
  EXPECT_TRUE(ra.pass);
  EXPECT_NEAR(ra.spectral_radius, rb.spectral_radius, 1e-9);
}

// A parameter corner moves the equilibrium (the law's model is nominal); Newton still finds it.
TEST(Stability, ParameterCornerEquilibrium) {
  const auto p = Paper();
  auto c = PaperBackstepping(p);
  auto corner = p;
  corner.mass *= 1.5;
  corner.bulk_modulus *= 0.7;
  const PointReport r = CheckEquilibrium(corner, *c, 0.15, 5000.0, Damping(), "corner");
  Print(r);
  EXPECT_TRUE(r.error.empty()) << r.error;
  EXPECT_TRUE(r.pass);
}

// PD at 1 kHz holding still: a slow pure-P PD passes and settles; fig. 2's grid optimum (tuned
// on the sine only) and a gain past the stability limit fail, and the simulation agrees.
TEST(Stability, PdPastItsLimitIsInfeasible) {
  const auto p = Paper();
  const StabilityOptions o = Damping();
  auto slow = MakePd({0.2, 0.0});
  auto grid = MakePd({0.44, 1.78e-3});
  auto bad = MakePd({40.0, 0.0});
  const PointReport rs = CheckEquilibrium(p, *slow, 0.15, 1000.0, o, "pd kp 0.2");
  const PointReport rg = CheckEquilibrium(p, *grid, 0.15, 1000.0, o, "pd grid optimum");
  const PointReport rb = CheckEquilibrium(p, *bad, 0.15, 1000.0, o, "pd kp 40");
  Print(rs);
  Print(rg);
  Print(rb);
  EXPECT_TRUE(rs.pass);
  EXPECT_LT(HoldStill(p, *slow, 0.15, 1000.0).residual_motion_m, 1e-5);
  EXPECT_FALSE(rg.pass);
  EXPECT_GT(HoldStill(p, *grid, 0.15, 1000.0).residual_motion_m, 1e-4);
  EXPECT_FALSE(rb.pass);
  EXPECT_TRUE(rb.error.empty()) << rb.error;
  EXPECT_GT(rb.spectral_radius, 1.0);
  // The simulation diverges: it runs into the end stop.
  EXPECT_THROW(HoldStill(p, *bad, 0.15, 1000.0), NumericalError);
}

// Margins at the valve command, the criterion for PD: the plant's own hydraulic mode is under-
// damped, and output feedback without pressure cannot lift it over a damping floor.
TEST(Stability, PdMarginsAtTheValveCommand) {
  const auto p = Paper();
  StabilityOptions o;
  o.criterion = Criterion::kMargins;
  auto slow = MakePd({0.08, 0.0});
  auto fast = MakePd({0.2, 0.0});
  auto grid = MakePd({0.44, 1.78e-3});
  auto bad = MakePd({40.0, 0.0});
  auto margins = [&](const Controller& k, double ext) {
    const PointReport r = CheckEquilibrium(p, k, ext, 1000.0, o, "pd margins");
    Print(r);
    std::printf("  GM %.3f  PM %.2f deg  DM %.4g s  wc %.4g rad/s  MM %.3f\n", r.gain_margin,
                r.phase_margin_deg, r.delay_margin_s, r.crossover_rad_s, r.modulus_margin);
    EXPECT_TRUE(r.has_loop);
    return r;
  };
  // A slow P passes across the stroke, though the damping floor fails it near full retraction
  // (the plant's own hydraulic mode, stiffest there: zeta 0.058).
  for (double ext : {0.05, 0.15, 0.25}) EXPECT_TRUE(margins(*slow, ext).pass);
  EXPECT_FALSE(CheckEquilibrium(p, *slow, 0.05, 1000.0, Damping(), "").pass);
  // kp 0.2 passes the damping floor at mid-stroke but has under 6 dB of gain margin there:
  // closed-loop stable (PdPastItsLimitIsInfeasible), not robust.
  const PointReport rf = margins(*fast, 0.15);
  EXPECT_FALSE(rf.pass);
  EXPECT_GT(rf.gain_margin, 1.0);
  EXPECT_LT(rf.gain_margin, 2.0);
  // Unstable gains fail by the radius whatever the margins say.
  EXPECT_FALSE(margins(*grid, 0.15).pass);
  const PointReport rb = margins(*bad, 0.15);
  EXPECT_FALSE(rb.pass);
  EXPECT_LT(rb.radius_margin, 0.0);
  EXPECT_TRUE(std::isnan(rb.gain_margin));  // unstable: no margins
  EXPECT_GT(rb.violation(), 0.0);
}

// Moving: 6 Hz tracks at 1 kHz, 2 Hz saturates; alpha-beta derivatives at 1 kHz fail
// (docs/reproducing-the-paper.md).
TEST(Stability, AlongASineReference) {
  const auto p = Paper();
  auto c = PaperBackstepping(p);
  const StabilityOptions o = Damping();
  auto check = [&](const Controller& k, double hz, double rate) {
    auto ref = Sine(p, hz);
    const State<double> y0 = Equilibrium(p, ref->Value(0.0), p.supply_pressure);
    const PointReport r = CheckAlongReference(p, k, *ref, y0, 1.0, rate, o,
                                              std::to_string(hz) + " Hz at " +
                                                  std::to_string(rate));
    Print(r);
    return r;
  };
  EXPECT_TRUE(check(*c, 6.0, 5000.0).pass);
  EXPECT_TRUE(check(*c, 2.0, 5000.0).pass);
  const PointReport r2 = check(*c, 2.0, 1000.0);
  EXPECT_FALSE(r2.pass);
  EXPECT_GT(r2.spectral_radius, 1.0);
  auto num = PaperBackstepping(p, DerivativeMode::kNumerical);
  EXPECT_EQ(num->InternalState().size(), 6u);
  EXPECT_FALSE(check(*num, 6.0, 1000.0).pass);
}

}  // namespace
}  // namespace hydtune::tune
