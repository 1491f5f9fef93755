// optimize's Monte Carlo stage (tune/search.cpp): a PD whose cheapest corner-feasible gain
// sits on its gain-margin floor at the nominal plant fails on the plants drawn with a larger
// flow coefficient (a higher loop gain); the stage must find that, and either re-search to
// gains that pass every drawn plant or report that none met the fraction.
#include <gtest/gtest.h>

#include <string>

#include "io/json_reader.h"
#include "tune/optimize.h"
#include "tune/robustness.h"
#include "test_paths.h"

namespace hydtune::tune {
namespace {

// One free gain (kp), cost the RMS error of a short sine (so the search raises kp until the
// gain margin of 2 at rest at 0.15 m, nominal plant only, stops it), and ranges in which the
// valve's flow coefficient is up to 30 % higher than the nominal one.
// ranges: the flow coefficient from nominal up by default, where the corner winner (at its
// margin floor on the nominal plant) loses margin on every draw.
TuneConfig PdTune(const std::string& monte_carlo,
                  const std::string& ranges = R"({ "flow_coefficient": ["0 %", "+30 %"] })") {
  const std::string path = ::testing::TempDir() + "/mc_stage_tune.json";
  WriteFileAtomic(path, R"({
    "schema": "hydtune.tune/1", "name": "mc",
    "plant": ")" + hydtune::test::SourceDir() + R"(/models/paper_rig.json",
    "seed": 3,
    "defaults": { "duration": "0.3 s", "integrator": { "type": "rk", "substeps": 2 } },
    "controller": { "type": "pd", "kp": 0.05, "kd": 0, "free": { "kp": [0.01, 1] } },
    "pd_baseline": { "type": "pd", "kp": 0.05, "kd": 0, "free": { "kp": [0.01, 1] } },
    "scenarios": [
      { "name": "sine", "reference": { "type": "sine", "amplitude": "2 mm", "frequency": "2 Hz", "offset": "0.15 m" } } ],
    "stability": { "extensions": ["0.15 m"] },
    "ranges": )" + ranges + R"(,
    "monte_carlo": )" + monte_carlo + R"(,
    "algorithm": { "global": "none", "local": "LN_COBYLA", "local_maxeval": 25 }
  })");
  return LoadTune(path);
}

TuneResult Tuned(const TuneConfig& c, int threads = 2) {
  TuneOptions o;
  o.threads = threads;
  return RunTune(c, o);
}

double GainMarginAtRest(const Evaluation& e) {
  for (const PointReport& p : e.stability)
    if (p.name.rfind("rest", 0) == 0) return p.gain_margin;
  return 0.0;
}

TEST(MonteCarloStage, CornerWinnerFailsInTheRangesAndTheReSearchFindsOneThatPasses) {
  // 75 %: the corner winner fails every plant with a higher flow coefficient (about all of
  // them); the re-search's winner sits on the floor at the worst plant cut, so a fresh plant
  // beyond it may fail (docs/tuning.md): 18 of the 24 fresh ones must pass.
  const TuneConfig c = PdTune(
      R"({"samples": 12, "pass_fraction": "75 %", "verify_samples": 24, "rounds": 3, "cuts": 2})");
  ASSERT_TRUE(c.monte_carlo.enabled);
  const TuneResult r = Tuned(c);
  ASSERT_TRUE(r.controller.monte_carlo.has_value());
  const MonteCarloStage& m = *r.controller.monte_carlo;
  ASSERT_TRUE(m.ran) << m.skipped;
  // The corner search's winner: on its floor at the nominal plant, failing drawn plants.
  ASSERT_GE(m.candidates.size(), 2u);
  EXPECT_EQ(m.candidates[0].round, 0);
  EXPECT_FALSE(m.candidates[0].meets);
  EXPECT_LT(m.candidates[0].passed, 9u);
  ASSERT_FALSE(m.cuts.empty());
  // A re-search with the failing plants added found gains that pass all of them, and the
  // fresh draw too; they cost more (a lower kp tracks worse) and are what the file carries.
  ASSERT_TRUE(m.winner.has_value());
  const McCandidate& w = m.candidates[*m.winner];
  EXPECT_GE(w.round, 1);
  EXPECT_EQ(w.passed, w.count);
  EXPECT_LT(w.gains[0], m.candidates[0].gains[0]);
  EXPECT_GT(w.cost, m.corner_cost);
  ASSERT_TRUE(m.verify.has_value());
  EXPECT_EQ(m.verify->count, 24u);
  EXPECT_GE(m.verify_passed, 18u);
  EXPECT_TRUE(m.pass);
  ASSERT_TRUE(r.controller.best.has_value());
  EXPECT_EQ(r.controller.best->gains, w.gains);
  EXPECT_GT(GainMarginAtRest(*r.controller.best), 2.0 * 1.1);  // margin for +30 % loop gain
  // The file: feasible, with the stage's figures in the block and the draw in the provenance.
  const Json j = ControllerFileJson(c, r);
  EXPECT_TRUE(j["feasible"].get<bool>());
  EXPECT_EQ(j["monte_carlo"]["verify"]["pass_fraction"].get<double>(), m.verify_passed / 24.0);
  EXPECT_EQ(j["monte_carlo"]["search"]["passed"].get<std::size_t>(), 12u);
  EXPECT_EQ(j["monte_carlo"]["verify"]["seed"].get<std::uint64_t>(), 4u);  // the tune's seed + 1
  EXPECT_EQ(j["provenance"]["monte_carlo"]["samples"].get<int>(), 12);
  EXPECT_EQ(j["controller"]["kp"].get<double>(), w.gains[0]);
  // The bare PD baseline does not go through the stage.
  EXPECT_FALSE(r.pd.monte_carlo.has_value());
  EXPECT_FALSE(j["pd_baseline"].contains("monte_carlo"));
}

TEST(MonteCarloStage, WithoutReSearchesTheShortfallIsReportedNotHidden) {
  const TuneConfig c = PdTune(R"({"samples": 12, "verify_samples": 12, "rounds": 0})");
  const TuneResult r = Tuned(c);
  const MonteCarloStage& m = *r.controller.monte_carlo;
  ASSERT_TRUE(m.ran);
  ASSERT_EQ(m.candidates.size(), 1u);
  EXPECT_FALSE(m.winner.has_value());
  EXPECT_FALSE(m.pass);
  EXPECT_TRUE(m.rounds.empty());
  // No gains met the fraction: the run has no feasible controller (optimize exits 3), and the
  // file carries the corner winner with "feasible": false and the reason.
  EXPECT_FALSE(r.controller.best.has_value());
  const Json j = ControllerFileJson(c, r);
  EXPECT_FALSE(j["feasible"].get<bool>());
  EXPECT_FALSE(j["monte_carlo"]["pass"].get<bool>());
  const std::string why = j["diagnosis"].get<std::string>();
  EXPECT_NE(why.find("no pd gains passed 12 of the 12 plants"), std::string::npos) << why;
  EXPECT_EQ(j["controller"]["kp"].get<double>(), m.candidates[0].gains[0]);
  // The fraction reported is the corner winner's on the fresh draw, below 1.
  ASSERT_TRUE(m.verify.has_value());
  EXPECT_LT(m.verify->pass_fraction, 1.0);
  EXPECT_DOUBLE_EQ(j["monte_carlo"]["verify"]["pass_fraction"].get<double>(),
                   m.verify->pass_fraction);
}

// A fraction the corner winner meets keeps it: the stage changes nothing it does not have to.
// The draws lower the flow coefficient (less loop gain than the nominal plant the winner's
// margins were met on), so the winner passes them.
TEST(MonteCarloStage, AFractionTheCornerWinnerMeetsKeepsIt) {
  const TuneConfig c = PdTune(R"({"samples": 12, "pass_fraction": "1 %", "verify_samples": 12})",
                              R"({ "flow_coefficient": ["-30 %", "0 %"] })");
  const TuneResult r = Tuned(c);
  const MonteCarloStage& m = *r.controller.monte_carlo;
  ASSERT_TRUE(m.winner.has_value());
  EXPECT_EQ(*m.winner, 0u);
  EXPECT_TRUE(m.cuts.empty());
  EXPECT_TRUE(m.pass);
  EXPECT_EQ(r.controller.best->cost, m.corner_cost);
}

// The figures the file reports are the ones `hydtune check --samples` gives on the written
// gains (the same draws, the same runs), and the same for any thread count.
TEST(MonteCarloStage, FreshFigureIsTheCheckOfTheWrittenGainsForAnyThreadCount) {
  const TuneConfig c = PdTune(R"({"samples": 12, "verify_samples": 16, "cuts": 2})");
  const TuneResult a = Tuned(c, 1), b = Tuned(c, 2);
  EXPECT_EQ(DumpJson(ControllerFileJson(c, a)), DumpJson(ControllerFileJson(c, b)));
  const MonteCarloStage& m = *a.controller.monte_carlo;
  const double kp = ControllerFileJson(c, a)["controller"]["kp"].get<double>();
  EXPECT_EQ(kp, m.candidates[m.chosen].gains[0]);
  const auto law = MakeController(CandidateConfig(c.controller, {kp}));
  const auto plants =
      DrawRangeSamples(c.ranges, c.plant.params, 16, m.verify_seed, c.file, "ranges");
  const MonteCarloSummary s =
      SummarizeMonteCarlo(MonteCarlo(c, *law, c.controller.stability, plants, m.verify_seed, 2));
  EXPECT_EQ(s.pass_fraction, m.verify->pass_fraction);
}

// At 100 %, the first winner sits on the floor at the worst plant cut and a fresh plant beyond
// it fails: that verification's failing plants are cut too, the rounds go on, and the
// verification reported is on a draw none of whose plants chose the gains.
TEST(MonteCarloStage, AFailedVerificationIsCutAndTheReportedOneIsFresh) {
  const TuneConfig c = PdTune(R"({"samples": 12, "verify_samples": 24, "rounds": 4, "cuts": 2})");
  const TuneResult r = Tuned(c);
  const MonteCarloStage& m = *r.controller.monte_carlo;
  ASSERT_TRUE(m.ran);
  ASSERT_FALSE(m.earlier_verifies.empty());
  EXPECT_EQ(m.earlier_verifies[0].seed, 4u);
  EXPECT_LT(m.earlier_verifies[0].passed, 24u);
  bool cut_from_verification = false;
  for (const McCut& k : m.cuts) {
    EXPECT_NE(k.seed, m.verify_seed) << "the reported verification's plant #" << k.sample << " was cut";
    cut_from_verification = cut_from_verification || k.seed == 4u;
  }
  EXPECT_TRUE(cut_from_verification);
  ASSERT_TRUE(m.verify.has_value());
  EXPECT_NE(m.verify_seed, c.monte_carlo.seed);
  const Json j = ControllerFileJson(c, r);
  EXPECT_EQ(j["monte_carlo"]["verify"]["seed"].get<std::uint64_t>(), m.verify_seed);
  EXPECT_EQ(j["monte_carlo"]["earlier_verifications"][0]["seed"].get<std::uint64_t>(), 4u);
  EXPECT_EQ(j["feasible"].get<bool>(), m.pass);
}

TEST(MonteCarloStage, SkippedWithoutRangesAndSaysSo) {
  const std::string path = ::testing::TempDir() + "/mc_stage_none.json";
  WriteFileAtomic(path, R"({
    "schema": "hydtune.tune/1", "name": "mc",
    "plant": ")" + hydtune::test::SourceDir() + R"(/models/paper_rig.json",
    "defaults": { "duration": "0.2 s", "integrator": { "type": "rk", "substeps": 2 } },
    "controller": { "type": "pd", "kp": 0.05, "kd": 0, "free": { "kp": [0.01, 1] } },
    "scenarios": [ { "name": "hold", "reference": { "type": "constant", "value": "0.15 m" } } ],
    "stability": { "extensions": ["0.15 m"] },
    "algorithm": { "global": "none", "local": "LN_COBYLA", "local_maxeval": 4 }
  })");
  const TuneConfig c = LoadTune(path);
  EXPECT_FALSE(c.monte_carlo.enabled);
  const TuneResult r = Tuned(c);
  ASSERT_TRUE(r.controller.monte_carlo.has_value());
  EXPECT_FALSE(r.controller.monte_carlo->ran);
  const Json j = ControllerFileJson(c, r);
  EXPECT_EQ(j["monte_carlo"]["skipped"].get<std::string>(), "the tune has no \"ranges\"");
  EXPECT_EQ(j["provenance"]["monte_carlo"]["skipped"].get<std::string>(),
            "the tune has no \"ranges\"");
}

}  // namespace
}  // namespace hydtune::tune
