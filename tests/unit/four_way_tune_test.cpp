// Four-way: optimize, check, analyze and the deploy runtime on a four-way plant. The sampled-data
// check on FourWayState agrees with what simulate shows of PD on models/four_way_example.json
// (kp 0.25 holds everywhere, kp 0.8 is unstable; experiments/examples/four_way_pd.json), a law
// is linearised on what a four-way rig measures (p_a, p_b; p_c NaN), tune's plant variations take
// the four-way fields and refuse the other configuration's, and the runtime takes p_a and p_b in
// place of p_c.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>

#include "core/controller.h"
#include "core/errors.h"
#include "core/plant_variation.h"
#include "core/signals.h"
#include "core/simulate.h"
#include "deploy/runtime.h"
#include "hydtune/four_way.h"
#include "io/json_reader.h"
#include "io/plant_config.h"
#include "io/plant_variation_reader.h"
#include "tune/stability.h"
#include "test_paths.h"

namespace hydtune {
namespace {

PlantParams<double> FourWayPlant() {
  return LoadPlantFile(hydtune::test::Source("/models/four_way_example.json")).params;
}
PlantParams<double> ThreeWayPlant() {
  return LoadPlantFile(hydtune::test::Source("/models/paper_rig.json")).params;
}

std::unique_ptr<Controller> FilteredPd(double kp) {
  PdGains g;
  g.kp = kp;
  g.velocity = PdVelocity::kFilter;
  g.velocity_filter = 1e-3;
  return MakePd(g);
}

std::string FailureOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(FourWayStability, PdAtRestAgreesWithSimulation) {
  const PlantParams<double> p = FourWayPlant();
  tune::StabilityOptions o;
  // kp 0.25 holds still at all three points in simulate (four_way_pd.json): stable here too.
  for (const double ext : {0.05, 0.15, 0.25}) {
    const tune::PointReport r =
        tune::CheckEquilibrium(p, *FilteredPd(0.25), ext, 1000.0, o, "rest");
    EXPECT_TRUE(r.error.empty()) << r.error;
    EXPECT_LT(r.spectral_radius, 1.0) << ext;
    EXPECT_TRUE(std::isfinite(r.gain_margin)) << ext;
  }
  // kp 0.8 is unstable anywhere in simulate: the map's spectral radius exceeds 1.
  const tune::PointReport bad =
      tune::CheckEquilibrium(p, *FilteredPd(0.8), 0.15, 1000.0, o, "rest");
  EXPECT_GT(bad.spectral_radius, 1.0);
  EXPECT_FALSE(bad.pass);
}

TEST(FourWayStability, UnstableGainGrowsInSimulationToo) {
  // The check's verdict on kp 0.8 is the closed loop's: a 1 um offset grows in a simulation.
  const PlantParams<double> p = FourWayPlant();
  RunSettings s;
  s.duration = 0.5;
  s.sample_rate = 1000.0;
  s.integrator.type = "rk";
  s.integrator.substeps = 4;
  const double x0 = p.retracted_length + 0.15;
  s.initial_four_way = FourWayEquilibrium(p, x0 + 1e-6, p.supply_pressure);
  s.reference = std::shared_ptr<const Signal>(MakeConstant(x0));
  auto grows = [&](double kp) {
    auto c = FilteredPd(kp);
    try {
      const RunTrace tr = SimulateRun(p, *c, s);
      double late = 0.0;
      for (std::size_t i = tr.rows() / 2; i < tr.rows(); ++i)
        late = std::max(late, std::abs(tr.at(i, tr.Column("x")) - x0));
      return late > 1e-5;  // 10x the initial offset
    } catch (const NumericalError&) {
      return true;  // left the domain
    }
  };
  EXPECT_FALSE(grows(0.25));
  EXPECT_TRUE(grows(0.8));
}

// Records the measurements the check hands the law.
class Recorder : public Controller {
 public:
  explicit Recorder(std::shared_ptr<Measurement> last) : last_(std::move(last)) {}
  std::string type() const override { return "recorder"; }
  void Reset() override {}
  double Step(double, const Measurement& m, const SignalSample& ref, double) override {
    *last_ = m;
    return 0.1 * (ref[0] - m.x);
  }
  std::unique_ptr<Controller> Clone() const override { return std::make_unique<Recorder>(*this); }
  unsigned ReadsChannels() const override { return 0; }

