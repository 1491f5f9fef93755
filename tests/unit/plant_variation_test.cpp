// Plants around the nominal one. VaryPlant: each accepted key scales exactly its parameter and
// nothing else, a non-positive factor or an unknown key is an InputError naming it, and the
// result is validated. DrawParameterSamples (the mean / sigma / correlation test is in
// optimize_test.cpp): the spread is linear in sigma_scale, sigma_scale 0 is the centre, a draw
// outside the physical domain is redrawn (not clamped), longer lists extend shorter ones, and
// the identification block is checked key by key.
#include "test_util.h"
#include "core/plant_variation.h"
#include "io/plant_config.h"
#include "io/plant_variation_reader.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <numbers>
#include <string>

#include "core/errors.h"
#include "test_paths.h"

namespace hydtune::tune {
namespace {

// The draws through the typed covariance, as LoadTune calls them.
std::vector<PlantParams<double>> Draw(const PlantConfig& p, int n, std::uint64_t seed, double scale,
                                      const std::string& file, const std::string& key) {
  return DrawParameterSamples(RequireCovariance(p, file, key), p.params, n, seed, scale, file, key);
}

using ::hydtune::testing::Contains;
using ::hydtune::testing::FailureOf;

PlantConfig PaperConfig() { return LoadPlantFile(hydtune::test::Source("/models/paper_rig.json")); }

PlantParams<double> Vary(const PlantParams<double>& p, const Json& j) {
  return VaryPlant(p, ObjectReader(j, "tune.json", "stability.corners[1]"));
}

Json AsJson(const PlantParams<double>& p) {
  PlantConfig c;
  c.name = "p";
  c.params = p;
  return PlantToJson(c);
}

// Each key of a corner multiplies one plant parameter (at its plant-file key path); every
// other parameter is untouched.
TEST(PlantVariation, EachKeyScalesExactlyItsParameter) {
  const PlantParams<double> p = PaperConfig().params;
  const struct {
    const char* key;
    const char* path;  // in the plant file
    double factor;
  } cases[] = {
      {"bulk_modulus", "/bulk_modulus", 0.8},
      {"flow_coefficient", "/flow_coefficient", 1.25},
      {"mass", "/mass", 1.5},
      {"underlap", "/underlap", 0.5},
      {"friction.viscous", "/friction/viscous", 2.0},
      {"valve.natural_frequency", "/valve/natural_frequency", 0.7},
      {"supply_pressure", "/supply_pressure", 1.1},
  };
  const Json nominal = AsJson(p);
  for (const auto& c : cases) {
    const PlantParams<double> q = Vary(p, {{c.key, c.factor}});
    Json expected = nominal;
    const Json::json_pointer at(c.path);
    expected[at] = nominal[at].get<double>() * c.factor;
    EXPECT_EQ(AsJson(q), expected) << c.key;
  }
  // All at once multiply together; an empty corner is the nominal plant.
  const PlantParams<double> all = Vary(p, {{"mass", 2.0}, {"bulk_modulus", 0.5}});
  EXPECT_EQ(all.mass, 2.0 * p.mass);
  EXPECT_EQ(all.bulk_modulus, 0.5 * p.bulk_modulus);
  EXPECT_EQ(AsJson(Vary(p, Json::object())), nominal);
  // A factor may be a dimensionless string too.
  EXPECT_EQ(Vary(p, {{"mass", "1.2"}}).mass, 1.2 * p.mass);
}

TEST(PlantVariation, NonPositiveFactorIsRefusedNamingTheKey) {
  const PlantParams<double> p = PaperConfig().params;
  for (double f : {0.0, -0.5}) {
    for (const char* key : {"mass", "friction.viscous", "supply_pressure"}) {
      const std::string e = FailureOf([&] { Vary(p, {{key, f}}); });
      EXPECT_TRUE(Contains(e, "tune.json: key 'stability.corners[1]." + std::string(key) + "'"))
          << e;
      EXPECT_TRUE(Contains(e, "positive")) << e;
    }
  }
  EXPECT_TRUE(Contains(FailureOf([&] { Vary(p, {{"mass", "heavy"}}); }),
                       "stability.corners[1].mass"));
}

TEST(PlantVariation, UnknownKeyIsRefusedWithASuggestion) {
  const PlantParams<double> p = PaperConfig().params;
  std::string e = FailureOf([&] { Vary(p, {{"bulk_modulos", 0.9}}); });
  EXPECT_TRUE(Contains(e, "tune.json: key 'stability.corners[1].bulk_modulos'")) << e;
  EXPECT_TRUE(Contains(e, "did you mean 'bulk_modulus'")) << e;
  // The tuner's old short names are refused with the plant file's dotted name.
  e = FailureOf([&] { Vary(p, {{"viscous", 0.9}}); });
  EXPECT_TRUE(Contains(e, "'stability.corners[1].viscous'")) << e;
  EXPECT_TRUE(Contains(e, "did you mean 'friction.viscous'")) << e;
  e = FailureOf([&] { Vary(p, {{"piston_area", 1.1}}); });
  EXPECT_TRUE(Contains(e, "'stability.corners[1].piston_area'")) << e;
}

// The varied plant goes through ValidatePlant: at 4 % of the supply pressure the annulus side
// can no longer hold the load (eq. 5 at rest: p_c = (p_s a - m g) / A < p_t).
TEST(PlantVariation, VariedPlantIsValidated) {
  const PlantParams<double> p = PaperConfig().params;
  ASSERT_LT(0.04 * p.supply_pressure * p.annulus_area, p.mass * p.gravity);
  const std::string e = FailureOf([&] { Vary(p, {{"supply_pressure", 0.04}}); });
  EXPECT_TRUE(Contains(e, "tune.json")) << e;
  EXPECT_TRUE(Contains(e, "stability.corners[1]")) << e;
  // ... and 30 times the mass likewise (m g > p_s a).
  ASSERT_GT(30.0 * p.mass * p.gravity, p.supply_pressure * p.annulus_area);
  EXPECT_TRUE(Contains(FailureOf([&] { Vary(p, {{"mass", 30.0}}); }), "stability.corners[1]"));
  EXPECT_NO_THROW(Vary(p, {{"mass", 10.0}}));
}

// Absolute variations: plant_set values in the field's units, and corners given as quantities,
// reach parameters whose nominal value is 0 (valve.delay, friction.coulomb).
TEST(PlantVariation, AbsoluteValuesSetParametersThatNoFactorMoves) {
  const PlantParams<double> p = PaperConfig().params;
  ASSERT_EQ(p.valve.delay, 0.0);
  ASSERT_EQ(p.friction.coulomb, 0.0);
  const Json set = {{"valve.delay", "0.5 ms"}, {"friction.coulomb", 60.0}};
  const PlantParams<double> q = SetPlantFields(p, ObjectReader(set, "tune.json", "scenarios[0].plant_set"));
  EXPECT_DOUBLE_EQ(q.valve.delay, 5e-4);
  EXPECT_DOUBLE_EQ(q.friction.coulomb, 60.0);
  EXPECT_EQ(q.mass, p.mass);
  // A unit of the wrong dimension, and a negative delay, name the key.
  std::string e = FailureOf([&] {
    SetPlantFields(p, ObjectReader(Json{{"valve.delay", "0.5 N"}}, "tune.json", "scenarios[0].plant_set"));
  });
  EXPECT_TRUE(Contains(e, "scenarios[0].plant_set.valve.delay")) << e;
  e = FailureOf([&] {
    SetPlantFields(p, ObjectReader(Json{{"valve.delay", -1e-3}}, "tune.json", "scenarios[0].plant_set"));
  });
  EXPECT_TRUE(Contains(e, "valve.delay")) << e;

  const Json st = {{"corners", {{"friction.coulomb", {"0 N", "60 N"}}, {"mass", {1.0, 1.1}}}}};
  ObjectReader r(st, "tune.json", "stability");
  const std::vector<NamedPlant> corners = ReadCornerPlants(p, r, "corners");
  ASSERT_EQ(corners.size(), 4u);
  double max_coulomb = 0.0, max_mass = 0.0;
  for (const auto& [name, c] : corners) {
    max_coulomb = std::max(max_coulomb, c.friction.coulomb);
    max_mass = std::max(max_mass, c.mass);
  }
  EXPECT_DOUBLE_EQ(max_coulomb, 60.0);
  EXPECT_DOUBLE_EQ(max_mass, 1.1 * p.mass);
  EXPECT_TRUE(Contains(corners.back().first, "friction.coulomb 60 N")) << corners.back().first;
  // A factor and a quantity mixed in one axis is refused.
  const Json mixed = {{"corners", {{"friction.coulomb", {0.5, "60 N"}}}}};
  ObjectReader rm(mixed, "tune.json", "stability");
  EXPECT_TRUE(Contains(FailureOf([&] { ReadCornerPlants(p, rm, "corners"); }), "values with units"));
}

// beta, c and the viscous friction b identified with sigmas and correlations.
PlantConfig Identified(double b_std = 20.0) {
  PlantConfig p = PaperConfig();
  Json id;
  id["parameters"] = {{"bulk_modulus", {{"value", 7e8}, {"std", 2e7}, {"free", true}}},
                      {"flow_coefficient", {{"value", 1.5e-4}, {"std", 3e-6}, {"free", true}}},
                      {"friction.viscous", {{"value", 1000.0}, {"std", b_std}, {"free", true}}}};
  id["correlation"] = {{"parameters", {"bulk_modulus", "flow_coefficient", "friction.viscous"}},
                       {"matrix", {{1.0, -0.6, 0.2}, {-0.6, 1.0, 0.1}, {0.2, 0.1, 1.0}}}};
  SetIdentification(id, &p);
  return p;
}

// theta = mean + s L z with the same z for the same seed: the deviations are proportional to
// sigma_scale, sample by sample; at sigma_scale 0 every sample is the centre.
TEST(PlantVariation, SpreadIsLinearInSigmaScale) {
  const PlantConfig p = Identified();
  const auto one = Draw(p, 50, 3, 1.0, "t.json", "k");
  const auto three = Draw(p, 50, 3, 3.0, "t.json", "k");
  const auto zero = Draw(p, 5, 3, 0.0, "t.json", "k");
  ASSERT_EQ(one.size(), 50u);
  ASSERT_EQ(three.size(), 50u);
  const PlantParams<double>& c = p.params;
  for (std::size_t i = 0; i < one.size(); ++i) {
    EXPECT_NEAR(three[i].bulk_modulus - c.bulk_modulus, 3.0 * (one[i].bulk_modulus - c.bulk_modulus),
                1e-6 * 2e7);
    EXPECT_NEAR(three[i].flow_coefficient - c.flow_coefficient,
                3.0 * (one[i].flow_coefficient - c.flow_coefficient), 1e-6 * 3e-6);
    EXPECT_NEAR(three[i].friction.viscous - c.friction.viscous,
                3.0 * (one[i].friction.viscous - c.friction.viscous), 1e-6 * 20.0);
  }
  EXPECT_NE(one[0].bulk_modulus, c.bulk_modulus);
  for (const auto& q : zero) EXPECT_EQ(AsJson(q), AsJson(c));
}

// The centre is the plant's own value, not the identification's "value" entry.
TEST(PlantVariation, SamplesAreCentredOnThePlantsOwnValues) {
  PlantConfig p = Identified();
  p.params.bulk_modulus = 9e8;  // e.g. edited after the fit
  const auto s = Draw(p, 2000, 5, 1.0, "t.json", "k");
  double mean = 0.0;
  for (const auto& q : s) mean += q.bulk_modulus / s.size();
  EXPECT_NEAR(mean, 9e8, 4.0 * 2e7 / std::sqrt(2000.0));
}

// b = 1000 +- 1000 N s/m: a sixth of the raw draws has b < 0, which is not physical. They are
// drawn again, so the samples follow the normal truncated at 0: mean b + sigma phi(1)/Phi(1)
// = 1287.6 N s/m (clamping to 0 would give 1083). Deterministic in the seed all the same.
TEST(PlantVariation, DrawsOutsideThePhysicalDomainAreRedrawn) {
  const PlantConfig p = Identified(1000.0);
  const int n = 4000;
  const auto s = Draw(p, n, 17, 1.0, "t.json", "k");
  ASSERT_EQ(s.size(), static_cast<std::size_t>(n));
  double mean = 0.0, lowest = 1e9;
  for (const auto& q : s) {
    EXPECT_NO_THROW(ValidatePlant(q, "sample", ""));
    mean += q.friction.viscous / n;
    lowest = std::min(lowest, q.friction.viscous);
  }
  EXPECT_GE(lowest, 0.0);
  EXPECT_LT(lowest, 50.0);  // the truncation is reached, not avoided
  const double phi1 = std::exp(-0.5) / std::sqrt(2.0 * std::numbers::pi);
  const double Phi1 = 0.5 * std::erfc(-1.0 / std::sqrt(2.0));
  const double lambda = phi1 / Phi1;                         // 0.2876
  const double truncated_mean = 1000.0 + 1000.0 * lambda;    // 1287.6
  const double truncated_sd = 1000.0 * std::sqrt(1.0 - lambda - lambda * lambda);  // 793
  EXPECT_NEAR(mean, truncated_mean, 4.0 * truncated_sd / std::sqrt(n));
  // The same seed gives the same samples, redraws and all.
  const auto again = Draw(p, n, 17, 1.0, "t.json", "k");
  for (int i = 0; i < n; ++i) ASSERT_EQ(AsJson(again[i]), AsJson(s[i])) << i;
}

// Samples are drawn one after the other from one stream: asking for more keeps the first ones.
TEST(PlantVariation, LongerListsExtendShorterOnes) {
  const PlantConfig p = Identified(1000.0);  // with redraws in the stream
  const auto few = Draw(p, 10, 99, 2.0, "t.json", "k");
  const auto many = Draw(p, 40, 99, 2.0, "t.json", "k");
  for (std::size_t i = 0; i < few.size(); ++i) EXPECT_EQ(AsJson(few[i]), AsJson(many[i])) << i;
  EXPECT_TRUE(Draw(p, 0, 99, 2.0, "t.json", "k").empty());
}

// Almost no draw is physical (an annulus area of +- 1000 m^2 must land in (m g / p_s, A)):
// after 100 in a row the draw gives up with an InputError instead of looping.
TEST(PlantVariation, HopelessSigmaIsAnInputError) {
  PlantConfig p = PaperConfig();
  SetIdentification(Json::parse(R"({"parameters": {"annulus_area": {"std": 1000}},
      "correlation": {"parameters": ["annulus_area"], "matrix": [[1.0]]}})"), &p);
  const std::string e =
      FailureOf([&] { Draw(p, 3, 1, 1.0, "tune.json", "parameter_samples"); });
  EXPECT_TRUE(Contains(e, "tune.json: key 'parameter_samples': ")) << e;
  EXPECT_TRUE(Contains(e, "sigma too large")) << e;
}

TEST(PlantVariation, IdentificationBlockErrorsNameTheParameter) {
  auto error = [](const std::function<void(Json&)>& edit) {
    PlantConfig p = Identified();
    Json id = p.identification;
    edit(id);
    SetIdentification(id, &p);
    return FailureOf([&] { Draw(p, 2, 1, 1.0, "tune.json", "parameter_samples"); });
  };
  std::string e = error([](Json& id) { id["parameters"].erase("flow_coefficient"); });
  EXPECT_TRUE(Contains(e, "identification.parameters.flow_coefficient.std")) << e;
  e = error([](Json& id) { id["parameters"]["bulk_modulus"]["std"] = -1.0; });
  EXPECT_TRUE(Contains(e, "identification.parameters.bulk_modulus.std")) << e;
  e = error([](Json& id) { id["correlation"]["matrix"][1] = {-0.6, 1.0}; });
  EXPECT_TRUE(Contains(e, "3 x 3")) << e;
  e = error([](Json& id) { id["correlation"]["matrix"][2][0] = nullptr; });
  EXPECT_TRUE(Contains(e, "null entry")) << e;
  e = error([](Json& id) { id["correlation"]["parameters"] = Json::array(); });
  EXPECT_TRUE(Contains(e, "no parameters")) << e;
  e = error([](Json& id) {
    id["correlation"]["parameters"][2] = "friction";
    id["parameters"]["friction"] = {{"std", 1.0}};
  });
  EXPECT_TRUE(Contains(e, "'friction' is not a plain number")) << e;
  EXPECT_TRUE(Contains(e, "tune.json: key 'parameter_samples': ")) << e;
}

}  // namespace
}  // namespace hydtune::tune
