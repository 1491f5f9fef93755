// The plant's one field list (models/hydtune/plant_fields.h) and everything built on it: the
// plant file's reader, writer and validation, PlantParams::Cast, identification's free
// parameters and tune's plant variations, which must all mean the same by the same name.
#include "hydtune/plant_fields.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <functional>
#include <limits>
#include <random>
#include <set>
#include <string>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Dense>

#include "core/errors.h"
#include "core/plant_variation.h"
#include "hydtune/dual.h"
#include "hydtune/plant.h"
#include "identify/parameters.h"
#include "io/json_reader.h"
#include "io/plant_config.h"
#include "io/plant_variation_reader.h"
#include "test_paths.h"

namespace hydtune {
namespace {

const std::string kSource = hydtune::test::SourceDir();

PlantConfig PaperRig() { return LoadPlantFile(kSource + "/models/paper_rig.json"); }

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

// Every leaf of a JSON object as a dotted path.
void Leaves(const Json& j, const std::string& prefix, std::set<std::string>* out) {
  for (const auto& [k, v] : j.items()) {
    const std::string path = prefix.empty() ? k : prefix + "." + k;
    if (v.is_object()) {
      Leaves(v, path, out);
    } else {
      out->insert(path);
    }
  }
}

// A plant whose every scalar field holds its own value (1.5, 2.5, ...), none of them a default.
PlantParams<double> DistinctPlant() {
  PlantParams<double> p;
  double next = 1.5;
  VisitFields(p, [&](const FieldInfo&, auto& field) {
    if constexpr (IsFlag<decltype(field)>) {
      field = !field;
    } else {
      field = next;
      next += 1.0;
    }
  });
  return p;
}

TEST(PlantFields, VisitorReachesEveryByteOfThePlantOnce) {
  // Zero the plant, then write a pattern without zero bytes through the visitor: any field the
  // list misses stays 8 zero bytes (a double, or the flag with its 7 padding bytes after it).
  PlantParams<double> p;
  std::memset(static_cast<void*>(&p), 0, sizeof p);
  std::set<const void*> seen;
  int visits = 0;
  VisitFields(p, [&](const FieldInfo&, auto& field) {
    EXPECT_TRUE(seen.insert(&field).second);
    ++visits;
    if constexpr (IsFlag<decltype(field)>) {
      field = true;
    } else {
      field = std::bit_cast<double>(std::uint64_t{0x3FF1111111111111});
    }
  });
  EXPECT_EQ(visits, kFieldCount);
  // The members outside the list: the configuration, which says which fields apply, and what
  // the valve's rated signal is (a current or a voltage).
  p.configuration = static_cast<Configuration>(0xFF);
  p.valve.signal_unit = static_cast<SignalUnit>(0xFF);
  const auto* bytes = reinterpret_cast<const unsigned char*>(&p);
  std::size_t run = 0, longest = 0;
  for (std::size_t i = 0; i < sizeof p; ++i) {
    run = bytes[i] == 0 ? run + 1 : 0;
    longest = std::max(longest, run);
  }
  EXPECT_LT(longest, sizeof(double)) << "a field of PlantParams is missing from the field list";
}

TEST(PlantFields, NamesAreTheUniqueKeysOfAWrittenPlantFile) {
  std::set<std::string> names;
  VisitFieldInfo([&](const FieldInfo& f) {
    EXPECT_TRUE(names.insert(std::string(f.name)).second) << f.name;
    EXPECT_EQ(FieldIndex(f.name), static_cast<int>(names.size()) - 1);
    EXPECT_EQ(f.group().empty() ? std::string(f.leaf())
                                : std::string(f.group()) + "." + std::string(f.leaf()),
              std::string(f.name));
  });
  // A written plant has exactly its configuration's fields; the two together have them all.
  std::set<std::string> all;
  for (const PlantConfig& plant :
       {PaperRig(), LoadPlantFile(kSource + "/models/four_way_example.json")}) {
    std::set<std::string> keys, applying;
    Leaves(PlantToJson(plant), "", &keys);
    keys.erase("schema");
    keys.erase("name");
    keys.erase("configuration");
    // A field written only when nonzero (valve.null_offset) is absent at its default 0.
    VisitFieldInfo([&](const FieldInfo& f) {
      if (f.AppliesTo(plant.params.configuration) && !f.written_if_nonzero)
        applying.insert(std::string(f.name));
    });
    EXPECT_EQ(keys, applying);
    all.insert(keys.begin(), keys.end());
  }
  VisitFieldInfo([&](const FieldInfo& f) {
    if (f.written_if_nonzero) all.insert(std::string(f.name));
  });
  EXPECT_EQ(all, names);
  EXPECT_EQ(FieldIndex("viscous"), -1);
  EXPECT_FALSE(FindField("valve_frequency"));
}

TEST(PlantFields, ScalarFieldFindsTheMemberByName) {
  PlantParams<double> p;
  EXPECT_EQ(ScalarField(p, "friction.viscous"), &p.friction.viscous);
  EXPECT_EQ(ScalarField(p, "valve.natural_frequency"), &p.valve.natural_frequency);
  EXPECT_EQ(ScalarField(p, "end_stops.cushion"), &p.end_stops.cushion);
  EXPECT_EQ(ScalarField(p, "end_stops.modelled"), nullptr);  // the flag is no scalar
  EXPECT_EQ(ScalarField(p, "viscous"), nullptr);
  const PlantParams<double>& c = p;
  EXPECT_EQ(ScalarField(c, "mass"), &p.mass);
}

TEST(PlantFields, CastRoundTripsEveryField) {
  const PlantParams<double> p = DistinctPlant();
  const PlantParams<long double> l = p.Cast<long double>();
  const PlantParams<Dual<double>> d = p.Cast<Dual<double>>();
  const PlantParams<double> back = l.Cast<double>();
  const PlantParams<double> def;
  VisitFields(p, back, [&](const FieldInfo& f, const auto& a, const auto& b) {
    EXPECT_EQ(a, b) << f.name;
  });
  VisitFields(p, d, [&](const FieldInfo& f, const auto& a, const auto& b) {
    if constexpr (IsFlag<decltype(a)>) {
      EXPECT_EQ(a, b) << f.name;
    } else {
      EXPECT_EQ(a, b.v) << f.name;
    }
  });
  // Not by accident: every value differs from the default.
  VisitFields(p, def, [&](const FieldInfo& f, const auto& a, const auto& b) {
    EXPECT_NE(a, b) << f.name;
  });
}

TEST(PlantFields, ReadingThenWritingAPlantFileIsIdentity) {
  // A file hydtune wrote reads back and writes out to the same bytes.
  const std::string identified = kSource + "/experiments/examples/identify/identified.json";
  const std::string text = DumpJson(LoadJsonFile(identified));
  EXPECT_EQ(DumpJson(PlantFileJson(LoadPlantFile(identified))), text);
  // Files written by hand (units, defaults left out) reach a fixed point after one write.
  for (const std::string f : {"/models/paper_rig.json", "/experiments/examples/identify/guess.json",
                              "/experiments/examples/identify/true_plant.json"}) {
    const PlantConfig a = LoadPlantFile(kSource + f);
    const Json written = PlantToJson(a);
    const PlantConfig b = PlantFromJson(ParseJsonText(DumpJson(written), f), f, "");
    VisitFields(a.params, b.params, [&](const FieldInfo& fi, const auto& x, const auto& y) {
      EXPECT_EQ(x, y) << f << ": " << fi.name;
    });
    EXPECT_EQ(PlantToJson(b), written) << f;
  }
  // Every field is read from its dotted key: each holds its own plausible value (its range's
  // typical value, scaled by 1.01, 1.011, ...), none of them a default.
  PlantConfig distinct;
  distinct.name = "distinct";
  double scale = 1.01;
  VisitFields(distinct.params, [&](const FieldInfo& f, auto& field) {
    if constexpr (IsFlag<decltype(field)>) {
      field = !field;
    } else {
      field = f.plausible->typical * scale;
      scale += 0.001;
    }
  });
  distinct.params.cavitation_pressure *= -1.0;  // the one relation the typical values break
  distinct.params.valve.signal_unit = SignalUnit::kAmpere;  // a rated signal says what it is
  ASSERT_FALSE(CheckPlant(distinct.params));
  ASSERT_FALSE(CheckPlausible(distinct.params));
  const PlantParams<double> def;
  VisitFields(distinct.params, def, [&](const FieldInfo& f, const auto& x, const auto& d) {
    EXPECT_NE(x, d) << f.name;
  });
  const Json j = PlantToJson(distinct);
  const PlantConfig c = PlantFromJson(j, "distinct.json", "");
  EXPECT_EQ(PlantToJson(c), j);
}

TEST(PlantFields, MissingKeysAreRequiredOrTakeTheDefault) {
  const Json full = PlantToJson(PaperRig());
  const PlantParams<double> def;
  VisitFields(def, [&](const FieldInfo& f, const auto& default_value) {
    Json j = full;
    if (f.group().empty()) {
      j.erase(std::string(f.name));
    } else {
      j[std::string(f.group())].erase(std::string(f.leaf()));
    }
    if (f.required) {
      EXPECT_EQ(FailureOf([&] { PlantFromJson(j, "p.json", ""); }),
                "p.json: key '" + std::string(f.name) + "': required key is missing");
    } else {
      const PlantParams<double> p = PlantFromJson(j, "p.json", "").params;
      VisitFields(p, [&](const FieldInfo& g, const auto& v) {
        if constexpr (std::is_same_v<std::remove_cvref_t<decltype(v)>,
                                     std::remove_cvref_t<decltype(default_value)>>) {
          if (g.name == f.name) {
            EXPECT_EQ(v, default_value) << f.name;
          }
        }
      });
    }
  });
}

// A value that breaks the field's bound or relation, or NaN when it has none but finiteness.
double BadValue(const PlantParams<double>& p, const FieldInfo& f) {
  if (!f.below.empty()) return *ScalarField(p, f.below);
  if (!f.above.empty()) return *ScalarField(p, f.above);
  switch (f.bound) {
    case Bound::kPositive: return 0.0;
    case Bound::kNonNegative: return -1e-9;
    case Bound::kFinite: break;
  }
  return std::numeric_limits<double>::quiet_NaN();
}

TEST(PlantFields, EveryBoundIsEnforcedNamingTheDottedKey) {
  // Each configuration's fields on a plant of that configuration; together, every field.
  int checked = 0;
  for (const PlantConfig& plant : {PaperRig(), LoadPlantFile(kSource + "/models/four_way_example.json")}) {
  const PlantParams<double> good = plant.params;
  ASSERT_FALSE(CheckPlant(good));
  VisitFields(good, [&](const FieldInfo& f, const auto&) {
    if (f.unit.empty()) return;  // the flag has no bound
    if (!f.AppliesTo(good.configuration)) return;
    if (f.configurations == 3 && good.configuration == Configuration::kFourWay) return;
    ++checked;
    const std::string name(f.name);
    for (const double bad : {BadValue(good, f), std::numeric_limits<double>::quiet_NaN(),
                             -std::numeric_limits<double>::infinity()}) {
      PlantParams<double> p = good;
      *ScalarField(p, f.name) = bad;
      const auto issue = CheckPlant(p);
      ASSERT_TRUE(issue) << name << " = " << bad;
      EXPECT_EQ(issue->key, name);
      EXPECT_TRUE(Contains(issue->message, "[" + std::string(f.unit) + "]") ||
                  Contains(issue->message, " " + std::string(f.unit) + ","))
          << issue->message;
      const std::string err = FailureOf([&] { ValidatePlant(p, "p.json", "plant"); });
      EXPECT_TRUE(Contains(err, "p.json: key 'plant." + name + "': expected ")) << err;
    }
    // Through a file: the same key, the value as written.
    Json j = PlantToJson(plant);
    Json& slot = f.group().empty() ? j[name] : j[std::string(f.group())][std::string(f.leaf())];
    const double bad = BadValue(good, f);
    slot = std::isfinite(bad) ? Json(bad) : Json("nan");
    const std::string err = FailureOf([&] { PlantFromJson(j, "p.json", ""); });
    EXPECT_TRUE(Contains(err, "p.json: key '" + name + "': ")) << err;
  });
  }
  const PlantParams<double> good = PaperRig().params;
  EXPECT_EQ(checked, kFieldCount - 1);
  // The plant as a whole: it must hold its load (eq. 5 at rest).
  PlantParams<double> heavy = good;
  heavy.mass *= 100.0;
  const auto issue = CheckPlant(heavy);
  ASSERT_TRUE(issue);
  EXPECT_EQ(issue->key, "");
  EXPECT_TRUE(Contains(PlantIssueText(*issue, "p.json", "plant"),
                       "p.json: key 'plant': the plant cannot hold its load"));
}

TEST(PlantFields, IdentifyFreesFieldsByTheirPlantFileKeys) {
  PlantParams<double> p = DistinctPlant();
  SensorBias<double> b;
  for (const ParamInfo& info : AllParams()) {
    if (info.sensor != Sensor::kNone) {  // a sensor's bias: a parameter of the measurement
      EXPECT_FALSE(FindField(info.key)) << info.key;
      EXPECT_EQ(&ParamRef(p, b, info.id), info.sensor == Sensor::kPc ? &b.pc : &b.ps);
      EXPECT_TRUE(info.may_be_negative) << info.key;
      continue;
    }
    const auto f = FindField(info.key);
    ASSERT_TRUE(f) << info.key;
    EXPECT_EQ(&ParamRef(p, b, info.id), &ParamRef(p, info.id)) << info.key;
    EXPECT_EQ(info.may_be_negative, f->bound == Bound::kFinite) << info.key;
    EXPECT_EQ(&ParamRef(p, info.id), ScalarField(p, info.key)) << info.key;
    EXPECT_EQ(info.strictly_positive, f->bound == Bound::kPositive) << info.key;
    // tune varies every three-way one; leakage_internal is four-way only (no tune there yet).
    EXPECT_TRUE(f->variable || !f->AppliesTo(Configuration::kThreeWay)) << info.key;
  }
  EXPECT_EQ(&ParamRef(p, ParamId::kViscous), &p.friction.viscous);
  EXPECT_EQ(&ParamRef(p, ParamId::kValveFrequency), &p.valve.natural_frequency);
}

TEST(PlantFields, IdentifiedCovarianceIsReadTyped) {
  const PlantConfig p = LoadPlantFile(kSource + "/experiments/examples/identify/identified.json");
  ASSERT_TRUE(p.covariance) << p.no_covariance_reason;
  const IdentifiedCovariance& c = *p.covariance;
  const Json& id = p.identification;
  ASSERT_EQ(c.names, id["correlation"]["parameters"].get<std::vector<std::string>>());
  const std::size_t n = c.names.size();
  ASSERT_EQ(c.std_dev.size(), n);
  ASSERT_EQ(c.correlation.size(), n * n);
  for (std::size_t i = 0; i < n; ++i) {
    EXPECT_EQ(c.std_dev[i], id["parameters"][c.names[i]]["std"].get<double>());
    for (std::size_t j = 0; j < n; ++j)
      EXPECT_EQ(c.correlation[i * n + j], id["correlation"]["matrix"][i][j].get<double>());
  }
  // A failed fit's covariance is no error until it is needed, and then names the need.
  Json broken = id;
  broken["correlation"]["matrix"][0][1] = nullptr;
  PlantConfig q = p;
  SetIdentification(broken, &q);
  EXPECT_FALSE(q.covariance);
  EXPECT_EQ(FailureOf([&] { RequireCovariance(q, "tune.json", "parameter_samples"); }),
            "tune.json: key 'parameter_samples': identification.correlation.matrix: a null entry "
            "(the fit's covariance failed)");
  EXPECT_TRUE(Contains(FailureOf([&] { RequireCovariance(PaperRig(), "t.json", "k"); }),
                       "t.json: key 'k': the plant has no identification covariance"));
}

}  // namespace
}  // namespace hydtune

