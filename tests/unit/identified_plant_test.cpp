// The identified plant file's writer (io/identified_plant.h) from a typed record built by hand:
// no fit is run, so each key is checked against the value that went in, and the file must read
// back as a plant file (its name its own, its frequency with a unit, its covariance typed).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

#include "io/identified_plant.h"
#include "io/plant_config.h"
#include "io/sha256.h"
#include "test_util.h"
#include "test_paths.h"

namespace hydtune {
namespace {

using testing::Contains;
using testing::FailureOf;

const std::string kSource = hydtune::test::SourceDir();

// A three-way record: beta and c free (correlated -0.4), mass fixed; a fitted log that exists
// (its SHA-256 is read), one --free auto step.
IdentificationRecord Record(const PlantParams<double>& plant, const std::string& log) {
  IdentificationRecord r;
  r.plant = plant;
  r.plant.bulk_modulus = 1.2e9;
  r.params = {{"bulk_modulus", true, 1.5e9, 1.3e9, 1.2e9, 2e7, 1e7},
              {"flow_coefficient", true, 2e-4, 1.6e-4, 1.5e-4, std::nan(""), 1e-6},
              {"mass", false, 30.0, 30.0, 30.0, 0.0, 0.0}};
  r.free_keys = {"bulk_modulus", "flow_coefficient"};
  r.correlation = Eigen::MatrixXd{{1.0, -0.4}, {-0.4, 1.0}};
  r.fit.initial_cost = 9.0;
  r.fit.final_cost = 2.5;
  r.fit.iterations = 12;
  r.fit.converged = true;
  r.fit.x.rms = 5e-6;
  r.fit.pc.rms = 2e4;
  r.fit.segments = 100;
  r.fit.residuals = 20000;
  r.method.segment_s = 0.1;
  r.method.sigma_method = "cluster-robust";
  r.validation = {"log.csv (last 25 %)", "", true, "", {1e-5, 2.0, 3e4, 4.0}};
  r.logs = {{log, 1000, 750, 1, 0}};
  r.notes = {"a note"};
  r.diagnostics.consistent = false;
  r.diagnostics.noise = {{"x", 5e-6, 4e-6, 3e-6, 2.6458e-6, 1.25}};
  r.diagnostics.scores = {{"mass", "x, pc", 30.0, 3.0, 0.5, 6.0, 36.0, 1e-9, 4.0, 40, true}};
  r.diagnostics.suggested_free = {"mass"};
  r.diagnostics.warnings = {"The model is not consistent with the data."};
  r.auto_steps = {{{"bulk_modulus", "flow_coefficient"}, "", 0.0, 2.5, false, {}, {}}};
  r.auto_stop = "the limit of 0 added parameters";
  return r;
}

PlantConfig Guess() { return LoadPlantFile(kSource + "/models/paper_rig.json"); }

TEST(IdentifiedPlant, IdentificationBlockHoldsTheRecord) {
  const std::string log = kSource + "/models/paper_rig.json";  // any file: it is only hashed
  const Json j = IdentificationJson(Record(Guess().params, log));
  const Json& beta = j.at("parameters").at("bulk_modulus");
  EXPECT_EQ(beta.at("value").get<double>(), 1.2e9);
  EXPECT_EQ(beta.at("guess").get<double>(), 1.5e9);
  EXPECT_EQ(beta.at("equation_error").get<double>(), 1.3e9);
  EXPECT_EQ(beta.at("std").get<double>(), 2e7);
  EXPECT_EQ(beta.at("std_white_residuals").get<double>(), 1e7);
  // A sigma that is not finite is null (JSON has no NaN); a fixed parameter's is 0.
  EXPECT_TRUE(j.at("parameters").at("flow_coefficient").at("std").is_null());
  EXPECT_EQ(j.at("parameters").at("mass").at("std").get<double>(), 0.0);
  EXPECT_FALSE(j.at("parameters").at("mass").contains("equation_error"));
  EXPECT_EQ(j.at("correlation").at("matrix")[0][1].get<double>(), -0.4);
  EXPECT_EQ(j.at("final_cost").get<double>(), 2.5);
  EXPECT_EQ(j.at("residual_rms").at("pc_Pa").get<double>(), 2e4);
  EXPECT_FALSE(j.at("residual_rms").contains("pa_Pa"));  // three-way
  EXPECT_EQ(j.at("validation").at("x_nrmse_percent").get<double>(), 2.0);
  EXPECT_EQ(j.at("validation").at("pc_rms_Pa").get<double>(), 3e4);
  EXPECT_EQ(j.at("method").at("output_error").at("residuals").get<int>(), 20000);
  EXPECT_EQ(j.at("sigma_method").get<std::string>(), "cluster-robust");
  EXPECT_EQ(j.at("logs")[0].at("sha256").get<std::string>(), Sha256File(log));
  EXPECT_EQ(j.at("logs")[0].at("rows_fitted").get<int>(), 750);
  EXPECT_FALSE(j.contains("valve_fit"));
  EXPECT_FALSE(j.contains("columns"));
  EXPECT_FALSE(j.contains("validation_log"));
  const Json& d = j.at("diagnostics");
  EXPECT_FALSE(d.at("consistent").get<bool>());
  EXPECT_EQ(d.at("noise").at("x").at("ratio").get<double>(), 1.25);
  EXPECT_EQ(d.at("suggested_free")[0].get<std::string>(), "mass");
  EXPECT_EQ(d.at("score_tests")[0].at("z").get<double>(), 6.0);
  EXPECT_EQ(j.at("warnings").size(), 1u);
  EXPECT_EQ(j.at("free_auto").at("stop").get<std::string>(), "the limit of 0 added parameters");
  EXPECT_FALSE(j.at("free_auto").at("steps")[0].contains("added"));  // the first step adds none
}

TEST(IdentifiedPlant, NamesTheIdentifiedPlantItsOwn) {
  EXPECT_EQ(IdentifiedName("rig_guess"), "rig_guess_identified");
  EXPECT_EQ(IdentifiedName("rig_identified"), "rig_identified");  // identified again
  EXPECT_EQ(IdentifiedName(""), "_identified");
}

TEST(IdentifiedPlant, WrittenFileReadsBackAsAPlantFile) {
  const PlantConfig guess = Guess();
  const std::string path = ::testing::TempDir() + "/identified.json";
  const std::string log = kSource + "/models/paper_rig.json";
  IdentificationRecord r = Record(guess.params, log);
  r.params[1].std = 3e-6;  // both sigmas finite: a usable covariance
  WriteIdentifiedPlant(path, guess, r, "my_rig", Json{{"mass", "5 %"}});
  const Json raw = LoadJsonFile(path);
  EXPECT_EQ(raw.at("name").get<std::string>(), "my_rig");
  // The frequency with its unit: a plant file's plain number there would be refused.
  EXPECT_EQ(raw.at("valve").at("natural_frequency").get<std::string>(), "255 rad/s");
  const PlantConfig back = LoadPlantFile(path);
  EXPECT_EQ(back.name, "my_rig");
  EXPECT_EQ(back.params.bulk_modulus, 1.2e9);
  EXPECT_EQ(back.params.valve.natural_frequency, guess.params.valve.natural_frequency);
  ASSERT_TRUE(back.covariance.has_value()) << back.no_covariance_reason;
  EXPECT_EQ(back.covariance->names.size(), 3u);  // the two fitted and the prior on mass
  EXPECT_EQ(back.identification.at("priors").at("mass").get<std::string>(), "5 %");
}

// A fitted sensor bias goes to identification.sensors with its sigma and correlations, and out
// of the plant's parameters and correlation (which tune and check draw plants from): the file
// reads back with a covariance of the plant parameters only.
TEST(IdentifiedPlant, SensorBiasesInTheirOwnBlock) {
  const PlantConfig guess = Guess();
  const std::string path = ::testing::TempDir() + "/identified_bias.json";
  IdentificationRecord r = Record(guess.params, kSource + "/models/paper_rig.json");
  r.params[1].std = 3e-6;
  r.params.push_back({"sensors.pc.bias", true, 0.0, 0.0, 5e4, 2e3, 1e3});
  r.free_keys.push_back("sensors.pc.bias");
  r.correlation = Eigen::MatrixXd{{1.0, -0.4, 0.3}, {-0.4, 1.0, 0.9}, {0.3, 0.9, 1.0}};
  WriteIdentifiedPlant(path, guess, r, "my_rig", Json::object());
  const Json id = LoadJsonFile(path).at("identification");
  const Json& pc = id.at("sensors").at("pc");
  EXPECT_EQ(pc.at("bias").get<double>(), 5e4);
  EXPECT_EQ(pc.at("std").get<double>(), 2e3);
  EXPECT_EQ(pc.at("correlation").at("flow_coefficient").get<double>(), 0.9);
  EXPECT_FALSE(id.at("sensors").contains("ps"));  // not fitted: not written
  EXPECT_FALSE(id.at("parameters").contains("sensors.pc.bias"));
  EXPECT_EQ(id.at("correlation").at("parameters").size(), 2u);
  EXPECT_EQ(id.at("correlation").at("matrix")[1][0].get<double>(), -0.4);
  const PlantConfig back = LoadPlantFile(path);
  ASSERT_TRUE(back.covariance.has_value()) << back.no_covariance_reason;
  EXPECT_EQ(back.covariance->names.size(), 2u);
}

TEST(IdentifiedPlant, PlantFileJsonKeepsEveryFrequencyExactly) {
  PlantConfig p = Guess();
  p.params.valve.natural_frequency = 2.0 * M_PI * 110.0;  // no short decimal
  const Json j = PlantFileJson(p);
  const PlantConfig back = PlantFromJson(j, "p.json", "", PlantAuthor::kUser);
  EXPECT_EQ(back.params.valve.natural_frequency, p.params.valve.natural_frequency);
  // As PlantToJson writes it (SI, plain), a user's plant file is refused, a block hydtune wrote
  // is not.
  const Json plain = PlantToJson(p);
  EXPECT_TRUE(Contains(FailureOf([&] { PlantFromJson(plain, "p.json", "", PlantAuthor::kUser); }),
                       "key 'valve.natural_frequency'"));
  EXPECT_NO_THROW(PlantFromJson(plain, "p.json", "", PlantAuthor::kHydtune));
}

}  // namespace
}  // namespace hydtune
