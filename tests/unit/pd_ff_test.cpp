// The industrial baseline "pd_ff" (core/pd_ff.h): its feed-forward inverts the plant's own flow
// curve, it holds offset-free under a valve null offset and leakage, its integral does not wind
// up at the spool limit, and its state round-trips through Clone and InternalState.
#include "core/pd_ff.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <vector>

#include "core/controller_config.h"
#include "core/sensors.h"
#include "core/signals.h"
#include "core/simulate.h"
#include "hydtune/four_way.h"
#include "io/plant_config.h"
#include "test_paths.h"

namespace hydtune {
namespace {

PlantParams<double> Paper() {
  return LoadPlantFile(hydtune::test::Source("/models/paper_rig.json")).params;
}

// The feed-forward's physical values (pd_ff.h) on a rigid model at mid-stroke: the valve's lag
// and second order, the friction's and the oil's compressibility.
PdFfConfig Baseline(const PlantParams<double>& model) {
  PdFfConfig c;
  c.model = model;
  c.gains.kp = 20.0;
  c.gains.ki = 200.0;
  const double we = model.valve.natural_frequency, ze = model.valve.damping;
  const double wh2 = std::pow(HydraulicNaturalFrequency(model, model.retracted_length + 0.15), 2);
  const double friction = model.friction.viscous / (model.mass * wh2);
  c.gains.ff_acceleration = 2.0 * ze / we + friction;
  c.gains.ff_jerk = 1.0 / (we * we) + 1.0 / wh2 + 2.0 * ze / we * friction;
  return c;
}

RunSettings RigRun(const PlantParams<double>& p, std::unique_ptr<Signal> offset_ref,
                   double duration, double x0) {
  RunSettings s;
  s.duration = duration;
  s.sample_rate = 1000.0;
  s.integrator.substeps = 10;
  s.supply = MakeConstant(p.supply_pressure);
  std::vector<std::unique_ptr<Signal>> terms;
  terms.push_back(std::move(offset_ref));
  terms.push_back(MakeConstant(x0));
  s.reference = MakeSum(std::move(terms));
  s.initial = Equilibrium(p, x0, p.supply_pressure);
  s.sensors = RigSensors();
  return s;
}

// Mean and RMS of x - ref over [from, end).
struct ErrorStats {
  double mean = 0.0, rms = 0.0;
};
ErrorStats Errors(const RunTrace& tr, double from_fraction) {
  const std::size_t cx = tr.Column("x"), cr = tr.Column("ref");
  ErrorStats e;
  std::size_t n = 0;
  for (std::size_t i = static_cast<std::size_t>(from_fraction * tr.rows()); i < tr.rows(); ++i) {
    const double d = tr.at(i, cx) - tr.at(i, cr);
    e.mean += d;
    e.rms += d * d;
    ++n;
  }
  e.mean /= n;
  e.rms = std::sqrt(e.rms / n);
  return e;
}

TEST(PdFf, FeedForwardInvertsThePlantsFlowCurveAtTheMeasuredPressures) {
  PlantParams<double> p = Paper();
  p.leakage = 2e-12;
  const PdFfConfig c = Baseline(p);
  for (double pc : {2e6, 5.5e6, 9e6}) {
    for (double v : {-0.3, -0.01, 0.0, 1e-4, 0.05, 0.4}) {
      Measurement m;
      m.pc = pc;
      m.ps = p.supply_pressure;
      const double u = PdFfSpool(c, v, m);
      // The flow the plant passes at that spool feeds A v, less the leakage it loses.
      const double q = Flow(p, pc, u, m.ps) + p.leakage * (m.ps - pc);
      EXPECT_NEAR(q, p.piston_area * v, 1e-9 * (1.0 + std::abs(p.piston_area * v)))
          << "p_c " << pc << " v " << v;
    }
  }
  // The same command at a lower pressure drop needs a wider spool: the gain follows it.
  Measurement lo, hi;
  lo.ps = hi.ps = p.supply_pressure;
  lo.pc = 9e6;  // p_s - p_c = 1.3 MPa
  hi.pc = 2e6;  // 8.3 MPa
  EXPECT_GT(PdFfSpool(c, 0.2, lo), 2.0 * PdFfSpool(c, 0.2, hi));
}

TEST(PdFf, FourWayFeedForwardMeetsBothChambersFlows) {
  PlantParams<double> p = Paper();
  p.configuration = Configuration::kFourWay;
  p.underlap = 0.0;
  const PdFfConfig c = Baseline(p);
  const double ps = p.supply_pressure;
  for (double v : {-0.2, 0.2}) {
    // The steady pressures of that motion: both chambers' flows meet A v and a v at one spool
    // (p_a ~ 8 MPa, p_b ~ 0.7 MPa extending: inside the inverse's pressure clamp).
    const double u = 1e-3 * v / std::abs(v);
    auto chamber_b = [&] {
      // p_b that passes -a v at spool u, from chamber B's flow.
      double lo = 0.0, hi = ps;
      for (int i = 0; i < 200; ++i) {
        const double mid = 0.5 * (lo + hi);
        (FlowB(p, mid, u, ps) + p.annulus_area * v > 0.0 ? lo : hi) = mid;
      }
      return 0.5 * (lo + hi);
    };
    double lo = 0.0, hi = ps;  // p_a passing A v at spool u
    for (int i = 0; i < 200; ++i) {
      const double mid = 0.5 * (lo + hi);
      (FlowA(p, mid, u, ps) - p.piston_area * v > 0.0 ? lo : hi) = mid;
    }
    Measurement m;
    m.ps = ps;
    m.pa = 0.5 * (lo + hi);
    m.pb = chamber_b();
    EXPECT_NEAR(PdFfSpool(c, v, m), u, 1e-6 * std::abs(u)) << v;
  }
}

TEST(PdFf, HoldsStillOffsetFreeUnderANullOffsetAndLeakage) {
  PlantParams<double> truth = Paper();
  truth.valve.null_offset = 10e-6;  // 10 um: 18 % of the underlap
  truth.leakage = 5e-12;
  truth.friction.coulomb = 50.0;
  const PlantParams<double> model = Paper();  // knows neither
  const double x0 = truth.retracted_length + 0.15;
  const RunSettings s = RigRun(truth, MakeConstant(0.0), 3.0, x0);
  PdFfConfig with = Baseline(model), without = Baseline(model);
  without.gains.ki = 0.0;
  const ErrorStats a = Errors(SimulateRun(truth, *MakePdFf(with), s), 2.0 / 3.0);
  const ErrorStats b = Errors(SimulateRun(truth, *MakePdFf(without), s), 2.0 / 3.0);
  std::printf(
      "hold under a 10 um null offset: mean error %.3g m with the integral, %.3g m "
      "without\n",
      a.mean, b.mean);
  EXPECT_GT(std::abs(b.mean), 20e-6);  // P alone: the offset's flow over kp
  EXPECT_LT(std::abs(a.mean), 2e-6);   // the integral supplies it
  EXPECT_LT(a.rms, 5e-6);              // and settles (no limit cycle)
}

TEST(PdFf, TracksTheSixHertzSineOnItsModel) {
  const PlantParams<double> p = Paper();
  const double x0 = p.retracted_length + 0.15;
  const RunSettings s = RigRun(p, MakeSine(0.01, 6.0, 0.0, 0.0), 1.0, x0);
  PdFfConfig ff = Baseline(p), bare = Baseline(p);
  bare.gains.ff_velocity = bare.gains.ff_acceleration = bare.gains.ff_jerk = 0.0;
  const double e_ff = Errors(SimulateRun(p, *MakePdFf(ff), s), 0.5).rms;
  const double e_bare = Errors(SimulateRun(p, *MakePdFf(bare), s), 0.5).rms;
  std::printf("6 Hz 10 mm sine: RMS %.3g m with feed-forward, %.3g m without\n", e_ff, e_bare);
  // The physical values alone, untuned, at a modest loop gain (the tuned gains of worked
  // example 1 reach 0.024 mm with its 0.5 ms delay: docs/baseline.md).
  EXPECT_LT(e_ff, 0.25e-3);
  EXPECT_GT(e_bare, 20.0 * e_ff);
}

TEST(PdFf, IntegralDoesNotWindUpAtTheSpoolLimit) {
  PlantParams<double> p = Paper();
  p.valve.spool_limit = 0.3e-3;  // a 20 mm step saturates for ~100 ms
  const double x0 = p.retracted_length + 0.1;
  PdFfConfig c = Baseline(p);
  c.gains.integral_limit = 1.0;  // so that only the conditional integration can stop it
  RunSettings s = RigRun(p, MakeSmoothStep(0.05, 0.02, 300.0, 8), 1.5, x0);
  s.sensors = SensorsConfig{};
  s.sensors.v.source = s.sensors.xv_dot.source = "none";
  const RunTrace tr = SimulateRun(p, *MakePdFf(c), s);
  const std::size_t cx = tr.Column("x"), cr = tr.Column("ref"), cw = tr.Column("integral_velocity");
  double overshoot = 0.0, w_max = 0.0;
  for (std::size_t i = 0; i < tr.rows(); ++i) {
    overshoot = std::max(overshoot, tr.at(i, cx) - tr.at(i, cr));
    w_max = std::max(w_max, std::abs(tr.at(i, cw)));
  }
  // Without the anti-windup the integral would gather ki * (e dt summed while saturated)
  // ~ 200 * 10 mm * 0.2 s = 0.4 m/s, and overshoot by its travel at that speed (tens of mm);
  // with it, the error integrates only while the spool is free.
  std::printf("saturated 20 mm step: overshoot %.3g m, max |w| %.3g m/s\n", overshoot, w_max);
  EXPECT_LT(overshoot, 2e-3);  // a tenth of the step
  EXPECT_LT(w_max, 0.05);      // an eighth of the wound-up value
}

TEST(PdFf, CloneAndInternalStateRoundTrip) {
  const PlantParams<double> p = Paper();
  for (int delay : {0, 1}) {
    PdFfConfig c = Baseline(p);
    c.gains.pressure_feedback = true;
    c.gains.kf = 1e-6;
    auto a = MakePdFf(c, delay);
    Measurement m;
    m.x = p.retracted_length + 0.15;
    m.pc = StaticPressure(p, p.supply_pressure);
    m.ps = p.supply_pressure;
    SignalSample ref{};
    ref[0] = m.x + 1e-3;
    ref[1] = 0.05;
    for (int k = 0; k < 20; ++k) {
      m.x += 1e-5;
      a->Step(k * 1e-3, m, ref, 1e-3);
    }
    const std::vector<double> st = a->InternalState();
    ASSERT_EQ(st.size(), delay ? 4u : 3u);
    auto b = a->Clone();
    auto fresh = MakePdFf(c, delay);
    fresh->SetInternalState(st);
    EXPECT_EQ(fresh->InternalState(), st);
    m.x += 1e-5;
    const double ua = a->Step(0.02, m, ref, 1e-3);
    EXPECT_EQ(b->Step(0.02, m, ref, 1e-3), ua);
    EXPECT_EQ(fresh->Step(0.02, m, ref, 1e-3), ua);
    EXPECT_EQ(a->ReadsChannels(), 0u);
  }
}

TEST(PdFf, ReadFromAControllerObjectWithEveryGainInTheFieldList) {
  ControllerConfig c;
  c.type = "pd_ff";
  c.pd_ff.gains.pressure_feedback = true;
  const std::vector<std::string> n = GainNames(c);
  for (const char* k : {"kp", "kd", "ki", "ff_velocity", "ff_acceleration", "ff_jerk",
                        "velocity_filter", "integral_limit", "kf"})
    EXPECT_NE(std::find(n.begin(), n.end(), k), n.end()) << k;
  c.pd_ff.gains.pressure_feedback = false;
  EXPECT_EQ(GainByName(c, "kf"), nullptr);
}

}  // namespace
}  // namespace hydtune
