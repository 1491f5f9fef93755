// LimitingMargin (tune/evaluation.h): which stability requirement limits a controller, by the
// relative margin a person reads, and a failed point before any margin.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "tune/evaluation.h"

namespace hydtune::tune {
namespace {

PointReport Point(const std::string& name, double decay, double gm_margin, double dm_margin) {
  PointReport p;
  p.name = name;
  p.criterion = Criterion::kMargins;
  p.spectral_radius = 0.99;
  p.decay_rate = decay;
  p.gain_margin = 2.0 * (1.0 + gm_margin);
  p.gain_margin_margin = gm_margin;
  p.delay_margin_s = 1e-3 * (1.0 + dm_margin);
  p.delay_margin_margin = dm_margin;
  p.has_loop = true;
  return p;
}

TEST(LimitingMargin, NamesTheRequirementNearestItsFloorRelatively) {
  StabilityOptions o;
  o.criterion = Criterion::kMargins;
  o.min_decay_rate = 5.0;
  o.min_gain_margin = 2.0;
  // The decay rate is 2.8x its floor (a small absolute radius margin); the gain margin of the
  // second point is 10 % above its floor: that is what limits.
  const std::vector<PointReport> pts = {Point("rest", 14.0, 0.5, 20.0),
                                        Point("along sine", 14.0, 0.1, 15.0)};
  const std::string s = LimitingMargin(pts, o, 1000.0);
  EXPECT_NE(s.find("gain margin 2.2 above the floor 2"), std::string::npos) << s;
  EXPECT_NE(s.find("'along sine'"), std::string::npos) << s;
}

TEST(LimitingMargin, ABrokenFloorAndAnUnstablePointAreNamed) {
  StabilityOptions o;
  o.criterion = Criterion::kMargins;
  o.min_decay_rate = 5.0;
  std::vector<PointReport> pts = {Point("rest", 14.0, 0.5, -0.44)};
  EXPECT_NE(LimitingMargin(pts, o, 1000.0).find("delay margin 0.56 ms below the floor 1 ms"),
            std::string::npos)
      << LimitingMargin(pts, o, 1000.0);
  pts.push_back(Point("along step", -3.0, 0.5, 1.0));
  pts.back().spectral_radius = 1.003;
  EXPECT_NE(LimitingMargin(pts, o, 1000.0).find("'along step': unstable"), std::string::npos)
      << LimitingMargin(pts, o, 1000.0);
}

}  // namespace
}  // namespace hydtune::tune
