// Rig effects (docs/model.md#rig-effects): the maps and equations one by one (sensor bias,
// entrained air, deadband, backlash, supply sag), the simulator applying each (and leaving a run
// without them as it was), jitter's determinism, and the Monte Carlo draws carrying sensor
// biases and jitter into the scenarios they run.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "core/controller.h"
#include "core/controller_config.h"
#include "core/plant_check.h"
#include "core/plant_variation.h"
#include "core/run_variation.h"
#include "core/sensors.h"
#include "core/signals.h"
#include "core/simulate.h"
#include "hydtune/dual.h"
#include "hydtune/four_way.h"
#include "hydtune/plant.h"
#include "io/json_reader.h"
#include "io/plant_config.h"
#include "io/plant_variation_reader.h"
#include "io/tune_file.h"
#include "test_util.h"
#include "tune/robustness.h"
#include "test_paths.h"

namespace hydtune {
namespace {

using testing::FixedCommand;  // an open-loop command held from t = 0

using testing::Contains;
using testing::FailureOf;

PlantParams<double> Paper() {
  return LoadPlantFile(hydtune::test::Source("/models/paper_rig.json")).params;
}
PlantParams<double> FourWay() {
  return LoadPlantFile(hydtune::test::Source("/models/four_way_example.json")).params;
}

// Holding still at mid-stroke from rest, PD on true states unless sensors are set.
RunSettings Hold(const PlantParams<double>& p, double duration = 0.3) {
  RunSettings s;
  s.duration = duration;
  s.sample_rate = 1000.0;
  s.integrator.substeps = 4;
  s.supply = MakeConstant(p.supply_pressure);
  const double x0 = p.retracted_length + 0.15;
  s.reference = MakeConstant(x0);
  s.initial = Equilibrium(p, x0, p.supply_pressure);
  s.initial_four_way = FourWayEquilibrium(p, x0, p.supply_pressure);
  return s;
}

// Records the t and dt each step is told.
class Clock final : public Controller {
 public:
  std::string type() const override { return "clock"; }
  void Reset() override { t.clear(), dt.clear(); }
  double Step(double ti, const Measurement&, const SignalSample&, double dti) override {
    t.push_back(ti);
    dt.push_back(dti);
    return 0.0;
  }
  std::unique_ptr<Controller> Clone() const override { return std::make_unique<Clock>(*this); }
  std::vector<double> t, dt;
};

TEST(RigEffects, SensorBiasIsAddedBeforeNoiseAndQuantisation) {
  SensorsConfig c;
  c.x.bias = 2.5e-6;
  c.x.quantization = 1e-6;
  c.pc.bias = -1e4;
  c.ps.bias = 3e4;
  c.xv.bias = 1e-7;
  ASSERT_TRUE(c.any());
  Sensors sensors(c, 1);
  State<double> y{1.5, 0.0, 5e6, 2e-6, 0.0};
  const Measurement m = sensors.Measure(y, 1e7, 1e-3);
  EXPECT_DOUBLE_EQ(m.x, 1e-6 * std::round((1.5 + 2.5e-6) / 1e-6));
  EXPECT_NE(m.x, 1.5);
  EXPECT_DOUBLE_EQ(m.pc, 5e6 - 1e4);
  EXPECT_DOUBLE_EQ(m.ps, 1e7 + 3e4);
  EXPECT_DOUBLE_EQ(m.xv, 2e-6 + 1e-7);
}

TEST(RigEffects, FourWayChambersTakeTheirOwnBiasOverThePcChannel) {
  SensorsConfig c;
  c.pc.noise = 0.0;
  c.pc.bias = 1e3;
  c.pb = c.pc;
  c.pb->bias = -5e4;
  Sensors sensors(c, 1);
  FourWayState<double> y{0.6, 0.0, 7e6, 1.4e7, 0.0, 0.0};
  const Measurement m = sensors.Measure(y, 2.1e7, 1e-3);
  EXPECT_DOUBLE_EQ(m.pa, 7e6 + 1e3);   // pa: the pc channel's
  EXPECT_DOUBLE_EQ(m.pb, 1.4e7 - 5e4);  // pb: its own
}

TEST(RigEffects, EntrainedAirMatchesTheClosedFormAt1And10MPa) {
  PlantParams<double> p = Paper();
  EXPECT_EQ(EffectiveBulkModulus(p, 1e6), p.bulk_modulus);  // eps = 0: beta itself
  p.air_fraction = 0.01;
  for (const double pc : {1e6, 1e7}) {
    const double pabs = pc + 101325.0;
    // 1 / beta_eff = 1 / beta + eps p_atm / p_abs^2 (no floor: 8e-5 of the air term at 1 MPa)
    const double expected = 1.0 / (1.0 / p.bulk_modulus + 0.01 * 101325.0 / (pabs * pabs));
    EXPECT_NEAR(EffectiveBulkModulus(p, pc) / expected - 1.0, 0.0, 1e-4) << pc;
  }
  EXPECT_NEAR(EffectiveBulkModulus(p, 1e6), 441.7e6, 0.1e6);  // docs/model.md
  EXPECT_NEAR(EffectiveBulkModulus(p, 1e7), 695.2e6, 0.1e6);
  // Smooth and positive through absolute vacuum, and it falls as the pressure does.
  EXPECT_GT(EffectiveBulkModulus(p, -101325.0), 0.0);
  EXPECT_LT(EffectiveBulkModulus(p, 2e5), EffectiveBulkModulus(p, 1e6));
  // Duals pass through: d beta_eff / dp against a central difference.
  const Dual<double> d = EffectiveBulkModulus(p, Dual<double>(1e6, 1.0));
  const double h = 10.0;
  const double fd = (EffectiveBulkModulus(p, 1e6 + h) - EffectiveBulkModulus(p, 1e6 - h)) / (2 * h);
  EXPECT_NEAR(d.d / fd - 1.0, 0.0, 1e-6);
}

TEST(RigEffects, DeadbandRemovesTheBandOnEachSide) {
  ValveParams<double> v;
  v.deadband_positive = 10e-6;
  v.deadband_negative = 4e-6;
  EXPECT_EQ(ValveDeadband(v, 5e-6), 0.0);
  EXPECT_EQ(ValveDeadband(v, -3e-6), 0.0);
  EXPECT_DOUBLE_EQ(ValveDeadband(v, 30e-6), 20e-6);
  EXPECT_DOUBLE_EQ(ValveDeadband(v, -30e-6), -26e-6);
  EXPECT_EQ(ValveDeadband(ValveParams<double>{}, -7e-6), -7e-6);  // none: the identity
}

TEST(RigEffects, BacklashIsAPlayOperatorWithHysteresis) {
  ValveParams<double> v;
  v.backlash = 20e-6;  // +-10 um of play
  double y = 0.0;
  // Up to 30 um, back to 25 um (inside the play: held), then down to -30 um, back up to 0.
  const double in[] = {5e-6, 30e-6, 25e-6, 15e-6, -30e-6, -25e-6, 0.0};
  const double out[] = {0.0, 20e-6, 20e-6, 20e-6, -20e-6, -20e-6, -10e-6};
  for (int i = 0; i < 7; ++i) {
    y = ValveBacklash(v, in[i], y);
    EXPECT_NEAR(y, out[i], 1e-18) << i;
  }
  // The same input gives two outputs on the way up and down: hysteresis of the full play.
  double up = 0.0, down = 0.0;
  for (const double u : {50e-6, 0.0}) up = ValveBacklash(v, u, up);
  for (const double u : {-50e-6, 0.0}) down = ValveBacklash(v, u, down);
  EXPECT_NEAR(up - down, 20e-6, 1e-18);
}

TEST(RigEffects, SupplySagSettlesAtSetMinusDroopTimesFlow) {
  PlantParams<double> p = Paper();
  p.supply_droop = 2e10;
  p.supply_time_constant = 0.02;
  const double q = 3e-5;  // m^3/s
  double s = 0.0;
  for (int k = 0; k < 1000; ++k) s = SupplySagStep(p, s, q, 1e-3);  // 50 time constants
  EXPECT_NEAR(s, 2e10 * q, 1e-6 * 2e10 * q);
  // One step is the exact first-order response, and tau = 0 is the static droop.
  EXPECT_NEAR(SupplySagStep(p, 0.0, q, 0.02), (1.0 - std::exp(-1.0)) * 2e10 * q, 1e-6);
  p.supply_time_constant = 0.0;
  EXPECT_EQ(SupplySagStep(p, 123.0, q, 1e-3), 2e10 * q);
}

TEST(RigEffects, SupplyFlowIsTheFlowIntoTheCircuitAtSteadyMotion) {
  const PlantParams<double> p = Paper();
  // Spool past the underlap, extending: the P edge feeds A v, the rod side gives back a v.
  const double ps = p.supply_pressure, pc = 6e6, xv = 1e-3;
  const State<double> y{1.5, 0.05, pc, xv, 0.0};
  const double edge = Flow(p, pc, xv, ps);  // control-to-tank edge shut: the P edge's flow
  EXPECT_DOUBLE_EQ(SupplyFlow(p, y, ps), edge - p.annulus_area * 0.05);
  const PlantParams<double> f = FourWay();
  const FourWayState<double> z{0.6, 0.0, 7e6, 1.4e7, 0.0, 0.0};
  // At the null spool both P edges are open by the underlap.
  EXPECT_GT(FourWaySupplyFlow(f, z, f.supply_pressure), 0.0);
}

TEST(RigEffects, NoEffectLeavesARunBitIdentical) {
  const PlantParams<double> p = Paper();
  auto pd = MakePd({0.3, 0.0005});
  RunSettings s = Hold(p);
  s.initial[kX] += 1e-3;
  const RunTrace a = SimulateRun(p, *pd, s);
  PlantParams<double> q = p;  // explicit zeros: the same
  q.air_fraction = q.supply_droop = q.valve.backlash = 0.0;
  const RunTrace b = SimulateRun(q, *pd, s);
  ASSERT_EQ(a.data.size(), b.data.size());
  EXPECT_EQ(a.columns, b.columns);
  for (std::size_t i = 0; i < a.data.size(); ++i) ASSERT_EQ(a.data[i], b.data[i]) << i;
}

TEST(RigEffects, DeadbandInTheSimulationIsTheCommandLessTheBand) {
  PlantParams<double> p = Paper();
  const RunSettings s = Hold(p, 0.1);
  FixedCommand wide(40e-6), narrow(30e-6);
  const RunTrace plain = SimulateRun(p, narrow, s);
  p.valve.deadband_positive = 10e-6;
  const RunTrace banded = SimulateRun(p, wide, s);
  const std::size_t xv = plain.Column("xv"), x = plain.Column("x");
  for (std::size_t i = 0; i < plain.rows(); ++i) {
    ASSERT_NEAR(banded.at(i, xv), plain.at(i, xv), 1e-15) << i;
    ASSERT_NEAR(banded.at(i, x), plain.at(i, x), 1e-12) << i;
  }
  // Inside the band the spool goes to 0 whatever the command.
  FixedCommand inside(8e-6);
  const RunTrace held = SimulateRun(p, inside, s);
  EXPECT_NEAR(held.at(held.rows() - 1, xv), 0.0, 1e-9);
}

TEST(RigEffects, BacklashInTheSimulationHoldsTheSpoolInsideThePlay) {
  PlantParams<double> p = Paper();
  p.valve.backlash = 40e-6;
  RunSettings s = Hold(p, 0.2);
  FixedCommand small(15e-6), large(60e-6);
  // 15 um is inside the +-20 um play from 0: the spool's input stays 0.
  const RunTrace held = SimulateRun(p, small, s);
  EXPECT_NEAR(held.at(held.rows() - 1, held.Column("xv")), 0.0, 1e-9);
  const RunTrace r = SimulateRun(p, large, s);
  EXPECT_NEAR(r.at(r.rows() - 1, r.Column("xv")), 40e-6, 1e-8);  // 60 - 20 um
}

TEST(RigEffects, SimulatedSagMatchesTheDroopTimesTheDeliveredFlow) {
  PlantParams<double> p = Paper();
  p.supply_droop = 1e10;  // about 5 bar at the flow below
  p.supply_time_constant = 0.02;
  RunSettings s = Hold(p, 0.4);
  s.initial = Equilibrium(p, p.retracted_length + 0.03, p.supply_pressure);
  // Extending steadily at about 0.1 m/s, the spool past the underlap.
  FixedCommand open(0.3e-3);
  const RunTrace r = SimulateRun(p, open, s);
  const std::size_t last = r.rows() - 1;
  const State<double> y{r.at(last, r.Column("x")), r.at(last, r.Column("v")),
                        r.at(last, r.Column("pc")), r.at(last, r.Column("xv")),
                        r.at(last, r.Column("xv_dot"))};
  const double ps = r.at(last, r.Column("ps"));
  const double sag = p.supply_pressure - ps;
  EXPECT_GT(sag, 1e5);  // a few bar
  EXPECT_NEAR(sag / (p.supply_droop * SupplyFlow(p, y, ps)), 1.0, 2e-3);
  // And with a steady v the flow is (A - a) v: the regenerative three-way circuit.
  EXPECT_NEAR(SupplyFlow(p, y, ps) / ((p.piston_area - p.annulus_area) * y[kV]), 1.0, 2e-3);
}

TEST(RigEffects, JitterIsSeededAndTheControllerIsToldNominalOrMeasuredTime) {
  const PlantParams<double> p = Paper();
  RunSettings s = Hold(p, 0.05);
  s.jitter.amplitude = 50e-6;
  auto pd = MakePd({0.3, 0.0005});
  const RunTrace a = SimulateRun(p, *pd, s), b = SimulateRun(p, *pd, s);
  EXPECT_EQ(a.columns.back(), "t_actual");
  ASSERT_EQ(a.data, b.data);  // the same seed: the same values
  double largest = 0.0;
  for (std::size_t i = 0; i < a.rows(); ++i) {
    const double d = a.at(i, a.Column("t_actual")) - a.at(i, 0);
    EXPECT_LE(std::abs(d), 50e-6);
    largest = std::max(largest, std::abs(d));
  }
  EXPECT_GT(largest, 40e-6);
  s.seed = 2;
  EXPECT_NE(SimulateRun(p, *pd, s).data, a.data);
  Clock clock;
  SimulateRun(p, clock, s);
  EXPECT_EQ(clock.t[7], 7 * 1e-3);
  EXPECT_EQ(clock.dt[7], 1e-3);
  s.jitter.measured_timestamps = true;
  const RunTrace m = SimulateRun(p, clock, s);
  EXPECT_EQ(clock.t[7], m.at(7, m.Column("t_actual")));
  EXPECT_DOUBLE_EQ(clock.dt[7], clock.t[7] - clock.t[6]);
  EXPECT_NE(clock.t[7], 7e-3);
}

TEST(RigEffects, ModelledEndStopsLetAClosedLoopSineRunOnAndReportContact) {
  PlantParams<double> p = Paper();
  p.end_stops.modelled = true;
  RunSettings s = Hold(p, 1.0);
  s.integrator.substeps = 10;  // the stop's 5800 rad/s spring
  const double x0 = p.retracted_length + 0.25;
  std::vector<std::unique_ptr<Signal>> terms;
  terms.push_back(MakeSine(0.08, 1.0, 0.0, 0.0));  // up to x - L = 0.33 m, past the 0.3 m stop
  terms.push_back(MakeConstant(x0));
  s.reference = MakeSum(std::move(terms));
  s.initial = Equilibrium(p, x0, p.supply_pressure);
  auto pd = MakePd({0.3, 0.0005});
  const RunTrace r = SimulateRun(p, *pd, s);
  ASSERT_EQ(r.rows(), 1000u);  // the whole run
  const RunMetrics m = ComputeMetrics("stop", r, p, s, std::nullopt);
  ASSERT_TRUE(m.end_stop_contact_s);
  EXPECT_GT(*m.end_stop_contact_s, 0.05);
  EXPECT_LT(*m.end_stop_contact_s, 0.6);
  p.end_stops.modelled = false;  // unmodelled: the run ends at the stop
  EXPECT_THROW(SimulateRun(p, *pd, s), NumericalError);
}

TEST(RigEffects, PlantFileRefusesANegativeBacklashNamingTheKey) {
  Json j = LoadJsonFile(hydtune::test::Source("/models/paper_rig.json"));
  j["valve"]["backlash"] = "-5 um";
  const std::string e = FailureOf([&] { PlantFromJson(j, "p.json", ""); });
  EXPECT_TRUE(Contains(e, "p.json: key 'valve.backlash'")) << e;
  EXPECT_TRUE(Contains(e, "non-negative")) << e;
  // Zero fields are not written back; a set one is.
  j["valve"]["backlash"] = "5 um";
  const PlantConfig c = PlantFromJson(j, "p.json", "");
  EXPECT_EQ(c.params.valve.backlash, 5e-6);
  EXPECT_TRUE(PlantToJson(c)["valve"].contains("backlash"));
  EXPECT_FALSE(PlantToJson(c).contains("air_fraction"));
}

}  // namespace

namespace tune {
namespace {

std::vector<ParameterRange> Read(const PlantParams<double>& p, const Json& ranges) {
  const Json top = {{"ranges", ranges}};
  ObjectReader r(top, "tune.json", "");
  return ReadParameterRanges(p, r, "ranges");
}

TEST(RigEffectRanges, RangesDrawRunSettingsBesideThePlantFields) {
  const PlantParams<double> p = Paper();
  const auto rs = Read(p, {{"air_fraction", {0, 0.01}},
                           {"sensors.pc.bias", {"-0.2 bar", "0.2 bar"}},
                           {"jitter.amplitude", {"0 us", "50 us"}}});
  ASSERT_EQ(rs.size(), 3u);
  const auto plants = DrawRangeSamples(rs, p, 20, 3, "f", "ranges");
  for (const DrawnPlant& d : plants) {
    ASSERT_EQ(d.values.size(), 3u);
    RunSettings s;
    ApplyRunValues(d.values, &s);
    for (const FieldValue& v : d.values) {
      if (v.name == "air_fraction") {
        EXPECT_EQ(d.plant.air_fraction, v.value);
      } else if (v.name == "sensors.pc.bias") {
        EXPECT_EQ(s.sensors.pc.bias, v.value);
      } else {
        EXPECT_EQ(s.jitter.amplitude, v.value);
      }
    }
    EXPECT_LE(std::abs(s.sensors.pc.bias), 2e4);
    EXPECT_TRUE(s.jitter.amplitude >= 0.0 && s.jitter.amplitude <= 50e-6);
  }
}

TEST(RigEffectRanges, BadRangeKeysAreRefusedNamingTheFileAndKey) {
  const PlantParams<double> p = Paper();
  auto fails = [&](const Json& j) { return FailureOf([&] { Read(p, j); }); };
  std::string e = fails({{"jitter", {0, 1e-5}}});
  EXPECT_TRUE(Contains(e, "tune.json: key 'ranges.jitter'")) << e;
  EXPECT_TRUE(Contains(e, "did you mean 'jitter.amplitude'")) << e;
  e = fails({{"sensors.pc.bias", {"-5 %", "5 %"}}});
  EXPECT_TRUE(Contains(e, "key 'ranges.sensors.pc.bias'")) << e;
  EXPECT_TRUE(Contains(e, "absolute values")) << e;
  e = fails({{"jitter.amplitude", {"-10 us", "10 us"}}});
  EXPECT_TRUE(Contains(e, "non-negative")) << e;
  e = fails({{"sensors.pa.bias", {0, 1e4}}});  // a three-way plant has no chamber A channel
  EXPECT_TRUE(Contains(e, "key 'ranges.sensors.pa.bias'")) << e;
  e = fails({{"sensors.pc.bais", {0, 1e4}}});
  EXPECT_TRUE(Contains(e, "sensors.pc.bias")) << e;  // listed among the run settings
  e = fails({{"valve.backlash", {"0 %", "10 %"}}});  // a percentage of a nominal 0
  EXPECT_TRUE(Contains(e, "key 'ranges.valve.backlash'")) << e;
}

TEST(RigEffectRanges, CornersAndPlantSetMoveTheNewPlantFields) {
  const PlantParams<double> p = Paper();
  const Json st = {{"corners", {{"air_fraction", {"0", "0.02"}},
                                {"valve.backlash", {"0 um", "20 um"}}}}};
  ObjectReader r(st, "tune.json", "stability");
  const std::vector<NamedPlant> corners = ReadCornerPlants(p, r, "corners");
  ASSERT_EQ(corners.size(), 4u);
  EXPECT_EQ(corners[3].second.air_fraction, 0.02);
  EXPECT_EQ(corners[3].second.valve.backlash, 20e-6);
  EXPECT_EQ(corners[0].second.valve.backlash, 0.0);
  const Json set = {{"supply_droop", 1e10}, {"supply_time_constant", "20 ms"},
                    {"valve.deadband_negative", "3 um"}};
  const PlantParams<double> q = SetPlantFields(p, ObjectReader(set, "tune.json", "s.plant_set"));
  EXPECT_EQ(q.supply_droop, 1e10);
  EXPECT_EQ(q.supply_time_constant, 0.02);
  EXPECT_EQ(q.valve.deadband_negative, 3e-6);
  // A deadband at the spool limit would never open the valve: refused, naming the key.
  const Json wide = {{"valve.deadband_positive", "5 mm"}};
  const std::string e = FailureOf([&] { SetPlantFields(p, ObjectReader(wide, "tune.json", "s")); });
  EXPECT_TRUE(Contains(e, "key 's.valve.deadband_positive'")) << e;
  EXPECT_TRUE(Contains(e, "valve.spool_limit")) << e;
}

TEST(RigEffectRanges, AMonteCarloSampleRunsItsScenariosWithItsSensorBias) {
  const PlantConfig plant = LoadPlantFile(hydtune::test::Source("/models/paper_rig.json"));
  TuneConfig c = DefaultCheckTune(plant, 1000.0, 5);
  c.scenarios.resize(2);  // the sine and holding low
  for (Scenario& s : c.scenarios) s.settings.duration = 0.4;
  ControllerConfig k;
  k.type = "pd";
  k.pd.kp = 0.07;
  k.pd.kd = 2e-5;
  k.pd.velocity = PdVelocity::kFilter;
  const auto law = MakeController(k);
  // Two samples with the same plant, x biased by 0 and by 200 um: a PD holds the measured x.
  const auto one = Read(plant.params, {{"sensors.x.bias", {"0 um", "0 um"}}});
  const auto two = Read(plant.params, {{"sensors.x.bias", {"200 um", "200 um"}}});
  std::vector<DrawnPlant> plants = DrawRangeSamples(one, plant.params, 1, 1, "f", "ranges");
  plants.push_back(DrawRangeSamples(two, plant.params, 1, 1, "f", "ranges")[0]);
  const MonteCarloResult r = MonteCarlo(c, *law, c.stability, plants, 1, 1);
  const double hold0 = r.samples[0].scenarios[1].metrics.rms_error_m;
  const double hold1 = r.samples[1].scenarios[1].metrics.rms_error_m;
  EXPECT_LT(hold0, 100e-6);
  EXPECT_NEAR(hold1 - hold0, 200e-6, 60e-6) << hold0 << " " << hold1;
}

TEST(RigEffectRanges, TuneScenariosCarrySupplyRippleAndJitter) {
  const std::string path = ::testing::TempDir() + "/rig_effects_tune.json";
  auto tune = [&](const std::string& extra) {
    WriteFileAtomic(path, R"({
      "schema": "hydtune.tune/1", "name": "t",
      "plant": ")" + hydtune::test::SourceDir() + R"(/models/paper_rig.json",
      "controller": { "type": "pd", "kp": 0.07, "free": { "kp": [0.01, 1] } },
      "scenarios": [ { "name": "hold", "reference": { "type": "constant", "value": "0.15 m" },
        "supply": { "type": "sine", "amplitude": "2 bar", "frequency": "50 Hz",
                    "offset": "1500 psi" },
        "jitter": { "amplitude": "50 us" } } ])" + extra + "}");
    return LoadTune(path);
  };
  const TuneConfig c = tune("");
  const RunSettings& s = c.scenarios[0].settings;
  EXPECT_NEAR(s.supply->Value(0.005), 1500 * 6894.757293168 + 2e5, 1.0);  // the ripple's crest
  EXPECT_EQ(s.jitter.amplitude, 50e-6);
  const std::string e = FailureOf([&] { tune(R"(, "ranges": {"jitter.amplitude": [0, "0.6 ms"]})"); });
  EXPECT_TRUE(Contains(e, path + ": key 'ranges.jitter.amplitude'")) << e;
  EXPECT_TRUE(Contains(e, "half the sample period")) << e;
}

}  // namespace
}  // namespace tune
}  // namespace hydtune
