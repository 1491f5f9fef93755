// ShareAcrossFloors: gains a looser floor's search found, with every loop's delay margin above a
// stricter floor, are feasible at that floor too; gains below it are not moved.
#include <gtest/gtest.h>

#include "tune/optimize.h"

namespace hydtune::tune {
namespace {

Evaluation Found(double cost, double delay_margin) {
  Evaluation e;
  e.cost = cost;
  e.feasible = true;
  e.violation = -0.1;
  PointReport p;
  p.has_loop = true;
  p.criterion = Criterion::kMargins;
  p.spectral_radius = 0.9;
  p.radius_margin = 0.05;
  p.gain_margin = 2.5;
  p.gain_margin_margin = 0.25;
  p.delay_margin_s = delay_margin;
  p.delay_margin_margin = 0.5;
  p.pass = true;
  e.stability = {p};
  return e;
}

TuneResult Sweep(std::optional<Evaluation> strict, std::optional<Evaluation> loose) {
  TuneResult r;
  r.pareto.resize(2);
  r.pareto[0].min_delay_margin = 1e-4;
  r.pareto[0].tuned.best = loose;
  r.pareto[1].min_delay_margin = 2e-4;
  r.pareto[1].tuned.best = strict;
  return r;
}

TEST(ParetoShare, LooserFindMeetingAStricterFloorIsSharedAndRejudged) {
  TuneResult r = Sweep(std::nullopt, Found(0.4, 1.8e-4 * 1.5));  // DM 0.27 ms
  ShareAcrossFloors(r);
  ASSERT_TRUE(r.pareto[1].tuned.best.has_value());
  EXPECT_DOUBLE_EQ(r.pareto[1].tuned.best->cost, 0.4);
  EXPECT_DOUBLE_EQ(r.pareto[1].found_at, 1e-4);
  EXPECT_DOUBLE_EQ(r.pareto[0].found_at, 1e-4);
  // Re-judged at 0.2 ms: 0.27 / 0.2 - 1.
  EXPECT_NEAR(r.pareto[1].tuned.best->stability[0].delay_margin_margin, 0.35, 1e-12);
  EXPECT_LE(r.pareto[1].tuned.best->violation, 0.0);
}

TEST(ParetoShare, FindBelowTheFloorOrCostlierIsNotShared) {
  TuneResult r = Sweep(std::nullopt, Found(0.4, 1.5e-4));  // DM 0.15 ms < 0.2 ms
  ShareAcrossFloors(r);
  EXPECT_FALSE(r.pareto[1].tuned.best.has_value());
  // A stricter floor's own cheaper gains stay; the looser floor takes them if cheaper.
  TuneResult s = Sweep(Found(0.3, 3e-4), Found(0.5, 3e-4));
  ShareAcrossFloors(s);
  EXPECT_DOUBLE_EQ(s.pareto[1].tuned.best->cost, 0.3);
  EXPECT_DOUBLE_EQ(s.pareto[1].found_at, 2e-4);
  EXPECT_DOUBLE_EQ(s.pareto[0].tuned.best->cost, 0.3);
  EXPECT_DOUBLE_EQ(s.pareto[0].found_at, 2e-4);
}

}  // namespace
}  // namespace hydtune::tune
