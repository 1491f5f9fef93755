// identification.priors: the uncertainty of parameters that were not fitted joins the
// covariance, independent of the fitted ones, so that parameter samples vary them too.
#include <gtest/gtest.h>

#include <cmath>

#include "core/errors.h"
#include "core/plant_variation.h"
#include "io/plant_config.h"
#include "test_paths.h"

namespace hydtune {
namespace {

Json Paper() {
  return LoadJsonFile(hydtune::test::Source("/models/paper_rig.json"));
}

TEST(Priors, AloneMakeTheCovarianceAndVaryTheSamples) {
  Json j = Paper();
  j["identification"] = {{"priors", {{"mass", "5 %"}, {"friction.viscous", "100 N*s/m"},
                                     {"valve.damping", 0.06}}}};
  const PlantConfig p = PlantFromJson(j, "p.json", "");
  ASSERT_TRUE(p.covariance.has_value()) << p.no_covariance_reason;
  ASSERT_EQ(p.covariance->names.size(), 3u);
  auto sigma = [&](const std::string& n) {
    for (std::size_t i = 0; i < p.covariance->names.size(); ++i)
      if (p.covariance->names[i] == n) return p.covariance->std_dev[i];
    return -1.0;
  };
  EXPECT_DOUBLE_EQ(sigma("mass"), 1.5);  // 5 % of 30 kg
  EXPECT_DOUBLE_EQ(sigma("friction.viscous"), 100.0);
  EXPECT_DOUBLE_EQ(sigma("valve.damping"), 0.06);
  const auto draws = tune::DrawParameterSamples(*p.covariance, p.params, 4000, 7, 1.0, "p.json",
                                                "parameter_samples");
  double s = 0.0, s2 = 0.0;
  for (const auto& d : draws) {
    s += d.mass;
    s2 += d.mass * d.mass;
  }
  const double mean = s / draws.size(), sd = std::sqrt(s2 / draws.size() - mean * mean);
  EXPECT_NEAR(mean, 30.0, 0.1);
  EXPECT_NEAR(sd, 1.5, 0.075);
}

TEST(Priors, JoinAFittedCovarianceIndependently) {
  Json j = LoadJsonFile(hydtune::test::Source("/experiments/examples/identify/identified.json"));
  const std::size_t n0 = PlantFromJson(j, "id.json", "").covariance->names.size();
  j["identification"]["priors"] = {{"mass", "2 kg"}};
  const PlantConfig p = PlantFromJson(j, "id.json", "");
  const auto& c = *p.covariance;
  ASSERT_EQ(c.names.size(), n0 + 1);
  EXPECT_EQ(c.names.back(), "mass");
  EXPECT_DOUBLE_EQ(c.std_dev.back(), 2.0);
  const std::size_t n = n0 + 1;
  for (std::size_t i = 0; i < n0; ++i) {
    EXPECT_EQ(c.correlation[i * n + n0], 0.0);
    EXPECT_EQ(c.correlation[n0 * n + i], 0.0);
  }
  EXPECT_EQ(c.correlation[n0 * n + n0], 1.0);
}

TEST(Priors, BadOnesAreRefusedNamingTheKey) {
  auto fails = [](const Json& priors, const std::string& needle) {
    Json j = Paper();
    j["identification"] = {{"priors", priors}};
    try {
      PlantFromJson(j, "p.json", "");
    } catch (const InputError& e) {
      const std::string m = e.what();
      EXPECT_NE(m.find("identification.priors"), std::string::npos) << m;
      EXPECT_NE(m.find(needle), std::string::npos) << m;
      return;
    }
    ADD_FAILURE() << "accepted " << priors.dump();
  };
  fails({{"stroke", "5 %"}}, "not an uncertain plant parameter");
  fails({{"mass", "-5 %"}}, "positive");
  fails({{"mass", "5 bar"}}, "expected a sigma");
  fails({{"friction.coulomb", "10 %"}}, "percentage of friction.coulomb = 0");
  fails(Json::array(), "expected an object");
  Json j = LoadJsonFile(hydtune::test::Source("/experiments/examples/identify/identified.json"));
  j["identification"]["priors"] = {{"bulk_modulus", "5 %"}};
  EXPECT_THROW(PlantFromJson(j, "id.json", ""), InputError);
}

}  // namespace
}  // namespace hydtune