 private:
  std::shared_ptr<Measurement> last_;
};

TEST(FourWayStability, LawSeesChamberPressuresAndNoControlPressure) {
  const PlantParams<double> p = FourWayPlant();
  auto last = std::make_shared<Measurement>();
  Recorder rec(last);
  tune::CheckEquilibrium(p, rec, 0.15, 1000.0, tune::StabilityOptions{}, "rest");
  const auto [pa, pb] = FourWayStaticPressures(p, p.supply_pressure);
  EXPECT_TRUE(std::isnan(last->pc));
  EXPECT_TRUE(std::isnan(last->v));
  EXPECT_TRUE(std::isnan(last->xv_dot));
  // Near rest (the last Step is a perturbed one): within 1 % of the static pressures.
  EXPECT_NEAR(last->pa, pa, 0.01 * pa);
  EXPECT_NEAR(last->pb, pb, 0.01 * pb);
  EXPECT_EQ(last->ps, p.supply_pressure);
}

TEST(FourWayStability, AlongASineReference) {
  const PlantParams<double> p = FourWayPlant();
  const double L = p.retracted_length;
  auto ref = MakeSine(0.02, 2.0, 0.0, L + 0.15);
  const FourWayState<double> y0 = FourWayEquilibrium(p, L + 0.15, p.supply_pressure);
  tune::StabilityOptions o;
  const tune::PointReport r =
      tune::CheckAlongReference(p, *FilteredPd(0.25), *ref, y0, 1.0, 1000.0, o, "along");
  EXPECT_TRUE(r.error.empty()) << r.error;
  EXPECT_LT(r.spectral_radius, 1.0);
  EXPECT_TRUE(r.pass);
  // A three-way state for a four-way plant is a bug in the caller.
  EXPECT_THROW(tune::CheckAlongReference(p, *FilteredPd(0.25), *ref, State<double>{}, 1.0, 1000.0,
                                         o, "along"),
               std::logic_error);
}

TEST(FourWayPlantVariation, FourWayFieldsVaryAndTheOtherConfigurationsAreRefused) {
  const PlantParams<double> p = FourWayPlant();
  const Json j = {{"dead_volume_a", 2.0}, {"dead_volume_b", 0.5}};
  const PlantParams<double> q = tune::VaryPlant(p, ObjectReader(j, "tune.json", "plant_scale"));
  EXPECT_EQ(q.dead_volume_a, 2.0 * p.dead_volume_a);
  EXPECT_EQ(q.dead_volume_b, 0.5 * p.dead_volume_b);
  const Json leak = {{"leakage_internal", 1e-12}};
  EXPECT_EQ(tune::SetPlantFields(p, ObjectReader(leak, "tune.json", "plant_set")).leakage_internal,
            1e-12);
  const std::string e = FailureOf([&] {
    tune::VaryPlant(p, ObjectReader(Json{{"dead_volume", 2.0}}, "tune.json", "plant_scale"));
  });
  EXPECT_NE(e.find("tune.json: key 'plant_scale.dead_volume'"), std::string::npos) << e;
  EXPECT_NE(e.find("\"four_way\" plant"), std::string::npos) << e;
  EXPECT_NE(e.find("dead_volume_a"), std::string::npos) << e;
  // And the reverse on the paper's three-way plant.
  const std::string e3 = FailureOf([&] {
    tune::VaryPlant(ThreeWayPlant(),
                    ObjectReader(Json{{"leakage_internal", 2.0}}, "tune.json", "plant_scale"));
  });
  EXPECT_NE(e3.find("key 'plant_scale.leakage_internal'"), std::string::npos) << e3;
  EXPECT_NE(e3.find("\"three_way\" plant"), std::string::npos) << e3;
  // The typed API refuses it too.
  PlantParams<double> out;
  const auto issue = tune::ScalePlant(p, {{"leakage", 2.0}}, &out);
  ASSERT_TRUE(issue);
  EXPECT_EQ(issue->key, "leakage");
  EXPECT_EQ(tune::VariableFieldNames(Configuration::kThreeWay).size() + 1,
            tune::VariableFieldNames(Configuration::kFourWay).size());
}

// A controller file for the four-way plant with a filtered PD and the plant inline.
std::string WriteFourWayControllerFile(const std::string& name) {
  Json j;
  j["schema"] = "hydtune.controller/1";
  j["name"] = "four_way_pd";
  j["sample_rate"] = 1000.0;
  j["controller"] = {{"type", "pd"}, {"kp", 0.25}, {"kd", 0.0}, {"velocity", "filter"},
                     {"velocity_filter", 1e-3}};
  PlantConfig pc;
  pc.params = FourWayPlant();
  pc.name = "four_way_example";
  j["saturation"] = {{"spool_limit", pc.params.valve.spool_limit}};
  j["plant"] = PlantToJson(pc);
  const std::string path = testing::TempDir() + name;
  std::ofstream(path) << j.dump(2);
  return path;
}

TEST(FourWayDeploy, RuntimeTakesChamberPressuresInPlaceOfPc) {
  const PlantParams<double> p = FourWayPlant();
  deploy::Runtime rt = deploy::Runtime::Load(WriteFourWayControllerFile("fw_ctl.json"));
  EXPECT_EQ(rt.configuration(), Configuration::kFourWay);
  const auto [pa, pb] = FourWayStaticPressures(p, p.supply_pressure);
  EXPECT_EQ(rt.safe_command(), FourWayNullSpool(p, pa, p.supply_pressure));
  const double L = p.retracted_length;
  deploy::RigMeasurement m;
  m.x = L + 0.15;
  m.pc = std::numeric_limits<double>::quiet_NaN();
  m.pa = pa;
  m.pb = pb;
  m.ps = p.supply_pressure;
  m.xv = rt.safe_command();
  SignalSample ref{};
  ref[0] = L + 0.151;
  const deploy::Command c = rt.Step(0.0, m, ref);
  EXPECT_EQ(c.faults, deploy::kFaultNone) << deploy::FaultNames(c.faults);
  EXPECT_NEAR(c.u, 0.25 * 1e-3, 1e-6);  // kp (x^d - x), saturation not reached
  // A three-way rig's measurement (p_c, no chambers): refused with the channel named.
  deploy::RigMeasurement three{L + 0.15, pa, p.supply_pressure, rt.safe_command()};
  const deploy::Command bad = rt.Step(0.001, three, ref);
  EXPECT_EQ(bad.faults, deploy::kFaultNonFinite | deploy::kFaultMissingChannel);
  EXPECT_EQ(bad.u, rt.safe_command());
  EXPECT_EQ(deploy::FaultNames(bad.faults), "nonfinite,missing_channel");
  // A chamber pressure out of range is out_of_range, as p_c is on a three-way rig.
  m.pb = 3.0 * p.supply_pressure;
  EXPECT_EQ(rt.Step(0.002, m, ref).faults, deploy::kFaultOutOfRange);
}

TEST(FourWayDeploy, ThreeWayRuntimeRefusesAFourWayMeasurement) {
  Json j;
  j["schema"] = "hydtune.controller/1";
  j["name"] = "pd";
  j["sample_rate"] = 1000.0;
  j["controller"] = {{"type", "pd"}, {"kp", 0.07}, {"kd", 0.0}, {"velocity", "filter"},
                     {"velocity_filter", 1e-3}};
  j["saturation"] = {{"spool_limit", 5e-3}};
  const std::string path = testing::TempDir() + "tw_ctl.json";
  std::ofstream(path) << j.dump(2);
  deploy::Runtime rt = deploy::Runtime::Load(path);
  EXPECT_EQ(rt.configuration(), Configuration::kThreeWay);
  deploy::RigMeasurement m;
  m.x = 1.37 + 0.15;
  m.pc = std::numeric_limits<double>::quiet_NaN();
  m.pa = 5e6;
  m.pb = 5e6;
  m.ps = 10.342e6;
  m.xv = 0.0;
  SignalSample ref{};
  ref[0] = 1.52;
  EXPECT_EQ(rt.Step(0.0, m, ref).faults, deploy::kFaultNonFinite | deploy::kFaultMissingChannel);
  m.pc = 5e6;
  EXPECT_EQ(rt.Step(0.001, m, ref).faults, deploy::kFaultNone);
}

}  // namespace
}  // namespace hydtune
