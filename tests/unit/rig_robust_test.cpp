// The backstepping on its observer under rig effects: the observer's flow and command offsets
// (offset-free holding under a valve null offset, leakage and a command offset), the modelled
// valve delay (the law computes for the instant its command acts), the supply's rate fed
// forward (ripple), and the anti-windup of the disturbance states. Each effect is also run with
// the remedy off, so that each test shows the remedy is what holds the number.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <numbers>
#include <vector>

#include "core/backstepping.h"
#include "core/controller_config.h"
#include "core/errors.h"
#include "core/observer.h"
#include "core/sensors.h"
#include "core/signals.h"
#include "core/simulate.h"
#include "io/controller_reader.h"
#include "io/plant_config.h"
#include "test_paths.h"

namespace hydtune {
namespace {

constexpr double kDelay = 0.5e-3;  // the rig's valve delay [s]

PlantParams<double> Rig() {
  PlantParams<double> p = LoadPlantFile(hydtune::test::Source("/models/paper_rig.json")).params;
  p.valve.delay = kDelay;
  return p;
}

// The committed worked example's backstepping (tuned under rig conditions, its observer as
// tuned), with the rig settings of the observer given here.
BacksteppingConfig WorkedExample(const PlantParams<double>& model, bool offsets, bool delay) {
  const Json spec = {
      {"file", hydtune::test::Source("/experiments/tuned/tune_backstepping.controller.json")}};
  ControllerConfig c = ControllerConfigFromJson(ObjectReader(spec, "test", "controller"), model,
                                                ".");
  BacksteppingConfig b = c.backstepping;
  EXPECT_TRUE(b.observer.has_value());
  // Every rig setting as the test says, whatever the file carries.
  b.observer->flow_offset_process = offsets ? 3e-5 : 0.0;
  b.observer->command_offset_process = offsets ? 1e-4 : 0.0;
  b.observer->delay = delay ? kDelay : 0.0;
  b.observer->x_noise = 1e-6;
  b.supply_rate = false;
  return b;
}

// Holding x0 = L + 0.15 m from 1 mm off (or a 6 Hz, 10 mm sine about it) with the rig's sensors.
RunSettings RigRun(const PlantParams<double>& p, double amplitude, double duration) {
  RunSettings s;
  s.duration = duration;
  s.sample_rate = 1000.0;
  s.integrator.substeps = 10;
  s.sensors = RigSensors();
  s.sensors.ps.noise = 1e4;  // the supply's sensor as noisy as the control pressure's
  s.supply = MakeConstant(p.supply_pressure);
  const double x0 = p.retracted_length + 0.15;
  std::vector<std::unique_ptr<Signal>> terms;
  terms.push_back(MakeSine(amplitude, 6.0, 0.0, 0.0));
  terms.push_back(MakeConstant(x0));
  s.reference = MakeSum(std::move(terms));
  s.initial = Equilibrium(p, x0 + (amplitude > 0.0 ? 0.0 : 1e-3), p.supply_pressure);
  return s;
}

struct Hold {
  double offset;      // mean x - ref over the last half [m]
  double half_p2p;    // half the peak-to-peak of x over the last half [m]
  double rms;         // RMS of x - ref over the last half [m]
};

Hold Measure(const PlantParams<double>& plant, const BacksteppingConfig& b, const RunSettings& s) {
  auto c = MakeBackstepping(b);
  const RunTrace tr = SimulateRun(plant, *c, s);
  const std::size_t cx = tr.Column("x"), cr = tr.Column("ref");
  double sum = 0.0, sq = 0.0, lo = 1e9, hi = -1e9;
  std::size_t n = 0;
  for (std::size_t i = tr.rows() / 2; i < tr.rows(); ++i, ++n) {
    const double e = tr.at(i, cx) - tr.at(i, cr);
    sum += e;
    sq += e * e;
    lo = std::min(lo, tr.at(i, cx));
    hi = std::max(hi, tr.at(i, cx));
  }
  const Hold h{sum / n, 0.5 * (hi - lo), std::sqrt(sq / n)};
  if (std::getenv("RIG_PRINT"))
    std::printf("offset %.3g um  half_p2p %.3g um  rms %.4g mm\n", h.offset * 1e6, h.half_p2p * 1e6,
                h.rms * 1e3);
  return h;
}

TEST(RigRobust, FlowAndCommandOffsetsHoldANullOffsetAndLeakageOffsetFree) {
  PlantParams<double> plant = Rig();
  plant.valve.null_offset = 10e-6;
  plant.leakage = 1e-12;
  const RunSettings s = RigRun(plant, 0.0, 2.0);
  const Hold off = Measure(plant, WorkedExample(Rig(), false, true), s);
  const Hold on = Measure(plant, WorkedExample(Rig(), true, true), s);
  EXPECT_GT(std::abs(off.offset), 20e-6) << "the effect must show without the offsets";
  EXPECT_LT(std::abs(on.offset), 5e-6);
  EXPECT_LT(on.half_p2p, 20e-6);
}

TEST(RigRobust, ModelledDelayTracksTheSineCloser) {
  const PlantParams<double> plant = Rig();
  const RunSettings s = RigRun(plant, 0.01, 1.0);
  const Hold without = Measure(plant, WorkedExample(Rig(), false, false), s);
  const Hold with = Measure(plant, WorkedExample(Rig(), false, true), s);
  EXPECT_LT(with.rms, 0.8 * without.rms) << with.rms << " vs " << without.rms;
}

TEST(RigRobust, SupplyRateFeedsRippleForward) {
  const PlantParams<double> plant = Rig();
  RunSettings s = RigRun(plant, 0.0, 2.0);
  s.supply = MakeSine(5e5, 12.0, 0.0, plant.supply_pressure);
  BacksteppingConfig b = WorkedExample(Rig(), true, true);
  const Hold without = Measure(plant, b, s);
  b.supply_rate = true;
  const Hold with = Measure(plant, b, s);
  EXPECT_LT(with.half_p2p, 0.3 * without.half_p2p) << with.half_p2p << " vs " << without.half_p2p;
  EXPECT_LT(with.half_p2p, 25e-6);
}

// Sampling jitter of +-200 us (a fifth of the period) on the 6 Hz sine. Told the measured
// instants, the observer redoes each prediction over the interval that passed; told the nominal
// ones, it must be told that x then reads wrong by up to v a (docs/tuning.md#observer-noise):
// trusting x as the 1 um sensor, the loop saturates or diverges.
double JitterRms(const BacksteppingConfig& b, bool measured) {
  const PlantParams<double> plant = Rig();
  RunSettings s = RigRun(plant, 0.01, 1.0);
  s.jitter.amplitude = 200e-6;
  s.jitter.measured_timestamps = measured;
  try {
    return Measure(plant, b, s).rms;
  } catch (const NumericalError&) {
    return INFINITY;  // a non-finite command
  }
}

TEST(RigRobust, MeasuredTimestampsRedoThePrediction) {
  const double rms = JitterRms(WorkedExample(Rig(), false, true), true);
  EXPECT_LT(rms, 0.1e-3);
}

TEST(RigRobust, JitterAsPositionNoiseKeepsTheSine) {
  BacksteppingConfig b = WorkedExample(Rig(), false, true);
  const double trusting = JitterRms(b, false);
  b.observer->x_noise = 1e-5;  // 0.377 m/s * 200 us / sqrt(3) is 44 um at the sine's peak speed
  const double told = JitterRms(b, false);
  // The effect must show with x trusted as the sensor: with the gains before the valve-delay
  // corners (k1 4.1e6) the loop saturated (RMS > 1 mm); with the committed ones it is 4x or more.
  EXPECT_GT(trusting, 4.0 * told) << trusting << " vs " << told;
  EXPECT_LT(told, 0.06e-3);
}

TEST(RigRobust, ObserverOffsetsOffKeepTheSixStateFilter) {
  const PlantParams<double> p = Rig();
  Observer o(p, ObserverConfig{});
  const State<double> rest = Equilibrium(p, p.retracted_length + 0.15, p.supply_pressure);
  o.Reset(rest, p.supply_pressure);
  for (int k = 0; k < 50; ++k) {
    o.Update(rest[kX] + 1e-6 * (k % 3), rest[kPc], rest[kXv], p.supply_pressure);
    o.Predict(rest[kXv] + 1e-5, p.supply_pressure, 1e-3);
  }
  EXPECT_EQ(o.flow_offset(), 0.0);
  EXPECT_EQ(o.command_offset(), 0.0);
  EXPECT_EQ(o.HistorySize(), 0);
}

TEST(RigRobust, PredictAheadFollowsTheDelayLine) {
  const PlantParams<double> p = Rig();
  ObserverConfig c;
  c.delay = 1.5e-3;
  Observer o(p, c);
  const State<double> rest = Equilibrium(p, p.retracted_length + 0.15, p.supply_pressure);
  o.Reset(rest, p.supply_pressure);
  // A step in the command: the delay line holds it 1.5 samples before the valve sees it.
  for (int k = 0; k < 3; ++k) o.Predict(rest[kXv] + (k == 2 ? 1e-3 : 0.0), p.supply_pressure, 1e-3);
  EXPECT_EQ(o.HistorySize(), 2);
  EXPECT_EQ(o.History(0), rest[kXv] + 1e-3);
  // The step, applied at the latest sample, reaches the valve 0.5 ms into the 1.5 ms horizon.
  const State<double> now = o.state(), ahead = o.PredictAhead(1.5e-3);
  EXPECT_GT(ahead[kXv] - now[kXv], 0.0) << "the stepped command reaches the valve in the horizon";
  EXPECT_LT(std::abs(ahead[kXv] - now[kXv]), 1e-3);
}

TEST(RigRobust, DisturbanceIsNotLearnedWhileSaturated) {
  const PlantParams<double> p = Rig();
  Observer o(p, ObserverConfig{});
  const State<double> rest = Equilibrium(p, p.retracted_length + 0.15, p.supply_pressure);
  o.Reset(rest, p.supply_pressure);
  // Saturated command; the measured pressure stays off the model's: d must not move.
  for (int k = 0; k < 20; ++k) {
    o.Predict(p.valve.spool_limit, p.supply_pressure, 1e-3);
    o.Update(rest[kX], rest[kPc] + 5e5, rest[kXv], p.supply_pressure);
  }
  EXPECT_EQ(o.disturbance(), 0.0);
}

}  // namespace
}  // namespace hydtune
