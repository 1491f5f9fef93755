// The controllers' one field list (core/controller_fields.h): names, defaults, lookups, and the
// controller file's reader and writer agreeing through it.
#include "core/controller_fields.h"

#include <gtest/gtest.h>

#include <set>
#include <string>

#include "core/errors.h"
#include "io/controller_reader.h"

namespace hydtune {
namespace {

ControllerConfig WithOptions(const std::string& type) {
  ControllerConfig c;
  c.type = type;
  c.pd.velocity = PdVelocity::kFilter;
  c.backstepping.observer = ObserverConfig{};
  return c;
}

const char* kTypes[] = {"pd", "backstepping", "adaptive_backstepping"};

TEST(ControllerFields, DefaultsAreTheConfigStructsDefaults) {
  for (const char* type : kTypes) {
    const ControllerConfig c = WithOptions(type);
    VisitGains(c, [&](const GainInfo& info, const double& v) {
      EXPECT_EQ(info.default_value, v) << type << " " << info.key;
    });
  }
}

TEST(ControllerFields, KeysAreUniqueAndEachLooksUpItsOwnField) {
  for (const char* type : kTypes) {
    ControllerConfig c = WithOptions(type);
    std::set<std::string> seen;
    VisitGains(c, [&](const GainInfo& info, double& field) {
      EXPECT_TRUE(seen.insert(std::string(info.key)).second) << info.key;
      EXPECT_EQ(GainByName(c, info.key), &field) << info.key;
      const ControllerConfig& cc = c;
      EXPECT_EQ(GainByName(cc, info.key), &field) << info.key;
    });
    EXPECT_EQ(seen.size(), GainNames(c).size());
  }
}

TEST(ControllerFields, GainValueRefusesANameTheConfigDoesNotHave) {
  ControllerConfig pd;  // velocity measured: no filter time constant
  EXPECT_EQ(GainByName(pd, "velocity_filter"), nullptr);
  EXPECT_THROW(GainValue(pd, "velocity_filter"), InternalError);
  EXPECT_THROW(GainValue(pd, "k3"), InternalError);
  ControllerConfig open;
  open.type = "open_loop";
  EXPECT_TRUE(GainNames(open).empty());
}

TEST(ControllerFields, ObserverGainsAreWrittenIntoTheObserverObject) {
  ControllerConfig c = WithOptions("backstepping");
  c.backstepping.model = PlantParams<double>{};
  *GainByName(c, "observer.v_process") = 2.5e-3;
  *GainByName(c, "k3") = 321.0;
  PlantConfig model;
  model.params = c.backstepping.model;
  const Json j = ControllerConfigToJson(c, model);
  EXPECT_EQ(j["observer"]["v_process"].get<double>(), 2.5e-3);
  EXPECT_FALSE(j.contains("observer.v_process"));
  const ControllerConfig back =
      ControllerConfigFromJson(ObjectReader(j, "t.json", ""), model.params, ".");
  for (const std::string& n : GainNames(c)) EXPECT_EQ(GainValue(back, n), GainValue(c, n)) << n;
}

TEST(ControllerFields, ReaderRefusesAGainOutsideItsBoundNamingTheKey) {
  const Json bad = Json::parse(R"({"type": "pd", "kp": -1})");
  try {
    ControllerConfigFromJson(ObjectReader(bad, "c.json", "controller"), PlantParams<double>{}, ".");
    FAIL() << "accepted kp = -1";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("kp"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace hydtune
