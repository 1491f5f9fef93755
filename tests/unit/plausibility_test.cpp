// Plausible inputs: every plant field has a plausible range (plant_fields.h);
// a user's value outside it is refused with the range and the unit that was likely meant, and a
// log whose units do not fit the plant is refused with the likely unit and --columns. Plant
// variations (corners, draws) are held to the physical bounds alone.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>

#include "core/errors.h"
#include "core/plant_variation.h"
#include "hydtune/plant_fields.h"
#include "io/json_reader.h"
#include "io/log.h"
#include "io/plant_config.h"
#include "test_paths.h"

namespace hydtune {
namespace {

const std::string kSource = hydtune::test::SourceDir();

std::string FailureOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

bool Contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

Json PaperJson() { return LoadJsonFile(kSource + "/models/paper_rig.json"); }

// The paper rig's file with one key set to `value` (a JSON number or a "<number> <unit>").
std::string ErrorWith(const std::string& key, const Json& value) {
  Json j = PaperJson();
  const auto dot = key.find('.');
  (dot == std::string::npos ? j[key] : j[key.substr(0, dot)][key.substr(dot + 1)]) = value;
  return FailureOf([&] { PlantFromJson(j, "p.json", ""); });
}

TEST(Plausibility, DefaultsAndCommittedPlantsArePlausible) {
  EXPECT_FALSE(CheckPlausible(PlantParams<double>{}));
  VisitFieldInfo([](const FieldInfo& f) {
    if (!f.plausible) return;
    EXPECT_GE(f.plausible->typical, f.plausible->lo) << f.name;
    EXPECT_LE(f.plausible->typical, f.plausible->hi) << f.name;
  });
  for (const char* f : {"/models/paper_rig.json", "/experiments/examples/identify/guess.json",
                        "/experiments/examples/identify/true_plant.json",
                        "/experiments/examples/identify/identified.json"}) {
    EXPECT_NO_THROW(LoadPlantFile(kSource + f)) << f;
  }
}

TEST(Plausibility, PlainNumbersOffByAUnitNameTheRangeAndTheUnit) {
  EXPECT_EQ(ErrorWith("bulk_modulus", 12000),
            "p.json: key 'bulk_modulus': 12000 Pa is no plausible bulk modulus for oil (1e8 to "
            "5e9 Pa); did you mean \"12000 bar\"? A plain number is read in SI units (Pa)");
  EXPECT_TRUE(Contains(ErrorWith("stroke", 300),
                       "key 'stroke': 300 m is no plausible stroke (0.001 to 20 m); did you mean "
                       "\"300 mm\"?"));
  EXPECT_TRUE(Contains(ErrorWith("underlap", 10),
                       "key 'underlap': 10 m is no plausible valve underlap (0 to 0.001 m); did "
                       "you mean \"10 um\"?"));
  EXPECT_TRUE(Contains(ErrorWith("underlap", 0.0554), "did you mean \"0.0554 mm\"?"));
  EXPECT_TRUE(Contains(ErrorWith("valve.spool_limit", 5), "did you mean \"5 mm\"?"));
  EXPECT_TRUE(Contains(ErrorWith("piston_area", 11.4), "did you mean \"11.4 cm^2\"?"));
  EXPECT_TRUE(Contains(ErrorWith("valve.natural_frequency", 2), "did you mean \"2 Hz\"?"));
  EXPECT_TRUE(Contains(ErrorWith("valve.delay", 5), "did you mean \"5 ms\"?"));
  EXPECT_TRUE(Contains(ErrorWith("retracted_length", 1370), "did you mean \"1370 mm\"?"));
  EXPECT_TRUE(Contains(ErrorWith("mass", 3e7), "did you mean \"30000000.0 g\"?"));
  // A supply in bar or psi is a unit slip before it is a load the supply cannot hold.
  EXPECT_TRUE(Contains(ErrorWith("supply_pressure", 210),
                       "key 'supply_pressure': 210 Pa is no plausible supply pressure (1e5 to "
                       "1e8 Pa); did you mean \"210 bar\"?"));
  EXPECT_TRUE(Contains(ErrorWith("supply_pressure", 3000), "did you mean \"3000 psi\"?"));
  // Written with a unit: the value as written, and no suggestion when no unit fits.
  EXPECT_EQ(ErrorWith("bulk_modulus", "12 kPa"),
            "p.json: key 'bulk_modulus': \"12 kPa\" (1.2e4 Pa) is no plausible bulk modulus for "
            "oil (1e8 to 5e9 Pa)");
  EXPECT_TRUE(Contains(ErrorWith("underlap", "5.5 mm"), "did you mean \"5.5 um\"?"));
  // Fields without units say what the number is.
  EXPECT_TRUE(Contains(ErrorWith("valve.damping", 60), "a ratio: 0.7, not 70"));
  EXPECT_TRUE(Contains(ErrorWith("flow_coefficient", 0.5), "\"rated_flow\""));
  EXPECT_TRUE(Contains(ErrorWith("leakage", 0.1), "1 L/min per bar is 1.67e-10"));
  // The physical bounds still come first, in their own words.
  EXPECT_EQ(ErrorWith("bulk_modulus", -7e8),
            "p.json: key 'bulk_modulus': expected a positive pressure, got -700000000.0");
}

TEST(Plausibility, RangesSetByOtherFields) {
  // 50 L of dead volume on a 0.34 L cylinder: at most 1 L + 10 x A * stroke.
  const std::string dv = ErrorWith("dead_volume", 0.05);
  EXPECT_TRUE(Contains(dv, "key 'dead_volume': 0.05 m^3 is no plausible dead volume (0 to "
                           "0.00442 m^3: 1 L of hoses and valve block + 10 x the swept volume "
                           "piston_area * stroke = 0.000342 m^3); did you mean \"0.05 L\"?"))
      << dv;
  EXPECT_EQ(ErrorWith("dead_volume", "4 L"), "");
  // The same 50 L on a press (0.3 m^2 x 1.5 m) is plausible.
  Json press = PaperJson();
  press["piston_area"] = "0.3 m^2";
  press["annulus_area"] = "0.2 m^2";
  press["stroke"] = "1.5 m";
  press["mass"] = "20000 kg";
  press["dead_volume"] = "50 L";
  EXPECT_NO_THROW(PlantFromJson(press, "press.json", ""));
  // An underlap past the spool's travel.
  Json j = PaperJson();
  j["valve"]["spool_limit"] = "0.5 mm";
  j["underlap"] = "0.8 mm";
  EXPECT_TRUE(Contains(FailureOf([&] { PlantFromJson(j, "p.json", ""); }),
                       "key 'underlap': \"0.8 mm\" (0.0008 m) is no plausible valve underlap (0 "
                       "to 0.0005 m: at most valve.spool_limit)"));
}

TEST(Plausibility, RigsFromLabToPressLoad) {
  // A small lab rig: 8 mm bore, 20 mm stroke, 50 g, 70 bar, a fast valve.
  Json lab = PaperJson();
  for (const auto& [k, v] : std::initializer_list<std::pair<const char*, const char*>>{
           {"piston_area", "0.5 cm^2"}, {"annulus_area", "0.3 cm^2"}, {"stroke", "20 mm"},
           {"retracted_length", "0 m"}, {"mass", "0.05 kg"}, {"supply_pressure", "70 bar"},
           {"bulk_modulus", "1200 MPa"}, {"dead_volume", "20 cm^3"}, {"underlap", "2 um"}})
    lab[k] = v;
  lab["flow_coefficient"] = 2e-5;
  lab["valve"]["natural_frequency"] = "600 Hz";
  lab["valve"]["spool_limit"] = "0.2 mm";
  lab["end_stops"]["cushion"] = "1 mm";
  lab["friction"]["viscous"] = 20;
  EXPECT_NO_THROW(PlantFromJson(lab, "lab.json", ""));
  // A large press: 0.5 m^2, 2 m stroke, 100 t, 350 bar, a slow valve.
  Json press = PaperJson();
  for (const auto& [k, v] : std::initializer_list<std::pair<const char*, const char*>>{
           {"piston_area", "0.5 m^2"}, {"annulus_area", "0.1 m^2"}, {"stroke", "2 m"},
           {"mass", "100000 kg"}, {"supply_pressure", "350 bar"}, {"dead_volume", "200 L"},
           {"underlap", "0.3 mm"}})
    press[k] = v;
  press["flow_coefficient"] = 5e-3;
  press["valve"]["natural_frequency"] = "15 Hz";
  press["valve"]["damping"] = 1.5;
  press["valve"]["spool_limit"] = "12 mm";
  press["friction"]["viscous"] = 2e6;
  press["friction"]["coulomb"] = 5e4;
  EXPECT_NO_THROW(PlantFromJson(press, "press.json", ""));
}

TEST(Plausibility, VariationsAreHeldToThePhysicalBoundsOnly) {
  // A plant near the edge of a range: its -20 % corner leaves the range, and corners, ranges
  // and draws are not refused for it (plausibility is about what a user writes).
  PlantParams<double> p = LoadPlantFile(kSource + "/models/paper_rig.json").params;
  p.bulk_modulus = 1.1e8;
  ASSERT_FALSE(CheckPlausible(p));
  std::vector<tune::NamedPlant> corners;
  EXPECT_FALSE(tune::CornerPlants(p, {{"bulk_modulus", 0.8, 1.2}}, &corners));
  ASSERT_EQ(corners.size(), 2u);
  EXPECT_TRUE(CheckPlausible(corners[0].second));  // 8.8e7 Pa: outside, and still used
  EXPECT_FALSE(CheckPlant(corners[0].second));
  // Every variable field of the paper rig scaled by 0.8 and 1.2 stays plausible.
  const PlantParams<double> paper = LoadPlantFile(kSource + "/models/paper_rig.json").params;
  for (const std::string& name : tune::VariableFieldNames(paper.configuration)) {
    for (const double f : {0.8, 1.2}) {
      PlantParams<double> q;
      ASSERT_FALSE(tune::ScalePlant(paper, {{name, f}}, &q)) << name;
      EXPECT_FALSE(CheckPlausible(q)) << name << " x" << f;
    }
  }
}

class LogUnits : public ::testing::Test {
 protected:
  void SetUp() override {
    char tmpl[] = "/tmp/hydtune_plaus_XXXXXX";
    dir_ = mkdtemp(tmpl);
    plant_ = LoadPlantFile(kSource + "/models/paper_rig.json").params;
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  // A 1 kHz log near mid-stroke: t [s], x [m], xv [m], pc, ps [Pa], u [m], each column
  // scaled by the given factor (the unit the log was written in).
  std::string Write(const std::string& name, double t_scale, double x_scale, double xv_scale,
                    double p_scale, bool with_ps = true) {
    const std::string path = dir_ + "/" + name;
    std::ofstream f(path);
    f << (with_ps ? "t,x,xv,pc,ps,u\n" : "t,x,xv,pc,u\n");
    for (int k = 0; k < 50; ++k) {
      f << k * 1e-3 * t_scale << "," << (1.52 + 1e-5 * k) * x_scale << "," << 2e-3 * xv_scale
        << "," << 5.48e6 * p_scale;
      if (with_ps) f << "," << 10.34e6 * p_scale;
      f << ",0\n";
    }
    return path;
  }
  std::string dir_;
  PlantParams<double> plant_;
};

TEST_F(LogUnits, AnSiLogPasses) {
  EXPECT_NO_THROW(ReadLog(Write("si.csv", 1, 1, 1, 1), {}, &plant_));
  EXPECT_NO_THROW(ReadLog(Write("si_nops.csv", 1, 1, 1, 1, false), {}, &plant_));
  EXPECT_NO_THROW(ReadLog(Write("ms.csv", 1e3, 1, 1, 1)));  // no plant, no units to check
}

TEST_F(LogUnits, TimeInMsOrUs) {
  const std::string ms = Write("ms.csv", 1e3, 1, 1, 1);
  EXPECT_EQ(FailureOf([&] { ReadLog(ms, {}, &plant_); }),
            ms + ": column 't': the median sample interval is 1 s, outside 1e-5 to 0.1 s (10 Hz "
                 "to 100 kHz) for a servo log; it looks like ms: a log is read in SI units "
                 "unless `--columns MAP.json` maps it, here MAP.json = {\"t\": {\"column\": "
                 "\"t\", \"unit\": \"ms\"}}");
  const std::string us = Write("us.csv", 1e6, 1, 1, 1);
  EXPECT_TRUE(Contains(FailureOf([&] { ReadLog(us, {}, &plant_); }), "\"unit\": \"us\""));
  // Mapped as the message says, it reads.
  ColumnMap map;
  map["t"] = {"t", "ms"};
  const LogData log = ReadLog(ms, map, &plant_);
  EXPECT_DOUBLE_EQ(log.t[1], 1e-3);
}

TEST_F(LogUnits, PressuresInBar) {
  const std::string bar = Write("bar.csv", 1, 1, 1, 1e-5);
  EXPECT_EQ(FailureOf([&] { ReadLog(bar, {}, &plant_); }),
            bar + ": column 'ps': median 103.4 Pa is far from the plant's supply_pressure "
                  "1.034e7 Pa (expected within a factor 2); the pressures look like bar: a log "
                  "is read in SI units unless `--columns MAP.json` maps them, here MAP.json = "
                  "{\"pc\": {\"column\": \"pc\", \"unit\": \"bar\"}, \"ps\": {\"column\": "
                  "\"ps\", \"unit\": \"bar\"}}");
  // Without a ps column, p_c alone.
  const std::string pc_bar = Write("pc_bar.csv", 1, 1, 1, 1e-5, false);
  EXPECT_TRUE(Contains(FailureOf([&] { ReadLog(pc_bar, {}, &plant_); }),
                       "column 'pc': median 54.8 Pa, largest |p_c| 54.8 Pa: a control pressure "
                       "between 1 % and 3 x the supply pressure 1.034e7 Pa was expected; it "
                       "looks like bar"));
  const std::string mpa = Write("mpa.csv", 1, 1, 1, 1e-6);
  EXPECT_TRUE(Contains(FailureOf([&] { ReadLog(mpa, {}, &plant_); }), "look like MPa"));
  ColumnMap map;
  map["pc"] = {"pc", "bar"};
  map["ps"] = {"ps", "bar"};
  EXPECT_NEAR(ReadLog(bar, map, &plant_).ps[0], 10.34e6, 1.0);
}

TEST_F(LogUnits, PositionAndSpoolInMm) {
  const std::string x = Write("x_mm.csv", 1, 1e3, 1, 1);
  EXPECT_TRUE(Contains(FailureOf([&] { ReadLog(x, {}, &plant_); }),
                       "column 'x': median 1520 m puts the piston 1519 m past the retracted "
                       "length L = 1.37 m, beyond the stroke 0.3 m; it looks like mm"));
  const std::string xv = Write("xv_mm.csv", 1, 1, 1e3, 1);
  EXPECT_TRUE(Contains(FailureOf([&] { ReadLog(xv, {}, &plant_); }),
                       "column 'xv': largest |x_v| 2 m is beyond the plant's "
                       "valve.spool_limit 0.005 m; it looks like mm"));
}

}  // namespace
}  // namespace hydtune
