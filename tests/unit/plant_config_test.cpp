#include "io/plant_config.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <string>

#include "core/errors.h"
#include "test_paths.h"

namespace hydtune {
namespace {

// A complete plant file in mixed units; each test breaks one thing.
Json GoodPlant() {
  return Json::parse(R"({
    "schema": "hydtune.plant/1",
    "name": "test_rig",
    "piston_area": "11.4 cm^2",
    "annulus_area": 6.33e-4,
    "retracted_length": "1.37 m",
    "stroke": "300 mm",
    "supply_pressure": "1500 psi",
    "bulk_modulus": "700 MPa",
    "flow_coefficient": 1.5e-4,
    "underlap": "55.4 um",
    "mass": "30 kg",
    "valve": {"natural_frequency": "255 rad/s", "damping": 0.6, "spool_limit": "5 mm"},
    "friction": {"viscous": "1000 N s/m"}
  })");
}

std::string FailureOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

std::string PlantError(const Json& j) {
  return FailureOf([&] { PlantFromJson(j, "plant.json", ""); });
}

bool Contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

// Every field, through the plant's field list (plant_fields_test checks the list is complete).
void ExpectSamePlant(const PlantParams<double>& a, const PlantParams<double>& b) {
  VisitFields(a, b, [](const FieldInfo& f, const auto& x, const auto& y) {
    EXPECT_EQ(x, y) << f.name;
  });
}

TEST(PlantConfigTest, ShippedPaperRigLoads) {
  const std::string path = hydtune::test::SourceDir() + "/models/paper_rig.json";
  const PlantConfig plant = LoadPlantFile(path);
  const PlantParams<double>& p = plant.params;
  EXPECT_EQ(plant.name, "paper_rig");
  EXPECT_EQ(plant.source, path);
  EXPECT_DOUBLE_EQ(p.piston_area, 1.14e-3);
  EXPECT_DOUBLE_EQ(p.annulus_area, 6.33e-4);
  EXPECT_NEAR(p.supply_pressure, 1500 * 6894.757293168, 1500 * 6894.757293168 * 1e-12);
  EXPECT_NEAR(p.supply_pressure, 10.342e6, 10.342e6 * 1e-4);
  EXPECT_EQ(p.bulk_modulus, 7e8);
  EXPECT_EQ(p.valve.natural_frequency, 255.0);
  EXPECT_EQ(p.valve.damping, 0.6);
  EXPECT_DOUBLE_EQ(p.valve.spool_limit, 5e-3);
  EXPECT_DOUBLE_EQ(p.underlap, 55.4e-6);
  EXPECT_EQ(p.mass, 30.0);
  EXPECT_EQ(p.friction.viscous, 1000.0);
  EXPECT_DOUBLE_EQ(p.laminar_pressure, 1e4);
  EXPECT_DOUBLE_EQ(p.cavitation_pressure, -1e5);
  EXPECT_FALSE(p.end_stops.modelled);
  EXPECT_TRUE(plant.identification.is_null());
}

TEST(PlantConfigTest, OptionalKeysTakeTheStructDefaults) {
  const PlantConfig plant = PlantFromJson(GoodPlant(), "plant.json", "");
  const PlantParams<double> d;
  const PlantParams<double>& p = plant.params;
  EXPECT_EQ(p.dead_volume, d.dead_volume);
  EXPECT_EQ(p.tank_pressure, d.tank_pressure);
  EXPECT_EQ(p.leakage, d.leakage);
  EXPECT_EQ(p.gravity, 9.81);
  EXPECT_EQ(p.laminar_pressure, d.laminar_pressure);
  EXPECT_EQ(p.cavitation_pressure, d.cavitation_pressure);
  EXPECT_EQ(p.cavitation_width, d.cavitation_width);
  EXPECT_EQ(p.valve.delay, 0.0);
  EXPECT_EQ(p.friction.coulomb, d.friction.coulomb);
  EXPECT_EQ(p.friction.stribeck_velocity, d.friction.stribeck_velocity);
  EXPECT_EQ(p.friction.smoothing_velocity, d.friction.smoothing_velocity);
  EXPECT_EQ(p.end_stops.modelled, d.end_stops.modelled);
  EXPECT_EQ(p.end_stops.stiffness, d.end_stops.stiffness);
  EXPECT_EQ(p.end_stops.cushion, d.end_stops.cushion);
  EXPECT_EQ(plant.source, "");
}

TEST(PlantConfigTest, RoundTripIsExact) {
  Json j = GoodPlant();
  // Values without a short decimal form, and every optional block.
  j["dead_volume"] = 1.0 / 3.0 * 1e-5;
  j["tank_pressure"] = "1.1 bar";
  j["leakage"] = 1e-13;
  j["gravity"] = -9.80665;
  j["valve"]["delay"] = "1.7 ms";
  j["valve"]["natural_frequency"] = "40.3 Hz";
  j["friction"]["coulomb"] = 12.345678901234567;
  j["friction"]["stribeck"] = 3;
  j["end_stops"] = {
      {"modelled", true}, {"stiffness", 2e9}, {"damping", "1e5 N*s/m"}, {"cushion", "4 mm"}};
  j["identification"] = {{"cost", 0.25}, {"method", "ceres"}};
  const PlantConfig a = PlantFromJson(j, "plant.json", "");

  const Json out = PlantToJson(a);
  EXPECT_EQ(out.at("schema"), "hydtune.plant/1");
  EXPECT_EQ(out.at("name"), "test_rig");
  EXPECT_TRUE(out.at("supply_pressure").is_number());
  EXPECT_TRUE(out.at("valve").at("spool_limit").is_number());
  EXPECT_EQ(out.at("identification"), j["identification"]);

  const PlantConfig b = PlantFromJson(out, "out.json", "");
  EXPECT_EQ(b.name, a.name);
  ExpectSamePlant(b.params, a.params);
  EXPECT_EQ(b.identification, a.identification);

  // Through text as written to disk.
  const PlantConfig c = PlantFromJson(ParseJsonText(DumpJson(out), "out.json"), "out.json", "");
  ExpectSamePlant(c.params, a.params);
}

TEST(PlantConfigTest, MissingRequiredKey) {
  Json j = GoodPlant();
  j.erase("bulk_modulus");
  EXPECT_EQ(PlantError(j), "plant.json: key 'bulk_modulus': required key is missing");
  j = GoodPlant();
  j["valve"].erase("spool_limit");
  EXPECT_EQ(PlantError(j), "plant.json: key 'valve.spool_limit': required key is missing");
  j = GoodPlant();
  j.erase("friction");
  EXPECT_EQ(PlantError(j), "plant.json: key 'friction': required key is missing");
  j = GoodPlant();
  j.erase("name");
  EXPECT_EQ(PlantError(j), "plant.json: key 'name': required key is missing");
}

TEST(PlantConfigTest, SchemaChecked) {
  Json j = GoodPlant();
  j["schema"] = "hydtune.plant/2";
  EXPECT_EQ(PlantError(j),
            "plant.json: key 'schema': expected \"hydtune.plant/1\", got \"hydtune.plant/2\"");
  j.erase("schema");
  EXPECT_EQ(PlantError(j), "plant.json: key 'schema': required key is missing");
}

TEST(PlantConfigTest, NegativeBulkModulus) {
  Json j = GoodPlant();
  j["bulk_modulus"] = "-700 MPa";
  EXPECT_EQ(PlantError(j),
            "plant.json: key 'bulk_modulus': expected a positive pressure, got -700 MPa");
  j["bulk_modulus"] = -7e8;
  EXPECT_TRUE(Contains(PlantError(j), "expected a positive pressure"));
}

TEST(PlantConfigTest, AnnulusNotSmallerThanPiston) {
  Json j = GoodPlant();
  j["annulus_area"] = "11.4 cm^2";
  const std::string err = PlantError(j);
  EXPECT_TRUE(Contains(err, "plant.json: key 'annulus_area': expected a value below piston_area"))
      << err;
  j["annulus_area"] = "12 cm^2";
  EXPECT_TRUE(Contains(PlantError(j), "key 'annulus_area'"));
}

TEST(PlantConfigTest, WrongUnitAndTypeNamed) {
  Json j = GoodPlant();
  j["valve"]["spool_limit"] = "5 MPa";
  EXPECT_EQ(PlantError(j),
            "plant.json: key 'valve.spool_limit': unit 'MPa' is a pressure, expected a length "
            "(m, cm, mm, µm, um)");
  j = GoodPlant();
  j["mass"] = "NaN kg";
  EXPECT_EQ(PlantError(j), "plant.json: key 'mass': 'NaN' is not a finite number");
  j = GoodPlant();
  j["end_stops"] = {{"modelled", "yes"}};
  EXPECT_TRUE(Contains(PlantError(j), "key 'end_stops.modelled': expected true or false"));
  j = GoodPlant();
  j["identification"] = 3;
  EXPECT_TRUE(Contains(PlantError(j), "key 'identification': expected an object"));
}

TEST(PlantConfigTest, UnknownKeysSuggestTheNearest) {
  Json j = GoodPlant();
  j["dead_volum"] = 0;
  EXPECT_EQ(PlantError(j), "plant.json: unknown key 'dead_volum' (did you mean 'dead_volume'?)");
  j = GoodPlant();
  j["valve"]["delai"] = 0;
  EXPECT_EQ(PlantError(j), "plant.json: unknown key 'valve.delai' (did you mean 'delay'?)");
  j = GoodPlant();
  j.erase("bulk_modulus");
  j["bulk_modulas"] = "700 MPa";
  EXPECT_TRUE(Contains(PlantError(j), "'bulk_modulas' a misspelling"));
}

TEST(PlantConfigTest, InlinePlantErrorsCarryThePath) {
  Json exp = {{"plant", GoodPlant()}};
  exp["plant"]["mass"] = 0;
  EXPECT_EQ(FailureOf([&] { PlantFromJson(exp["plant"], "experiments/x.json", "plant"); }),
            "experiments/x.json: key 'plant.mass': expected a positive mass, got 0");
}

TEST(PlantConfigTest, PlantThatCannotHoldItsLoad) {
  Json j = GoodPlant();
  j["mass"] = "3000 kg";  // m g > a p_s: p_c at rest would be negative
  const std::string err = PlantError(j);
  EXPECT_TRUE(Contains(err, "plant.json: the plant cannot hold its load")) << err;
  EXPECT_TRUE(Contains(err, "outside (tank_pressure, supply_pressure)")) << err;
}

TEST(PlantConfigTest, ValidatePlantRanges) {
  const PlantParams<double> good = PlantFromJson(GoodPlant(), "p.json", "").params;
  EXPECT_NO_THROW(ValidatePlant(good, "p.json", ""));
  const auto error_with = [&](const std::function<void(PlantParams<double>&)>& change) {
    PlantParams<double> p = good;
    change(p);
    return FailureOf([&] { ValidatePlant(p, "p.json", "plant"); });
  };
  EXPECT_TRUE(Contains(error_with([](auto& p) { p.stroke = p.end_stops.cushion; }),
                       "key 'plant.stroke': expected a value above end_stops.cushion"));
  EXPECT_TRUE(Contains(error_with([](auto& p) { p.tank_pressure = p.supply_pressure; }),
                       "key 'plant.tank_pressure': expected a value below supply_pressure"));
  EXPECT_TRUE(Contains(error_with([](auto& p) { p.cavitation_pressure = 0.0; }),
                       "key 'plant.cavitation_pressure': expected a value below tank_pressure"));
  EXPECT_TRUE(
      Contains(error_with([](auto& p) { p.gravity = std::numeric_limits<double>::quiet_NaN(); }),
               "key 'plant.gravity': expected a finite value"));
  EXPECT_TRUE(Contains(error_with([](auto& p) { p.piston_area = 0.0; }),
                       "key 'plant.piston_area': expected a positive value [m^2], got 0 m^2"));
  EXPECT_TRUE(Contains(error_with([](auto& p) { p.friction.smoothing_velocity = 0.0; }),
                       "key 'plant.friction.smoothing_velocity'"));
  EXPECT_TRUE(Contains(error_with([](auto& p) { p.valve.delay = -1e-3; }),
                       "key 'plant.valve.delay': expected a non-negative value"));
  EXPECT_TRUE(Contains(error_with([](auto& p) { p.end_stops.damping = -1.0; }),
                       "key 'plant.end_stops.damping'"));
  EXPECT_TRUE(Contains(error_with([](auto& p) { p.laminar_pressure = 0.0; }),
                       "key 'plant.laminar_pressure'"));
  EXPECT_TRUE(Contains(error_with([](auto& p) { p.underlap = -1e-6; }), "key 'plant.underlap'"));
}

TEST(PlantConfigTest, MissingPlantFile) {
  EXPECT_TRUE(Contains(FailureOf([] { LoadPlantFile("/nonexistent/plant.json"); }),
                       "/nonexistent/plant.json: cannot open"));
}


TEST(PlantConfigTest, FlowCoefficientFromValveDatasheet) {
  Json j = LoadJsonFile(hydtune::test::Source("/models/paper_rig.json"));
  // 40 L/min at 35 bar per edge, 1 mm rated opening; the paper rig's underlap is 55.4 um.
  j["flow_coefficient"] = {{"rated_flow", "40 L/min"}, {"rated_pressure_drop", "35 bar"},
                           {"rated_opening", "1 mm"}};
  const PlantConfig c = PlantFromJson(j, "datasheet.json", "");
  const double qn = 40e-3 / 60.0, dpn = 35e5, xn = 1e-3, d = 55.4e-6;
  EXPECT_NEAR(c.params.flow_coefficient, qn / ((xn + d) * std::sqrt(dpn)), 1e-12);
  // Eq. (3) as coded gives back the rated flow at the rated opening and drop (one edge open,
  // the other closed: p_c at tank, dp_N across the supply edge).
  PlantParams<double> p = c.params;
  p.tank_pressure = 0.0;
  const double q = Flow(p, 0.0, xn, dpn);
  EXPECT_NEAR(q / qn, 1.0, 1e-5);  // the laminar regularisation: (p_lam/dp)^2 / 4 = 2e-6
  // Without the underlap c came out d / x_N = 5.5 % too high.
  EXPECT_NEAR(qn / (xn * std::sqrt(dpn)) / c.params.flow_coefficient - 1.0, d / xn, 1e-12);
  ASSERT_EQ(c.notes.size(), 1u);
  EXPECT_NE(c.notes[0].find("Q_N / ((x_N + d) sqrt(dp_N))"), std::string::npos) << c.notes[0];
  EXPECT_NE(c.notes[0].find("5.54e-05 m"), std::string::npos) << c.notes[0];
  // The underlap comes after flow_coefficient in the file: its value as given is used.
  j["underlap"] = "10 um";
  EXPECT_NEAR(PlantFromJson(j, "datasheet.json", "").params.flow_coefficient,
              qn / ((xn + 10e-6) * std::sqrt(dpn)), 1e-12);
  j["flow_coefficient"]["rated_opening"] = "1 bar";
  EXPECT_THROW(PlantFromJson(j, "datasheet.json", ""), InputError);
}

// The valve's electrical side: a current or a voltage with its opening, both or neither.
TEST(PlantConfigTest, ValveRatedSignalReadsWithItsUnit) {
  Json j = LoadJsonFile(hydtune::test::Source("/models/paper_rig.json"));
  const PlantParams<double> none = PlantFromJson(j, "plant.json", "").params;
  EXPECT_EQ(none.valve.signal_unit, SignalUnit::kNone);
  EXPECT_EQ(none.valve.rated_signal, 0.0);
  EXPECT_FALSE(PlantToJson({"p", none})["valve"].contains("rated_signal"));
  j["valve"]["rated_signal"] = "40 mA";
  j["valve"]["rated_opening"] = "4 mm";
  const PlantConfig c = PlantFromJson(j, "plant.json", "");
  EXPECT_EQ(c.params.valve.signal_unit, SignalUnit::kAmpere);
  EXPECT_EQ(c.params.valve.rated_signal, 0.04);
  EXPECT_EQ(c.params.valve.rated_opening, 4e-3);
  // Written with the unit (a plain number would not say A or V), read back the same.
  const Json w = PlantToJson(c);
  EXPECT_EQ(w["valve"]["rated_signal"], "0.04 A");
  EXPECT_EQ(w["valve"]["rated_opening"], 4e-3);
  const PlantConfig back = PlantFromJson(PlantFileJson(c), "back.json", "", PlantAuthor::kUser);
  ExpectSamePlant(back.params, c.params);
  EXPECT_EQ(back.params.valve.signal_unit, SignalUnit::kAmpere);
  EXPECT_EQ(c.params.Cast<double>().valve.signal_unit, SignalUnit::kAmpere);
  j["valve"]["rated_signal"] = "10 V";
  EXPECT_EQ(PlantFromJson(j, "plant.json", "").params.valve.signal_unit, SignalUnit::kVolt);
}

TEST(PlantConfigTest, BadValveRatedSignalsNameTheKey) {
  Json j = LoadJsonFile(hydtune::test::Source("/models/paper_rig.json"));
  j["valve"]["rated_signal"] = "10 mA";
  std::string e = PlantError(j);
  EXPECT_TRUE(Contains(e, "plant.json: key 'valve.rated_signal': given without "
                          "valve.rated_opening: expected the spool opening")) << e;
  j["valve"].erase("rated_signal");
  j["valve"]["rated_opening"] = "1 mm";
  e = PlantError(j);
  EXPECT_TRUE(Contains(e, "key 'valve.rated_opening': given without valve.rated_signal")) << e;
  j["valve"]["rated_signal"] = 10;
  e = PlantError(j);
  EXPECT_TRUE(Contains(e, "key 'valve.rated_signal': a plain number (10) is ambiguous")) << e;
  j["valve"]["rated_signal"] = "10 bar";
  e = PlantError(j);
  EXPECT_TRUE(Contains(e, "key 'valve.rated_signal': unit 'bar' is a pressure, expected a "
                          "current or voltage (A, mA, V, mV)")) << e;
  j["valve"]["rated_signal"] = "0 mA";
  EXPECT_TRUE(Contains(PlantError(j), "expected a positive current or voltage")) << PlantError(j);
  j["valve"]["rated_signal"] = "10 mA";
  j["valve"]["rated_opening"] = "0 mm";
  EXPECT_TRUE(Contains(PlantError(j), "key 'valve.rated_opening': expected a positive length"));
  j["valve"]["rated_opening"] = 1;  // 1 m
  EXPECT_TRUE(Contains(PlantError(j), "is no plausible spool opening at the rated signal"));
}

// The datasheet's flow at the rated signal: its opening is the valve's.
TEST(PlantConfigTest, DatasheetFlowAtTheRatedSignal) {
  Json j = LoadJsonFile(hydtune::test::Source("/models/paper_rig.json"));
  j["flow_coefficient"] = {{"rated_flow", "40 L/min"}, {"rated_pressure_drop", "35 bar"},
                           {"rated_opening", "4 mm"}};
  const double explicit_c = PlantFromJson(j, "plant.json", "").params.flow_coefficient;
  j["flow_coefficient"].erase("rated_opening");
  std::string e = PlantError(j);
  EXPECT_TRUE(Contains(e, "key 'flow_coefficient': expected rated_opening")) << e;
  EXPECT_TRUE(Contains(e, "or valve.rated_signal and valve.rated_opening")) << e;
  j["valve"]["rated_signal"] = "10 mA";
  j["valve"]["rated_opening"] = "4 mm";
  const PlantConfig c = PlantFromJson(j, "plant.json", "");
  EXPECT_EQ(c.params.flow_coefficient, explicit_c);
  ASSERT_EQ(c.notes.size(), 2u);
  EXPECT_TRUE(Contains(c.notes[0], "x_N = 1 x valve.rated_opening = 0.004 m")) << c.notes[0];
  // Quoted at half the rated signal: half the opening.
  j["flow_coefficient"]["rated_signal"] = "5 mA";
  j["flow_coefficient"]["rated_opening"] = "2 mm";
  EXPECT_TRUE(Contains(PlantError(j), "key 'flow_coefficient.rated_signal': given with "
                                      "rated_opening")) << PlantError(j);
  j["flow_coefficient"].erase("rated_opening");
  const double half = PlantFromJson(j, "plant.json", "").params.flow_coefficient;
  j["flow_coefficient"]["rated_opening"] = "2 mm";
  j["flow_coefficient"].erase("rated_signal");
  EXPECT_EQ(half, PlantFromJson(j, "plant.json", "").params.flow_coefficient);
  j["flow_coefficient"].erase("rated_opening");
  j["flow_coefficient"]["rated_signal"] = "5 V";
  EXPECT_TRUE(Contains(PlantError(j), "a voltage, but valve.rated_signal is a current"));
}

}  // namespace
}  // namespace hydtune
