// The Pareto sweep over the delay-margin floor: the tune file's "pareto" block is read strictly
// (floors positive and distinct, "choose" one of them, a criterion that judges the delay
// margin), and the sweep keeps its incumbent from floor to floor, so the best cost never rises
// as the floor loosens, every feasible point meets its floor, and the controller block is the
// chosen point's.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "core/errors.h"
#include "io/json_reader.h"
#include "io/tune_csv.h"
#include "test_util.h"
#include "tune/optimize.h"
#include "test_paths.h"

namespace hydtune::tune {
namespace {

using hydtune::testing::Contains;
using hydtune::testing::FailureOf;

// A small tune with `pareto` (a JSON object's text, or "" for none) and the controller's
// stability block `stability`.
std::string TuneText(const std::string& pareto, const std::string& stability =
                                                    R"({"criterion": "margins"})") {
  return R"({
    "schema": "hydtune.tune/1", "name": "t",
    "plant": ")" + hydtune::test::SourceDir() + R"(/models/paper_rig.json",
    "defaults": { "duration": "0.3 s", "integrator": { "type": "rk", "substeps": 4 } },
    "controller": { "type": "backstepping", "k1": 4e5, "k2": 1e4, "k3": 270, "k4": 150,
                    "k5": 350, "gamma4": 3e10, "gamma5": 3e7,
                    "free": { "k3": [1, 1e4], "k5": [1, 1e4] },
                    "stability": )" + stability + R"( },
    "pd_baseline": { "type": "pd", "kp": 0.08, "kd": 1e-5, "free": { "kp": [0.01, 10] } },
    "scenarios": [
      { "name": "sine", "reference": { "type": "sine", "amplitude": "5 mm", "frequency": "4 Hz", "offset": "0.15 m" } }
    ],
    "stability": { "extensions": ["0.15 m"] },
    "algorithm": { "global": "GN_ISRES", "global_maxeval": 8, "global_population": 4,
                   "local": "LN_COBYLA", "local_maxeval": 8 })" +
         (pareto.empty() ? std::string() : ",\n    \"pareto\": " + pareto) + "\n  }";
}

std::string Path(const std::string& name) { return ::testing::TempDir() + "/" + name; }

TuneConfig Load(const std::string& text) {
  const std::string path = Path("pareto_test_tune.json");
  WriteFileAtomic(path, text);
  return LoadTune(path);
}

std::string Refusal(const std::string& text) {
  const std::string path = Path("pareto_test_refused.json");
  WriteFileAtomic(path, text);
  return FailureOf([&] { LoadTune(path); });
}

TEST(Pareto, FloorsAreSortedAndChooseIsOneOfThem) {
  const TuneConfig c = Load(TuneText(R"({"min_delay_margin": ["2 ms", "0.25 ms", 0.001],
                                         "choose": "1 ms"})"));
  ASSERT_TRUE(c.pareto.has_value());
  EXPECT_EQ(c.pareto->floors, (std::vector<double>{0.25e-3, 1e-3, 2e-3}));
  ASSERT_TRUE(c.pareto->choose.has_value());
  EXPECT_EQ(*c.pareto->choose, 1u);
  EXPECT_EQ(DelayFloorLabel(c.pareto->floors[0]), "0.25 ms");
  EXPECT_FALSE(Load(TuneText(R"({"min_delay_margin": ["1 ms"]})")).pareto->choose.has_value());
  EXPECT_FALSE(Load(TuneText("")).pareto.has_value());
}

TEST(Pareto, BadBlocksAreRefusedNamingFileAndKey) {
  std::string e = Refusal(TuneText(R"({"min_delay_margin": ["0.5 ms", "1 ms"], "choose": "0.7 ms"})"));
  EXPECT_TRUE(Contains(e, "pareto_test_refused.json")) << e;
  EXPECT_TRUE(Contains(e, "pareto.choose")) << e;
  EXPECT_TRUE(Contains(e, "0.5 ms, 1 ms")) << e;

  e = Refusal(TuneText(R"({"min_delay_margin": ["0 ms", "1 ms"]})"));
  EXPECT_TRUE(Contains(e, "pareto.min_delay_margin")) << e;
  EXPECT_TRUE(Contains(e, "positive")) << e;
  e = Refusal(TuneText(R"({"min_delay_margin": [-0.001]})"));
  EXPECT_TRUE(Contains(e, "pareto.min_delay_margin")) << e;

  e = Refusal(TuneText(R"({"min_delay_margin": ["1 ms", 0.001]})"));
  EXPECT_TRUE(Contains(e, "pareto.min_delay_margin")) << e;
  EXPECT_TRUE(Contains(e, "duplicate floor 1 ms")) << e;

  e = Refusal(TuneText(R"({"min_delay_margin": []})"));
  EXPECT_TRUE(Contains(e, "pareto.min_delay_margin")) << e;

  e = Refusal(TuneText(R"({"min_delay_margin": ["1 m"]})"));  // a length, not a time
  EXPECT_TRUE(Contains(e, "pareto.min_delay_margin")) << e;

  e = Refusal(TuneText(R"({"min_delay_margin": ["1 ms"], "chose": "1 ms"})"));
  EXPECT_TRUE(Contains(e, "pareto_test_refused.json")) << e;
  EXPECT_TRUE(Contains(e, "pareto.chose")) << e;
  EXPECT_TRUE(Contains(e, "choose")) << e;  // the suggestion

  e = Refusal(TuneText(R"({"delay_margin": ["1 ms"]})"));
  EXPECT_TRUE(Contains(e, "pareto.min_delay_margin")) << e;  // required

  e = Refusal(TuneText(R"(["1 ms"])"));
  EXPECT_TRUE(Contains(e, "pareto")) << e;

  // A delay-margin floor means nothing under the damping criterion.
  e = Refusal(TuneText(R"({"min_delay_margin": ["1 ms"]})", R"({"criterion": "damping"})"));
  EXPECT_TRUE(Contains(e, "pareto_test_refused.json")) << e;
  EXPECT_TRUE(Contains(e, "'pareto'")) << e;
  EXPECT_TRUE(Contains(e, "damping")) << e;
  EXPECT_TRUE(Contains(e, "margins")) << e;
  // "both" judges the delay margin: accepted.
  EXPECT_TRUE(Load(TuneText(R"({"min_delay_margin": ["1 ms"]})", R"({"criterion": "both"})"))
                  .pareto.has_value());
}

// The sweep on a small budget: strictest floor first, the incumbent kept, the controller block
// the chosen point's at its floor; deterministic.
TEST(Pareto, SweepKeepsItsIncumbentAndIsDeterministic) {
  TuneConfig c = Load(TuneText(R"({"min_delay_margin": ["0.5 ms", "0.8 ms", "3 ms"]})"));
  TuneOptions o;
  o.threads = 2;
  long calls = 0;
  o.progress = [&](const Progress& p) {
    ++calls;
    EXPECT_LE(p.evaluations, p.budget);
  };
  const TuneResult a = RunTune(c, o);
  ASSERT_EQ(a.pareto.size(), 3u);
  EXPECT_EQ(calls, TotalEvaluations(a));
  long sum = a.pd.evaluations;
  for (const ParetoPoint& p : a.pareto) sum += p.tuned.evaluations;
  EXPECT_EQ(TotalEvaluations(a), sum);
  const std::vector<ParetoRow> rows = ParetoRows(a);
  ASSERT_EQ(rows.size(), 3u);
  for (std::size_t i = 0; i < rows.size(); ++i) {
    EXPECT_EQ(rows[i].min_delay_margin, c.pareto->floors[i]);
    EXPECT_EQ(a.pareto[i].tuned.spec.stability.min_delay_margin, c.pareto->floors[i]);
    if (!rows[i].feasible) continue;
    EXPECT_GE(rows[i].delay_margin_s, rows[i].min_delay_margin) << i;
    EXPECT_GE(rows[i].gain_margin, c.controller.stability.min_gain_margin) << i;
    // A feasible stricter floor makes every looser one feasible, at no higher cost.
    for (std::size_t k = 0; k < i; ++k) {
      EXPECT_TRUE(rows[k].feasible) << k;
      EXPECT_LE(rows[k].cost, rows[i].cost) << k;
    }
  }
  ASSERT_TRUE(rows[0].feasible);  // the start gains meet 0.5 ms
  EXPECT_FALSE(rows[2].feasible);  // nothing meets 3 ms on this budget
  // The default: the largest floor with feasible gains, since 3 ms has none.
  EXPECT_EQ(a.chosen, rows[1].feasible ? 1u : 0u);
  EXPECT_TRUE(Contains(a.chosen_by, "has no feasible gains")) << a.chosen_by;
  ASSERT_TRUE(a.controller.best.has_value());
  EXPECT_EQ(a.controller.best->gains, rows[a.chosen].gains);
  const Json j = ControllerFileJson(c, a);
  EXPECT_EQ(j["pareto"]["chosen"], DelayFloorLabel(c.pareto->floors[a.chosen]));
  EXPECT_EQ(j["margin"]["delay_margin_floor_s"].get<double>(), c.pareto->floors[a.chosen]);
  EXPECT_EQ(j["controller"]["k3"].get<double>(), rows[a.chosen].gains[0]);
  EXPECT_EQ(j["pareto"]["points"].size(), 3u);
  EXPECT_TRUE(j["pareto"]["points"][2]["cost"].is_null());
  const std::string csv = ParetoCsv(ParetoRows(a));
  EXPECT_EQ(csv.substr(0, csv.find('\n')),
            "min_delay_margin_s,feasible,cost,delay_margin_s,gain_margin,evaluations");

  o.threads = 1;
  o.progress = nullptr;
  const TuneResult b = RunTune(c, o);
  EXPECT_EQ(DumpJson(ControllerFileJson(c, b)), DumpJson(j));
  EXPECT_EQ(ParetoCsv(ParetoRows(b)), csv);

  // "choose" takes its point, feasible or not.
  c.pareto->choose = 2;
  const TuneResult d = RunTune(c, o);
  EXPECT_EQ(d.chosen, 2u);
  EXPECT_TRUE(Contains(d.chosen_by, "choose")) << d.chosen_by;
  EXPECT_FALSE(d.controller.best.has_value());
}

// SIGINT before the sweep: no floor is searched, every point is marked interrupted, and the
// file is still written.
TEST(Pareto, InterruptedSweepStillReportsEveryFloor) {
  const TuneConfig c = Load(TuneText(R"({"min_delay_margin": ["0.5 ms", "1 ms"]})"));
  std::atomic<bool> stop{true};
  TuneOptions o;
  o.interrupt = &stop;
  const TuneResult r = RunTune(c, o);
  ASSERT_EQ(r.pareto.size(), 2u);
  for (const ParetoPoint& p : r.pareto) {
    EXPECT_TRUE(p.tuned.interrupted);
    EXPECT_EQ(p.tuned.evaluations, 0);
  }
  const Json j = ControllerFileJson(c, r);
  EXPECT_FALSE(j["complete"].get<bool>());
  EXPECT_EQ(j["pareto"]["points"].size(), 2u);
  EXPECT_FALSE(ParetoCsv(ParetoRows(r)).empty());
}

}  // namespace
}  // namespace hydtune::tune
