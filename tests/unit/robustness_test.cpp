// `hydtune check`'s library: the tune file's "ranges" (percentages of the nominal and absolute
// values; bad keys, units and bounds refused naming the file and key), the uniform draws (within
// the ranges, only the ranged fields moved, deterministic in the seed, plant k independent of
// the count), the spread's order statistics, and a Monte Carlo run that is the same for any
// thread count.
#include "test_util.h"
#include "core/plant_variation.h"
#include "io/plant_variation_reader.h"
#include "tune/robustness.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "core/controller_config.h"
#include "core/errors.h"
#include "hydtune/plant_fields.h"
#include "io/json_reader.h"
#include "io/plant_config.h"
#include "test_paths.h"

namespace hydtune::tune {
namespace {

using ::hydtune::testing::Contains;
using ::hydtune::testing::FailureOf;

PlantConfig Paper() { return LoadPlantFile(hydtune::test::Source("/models/paper_rig.json")); }

std::vector<ParameterRange> Read(const PlantParams<double>& p, const Json& ranges) {
  const Json top = {{"ranges", ranges}};
  ObjectReader r(top, "tune.json", "");
  return ReadParameterRanges(p, r, "ranges");
}

const ParameterRange& Named(const std::vector<ParameterRange>& rs, const std::string& name) {
  for (const auto& r : rs)
    if (r.name == name) return r;
  throw std::runtime_error("no range " + name);
}

TEST(Ranges, PercentagesAreRelativeAndValuesAbsolute) {
  const PlantParams<double> p = Paper().params;
  const auto rs = Read(p, {{"valve.natural_frequency", {"-20 %", "+20 %"}},
                           {"mass", {"0 %", "+10%"}},
                           {"valve.delay", {0, "0.5 ms"}},
                           {"friction.coulomb", {"0 N", "60 N"}},
                           {"bulk_modulus", {5e8, "700 MPa"}}});
  ASSERT_EQ(rs.size(), 5u);
  auto lo = [&](const char* n) { return RangeValue(Named(rs, n), Named(rs, n).low, p); };
  auto hi = [&](const char* n) { return RangeValue(Named(rs, n), Named(rs, n).high, p); };
  EXPECT_DOUBLE_EQ(lo("valve.natural_frequency"), 0.8 * p.valve.natural_frequency);
  EXPECT_DOUBLE_EQ(hi("valve.natural_frequency"), 1.2 * p.valve.natural_frequency);
  EXPECT_DOUBLE_EQ(lo("mass"), p.mass);
  EXPECT_DOUBLE_EQ(hi("mass"), 1.1 * p.mass);
  EXPECT_EQ(lo("valve.delay"), 0.0);
  EXPECT_DOUBLE_EQ(hi("valve.delay"), 5e-4);
  EXPECT_EQ(lo("friction.coulomb"), 0.0);
  EXPECT_EQ(hi("friction.coulomb"), 60.0);
  EXPECT_EQ(lo("bulk_modulus"), 5e8);
  EXPECT_DOUBLE_EQ(hi("bulk_modulus"), 7e8);
  EXPECT_TRUE(Named(rs, "mass").low.relative);
  EXPECT_FALSE(Named(rs, "valve.delay").low.relative);
  // No block: no ranges.
  const Json none = Json::object();
  ObjectReader r(none, "tune.json", "");
  EXPECT_TRUE(ReadParameterRanges(p, r, "ranges").empty());
}

TEST(Ranges, BadInputIsRefusedNamingFileAndKey) {
  const PlantParams<double> p = Paper().params;
  auto fails = [&](const Json& ranges) { return FailureOf([&] { Read(p, ranges); }); };
  // An unknown key, with the nearest variable parameter suggested.
  std::string e = fails({{"mas", {"0 %", "10 %"}}});
  EXPECT_TRUE(Contains(e, "tune.json: key 'ranges.mas'")) << e;
  EXPECT_TRUE(Contains(e, "did you mean 'mass'")) << e;
  e = fails({{"valve_frequency", {"-20 %", "20 %"}}});
  EXPECT_TRUE(Contains(e, "did you mean 'valve.natural_frequency'")) << e;
  // A field that is not a variable one.
  e = fails({{"piston_area", {"-1 %", "1 %"}}});
  EXPECT_TRUE(Contains(e, "tune.json: key 'ranges.piston_area': not a variable")) << e;
  // A unit of another dimension.
  e = fails({{"valve.delay", {"0 ms", "60 N"}}});
  EXPECT_TRUE(Contains(e, "tune.json: key 'ranges.valve.delay': high bound")) << e;
  EXPECT_TRUE(Contains(e, "force")) << e;
  // Low above high, after resolving percentages.
  e = fails({{"mass", {"+10 %", "0 %"}}});
  EXPECT_TRUE(Contains(e, "tune.json: key 'ranges.mass': the low bound 33 kg is above the high "
                          "bound 30 kg")) << e;
  e = fails({{"friction.coulomb", {"60 N", "0 N"}}});
  EXPECT_TRUE(Contains(e, "key 'ranges.friction.coulomb': the low bound")) << e;
  // A percentage of a nominal 0 moves nothing.
  e = fails({{"valve.delay", {"0 %", "+50 %"}}});
  EXPECT_TRUE(Contains(e, "key 'ranges.valve.delay': the nominal value is 0")) << e;
  // A bound outside the physical domain, alone.
  e = fails({{"mass", {"-150 %", "0 %"}}});
  EXPECT_TRUE(Contains(e, "key 'ranges.mass': the bound -15 kg leaves the physical domain")) << e;
  // Shapes.
  for (const Json& bad : {Json{{"mass", {1.0}}}, Json{{"mass", 1.0}}, Json{{"mass", {true, 2}}},
                          Json{{"mass", {"1 kg", "2 kg", "3 kg"}}}})
    EXPECT_TRUE(Contains(fails(bad), "tune.json: key 'ranges.mass': expected [low, high]"))
        << bad.dump();
  EXPECT_TRUE(Contains(fails(Json::object()), "tune.json: key 'ranges': expected"));
  EXPECT_TRUE(Contains(fails(Json::array()), "tune.json: key 'ranges': expected"));
  e = fails({{"mass", {"1 kg", "ten %"}}});
  EXPECT_TRUE(Contains(e, "key 'ranges.mass': high bound")) << e;
}

TEST(Ranges, LoadTuneReadsTheBlockAndNamesTheTuneFile) {
  const std::string path = ::testing::TempDir() + "/robustness_test_tune.json";
  auto tune = [&](const std::string& ranges) {
    WriteFileAtomic(path, R"({
      "schema": "hydtune.tune/1", "name": "t",
      "plant": ")" + hydtune::test::SourceDir() + R"(/models/paper_rig.json",
      "controller": { "type": "pd", "kp": 0.07, "free": { "kp": [0.01, 1] } },
      "scenarios": [ { "name": "hold", "reference": { "type": "constant", "value": "0.15 m" } } ],
      "ranges": )" + ranges + "}");
    return LoadTune(path);
  };
  const TuneConfig c = tune(R"({"mass": ["0 %", "+10 %"], "valve.delay": [0, "0.5 ms"]})");
  ASSERT_EQ(c.ranges.size(), 2u);
  const std::string e = FailureOf([&] { tune(R"({"bulk_modulos": ["-20 %", "0 %"]})"); });
  EXPECT_TRUE(Contains(e, path + ": key 'ranges.bulk_modulos'")) << e;
  EXPECT_TRUE(Contains(e, "did you mean 'bulk_modulus'")) << e;
}

TEST(Ranges, DrawsStayWithinTheRangesAndMoveOnlyTheirFields) {
  const PlantParams<double> p = Paper().params;
  const std::vector<ParameterRange> rs = DefaultRanges();
  const auto plants = DrawRangeSamples(rs, p, 300, 7, "f", "ranges");
  ASSERT_EQ(plants.size(), 300u);
  for (const DrawnPlant& d : plants) {
    ASSERT_EQ(d.values.size(), rs.size());
    PlantParams<double> rebuilt = p;
    for (std::size_t i = 0; i < rs.size(); ++i) {
      const double lo = RangeValue(rs[i], rs[i].low, p), hi = RangeValue(rs[i], rs[i].high, p);
      EXPECT_EQ(d.values[i].name, rs[i].name);
      EXPECT_GE(d.values[i].value, lo) << rs[i].name;
      EXPECT_LE(d.values[i].value, hi) << rs[i].name;
      EXPECT_EQ(*ScalarField(d.plant, rs[i].name), d.values[i].value);
      *ScalarField(rebuilt, rs[i].name) = d.values[i].value;
    }
    EXPECT_FALSE(CheckPlant(d.plant).has_value());
    // Nothing else moved.
    PlantConfig a, b;
    a.params = d.plant;
    b.params = rebuilt;
    EXPECT_EQ(PlantToJson(a), PlantToJson(b));
  }
  // The draws spread over the range (uniform: about a tenth in each tenth).
  int low_tenth = 0;
  const double lo = 0.8 * p.valve.natural_frequency, hi = 1.2 * p.valve.natural_frequency;
  for (const DrawnPlant& d : plants) low_tenth += d.plant.valve.natural_frequency < lo + 0.1 * (hi - lo);
  EXPECT_GT(low_tenth, 10);
  EXPECT_LT(low_tenth, 60);
}

TEST(Ranges, DrawsAreDeterministicInTheSeedAndIndependentOfTheCount) {
  const PlantParams<double> p = Paper().params;
  const auto rs = DefaultRanges();
  const auto a = DrawRangeSamples(rs, p, 20, 3, "f", "ranges");
  const auto b = DrawRangeSamples(rs, p, 20, 3, "f", "ranges");
  const auto c = DrawRangeSamples(rs, p, 5, 3, "f", "ranges");
  const auto d = DrawRangeSamples(rs, p, 20, 4, "f", "ranges");
  for (std::size_t k = 0; k < a.size(); ++k)
    for (std::size_t i = 0; i < rs.size(); ++i) {
      EXPECT_EQ(a[k].values[i].value, b[k].values[i].value);
      if (k < c.size()) {
        EXPECT_EQ(a[k].values[i].value, c[k].values[i].value);
      }
    }
  int same = 0;
  for (std::size_t k = 0; k < a.size(); ++k) same += a[k].values[0].value == d[k].values[0].value;
  EXPECT_EQ(same, 0);
}

// A range whose combinations leave the domain: redrawn, and an InputError when hopeless.
TEST(Ranges, PlantsOutsideTheDomainAreRedrawnOrRefused) {
  const PlantParams<double> p = Paper().params;
  // Valve delay up to 5 samples alone is fine; the draws keep within it.
  const std::vector<ParameterRange> rs = {{"valve.delay", {0.0, false}, {5e-3, false}}};
  EXPECT_EQ(DrawRangeSamples(rs, p, 10, 1, "f", "ranges").size(), 10u);
  // A range checked alone at each bound: refused before any draw.
  const std::vector<ParameterRange> bad = {{"mass", {-2.0, true}, {0.0, true}}};
  const std::string e = FailureOf([&] { DrawRangeSamples(bad, p, 10, 1, "f.json", "ranges"); });
  EXPECT_TRUE(Contains(e, "f.json: key 'ranges.mass'")) << e;
}

TEST(Spread, NearestRankOrderStatistics) {
  std::vector<double> v;
  for (int i = 100; i >= 1; --i) v.push_back(i);
  const Spread s = SpreadOf(v);
  EXPECT_EQ(s.count, 100u);
  EXPECT_EQ(s.min, 1.0);
  EXPECT_EQ(s.p5, 5.0);
  EXPECT_EQ(s.median, 50.0);
  EXPECT_EQ(s.p95, 95.0);
  EXPECT_EQ(s.max, 100.0);
  const Spread one = SpreadOf({3.0});
  EXPECT_EQ(one.p5, 3.0);
  EXPECT_EQ(one.p95, 3.0);
  EXPECT_EQ(SpreadOf({}).count, 0u);
}

// The default check setup, shortened; a PD that differentiates x itself (rig sensors).
TuneConfig ShortCheck(const PlantConfig& plant) {
  TuneConfig c = DefaultCheckTune(plant, 1000.0, 5);
  for (Scenario& s : c.scenarios) s.settings.duration = 0.3;
  return c;
}
ControllerConfig FilteredPd() {
  ControllerConfig k;
  k.type = "pd";
  k.pd.kp = 0.07;
  k.pd.kd = 2e-5;
  k.pd.velocity = PdVelocity::kFilter;
  return k;
}

TEST(CheckDefaults, ScenariosAndPointsAreTheDocumentedOnes) {
  const PlantConfig plant = Paper();
  const TuneConfig c = DefaultCheckTune(plant, 1000.0, 5);
  ASSERT_EQ(c.scenarios.size(), 4u);
  EXPECT_EQ(c.scenarios[0].name, "sine_6hz");
  EXPECT_EQ(c.scenarios[0].settings.duration, 2.0);
  EXPECT_EQ(c.scenarios[0].settings.reference->SineFrequency().value_or(0.0), 6.0);
  const double L = plant.params.retracted_length;
  ASSERT_EQ(c.extensions.size(), 3u);
  EXPECT_DOUBLE_EQ(c.extensions[0], 0.005 + 0.003);
  EXPECT_DOUBLE_EQ(c.extensions[2], 0.3 - 0.005 - 0.003);
  for (std::size_t i = 1; i < 4; ++i) {
    const Scenario& s = c.scenarios[i];
    EXPECT_EQ(s.settings.duration, 1.0);
    const double x = c.extensions[i - 1];
    EXPECT_DOUBLE_EQ(s.settings.reference->Value(0.5), L + x);
    EXPECT_NEAR(std::abs(s.settings.initial[kX] - (L + x)), 1e-3, 1e-12);
    EXPECT_EQ(s.max_residual_motion.value_or(0.0), kCheckMaxResidualMotion);
  }
  for (const Scenario& s : c.scenarios) {
    EXPECT_EQ(s.settings.sensors.v.source, "none");
    EXPECT_EQ(s.settings.sensors.xv_dot.source, "none");
    EXPECT_EQ(s.settings.sensors.x.noise, 1e-6);
    EXPECT_EQ(s.settings.integrator.type, "rk");
    EXPECT_EQ(s.settings.integrator.substeps, 4);
    EXPECT_EQ(s.settings.seed, 5u);
  }
}

TEST(CheckController, APdThatDifferentiatesXPassesItsStabilityPoints) {
  const PlantConfig plant = Paper();
  const TuneConfig c = ShortCheck(plant);
  const auto law = MakeController(FilteredPd());
  const CheckResult r = CheckController(c, *law, c.stability, 2);
  ASSERT_EQ(r.evaluation.stability.size(), 3u + 4u);  // rest points, then along each scenario
  for (const auto& p : r.evaluation.stability) {
    EXPECT_TRUE(p.pass) << p.name;
    EXPECT_TRUE(p.has_loop) << p.name;  // margins reported
  }
  for (const auto& s : r.evaluation.scenarios) EXPECT_TRUE(s.simulated) << s.name << s.error;
  // A law that reads v fails on rig sensors, and says why.
  ControllerConfig measured = FilteredPd();
  measured.pd.velocity = PdVelocity::kMeasured;
  const CheckResult m = CheckController(c, *MakeController(measured), c.stability, 1);
  EXPECT_FALSE(m.pass);
  EXPECT_TRUE(Contains(m.why, "reads v")) << m.why;
}

TEST(MonteCarlo, SameResultForOneAndTwoThreads) {
  const PlantConfig plant = Paper();
  const TuneConfig c = ShortCheck(plant);
  const auto law = MakeController(FilteredPd());
  const auto plants = DrawRangeSamples(DefaultRanges(), plant.params, 6, 11, "f", "ranges");
  std::vector<std::size_t> seen;
  const MonteCarloResult a = MonteCarlo(c, *law, c.stability, plants, 11, 1,
                                        [&](std::size_t done, std::size_t) { seen.push_back(done); });
  const MonteCarloResult b = MonteCarlo(c, *law, c.stability, plants, 11, 2);
  ASSERT_EQ(seen.size(), 6u);  // one thread: every plant reported on the caller's thread
  EXPECT_EQ(seen.back(), 6u);
  ASSERT_EQ(a.samples.size(), 6u);
  ASSERT_EQ(b.samples.size(), 6u);
  EXPECT_EQ(a.worst, b.worst);
  for (std::size_t k = 0; k < 6; ++k) {
    const Evaluation &x = a.samples[k], &y = b.samples[k];
    EXPECT_EQ(x.violation, y.violation);
    EXPECT_EQ(x.feasible, y.feasible);
    ASSERT_EQ(x.stability.size(), 3u);  // rest points only
    ASSERT_EQ(x.scenarios.size(), 4u);
    for (std::size_t i = 0; i < 3; ++i) {
      EXPECT_EQ(x.stability[i].spectral_radius, y.stability[i].spectral_radius);
      EXPECT_EQ(x.stability[i].gain_margin, y.stability[i].gain_margin);
    }
    for (std::size_t j = 0; j < 4; ++j) {
      EXPECT_TRUE(x.scenarios[j].simulated) << x.scenarios[j].error;
      EXPECT_EQ(x.scenarios[j].metrics.rms_error_m, y.scenarios[j].metrics.rms_error_m);
    }
  }
  // Plants differ, so their results do; the summary covers every plant.
  EXPECT_NE(a.samples[0].scenarios[0].metrics.rms_error_m,
            a.samples[1].scenarios[0].metrics.rms_error_m);
  const MonteCarloSummary s = SummarizeMonteCarlo(a);
  EXPECT_EQ(s.count, 6u);
  ASSERT_EQ(s.scenarios.size(), 4u);
  ASSERT_EQ(s.points.size(), 3u);
  EXPECT_EQ(s.scenarios[0].rms_error_m.count, 6u);
  EXPECT_LE(s.scenarios[0].rms_error_m.median, s.scenarios[0].rms_error_m.max);
}

}  // namespace
}  // namespace hydtune::tune
