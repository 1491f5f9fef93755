// Physics facts of the four-way plant, (F1)-(F6) of models/hydtune/four_way.h, and its plant file.
#include <gtest/gtest.h>

#include <cmath>

#include <algorithm>
#include <fstream>
#include <stdexcept>

#include "core/integrators.h"
#include "core/simulate.h"
#include "hydtune/dual.h"
#include "hydtune/four_way.h"
#include "io/log.h"
#include "io/plant_config.h"
#include "test_util.h"
#include "test_paths.h"

namespace hydtune {
namespace {

using testing::Contains;
using testing::FailureOf;

PlantConfig Example() { return LoadPlantFile(hydtune::test::Source("/models/four_way_example.json")); }

TEST(FourWay, ExampleFileReadsTheDatasheetValues) {
  const PlantConfig c = Example();
  const PlantParams<double>& p = c.params;
  EXPECT_EQ(p.configuration, Configuration::kFourWay);
  EXPECT_DOUBLE_EQ(p.piston_area, 20e-4);
  EXPECT_DOUBLE_EQ(p.annulus_area, 10e-4);
  EXPECT_DOUBLE_EQ(p.stroke, 0.3);
  EXPECT_DOUBLE_EQ(p.mass, 15.0);
  EXPECT_DOUBLE_EQ(p.dead_volume_a, 20e-6);
  EXPECT_DOUBLE_EQ(p.dead_volume_b, 20e-6);
  EXPECT_DOUBLE_EQ(p.supply_pressure, 210e5);
  EXPECT_DOUBLE_EQ(p.underlap, 10e-6);
  EXPECT_NEAR(p.valve.natural_frequency, 2.0 * M_PI * 100.0, 1e-9);
  // Datasheet, whole valve: 40 L/min at 70 bar over P -> A and B -> T in series, 35 bar per
  // edge, at the rated opening plus the underlap.
  const double qn = 40e-3 / 60.0;
  EXPECT_NEAR(p.flow_coefficient, qn / ((1e-3 + 10e-6) * std::sqrt(35e5)), 1e-18);
  ASSERT_EQ(c.notes.size(), 1u);
  EXPECT_TRUE(Contains(c.notes[0], "sqrt(dp_N / 2)")) << c.notes[0];
  // Back through (F1) and (F2): at the rated opening with A and B joined (p_a = p_b), the
  // rated flow passes at the rated total drop, split evenly over the two edges.
  PlantParams<double> q = p;
  q.laminar_pressure = 1e-2;  // the turbulent root the datasheet assumes
  const double ps = 70e5, pm = 35e5;
  EXPECT_NEAR(FlowA(q, pm, 1e-3, ps) / qn, 1.0, 1e-9);
  EXPECT_NEAR(FlowB(q, pm, 1e-3, ps) / qn, -1.0, 1e-9);
}

TEST(FourWay, RestEquilibriumIsAtRestWithTheStaticPressures) {
  PlantParams<double> p = Example().params;
  for (const double ci : {0.0, 2e-13}) {
    p.leakage_internal = ci;
    const auto [pa, pb] = FourWayStaticPressures(p, p.supply_pressure);
    // (F6) at rest: A p_a - a p_b = -m g, with p_a + p_b = p_s + p_t.
    EXPECT_NEAR(pa, (10e-4 * 210e5 - 15.0 * 9.81) / 30e-4, 1e-6);
    EXPECT_NEAR(pa + pb, p.supply_pressure + p.tank_pressure, 1e-6);
    EXPECT_NEAR(FourWayForce(p, pa, pb), -p.mass * p.gravity, 1e-8);
    for (const double ext : {0.02, 0.15, 0.28}) {
      const FourWayState<double> s =
          FourWayEquilibrium(p, p.retracted_length + ext, p.supply_pressure);
      const FourWayState<double> f = FourWayDerivatives(p, s, s[kFwXv], p.supply_pressure);
      EXPECT_EQ(f[kFwX], 0.0);
      EXPECT_NEAR(f[kFwV], 0.0, 1e-9);  // m/s^2
      EXPECT_NEAR(f[kPa], 0.0, 1e-2);   // Pa/s, against beta / V_a ~ 1e13 1/s
      EXPECT_NEAR(f[kPb], 0.0, 1e-2);
      EXPECT_EQ(f[kFwXv], 0.0);
      EXPECT_NEAR(f[kFwXvDot], 0.0, 1e-9);
    }
    // With leakage the spool must feed it; without, the null is off centre by the load alone.
    const double xv0 = FourWayNullSpool(p, pa, p.supply_pressure);
    if (ci > 0.0) {
      p.leakage_internal = 0.0;
      EXPECT_NE(xv0, FourWayNullSpool(p, pa, p.supply_pressure));
    } else {
      EXPECT_LT(xv0, 0.0);  // p_a < p_s / 2: the null opens A a little more to tank
      EXPECT_GT(xv0, -p.underlap);
    }
  }
}

TEST(FourWay, NoFlowIntoAChamberAtTheNullSpoolAtMidPressure) {
  PlantParams<double> p = Example().params;
  for (const double pt : {0.0, 3e5}) {
    p.tank_pressure = pt;
    const double ps = p.supply_pressure, pm = 0.5 * (ps + pt);
    EXPECT_EQ(FlowA(p, pm, 0.0, ps), 0.0);
    EXPECT_EQ(FlowB(p, pm, 0.0, ps), 0.0);
    // And not at another pressure: the test can fail.
    EXPECT_GT(std::abs(FlowA(p, 0.6 * ps, 0.0, ps)), 1e-7);
    EXPECT_GT(std::abs(FlowB(p, 0.6 * ps, 0.0, ps)), 1e-7);
  }
}

TEST(FourWay, FlowBIsMinusFlowAAtMidPressureInEveryRegion) {
  PlantParams<double> p = Example().params;
  const double ps = p.supply_pressure, pm = 0.5 * (ps + p.tank_pressure), d = p.underlap;
  for (const double xv : {-1e-3, -3 * d, -d, -0.4 * d, 0.0, 0.7 * d, d, 5 * d, 1e-3}) {
    const double qa = FlowA(p, pm, xv, ps), qb = FlowB(p, pm, xv, ps);
    EXPECT_NEAR(qb, -qa, 1e-15 * (1.0 + std::abs(qa))) << xv;
    if (xv != 0.0) {
      EXPECT_GT(std::abs(qa), 0.0) << xv;
    }
  }
  // The mirror identity q_b(x_v, p) = -q_a(x_v, p_s + p_t - p) at any pressure.
  for (const double xv : {-2 * d, -0.5 * d, 0.3 * d, 4 * d})
    for (const double pb : {0.1 * ps, 0.8 * ps, 1.1 * ps})
      EXPECT_NEAR(FlowB(p, pb, xv, ps), -FlowA(p, ps + p.tank_pressure - pb, xv, ps), 1e-15);
}

TEST(FourWay, FlowsMatchTheirEdgesInAllThreeValveRegions) {
  PlantParams<double> p = Example().params;
  p.tank_pressure = 2e5;
  const double ps = p.supply_pressure, pt = p.tank_pressure, c = p.flow_coefficient;
  const double d = p.underlap, pl = p.laminar_pressure;
  const auto R = [&](double dp) { return dp / std::pow(dp * dp + pl * pl, 0.25); };
  const double pa = 0.3 * ps, pb = 0.75 * ps;
  // x_v > d: P -> A and B -> T only.
  EXPECT_NEAR(FlowA(p, pa, 4 * d, ps), c * 5 * d * R(ps - pa), 1e-18);
  EXPECT_NEAR(FlowB(p, pb, 4 * d, ps), -c * 5 * d * R(pb - pt), 1e-18);
  // |x_v| < d: all four edges open.
  const double x = 0.25 * d;
  EXPECT_NEAR(FlowA(p, pa, x, ps), c * (x + d) * R(ps - pa) - c * (d - x) * R(pa - pt), 1e-18);
  EXPECT_NEAR(FlowB(p, pb, x, ps), c * (d - x) * R(ps - pb) - c * (x + d) * R(pb - pt), 1e-18);
  // x_v < -d: A -> T and P -> B only.
  EXPECT_NEAR(FlowA(p, pa, -4 * d, ps), -c * 5 * d * R(pa - pt), 1e-18);
  EXPECT_NEAR(FlowB(p, pb, -4 * d, ps), c * 5 * d * R(ps - pb), 1e-18);
  // Above supply (braking) the signed root reverses the supply edge's flow.
  EXPECT_LT(FlowA(p, 1.2 * ps, 4 * d, ps), 0.0);
}

TEST(FourWay, ChamberRatesUseTheirOwnVolumeLeakageAndCavitationFloor) {
  PlantParams<double> p = Example().params;
  p.leakage_internal = 1e-12;
  const double ps = p.supply_pressure, x = p.retracted_length + 0.1, v = 0.05;
  const double pa = 0.4 * ps, pb = 0.6 * ps, xv = 2e-4;
  const double va = 20e-6 + 20e-4 * 0.1, vb = 20e-6 + 10e-4 * 0.2;
  EXPECT_NEAR(VolumeA(p, x), va, 1e-15);
  EXPECT_NEAR(VolumeB(p, x), vb, 1e-15);
  const double leak = 1e-12 * (pa - pb);
  EXPECT_NEAR(PressureRateA(p, x, v, pa, pb, xv, ps),
              p.bulk_modulus / va * (FlowA(p, pa, xv, ps) - 20e-4 * v - leak), 1e-3);
  EXPECT_NEAR(PressureRateB(p, x, v, pa, pb, xv, ps),
              p.bulk_modulus / vb * (FlowB(p, pb, xv, ps) + 10e-4 * v + leak), 1e-3);
  // A chamber at the cavitation pressure keeps half its stiffness, as the three-way one.
  const double pcav = p.cavitation_pressure;
  EXPECT_NEAR(PressureRateA(p, x, v, pcav, pb, xv, ps),
              0.5 * p.bulk_modulus / va * (FlowA(p, pcav, xv, ps) - 20e-4 * v - 1e-12 * (pcav - pb)),
              1e-3);
}

TEST(FourWay, DualJacobianMatchesFiniteDifferencesInEveryValveRegion) {
  const PlantParams<double> p = Example().params;
  const PlantParams<Dual<double>> pd = p.Cast<Dual<double>>();
  const double ps = p.supply_pressure, d = p.underlap;
  for (const double xv : {-5 * d, -0.5 * d, 0.3 * d, 5 * d}) {
    const FourWayState<double> s{p.retracted_length + 0.12, 0.03, 0.45 * ps, 0.55 * ps, xv, 1e-3};
    const double u = 2e-4;
    for (std::size_t j = 0; j < kFourWayStateSize; ++j) {
      FourWayState<Dual<double>> sd;
      for (std::size_t i = 0; i < kFourWayStateSize; ++i) sd[i] = Dual<double>(s[i], i == j);
      const auto fd = FourWayDerivatives(pd, sd, Dual<double>(u), Dual<double>(ps));
      const double h = 1e-6 * std::max(std::abs(s[j]), j == kFwXv ? d : 1e-3);
      FourWayState<double> sp = s, sm = s;
      sp[j] += h;
      sm[j] -= h;
      const auto fp = FourWayDerivatives(p, sp, u, ps), fm = FourWayDerivatives(p, sm, u, ps);
      for (std::size_t i = 0; i < kFourWayStateSize; ++i) {
        const double fdiff = (fp[i] - fm[i]) / (2 * h);
        EXPECT_NEAR(fd[i].d, fdiff, 1e-6 * (std::abs(fdiff) + 1.0) + 1e-5 * std::abs(fd[i].d))
            << "xv " << xv << " d f" << i << "/d s" << j;
        const double f = FourWayDerivatives(p, s, u, ps)[i];
        EXPECT_NEAR(fd[i].v, f, 1e-13 * std::abs(f));
      }
    }
  }
}

TEST(FourWay, DomainEndsWhereAChamberVolumeVanishes) {
  PlantParams<double> p = Example().params;
  FourWayState<double> s = FourWayEquilibrium(p, p.retracted_length + 0.15, p.supply_pressure);
  EXPECT_EQ(CheckFourWayDomain(p, s), DomainStatus::kOk);
  s[kFwX] = p.retracted_length + 0.301;
  EXPECT_EQ(CheckFourWayDomain(p, s), DomainStatus::kExtendedStop);
  p.end_stops.modelled = true;
  EXPECT_EQ(CheckFourWayDomain(p, s), DomainStatus::kOk);
  s[kFwX] = p.retracted_length + 0.3 + p.dead_volume_b / p.annulus_area;
  EXPECT_EQ(CheckFourWayDomain(p, s), DomainStatus::kExtended);
  s[kFwX] = p.retracted_length;
  EXPECT_EQ(CheckFourWayDomain(p, s), DomainStatus::kRetracted);
}

// --- the plant file ---

Json ExampleJson() { return LoadJsonFile(hydtune::test::Source("/models/four_way_example.json")); }

TEST(FourWayFile, ThreeWayKeysAreRefusedWithTheFourWayNames) {
  Json j = ExampleJson();
  j["dead_volume"] = "20 cm^3";
  std::string err = FailureOf([&] { PlantFromJson(j, "p.json", ""); });
  EXPECT_TRUE(Contains(err, "p.json: key 'dead_volume': ")) << err;
  EXPECT_TRUE(Contains(err, "did you mean \"dead_volume_a\" and \"dead_volume_b\"")) << err;
  j = ExampleJson();
  j["leakage"] = 0;
  err = FailureOf([&] { PlantFromJson(j, "p.json", ""); });
  EXPECT_TRUE(Contains(err, "p.json: key 'leakage': ")) << err;
  EXPECT_TRUE(Contains(err, "did you mean \"leakage_internal\"")) << err;
}

TEST(FourWayFile, FourWayKeysAreRefusedInAThreeWayFile) {
  Json j = LoadJsonFile(hydtune::test::Source("/models/paper_rig.json"));
  j["dead_volume_a"] = 0;
  std::string err = FailureOf([&] { PlantFromJson(j, "p.json", ""); });
  EXPECT_TRUE(Contains(err, "p.json: key 'dead_volume_a': is no key of a \"three_way\" plant"))
      << err;
  EXPECT_TRUE(Contains(err, "did you mean \"dead_volume\"")) << err;
  j.erase("dead_volume_a");
  j["configuration"] = "fourway";
  err = FailureOf([&] { PlantFromJson(j, "p.json", ""); });
  EXPECT_TRUE(Contains(err, "p.json: key 'configuration'")) << err;
}

TEST(FourWayFile, DoubleRodIsAFourWayPlantOnly) {
  Json j = ExampleJson();
  j["annulus_area"] = "20 cm^2";
  EXPECT_DOUBLE_EQ(PlantFromJson(j, "p.json", "").params.annulus_area, 20e-4);
  j["annulus_area"] = "21 cm^2";
  const std::string err = FailureOf([&] { PlantFromJson(j, "p.json", ""); });
  EXPECT_TRUE(Contains(err, "key 'annulus_area': expected a value at most piston_area")) << err;
  Json t = LoadJsonFile(hydtune::test::Source("/models/paper_rig.json"));
  t["annulus_area"] = t["piston_area"];
  EXPECT_TRUE(Contains(FailureOf([&] { PlantFromJson(t, "p.json", ""); }),
                       "key 'annulus_area': expected a value below piston_area"));
}

TEST(FourWayFile, ImplausibleChamberVolumeNamesItsKeyAndUnit) {
  Json j = ExampleJson();
  j["dead_volume_b"] = 20;  // 20 m^3, meant cm^3
  const std::string err = FailureOf([&] { PlantFromJson(j, "p.json", ""); });
  EXPECT_TRUE(Contains(err, "key 'dead_volume_b': 20 m^3 is no plausible dead volume of chamber B"))
      << err;
  EXPECT_TRUE(Contains(err, "did you mean")) << err;
}

TEST(FourWayFile, ALoadTheSupplyCannotHoldIsRefused) {
  Json j = ExampleJson();
  j["mass"] = "2000 kg";  // m g = 19.6 kN < a p_s = 21 kN: p_a = 4.6 bar
  EXPECT_NO_THROW(PlantFromJson(j, "p.json", ""));
  j["mass"] = "3000 kg";  // p_a < 0
  const std::string err = FailureOf([&] { PlantFromJson(j, "p.json", ""); });
  EXPECT_TRUE(Contains(err, "the plant cannot hold its load: the static chamber pressures")) << err;
}

TEST(FourWayFile, WrittenAndReadBackItIsTheSamePlant) {
  const PlantConfig a = Example();
  const Json w = PlantToJson(a);
  EXPECT_EQ(w.at("configuration"), "four_way");
  EXPECT_FALSE(w.contains("dead_volume"));
  EXPECT_FALSE(w.contains("leakage"));
  const PlantConfig b = PlantFromJson(w, "w.json", "");
  EXPECT_EQ(b.params.configuration, Configuration::kFourWay);
  VisitFields(a.params, b.params, [&](const FieldInfo& f, const auto& x, const auto& y) {
    EXPECT_EQ(x, y) << f.name;
  });
  // A three-way plant is written without the key, as before it existed.
  const Json t = PlantToJson(LoadPlantFile(hydtune::test::Source("/models/paper_rig.json")));
  EXPECT_FALSE(t.contains("configuration"));
  EXPECT_FALSE(t.contains("dead_volume_a"));
  EXPECT_TRUE(t.contains("dead_volume"));
}

// --- simulation (the integrators and SimulateRun on a four-way state) ---

TEST(FourWaySimulate, RestStaysAtRestInEveryIntegrator) {
  const PlantParams<double> p = Example().params;
  const auto supply = MakeConstant(p.supply_pressure);
  for (const char* type : {"rk", "cvode", "arkode"}) {
    IntegratorConfig c;
    c.type = type;
    auto integ = MakeIntegrator(c, p, *supply);
    const FourWayState<double> y0 =
        FourWayEquilibrium(p, p.retracted_length + 0.15, p.supply_pressure);
    FourWayState<double> y = y0;
    for (int i = 0; i < 200; ++i) integ->Advance(i * 1e-3, (i + 1) * 1e-3, y0[kFwXv], y);
    EXPECT_NEAR(y[kFwX], y0[kFwX], 1e-12) << type;
    EXPECT_NEAR(y[kFwV], 0.0, 1e-10) << type;
    EXPECT_NEAR(y[kPa], y0[kPa], 1.0) << type;  // Pa, of 69.5 bar
    EXPECT_NEAR(y[kPb], y0[kPb], 1.0) << type;
    // The three-way state is refused by a four-way integrator, not integrated.
    State<double> wrong{};
    EXPECT_THROW(integ->Advance(0.0, 1e-3, 0.0, wrong), std::logic_error);
  }
}

// A critically lapped valve (d = 0) held open at x_v > 0, no friction or gravity: at steady
// velocity A v = c x_v sqrt(p_s - p_a), a v = c x_v sqrt(p_b) (p_t = 0) and A p_a = a p_b, so
// v = c x_v sqrt(A p_s / (A^3 + a^3)).
TEST(FourWaySimulate, SteadyVelocityMatchesTheClosedFormForACriticallyLappedValve) {
  PlantParams<double> p = Example().params;
  p.underlap = 0.0;
  p.gravity = 0.0;
  p.friction.viscous = 0.0;
  p.laminar_pressure = 1.0;  // the turbulent root of the closed form
  const double A = p.piston_area, a = p.annulus_area, ps = p.supply_pressure;
  const auto supply = MakeConstant(ps);
  for (const double xv : {1e-4, 3e-4}) {
    IntegratorConfig c;
    c.type = "cvode";
    auto integ = MakeIntegrator(c, p, *supply);
    const auto [pa0, pb0] = FourWayStaticPressures(p, ps);
    FourWayState<double> y{p.retracted_length + 0.02, 0.0, pa0, pb0, xv, 0.0};
    for (int i = 0; i < 400; ++i) integ->Advance(i * 1e-3, (i + 1) * 1e-3, xv, y);
    const double v = p.flow_coefficient * xv * std::sqrt(A * ps / (A * A * A + a * a * a));
    EXPECT_NEAR(y[kFwV] / v, 1.0, 1e-4) << xv;
    EXPECT_NEAR(A * y[kPa], a * y[kPb], 1e-4 * a * y[kPb]) << xv;
  }
}

TEST(FourWaySimulate, RunCsvHasBothChambersAndTheLoadForce) {
  const PlantParams<double> p = Example().params;
  PdGains g;
  g.kp = 0.1;
  g.kd = 0.0;
  auto pd = MakePd(g);
  RunSettings s;
  s.duration = 0.2;
  s.initial_four_way = FourWayEquilibrium(p, p.retracted_length + 0.15, p.supply_pressure);
  s.reference = MakeConstant(p.retracted_length + 0.151);
  s.sensors.pc.noise = 1e4;  // each chamber through the pc channel
  const RunTrace tr = SimulateRun(p, *pd, s);
  const std::vector<std::string> fixed = {"t",  "ref", "x",  "v",     "pa",    "pb",
                                          "ps", "xv",  "u",  "force", "xv_dot"};
  ASSERT_GE(tr.columns.size(), fixed.size());
  EXPECT_TRUE(std::equal(fixed.begin(), fixed.end(), tr.columns.begin()));
  EXPECT_EQ(tr.measured_columns, kFourWayMeasuredColumns);
  EXPECT_EQ(tr.measured.size(), tr.rows() * kFourWayMeasuredColumns.size());
  for (std::size_t i = 0; i < tr.rows(); ++i) {
    EXPECT_DOUBLE_EQ(tr.at(i, tr.Column("force")),
                     FourWayForce(p, tr.at(i, tr.Column("pa")), tr.at(i, tr.Column("pb"))));
  }
  // The step of 1 mm is followed: PD closes the loop on the four-way plant.
  EXPECT_NEAR(tr.at(tr.rows() - 1, tr.Column("x")), p.retracted_length + 0.151, 1e-4);
  // The measured chambers are noisy copies of the true ones.
  const double pa_true = tr.at(5, tr.Column("pa")), pa_meas = tr.measured[5 * 7 + 3];
  EXPECT_NE(pa_true, pa_meas);
  EXPECT_NEAR(pa_true, pa_meas, 6e4);
}

// --- logs of a four-way plant ---

// A rig log at rest, pressures in bar under the given column names.
std::string WriteBarLog(const std::string& name, const std::string& pa, const std::string& pb) {
  const std::string path = ::testing::TempDir() + "/" + name;
  std::ofstream f(path);
  f << "t,x,xv," << pa << "," << pb << ",ps,u\n";
  for (int i = 0; i < 100; ++i)
    f << i * 1e-3 << ",0.65,-1.74e-6,69.5,140.5,2.1e7,-1.74e-6\n";
  return path;
}

TEST(FourWayLog, ColumnsMapThePressuresOfBothChambers) {
  const PlantParams<double> p = Example().params;
  const std::string path = WriteBarLog("fw_bar.csv", "P_A", "P_B");
  ColumnMap map;
  map["pa"] = ColumnSpec{"P_A", "bar"};
  map["pb"] = ColumnSpec{"P_B", "bar"};
  const LogData log = ReadLog(path, map, &p);
  ASSERT_EQ(log.rows(), 100u);
  EXPECT_DOUBLE_EQ(log.pa[0], 69.5e5);
  EXPECT_DOUBLE_EQ(log.pb[99], 140.5e5);
  EXPECT_TRUE(log.pc.empty());
  // Unmapped, the pressures read as Pa: refused naming the column and the map that reads it.
  const std::string plain = WriteBarLog("fw_bar_plain.csv", "pa", "pb");
  std::string err = FailureOf([&] { ReadLog(plain, {}, &p); });
  EXPECT_TRUE(Contains(err, "column 'pa': median 69.5 Pa")) << err;
  EXPECT_TRUE(Contains(err, "a chamber pressure")) << err;
  EXPECT_TRUE(Contains(err, "\"unit\": \"bar\"")) << err;
  // pc is a three-way signal; a three-way plant's log needs it.
  map["pc"] = ColumnSpec{"P_A", "bar"};
  err = FailureOf([&] { ReadLog(path, map, &p); });
  EXPECT_TRUE(Contains(err, "signal 'pc' is no signal of a four_way plant")) << err;
  const PlantParams<double> three = LoadPlantFile(hydtune::test::Source("/models/paper_rig.json")).params;
  err = FailureOf([&] { ReadLog(plain, {}, &three); });
  EXPECT_TRUE(Contains(err, "missing column 'pc'; required columns: t, x, xv, pc, u")) << err;
}

}  // namespace
}  // namespace hydtune