namespace hydtune::tune {
namespace {

// A nominal plant where every variable field is non-zero, so that a scale shows.
PlantParams<double> Nominal() {
  PlantParams<double> p = PaperRig().params;
  p.dead_volume = 1e-5;
  p.leakage = 1e-13;
  p.valve.delay = 1e-3;
  p.friction.coulomb = 10.0;
  p.friction.stribeck = 5.0;
  return p;
}

TEST(PlantFieldsInTune, PlantScaleTakesEveryVariableFieldByItsPlantFileKey) {
  const PlantParams<double> p = Nominal();
  ASSERT_GE(VariableFieldNames(p.configuration).size(), 10u);
  for (const std::string& name : VariableFieldNames(p.configuration)) {
    const Json j = {{name, 1.25}};
    const PlantParams<double> q = VaryPlant(p, ObjectReader(j, "tune.json", "plant_scale"));
    VisitFields(p, q, [&](const FieldInfo& f, const auto& a, const auto& b) {
      if (f.name == name) {
        EXPECT_EQ(b, a * 1.25) << name;
      } else {
        EXPECT_EQ(b, a) << name << " changed " << f.name;
      }
    });
  }
}

std::string VaryError(const Json& j) {
  return FailureOf([&] { VaryPlant(Nominal(), ObjectReader(j, "tune.json", "s.plant_scale")); });
}

TEST(PlantFieldsInTune, OldShortNamesAreRefusedWithTheDottedOne) {
  EXPECT_TRUE(Contains(VaryError({{"viscous", 1.2}}),
                       "tune.json: key 's.plant_scale.viscous': unknown plant parameter (did you "
                       "mean 'friction.viscous'?)"))
      << VaryError({{"viscous", 1.2}});
  EXPECT_TRUE(Contains(VaryError({{"valve_frequency", 1.2}}),
                       "(did you mean 'valve.natural_frequency'?)"));
  EXPECT_TRUE(Contains(VaryError({{"coulomb", 1.2}}), "(did you mean 'friction.coulomb'?)"));
  EXPECT_TRUE(Contains(VaryError({{"bulk_modulos", 1.2}}), "(did you mean 'bulk_modulus'?)"));
  EXPECT_TRUE(Contains(VaryError({{"piston_area", 1.2}}),
                       "key 's.plant_scale.piston_area': not a variable plant parameter"));
  EXPECT_TRUE(Contains(VaryError({{"mass", -1}}),
                       "key 's.plant_scale.mass': expected a positive dimensionless number"));
  // A scaled plant outside the domain names the field, after the scale's path.
  EXPECT_TRUE(Contains(VaryError({{"mass", 100.0}}),
                       "tune.json: key 's.plant_scale': the plant cannot hold its load"));
}

TEST(PlantFieldsInTune, CornersCombineLowAndHighOfDottedNames) {
  const PlantParams<double> p = Nominal();
  const Json stability = {{"corners", {{"friction.viscous", {0.5, 2.0}}, {"mass", {0.9, 1.1}}}}};
  ObjectReader r(stability, "tune.json", "stability");
  const std::vector<NamedPlant> c = ReadCornerPlants(p, r, "corners");
  ASSERT_EQ(c.size(), 4u);
  EXPECT_EQ(c[0].first, "friction.viscous x0.5, mass x0.9");
  EXPECT_EQ(c[3].first, "friction.viscous x2, mass x1.1");
  EXPECT_EQ(c[1].second.friction.viscous, p.friction.viscous * 2.0);
  EXPECT_EQ(c[1].second.mass, p.mass * 0.9);
  EXPECT_EQ(c[2].second.mass, p.mass * 1.1);
  const Json old = {{"corners", {{"valve_frequency", {0.5, 2.0}}}}};
  ObjectReader ro(old, "tune.json", "stability");
  EXPECT_TRUE(Contains(FailureOf([&] { ReadCornerPlants(p, ro, "corners"); }),
                       "tune.json: key 'stability.corners.valve_frequency': unknown plant "
                       "parameter (did you mean 'valve.natural_frequency'?)"));
  const Json neg = {{"corners", {{"mass", {0, 2.0}}}}};
  ObjectReader rn(neg, "tune.json", "stability");
  EXPECT_EQ(FailureOf([&] { ReadCornerPlants(p, rn, "corners"); }),
            "tune.json: key 'stability.corners.mass': expected a positive dimensionless number, "
            "got 0.0");
}

// The draws as they were made before the covariance was typed: through the plant file's JSON,
// with every draw read back by PlantFromJson and a refused one drawn again.
std::vector<PlantParams<double>> DrawThroughJson(const PlantConfig& plant,
                                                 const IdentifiedCovariance& c, int count,
                                                 std::uint64_t seed, int* refused) {
  const std::size_t n = c.names.size();
  Eigen::MatrixXd R(n, n);
  Eigen::VectorXd sd(n);
  for (std::size_t i = 0; i < n; ++i) {
    sd[i] = c.std_dev[i];
    for (std::size_t j = 0; j < n; ++j) R(i, j) = c.correlation[i * n + j];
  }
  const Eigen::MatrixXd L = sd.asDiagonal() * Eigen::LLT<Eigen::MatrixXd>(R).matrixL().toDenseMatrix();
  const auto at = [](Json& j, const std::string& path) -> Json& {
    const auto dot = path.find('.');
    return dot == std::string::npos ? j[path] : j[path.substr(0, dot)][path.substr(dot + 1)];
  };
  Json centre = PlantToJson(plant);
  Eigen::VectorXd mean(n);
  for (std::size_t i = 0; i < n; ++i) mean[i] = at(centre, c.names[i]).get<double>();
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::vector<PlantParams<double>> out;
  while (static_cast<int>(out.size()) < count) {
    Eigen::VectorXd z(n);
    for (std::size_t i = 0; i < n; ++i) z[i] = gauss(rng);
    const Eigen::VectorXd theta = mean + 1.0 * (L * z);  // sigma_scale 1
    Json j = centre;
    for (std::size_t i = 0; i < n; ++i) at(j, c.names[i]) = theta[i];
    j.erase("identification");
    try {
      out.push_back(PlantFromJson(j, "f", "k").params);
    } catch (const InputError&) {
      ++*refused;
    }
  }
  return out;
}

TEST(PlantFieldsInTune, TypedDrawsAreBitIdenticalToTheDrawsThroughJson) {
  PlantConfig plant = LoadPlantFile(kSource + "/experiments/examples/identify/identified.json");
  ASSERT_TRUE(plant.covariance);
  // Wide sigmas on a small Coulomb force, so that many draws are refused and drawn again.
  IdentifiedCovariance c = *plant.covariance;
  for (std::size_t i = 0; i < c.names.size(); ++i)
    if (c.names[i] == "friction.coulomb") c.std_dev[i] = 2.0 * plant.params.friction.coulomb;
  for (const bool wide : {false, true}) {
    const IdentifiedCovariance& cov = wide ? c : *plant.covariance;
    const auto typed = DrawParameterSamples(cov, plant.params, 50, 11, 1.0, "f", "k");
    int refused = 0;
    const auto json = DrawThroughJson(plant, cov, 50, 11, &refused);
    if (wide) {
      EXPECT_GT(refused, 5);  // the redraw rule is exercised
    }
    ASSERT_EQ(typed.size(), json.size());
    for (std::size_t k = 0; k < typed.size(); ++k) {
      VisitFields(typed[k], json[k], [&](const FieldInfo& f, const auto& a, const auto& b) {
        EXPECT_EQ(std::memcmp(&a, &b, sizeof a), 0) << "draw " << k << ": " << f.name;
      });
    }
  }
}

}  // namespace
}  // namespace hydtune::tune
