// The four-way backstepping law (core/four_way_law.h): its exact derivatives against long-double
// Richardson differences along the flow in every valve region, the Lyapunov identity (eq. 22's
// analogue) on the closed-loop vector field, closed-loop tracking against the PD, and the
// uncontrolled pressure combination (internal dynamics).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "core/backstepping.h"
#include "core/four_way_law.h"
#include "core/simulate.h"
#include "io/plant_config.h"
#include "law_finite_differences.h"
#include "test_paths.h"

namespace hydtune {
namespace {

using law_fd::LD;

PlantParams<double> Example() {
  return LoadPlantFile(hydtune::test::Source("/models/four_way_example.json")).params;
}

LawModel ModelOf(const PlantParams<double>& p, double flow_smoothing) {
  LawModel m;
  m.SetPlant(p);
  m.g = FourWayDefaultGains();
  m.flow_smoothing = flow_smoothing;
  return m;
}

// AD against finite differences at random states: 5 in each region of x4d (< -d, underlap,
// > d) and, smoothed, 5 within min(eps, d) / 2 of each edge, as the three-way test
// (backstepping_test.cpp; the same steps and orders).
void CheckAllRegions(double flow_smoothing, bool supply_rates, bool leakage) {
  auto p = Example();
  if (leakage) p.leakage_internal = 2e-12;
  const LawModel m = ModelOf(p, flow_smoothing);
  const double eps = m.FlowSmoothing(), d = p.underlap;
  const int categories = eps > 0.0 ? 5 : 3;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  int count[5] = {0, 0, 0, 0, 0};
  auto done = [&] { return std::all_of(count, count + categories, [](int c) { return c >= 5; }); };
  int tries = 0;
  double worst = 0.0;
  while (!done() && ++tries < 40000) {
    FourWayLawInput<double> in;
    const double ext = 0.15 + 0.1 * U(rng);
    in.x = {p.retracted_length + ext, 0.3 * U(rng), p.supply_pressure * (0.35 + 0.2 * U(rng)),
            p.supply_pressure * (0.65 + 0.2 * U(rng)), 4 * d * U(rng), 0.01 * U(rng)};
    in.r = {in.x[kFwX] + 1e-4 * U(rng), in.x[kFwV] + 0.01 * U(rng), 20 * U(rng), 2e3 * U(rng),
            2e5 * U(rng), 2e7 * U(rng)};
    in.ps = p.supply_pressure;
    if (supply_rates) in.dps = {1e8 * U(rng), 1e11 * U(rng), 1e14 * U(rng)};
    const LawOutput ad = FourWayAnalyticLaw(m, in);
    const double xr = ad.x4d;
    const double dist = std::min(std::abs(xr - d), std::abs(xr + d));
    int cat = xr < -d ? 0 : (xr > d ? 2 : 1);
    if (eps > 0.0 && dist < 0.5 * std::min(eps, d)) cat = xr < 0.0 ? 3 : 4;
    // The piecewise law's kinks: off them by more than the differences' reach (4 h |x4d'|).
    if (eps == 0.0 && dist < 0.05 * d + 4e-5 * std::abs(ad.dx4d)) continue;
    if (count[cat] >= 5) continue;
    if (std::abs(ad.x4d) > p.valve.spool_limit) continue;
    int order = 4;
    LD h = 1e-5L;
    if (eps > 0.0) {
      const double tau = std::hypot(eps, dist) / std::abs(ad.dx4d);
      if (tau < 2e-4) continue;
      order = 6;
      h = std::min(0.05 * tau, 4e-5);
    }
    ++count[cat];
    const law_fd::Reference fd = law_fd::FiniteDifferences(m, law_fd::ToLongDouble(in), h, order);
    auto rel = [](double a, LD b, double floor = 0.0) {
      return static_cast<double>(std::abs(a - b) / std::max(std::abs(b), (LD)floor));
    };
    // x5d' can cancel to near zero, below the reference's absolute accuracy (about 1e-6 m/s^2
    // nested three deep): compared relative to the larger of |x5d'|, its term k4 |e4'| and
    // 100 m/s^2 (a spool acceleration of 0.1 um at the valve's 628 rad/s).
    const double k4e4 = std::max(m.g.k4 * std::abs(in.x[kFwXvDot] - ad.dx4d), 100.0);
    const double r3 = rel(ad.dx3d, fd.dx3d), r4 = rel(ad.dx4d, fd.dx4d),
                 r5 = rel(ad.dx5d, fd.dx5d, k4e4);
    worst = std::max({worst, r3, r4, r5});
    EXPECT_LT(r3, 1e-8) << "category " << cat << " F^d' " << ad.dx3d << " vs " << (double)fd.dx3d;
    EXPECT_LT(r4, 1e-8) << "category " << cat << " x4d' " << ad.dx4d << " vs " << (double)fd.dx4d;
    EXPECT_LT(r5, 1e-8) << "category " << cat << " x5d' " << ad.dx5d << " vs " << (double)fd.dx5d;
  }
  for (int c = 0; c < categories; ++c) EXPECT_EQ(count[c], 5) << "category " << c;
  std::printf("four-way law derivatives: worst relative error %.3g over %d categories\n", worst,
              categories);
}

TEST(FourWayBackstepping, AnalyticDerivativesMatchFiniteDifferences) {
  CheckAllRegions(0.0, false, false);
}
TEST(FourWayBackstepping, AnalyticDerivativesMatchFiniteDifferencesUnsmoothed) {
  CheckAllRegions(-1.0, false, false);
}
TEST(FourWayBackstepping, AnalyticDerivativesMatchFiniteDifferencesSupplyRatesAndLeakage) {
  CheckAllRegions(0.0, true, true);
}

// G(x_v) / c is eq. (3) / c with the roots RS, RC (four_way_law.h): the law's force-rate model
// equals A p_a' - a p_b' of the plant's (F4)-(F5) unsmoothed, at states in all three regions.
TEST(FourWayBackstepping, ForceRateModelIsThePlants) {
  auto p = Example();
  p.leakage_internal = 1e-12;
  const LawModel m = ModelOf(p, -1.0);
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  for (int n = 0; n < 30; ++n) {
    FourWayLawInput<double> in;
    in.x = {p.retracted_length + 0.15 + 0.1 * U(rng), 0.3 * U(rng),
            p.supply_pressure * (0.4 + 0.3 * U(rng)), p.supply_pressure * (0.6 + 0.3 * U(rng)),
            5 * p.underlap * U(rng), 0.0};
    in.ps = p.supply_pressure;
    const auto& s = in.x;
    const double plant =
        p.piston_area * PressureRateA(p, s[kFwX], s[kFwV], s[kPa], s[kPb], s[kFwXv], in.ps) -
        p.annulus_area * PressureRateB(p, s[kFwX], s[kFwV], s[kPa], s[kPb], s[kFwXv], in.ps);
    EXPECT_NEAR(LawForceRate(m, in, s[kFwXv]), plant, 1e-9 * std::abs(plant) + 1e-3) << n;
  }
}

// Eq. (22)'s analogue: with the plant equal to the law's model, V' = -k2 e2^2 - gamma3 k3 e3^2
// - gamma4 k4 e4^2 - gamma5 k5 e5^2 (+ the smoothing remainder gamma3 e3 c (phi(x4) - phi(x4d)
// - phi'(x4d) e4)), on the closed-loop vector field at random states.
void CheckLyapunov(double flow_smoothing) {
  const auto p = Example();
  const LawModel m = ModelOf(p, flow_smoothing);
  const double eps = m.FlowSmoothing();
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  int checked = 0;
  for (int n = 0; n < 100; ++n) {
    FourWayLawInput<double> in;
    const auto rest = FourWayStaticPressures(p, p.supply_pressure);
    in.x = {p.retracted_length + 0.15, 0.05 * U(rng), rest[0] * (1 + 0.002 * U(rng)),
            rest[1] * (1 + 0.002 * U(rng)), 2 * p.underlap * U(rng), 0.002 * U(rng)};
    in.r = {in.x[kFwX] + 1e-5 * U(rng), in.x[kFwV] + 1e-3 * U(rng), 0, 0, 0, 0};
    in.ps = p.supply_pressure;
    in.x[kFwXv] = FourWayAnalyticLaw(m, in).x4d + 1e-6 * U(rng);  // x4d does not depend on x4
    const LawOutput o = FourWayAnalyticLaw(m, in);
    if (eps == 0.0 && std::abs(std::abs(o.x4d) - p.underlap) < 2e-6) continue;
    if (std::abs(o.u) >= p.valve.spool_limit) continue;  // saturated
    const FourWayState<double> f = FourWayDerivatives(p, in.x, o.u, in.ps);
    const double dF = LawForceRate(m, in, in.x[kFwXv]);  // the law's own model of F'
    double remainder = 0.0;
    if (eps > 0.0) {
      const FourWayForceRate<double> parts = ForceRateParts(m, in, eps);
      const auto at4 = SmoothFlow(p.underlap, parts.rs, parts.rc, in.x[kFwXv], eps);
      const auto at4d = SmoothFlow(p.underlap, parts.rs, parts.rc, o.x4d, eps);
      const double e4 = in.x[kFwXv] - o.x4d;
      remainder = m.g.gamma3 * (FourWayForce(p, in.x[kPa], in.x[kPb]) - o.x3d) *
                  p.flow_coefficient * (at4.phi - at4d.phi - at4d.dphi * e4);
    }
    const auto& g = m.g;
    const double e1 = in.x[kFwX] - in.r[0], e2 = in.x[kFwV] - in.r[1],
                 e3 = FourWayForce(p, in.x[kPa], in.x[kPb]) - o.x3d, e4 = in.x[kFwXv] - o.x4d,
                 e5 = in.x[kFwXvDot] - o.x5d;
    const double dV = g.k1 * e1 * (f[kFwX] - in.r[1]) + p.mass * e2 * (f[kFwV] - in.r[2]) +
                      g.gamma3 * e3 * (dF - o.dx3d) + g.gamma4 * e4 * (f[kFwXv] - o.dx4d) +
                      g.gamma5 * e5 * (f[kFwXvDot] - o.dx5d);
    const double bound = -(g.k2 * e2 * e2 + g.gamma3 * g.k3 * e3 * e3 + g.gamma4 * g.k4 * e4 * e4 +
                           g.gamma5 * g.k5 * e5 * e5);
    EXPECT_NEAR(dV, bound + remainder, 1e-6 * std::abs(bound) + 1e-12) << n;
    EXPECT_LE(dV, 1e-12) << n;
    ++checked;
  }
  EXPECT_GE(checked, 30);
}

TEST(FourWayBackstepping, LyapunovDerivativeIsNegative) { CheckLyapunov(-1.0); }
TEST(FourWayBackstepping, LyapunovDerivativeIsNegativeSmoothFlow) { CheckLyapunov(0.0); }


// A run of the example plant from rest at extension 0.15 m (or from `initial`), true states,
// 1 kHz, RK4 with 10 substeps.
RunTrace RunPlant(const PlantParams<double>& p, Controller& c, std::shared_ptr<const Signal> ref,
             double duration, const FourWayState<double>* initial = nullptr) {
  RunSettings s;
  s.duration = duration;
  s.sample_rate = 1000.0;
  s.reference = std::move(ref);
  s.initial_four_way = initial ? *initial
                               : FourWayEquilibrium(p, p.retracted_length + 0.15,
                                                    p.supply_pressure);
  return SimulateRun(p, c, s);
}

// RMS of x - x^d over the second half, as metrics.json's rms_error_m [m].
double RmsError(const RunTrace& tr, double duration) {
  const std::size_t cx = tr.Column("x"), cr = tr.Column("ref");
  double se = 0.0;
  std::size_t n = 0;
  for (std::size_t i = 0; i < tr.rows(); ++i) {
    if (tr.at(i, 0) < 0.5 * duration) continue;
    const double e = tr.at(i, cx) - tr.at(i, cr);
    se += e * e;
    ++n;
  }
  return std::sqrt(se / n);
}

BacksteppingConfig LawConfig(const PlantParams<double>& p) {
  BacksteppingConfig c;
  c.model = p;
  c.gains = FourWayDefaultGains();
  return c;
}

// With true states, the force law tracks both example sines far better than the PD of
// experiments/examples/four_way_pd.json (kp 0.25: 1.10 mm and 0.78 mm RMS).
TEST(FourWayBackstepping, ClosedLoopTracksSinesFarBetterThanPd) {
  const auto p = Example();
  const double x0 = p.retracted_length + 0.15;
  struct Case {
    double amplitude, hz;
  };
  for (const Case k : {Case{0.02, 2.0}, Case{0.005, 6.0}}) {
    std::shared_ptr<const Signal> ref(MakeSine(k.amplitude, k.hz, 0.0, x0));
    const auto law = MakeBackstepping(LawConfig(p));
    const auto pd = MakePd(PdGains{0.25});
    const double bs = RmsError(RunPlant(p, *law, ref, 2.0), 2.0);
    const double base = RmsError(RunPlant(p, *pd, ref, 2.0), 2.0);
    std::printf("four-way %g mm %g Hz: backstepping %.4g um RMS, PD %.4g um RMS (ratio %.3g)\n",
                k.amplitude * 1e3, k.hz, bs * 1e6, base * 1e6, bs / base);
    EXPECT_LT(bs, 0.05 * base) << k.hz << " Hz";
  }
}

// The uncontrolled pressure combination S = p_a + p_b (four_way_law.h, "Internal dynamics"):
// along a 20 s, 2 Hz, 20 mm sine it stays bounded (the last 10 s no further from p_s + p_t than
// the first), at the value steady extension past the underlap predicts (a < A: the chambers
// take A v and a v, so p_b = (a/A)^2 (p_s - p_a), with A p_a - a p_b = -m g at the sine's peak
// velocity), and in the hold after it returns to its rest value p_s + p_t.
TEST(FourWayBackstepping, PressureSumStaysBoundedAlongALongSineAndReturnsAtHold) {
  const auto p = Example();
  const double x0 = p.retracted_length + 0.15, rest = p.supply_pressure + p.tank_pressure;
  const double A = p.piston_area, a = p.annulus_area, r2 = (a / A) * (a / A);
  const double pa_ext = (-p.mass * p.gravity + r2 * a * p.supply_pressure) / (A + r2 * a);
  const double predicted = rest - (pa_ext + r2 * (p.supply_pressure - pa_ext));
  const auto law = MakeBackstepping(LawConfig(p));
  const RunTrace sine = RunPlant(p, *law, std::shared_ptr<const Signal>(MakeSine(0.02, 2.0, 0.0, x0)),
                                 20.0);
  const std::size_t ca = sine.Column("pa"), cb = sine.Column("pb");
  double first = 0.0, last = 0.0;
  for (std::size_t i = 0; i < sine.rows(); ++i) {
    const double dev = std::abs(sine.at(i, ca) + sine.at(i, cb) - rest);
    double& m = sine.at(i, 0) < 10.0 ? first : last;
    m = std::max(m, dev);
  }
  std::printf("pressure sum along the sine: max |S - (p_s + p_t)| %.4g bar (first 10 s), %.4g "
              "bar (last 10 s); steady extension predicts %.4g bar\n", first * 1e-5, last * 1e-5,
              predicted * 1e-5);
  EXPECT_LT(last, first * 1.001 + 1e3);  // not growing
  EXPECT_NEAR(last, predicted, 0.02 * predicted);
  // Hold at the sine's last position from its last state.
  const std::size_t n = sine.rows() - 1;
  FourWayState<double> y;
  const char* cols[] = {"x", "v", "pa", "pb", "xv", "xv_dot"};
  for (std::size_t k = 0; k < kFourWayStateSize; ++k) y[k] = sine.at(n, sine.Column(cols[k]));
  const auto hold_law = MakeBackstepping(LawConfig(p));
  const RunTrace hold =
      RunPlant(p, *hold_law, std::shared_ptr<const Signal>(MakeConstant(x0)), 2.0, &y);
  const std::size_t m = hold.rows() - 1;
  const double end = std::abs(hold.at(m, ca) + hold.at(m, cb) - rest);
  std::printf("pressure sum after a 2 s hold: |S - (p_s + p_t)| %.4g bar, x error %.3g um\n",
              end * 1e-5, (hold.at(m, hold.Column("x")) - x0) * 1e6);
  EXPECT_LT(end, 0.002 * rest);
}

// The rate of the internal dynamics against four_way_law.h's linearisation: at rest with F held
// and p_b moved by 10 bar (p_a by a/A of it, F unchanged), S decays as exp(-lambda t) with
// lambda = (a K_ca + A K_cb) / (A C_b + a C_a).
TEST(FourWayBackstepping, PressureSumDecaysAtTheLinearisedRate) {
  const auto p = Example();
  const double x0 = p.retracted_length + 0.15, ps = p.supply_pressure;
  FourWayState<double> y = FourWayEquilibrium(p, x0, ps);
  const double xv0 = y[kFwXv];
  auto conductance = [&](double pr, double xv) {  // -dq/dp of chamber A's (F1) at spool xv
    const double h = 1.0;
    return -(Flow(p, pr + h, xv, ps) - Flow(p, pr - h, xv, ps)) / (2 * h);
  };
  const double kca = conductance(y[kPa], xv0), kcb = conductance(y[kPb], -xv0);
  const double ca = VolumeA(p, x0) / p.bulk_modulus, cb = VolumeB(p, x0) / p.bulk_modulus;
  const double A = p.piston_area, a = p.annulus_area;
  const double lambda = (a * kca + A * kcb) / (A * cb + a * ca);
  const double dpb = 10e5;
  y[kPb] += dpb;
  y[kPa] += a / A * dpb;
  const auto law = MakeBackstepping(LawConfig(p));
  const RunTrace tr = RunPlant(p, *law, std::shared_ptr<const Signal>(MakeConstant(x0)), 0.6, &y);
  const double rest = ps + p.tank_pressure;
  auto dev = [&](double t) {
    const std::size_t i = static_cast<std::size_t>(std::lround(t * 1000.0));
    return tr.at(i, tr.Column("pa")) + tr.at(i, tr.Column("pb")) - rest;
  };
  const double measured = std::log(dev(0.1) / dev(0.5)) / 0.4;
  std::printf("pressure sum decay: measured %.4g 1/s, linearised lambda %.4g 1/s\n", measured,
              lambda);
  EXPECT_GT(dev(0.5), 0.0);
  EXPECT_NEAR(measured, lambda, 0.05 * lambda);
}

}  // namespace
}  // namespace hydtune
