// The backstepping law's exact derivatives (nested forward-mode AD along the model's vector
// field) against an independent reference: Richardson-extrapolated central differences along the
// flow, in long double, nested level by level, at random states in all three valve regions.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <random>
#include <utility>
#include <vector>

#include "core/backstepping.h"
#include "io/plant_config.h"

namespace hydtune {
namespace {

using LD = long double;

PlantParams<double> Paper() {
  return LoadPlantFile(HYDTUNE_SOURCE_DIR "/models/paper_rig.json").params;
}

// The state moved by s seconds along the tangent of the model's flow (and the reference along
// its derivatives). Only the first derivative at s = 0 is used, which the tangent gives exactly.
LawInput<LD> Along(const LawModel& m, const LawInput<LD>& in, LD s) {
  const auto& p = m.P<LD>();
  const State<LD>& x = in.x;
  LawInput<LD> o = in;
  o.x[kX] += s * x[kV];
  o.x[kV] += s * Acceleration(p, x[kX], x[kV], x[kPc], in.ps);
  o.x[kPc] += s * PressureRate(p, x[kX], x[kV], x[kPc], x[kXv], in.ps);
  o.x[kXv] += s * x[kXvDot];
  for (int k = 0; k < 5; ++k) o.r[k] += s * in.r[k + 1];
  return o;
}

using Fn = std::function<LD(const LawInput<LD>&)>;

// d/dt g along the flow: Richardson extrapolation of central differences (error O(h^4)).
LD Rate(const LawModel& m, const Fn& g, const LawInput<LD>& in, LD h) {
  auto central = [&](LD hh) { return (g(Along(m, in, hh)) - g(Along(m, in, -hh))) / (2 * hh); };
  return (4 * central(h / 2) - central(h)) / 3;
}

struct Reference {
  LD dx3d, dx4d, dx5d;
};

Reference FiniteDifferences(const LawModel& m, const LawInput<LD>& in, LD h) {
  const Fn x3d = [&](const LawInput<LD>& i) { return DesiredPressure(m, i); };
  const Fn x4d = [&](const LawInput<LD>& i) {
    return SpoolDemand(m, i, DesiredPressure(m, i), Rate(m, x3d, i, h)).x4d;
  };
  const Fn x5d = [&](const LawInput<LD>& i) {
    const Stage4<LD> s4 = SpoolDemand(m, i, DesiredPressure(m, i), Rate(m, x3d, i, h));
    return SpoolRateDemand(m, i, s4, Rate(m, x4d, i, h)).x5d;
  };
  return {Rate(m, x3d, in, h), Rate(m, x4d, in, h), Rate(m, x5d, in, h)};
}

int Region(double xv, double d) { return xv < -d ? 0 : (xv > d ? 2 : 1); }

void CheckAllRegions(FlowVariant flow) {
  const auto p = Paper();
  LawModel m;
  m.SetPlant(p);
  m.flow = flow;
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  int per_region[3] = {0, 0, 0};
  int tries = 0;
  while ((per_region[0] < 5 || per_region[1] < 5 || per_region[2] < 5) && ++tries < 20000) {
    LawInput<double> in;
    const double ext = 0.15 + 0.1 * U(rng);
    in.x = {p.retracted_length + ext, 0.3 * U(rng), p.supply_pressure * (0.5 + 0.3 * U(rng)),
            4 * p.underlap * U(rng), 0.02 * U(rng)};
    in.r = {in.x[kX] + 1e-4 * U(rng), in.x[kV] + 0.01 * U(rng), 20 * U(rng), 2e3 * U(rng),
            2e5 * U(rng), 2e7 * U(rng)};
    in.ps = p.supply_pressure;
    const LawOutput ad = AnalyticLaw(m, in);
    const int region = Region(flow == FlowVariant::kExact ? ad.x4d : in.x[kXv], p.underlap);
    // Stay off the region boundaries, where eq. (3) has a kink.
    const double dist = std::min(std::abs(std::abs(flow == FlowVariant::kExact ? ad.x4d : in.x[kXv]) - p.underlap), 1.0);
    if (per_region[region] >= 5 || dist < 0.05 * p.underlap) continue;
    if (flow == FlowVariant::kExact && std::abs(ad.x4d) > 5e-3) continue;
    ++per_region[region];
    LawInput<LD> li;
    for (std::size_t i = 0; i < kStateSize; ++i) li.x[i] = in.x[i];
    for (int k = 0; k < 6; ++k) li.r[k] = in.r[k];
    li.ps = in.ps;
    // h = 10 us: truncation (O(h^4)) and round-off (nested three deep) balance near 1e-10 here;
    // 30 us starts to straddle the kinks of eq. (3), 3 us lets round-off through.
    const LD h = 1e-5L;
    const Reference fd = FiniteDifferences(m, li, h);
    auto rel = [](double a, LD b) { return static_cast<double>(std::abs(a - b) / std::abs(b)); };
    EXPECT_LT(rel(ad.dx3d, fd.dx3d), 1e-8) << "region " << region << " x3d' " << ad.dx3d << " vs " << static_cast<double>(fd.dx3d);
    EXPECT_LT(rel(ad.dx4d, fd.dx4d), 1e-8) << "region " << region << " x4d' " << ad.dx4d << " vs " << static_cast<double>(fd.dx4d);
    EXPECT_LT(rel(ad.dx5d, fd.dx5d), 1e-8) << "region " << region << " x5d' " << ad.dx5d << " vs " << static_cast<double>(fd.dx5d);
  }
  EXPECT_EQ(per_region[0], 5);
  EXPECT_EQ(per_region[1], 5);
  EXPECT_EQ(per_region[2], 5);
}

TEST(Backstepping, AnalyticDerivativesMatchFiniteDifferencesExactFlow) {
  CheckAllRegions(FlowVariant::kExact);
}

TEST(Backstepping, AnalyticDerivativesMatchFiniteDifferencesPaperFlow) {
  CheckAllRegions(FlowVariant::kPaper);
}

// Eq. (22): with the plant equal to the model and exact derivatives, the continuous-time law
// makes V4 decrease: checked on the closed-loop vector field at random states.
TEST(Backstepping, Eq22LyapunovDerivativeIsNegative) {
  const auto p = Paper();
  LawModel m;
  m.SetPlant(p);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  for (int n = 0; n < 50; ++n) {
    LawInput<double> in;
    in.x = {p.retracted_length + 0.15, 0.1 * U(rng), p.supply_pressure * (0.53 + 0.05 * U(rng)),
            2 * p.underlap * U(rng), 0.01 * U(rng)};
    in.r = {in.x[kX] + 1e-3 * U(rng), 0.1 * U(rng), 0, 0, 0, 0};
    in.ps = p.supply_pressure;
    // x4d does not depend on x4 (exact flow): put x4 in x4d's valve region, where eq. (3) is
    // linear in x_v and the slope g3 equals the secant, so (14)-(18) hold exactly.
    in.x[kXv] = AnalyticLaw(m, in).x4d + 1e-6 * U(rng);
    const LawOutput o = AnalyticLaw(m, in);
    if (std::abs(std::abs(o.x4d) - p.underlap) < 2e-6) continue;
    const State<double> f = Derivatives(p, in.x, o.u, in.ps);
    if (std::abs(o.u) >= p.valve.spool_limit) continue;  // saturated: (22) does not apply
    const auto& g = m.g;
    const double e1 = in.x[kX] - in.r[0], e2 = in.x[kV] - in.r[1], e3 = in.x[kPc] - o.x3d,
                 e4 = in.x[kXv] - o.x4d, e5 = in.x[kXvDot] - o.x5d;
    const double dV = g.k1 * e1 * (f[kX] - in.r[1]) + p.mass * e2 * (f[kV] - in.r[2]) +
                      g.gamma3 * e3 * (f[kPc] - o.dx3d) + g.gamma4 * e4 * (f[kXv] - o.dx4d) +
                      g.gamma5 * e5 * (f[kXvDot] - o.dx5d);
    const double bound = -(g.k2 * e2 * e2 + g.gamma3 * g.k3 * e3 * e3 + g.gamma4 * g.k4 * e4 * e4 +
                           g.gamma5 * g.k5 * e5 * e5);
    EXPECT_NEAR(dV, bound, 1e-6 * std::abs(bound) + 1e-12) << n;
    EXPECT_LE(dV, 1e-12);
  }
}

// Clones share the law model's casts until one adapts (copy on write): an adaptive law's clone
// that adapts leaves the original as it was, and the original adapting leaves the clone.
TEST(Backstepping, AdaptiveClonesAdaptIndependently) {
  const auto p = Paper();
  BacksteppingConfig bc;
  bc.model = p;
  const auto original = MakeAdaptiveBackstepping(bc, AdaptiveConfig{});
  const auto fresh = MakeAdaptiveBackstepping(bc, AdaptiveConfig{});
  // Moving, with the pressure far from the law's demand: both estimates move each sample.
  const Measurement m{p.retracted_length + 0.15, 0.05, 0.3 * p.supply_pressure, p.supply_pressure,
                      1e-5, 0.0};
  SignalSample ref{};
  ref[0] = p.retracted_length + 0.16;
  auto theta = [](const Controller& c) {
    std::vector<double> v(c.LogColumns().size());
    c.LogValues(v.data());
    return std::make_pair(v.at(4), v.at(5));  // theta1_hat, theta2_hat used by the last Step
  };
  const auto clone = original->Clone();
  for (int i = 0; i < 20; ++i) clone->Step(i * 1e-3, m, ref, 1e-3);
  clone->Step(0.02, m, ref, 1e-3);
  EXPECT_EQ(original->Step(0.0, m, ref, 1e-3), fresh->Step(0.0, m, ref, 1e-3));
  EXPECT_EQ(theta(*original), theta(*fresh));
  EXPECT_NE(theta(*clone).first, theta(*fresh).first);  // the clone did adapt
  EXPECT_NE(theta(*clone).second, theta(*fresh).second);
  // The other way: a clone taken now gives the same next command after the original adapted on.
  const auto later = original->Clone();
  const double expected = original->Clone()->Step(1e-3, m, ref, 1e-3);
  for (int i = 1; i < 20; ++i) original->Step(i * 1e-3, m, ref, 1e-3);
  EXPECT_EQ(later->Step(1e-3, m, ref, 1e-3), expected);
  EXPECT_NE(theta(*original), theta(*later));
}

}  // namespace
}  // namespace hydtune
