// hydtune excite: the faded multisine, the played file, the experiment's "file" reference, the
// limits check and the Fisher information of a design.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "core/errors.h"
#include "core/excitation.h"
#include "io/controller_reader.h"
#include "io/experiment.h"
#include "io/plant_config.h"
#include "tune/excite.h"
#include "test_paths.h"

namespace hydtune {
namespace {

TEST(Excitation, FadedMultisineStartsAtRestAndHasItsDerivatives) {
  const auto s = MakeFadedMultisine({{0.01, 1.5, 0.3}, {0.004, 7.0, -1.0}}, 0.15, 0.5);
  const SignalSample at0 = s->Eval(0.0);
  EXPECT_DOUBLE_EQ(at0[0], 0.15);
  for (int k = 1; k < kSignalOrder; ++k) EXPECT_EQ(at0[k], 0.0) << k;
  // Past the ramp it is the plain multisine.
  const double t = 1.3;
  const double plain = 0.15 + 0.01 * std::sin(2 * M_PI * 1.5 * t + 0.3) +
                       0.004 * std::sin(2 * M_PI * 7.0 * t - 1.0);
  EXPECT_NEAR(s->Value(t), plain, 1e-15);
  // Each derivative is the central difference of the one below, inside the ramp and after it.
  for (double tt : {0.21, 0.37, 0.9}) {
    const double h = 1e-6;
    const SignalSample a = s->Eval(tt - h), b = s->Eval(tt + h), m = s->Eval(tt);
    EXPECT_DOUBLE_EQ(m[0], s->Value(tt));
    for (int k = 1; k < kSignalOrder; ++k)
      EXPECT_NEAR(m[k], (b[k - 1] - a[k - 1]) / (2 * h), 1e-5 * (1.0 + std::abs(m[k]))) << k;
  }
}

TEST(Excitation, SchroederPhasesKeepTheCrestFactorLow) {
  const int n = 5;
  const std::vector<double> ph = SchroederPhases(n);
  double peak = 0.0, zero_phase_peak = 0.0;
  for (int i = 0; i < 2000; ++i) {
    const double t = i / 2000.0;
    double a = 0.0, b = 0.0;
    for (int k = 0; k < n; ++k) {
      a += std::sin(2 * M_PI * (k + 1) * t + ph[k]);
      b += std::cos(2 * M_PI * (k + 1) * t);
    }
    peak = std::max(peak, std::abs(a));
    zero_phase_peak = std::max(zero_phase_peak, std::abs(b));
  }
  EXPECT_NEAR(zero_phase_peak, n, 1e-9);
  EXPECT_LT(peak, 0.6 * n);
}

TEST(Excitation, PlayedSamplesGiveTheColumns) {
  ExcitationSamples s;
  for (int i = 0; i < 200; ++i) {
    s.t.push_back(i * 1e-3);
    s.reference.push_back(0.1 + 0.01 * std::sin(2 * M_PI * 3.0 * i * 1e-3));
    s.dither.push_back(i % 2 ? 1e-4 : -1e-4);
  }
  const PlayedExcitation p = PlayExcitation(s);
  for (int i : {0, 17, 100, 198}) {
    EXPECT_NEAR(p.reference_ext->Value(s.t[i]), s.reference[i], 1e-12);
    EXPECT_EQ(p.dither->Value(s.t[i]), s.dither[i]);
    EXPECT_EQ(p.dither->Value(s.t[i] + 0.4e-3), s.dither[i]);  // held to the next sample
  }
  // The spline's velocity is the sine's, away from the ends.
  EXPECT_NEAR(p.reference_ext->Eval(0.1)[1], 0.01 * 2 * M_PI * 3.0 * std::cos(2 * M_PI * 0.3),
              1e-6);
  s.dither.pop_back();
  EXPECT_THROW(PlayExcitation(s), InputError);
}

std::string WriteFile(const std::string& name, const std::string& text) {
  const std::string path = ::testing::TempDir() + "/" + name;
  std::ofstream(path) << text;
  return path;
}

Json FileExperiment(const std::string& csv, bool with_dither) {
  Json e = {{"schema", "hydtune.experiment/1"},
            {"name", "played"},
            {"plant", hydtune::test::Source("/models/paper_rig.json")},
            {"duration", "0.1 s"},
            {"reference", {{"type", "file"}, {"path", csv}}},
            {"runs", {{{"name", "pd"}, {"controller", {{"type", "pd"}, {"kp", 0.1}}}}}}};
  if (with_dither) e["command_dither"] = {{"type", "constant"}, {"value", 0.0}};
  return e;
}

TEST(Excitation, ExperimentPlaysTheFileAsReferenceAndDither) {
  WriteFile("excite_played.csv", "t,reference,dither\n0,0.15,0\n0.05,0.151,2e-5\n0.1,0.152,-3e-5\n");
  const ExperimentConfig e =
      ExperimentFromJson(FileExperiment("excite_played.csv", false), ::testing::TempDir() + "/x.json");
  const RunSettings& s = e.runs.at(0).settings;
  const double L = e.plant.params.retracted_length;
  EXPECT_NEAR(s.reference->Value(0.05), L + 0.151, 1e-12);
  ASSERT_TRUE(s.dither);
  EXPECT_EQ(s.dither->Value(0.06), 2e-5);
  EXPECT_NEAR(s.initial[kX], L + 0.15, 1e-12);  // at rest at the reference's start
}

TEST(Excitation, FileReferenceErrorsNameTheKey) {
  WriteFile("excite_played2.csv", "t,reference,dither\n0,0.15,0\n0.1,0.15,0\n");
  const std::string file = ::testing::TempDir() + "/x.json";
  try {
    ExperimentFromJson(FileExperiment("excite_played2.csv", true), file);
    FAIL() << "command_dither beside a file reference was accepted";
  } catch (const InputError& err) {
    EXPECT_NE(std::string(err.what()).find("command_dither"), std::string::npos) << err.what();
  }
  try {
    ExperimentFromJson(FileExperiment("nope.csv", false), file);
    FAIL() << "a missing file was accepted";
  } catch (const InputError& err) {
    EXPECT_NE(std::string(err.what()).find("reference.path"), std::string::npos) << err.what();
  }
  Json in_sum = FileExperiment("excite_played2.csv", false);
  in_sum["reference"] = {{"type", "sum"}, {"terms", {in_sum["reference"]}}};
  EXPECT_THROW(ExperimentFromJson(in_sum, file), InputError);
}

tune::ExciteSetup PdSetup() {
  tune::ExciteSetup s;
  s.plant = LoadPlantFile(hydtune::test::Source("/experiments/examples/identify/guess.json")).params;
  s.controller.type = "pd";
  s.controller.pd.kp = 0.44;
  s.controller.pd.kd = 0.0018;
  s.sensors.x.noise = 5e-6;
  s.sensors.pc.noise = 2e4;
  s.integrator.type = "rk";
  s.integrator.substeps = 4;
  s.free = {"bulk_modulus", "flow_coefficient", "friction.viscous"};
  s.limits = tune::DefaultExciteLimits(s.plant);
  return s;
}

TEST(Excitation, MoreDitherGivesMoreInformation) {
  const tune::ExciteSetup s = PdSetup();
  const ExcitationDesign small = tune::HandMadeDesign(s, 0.02);
  ExcitationDesign big = small;
  for (SineComponent& c : big.dither) c.amplitude *= 4.0;
  const auto a = tune::EvaluateDesign(s, small, 2.5, tune::Differences::kCentral);
  const auto b = tune::EvaluateDesign(s, big, 2.5, tune::Differences::kCentral);
  ASSERT_EQ(a.sigma.size(), 3u);
  EXPECT_GT(b.log_det, a.log_det + 1.0);
  EXPECT_LT(b.sigma[0], a.sigma[0]);  // beta is pinned by the dither
  for (std::size_t i = 0; i < 3; ++i)
    for (std::size_t j = 0; j < 3; ++j) EXPECT_DOUBLE_EQ(a.fisher[i][j], a.fisher[j][i]);
}

TEST(Excitation, PlayedFileGivesTheDesignsPrediction) {
  const tune::ExciteSetup s = PdSetup();
  const ExcitationDesign d = tune::HandMadeDesign(s, 0.05);
  const auto analytic = tune::EvaluateDesign(s, d, 2.5, tune::Differences::kForward, false);
  const auto played = tune::EvaluateDesign(s, d, 2.5, tune::Differences::kForward, true);
  for (std::size_t i = 0; i < s.free.size(); ++i)
    EXPECT_NEAR(played.sigma[i] / analytic.sigma[i], 1.0, 0.02) << s.free[i];
  EXPECT_NEAR(played.check.max_extension, analytic.check.max_extension, 1e-5);
}

// The backstepping law on its observer is not smooth everywhere in the plant's parameters: with a
// relative step of 1e-3 forward and central differences gave sigmas 2x apart on this design.
TEST(Excitation, BacksteppingSensitivitiesAgreeForwardAndCentral) {
  tune::ExciteSetup s = PdSetup();
  const Json ref = {{"file", hydtune::test::Source("/experiments/examples/excite/rig_controller.json")},
                    {"use", "controller"}};
  s.controller = ControllerConfigFromJson(ObjectReader(ref, "ctl", ""), s.plant, ".");
  s.sensors = RigSensors();
  s.free = tune::DefaultExciteFree();
  const ExcitationDesign d = tune::HandMadeDesign(s, 0.06);
  const auto f = tune::EvaluateDesign(s, d, 2.0, tune::Differences::kForward);
  const auto c = tune::EvaluateDesign(s, d, 2.0, tune::Differences::kCentral);
  for (std::size_t i = 0; i < s.free.size(); ++i)
    EXPECT_NEAR(f.sigma[i] / c.sigma[i], 1.0, 0.01) << s.free[i];
}

TEST(Excitation, LimitsAreChecked) {
  tune::ExciteSetup s = PdSetup();
  const ExcitationDesign d = tune::HandMadeDesign(s, 0.05);
  EXPECT_TRUE(tune::EvaluateDesign(s, d, 2.5, tune::Differences::kNone).check.feasible());
  s.limits.min_pressure = 0.5 * s.plant.supply_pressure;  // p_c rests near 0.56 p_s
  s.limits.max_pressure = 0.6 * s.plant.supply_pressure;
  const auto e = tune::EvaluateDesign(s, d, 2.5, tune::Differences::kNone);
  ASSERT_FALSE(e.check.feasible());
  EXPECT_NE(e.check.violations.front().find("pressure"), std::string::npos);
}

TEST(Excitation, FreeKeysAreChecked) {
  const tune::ExciteSetup s = PdSetup();
  EXPECT_NO_THROW(tune::CheckExciteFree(tune::DefaultExciteFree(), s.plant, "--free"));
  EXPECT_THROW(tune::CheckExciteFree({"bulk_modulos"}, s.plant, "--free"), InputError);
  EXPECT_THROW(tune::CheckExciteFree({"mass", "mass"}, s.plant, "--free"), InputError);
  EXPECT_THROW(tune::CheckExciteFree({"leakage_internal"}, s.plant, "--free"), InputError);
  EXPECT_THROW(tune::CheckExciteFree({}, s.plant, "--free"), InputError);
}

}  // namespace
}  // namespace hydtune
