// The two-pressure observer (FourWayObserver, core/observer.h) on the four-way example plant
// simulated finely under a spool sine: convergence from a wrong start, the velocity error under
// rig noise against a backward difference of x, the transition Jacobian against differences,
// and the backstepping law on its estimate reading no velocity channel.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <vector>

#include "core/backstepping.h"
#include "core/four_way_law.h"
#include "core/observer.h"
#include "core/simulate.h"
#include "hydtune/rk.h"
#include "io/plant_config.h"
#include "test_paths.h"

namespace hydtune {
namespace {

constexpr double kDt = 1e-3;
constexpr double kPi = 3.14159265358979323846;

PlantParams<double> Example() {
  return LoadPlantFile(hydtune::test::Source("/models/four_way_example.json")).params;
}

struct Trace {
  std::vector<double> t, v_err, pa_err, pb_err, xv_dot_err, d, bd_err;
};

// The true plant from `initial` under u = null + 0.2 mm sin(2 pi 3 t), measured each sample
// (with the observer's default noise if noisy), for `duration` s.
Trace Simulate(const PlantParams<double>& p, FourWayObserver& obs,
               const FourWayState<double>& initial, bool noisy, std::uint64_t seed,
               double duration = 1.0) {
  const ObserverConfig noise;
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  auto sense = [&](double value, double std) { return noisy ? value + std * normal(rng) : value; };
  const double ps = p.supply_pressure, null = initial[kFwXv];
  FourWayState<double> s = initial;
  Trace tr;
  double x_prev = std::numeric_limits<double>::quiet_NaN();
  const int n = static_cast<int>(std::lround(duration / kDt));
  for (int k = 0; k <= n; ++k) {
    const double t = k * kDt;
    const double x = sense(s[kFwX], noise.x_noise);
    obs.Update(x, sense(s[kPa], noise.pc_noise), sense(s[kPb], noise.pc_noise),
               sense(s[kFwXv], noise.xv_noise), ps);
    const FourWayState<double> e = obs.state();
    tr.t.push_back(t);
    tr.v_err.push_back(e[kFwV] - s[kFwV]);
    tr.pa_err.push_back(e[kPa] - s[kPa]);
    tr.pb_err.push_back(e[kPb] - s[kPb]);
    tr.xv_dot_err.push_back(e[kFwXvDot] - s[kFwXvDot]);
    tr.d.push_back(obs.disturbance());
    tr.bd_err.push_back(k == 0 ? 0.0 : (x - x_prev) / kDt - s[kFwV]);
    x_prev = x;
    const double u = null + 2e-4 * std::sin(2.0 * kPi * 3.0 * t);
    obs.Predict(u, ps, kDt);
    auto f = [&](double, const FourWayState<double>& y) { return FourWayDerivatives(p, y, u, ps); };
    s = Rk4Integrate(f, t, t + kDt, s, 50);
  }
  return tr;
}

double SettlingTime(const Trace& tr, const std::vector<double>& e, double bound) {
  double t = tr.t.back();
  for (std::size_t i = e.size(); i-- > 0;) {
    if (std::abs(e[i]) >= bound) break;
    t = tr.t[i];
  }
  return t;
}

double Rms(const Trace& tr, const std::vector<double>& e, double from) {
  double sum = 0.0;
  int n = 0;
  for (std::size_t i = 0; i < e.size(); ++i)
    if (tr.t[i] >= from) {
      sum += e[i] * e[i];
      ++n;
    }
  return std::sqrt(sum / n);
}

FourWayState<double> MidStroke(const PlantParams<double>& p) {
  return FourWayEquilibrium(p, p.retracted_length + 0.15, p.supply_pressure);
}

// Noise-free measurements of the exact model, from v 0.05 m/s, each chamber 5 bar, x_v 20 um
// and x_v' 0.01 m/s off. v is within 4 um/s after 5 ms; its error then has short spikes (to
// about 2e-5 m/s where the spool crosses an edge: the observer's 2 RK4 substeps of a 1.2 krad/s
// pressure mode), hence the 30 um/s bound.
TEST(FourWayObserver, ConvergesFromWrongInitialState) {
  const auto p = Example();
  const FourWayState<double> truth = MidStroke(p);
  FourWayObserver obs(p, ObserverConfig{});
  FourWayState<double> wrong = truth;
  wrong[kFwV] += 0.05;
  wrong[kPa] += 5e5;
  wrong[kPb] -= 5e5;
  wrong[kFwXv] += 2e-5;
  wrong[kFwXvDot] += 0.01;
  obs.Reset(wrong, p.supply_pressure);
  const Trace tr = Simulate(p, obs, truth, false, 1);
  const double tv = SettlingTime(tr, tr.v_err, 3e-5), ta = SettlingTime(tr, tr.pa_err, 100.0),
               tb = SettlingTime(tr, tr.pb_err, 100.0), td = SettlingTime(tr, tr.d, 0.1),
               txvd = SettlingTime(tr, tr.xv_dot_err, 1e-5);
  std::printf("four-way convergence: |v err| < 30 um/s after %.1f ms, |xv' err| < 10 um/s after "
              "%.1f ms, |pa err|, |pb err| < 100 Pa after %.1f, %.1f ms, |d| < 0.1 N after %.1f "
              "ms\n", 1e3 * tv, 1e3 * txvd, 1e3 * ta, 1e3 * tb, 1e3 * td);
  double vmax = 0.0;  // after 50 ms: the observer's RK4 (2 substeps) against the truth's 50
  for (std::size_t i = 50; i < tr.v_err.size(); ++i) vmax = std::max(vmax, std::abs(tr.v_err[i]));
  std::printf("  max |v err| after 50 ms: %.3g m/s\n", vmax);
  EXPECT_GT(std::abs(tr.v_err[0]), 0.01);  // it did start wrong
  EXPECT_LT(tv, 0.05);
  EXPECT_LT(txvd, 0.05);
  EXPECT_LT(ta, 0.05);
  EXPECT_LT(tb, 0.05);
  EXPECT_LT(td, 0.05);
}

// Under the rig's noise (x 1 um, each chamber 10 kPa, x_v 0.1 um: ObserverConfig's defaults)
// the velocity estimate beats a backward difference of x, and the chamber estimates beat the
// raw 10 kPa.
TEST(FourWayObserver, EstimateErrorUnderRigNoise) {
  const auto p = Example();
  const FourWayState<double> truth = MidStroke(p);
  for (std::uint64_t seed : {1u, 7u, 20240611u}) {
    FourWayObserver obs(p, ObserverConfig{});
    obs.Reset(truth, p.supply_pressure);
    const Trace tr = Simulate(p, obs, truth, true, seed);
    const double v = Rms(tr, tr.v_err, 0.2), bd = Rms(tr, tr.bd_err, 0.2);
    const double pa = Rms(tr, tr.pa_err, 0.2), pb = Rms(tr, tr.pb_err, 0.2);
    std::printf("seed %llu: v RMS error %.3g m/s (backward difference %.3g, ratio %.2f), p_a %.3g "
                "Pa, p_b %.3g Pa, d RMS %.3g N\n", static_cast<unsigned long long>(seed), v, bd,
                bd / v, pa, pb, Rms(tr, tr.d, 0.2));
    EXPECT_GT(bd / v, 2.0) << seed;
    EXPECT_LT(pa, 1e4) << seed;
    EXPECT_LT(pb, 1e4) << seed;
  }
}

// The exact (dual) transition Jacobian against central differences of Predict, entry by entry
// in z's typical magnitudes [m, m/s, Pa, Pa, m, m/s, N].
TEST(FourWayObserver, TransitionMatchesFiniteDifferences) {
  const double kScale[] = {0.1, 0.1, 1e7, 1e7, 1e-3, 0.1, 1e3, 1e-5, 1e-5};
  const auto p = Example();
  FourWayState<double> s = MidStroke(p);
  s[kFwV] = 0.1;
  s[kFwXv] = 1e-4;
  FourWayObserver obs(p, ObserverConfig{});
  obs.Reset(s, p.supply_pressure, 20.0);
  obs.Predict(1.2e-4, p.supply_pressure, kDt);
  const FourWayObserver::Matrix f = obs.Transition();
  const FourWayObserver::Vector z0 = [&] {
    FourWayObserver o(p, ObserverConfig{});
    o.Reset(s, p.supply_pressure, 20.0);
    return o.InternalState();
  }();
  for (std::size_t j = 0; j < kFourWayObserverStateSize; ++j) {
    const double h = 1e-6 * kScale[j];
    FourWayObserver::Vector col;
    {
      FourWayObserver a(p, ObserverConfig{}), b(p, ObserverConfig{});
      FourWayObserver::Vector za = z0, zb = z0;
      za[j] += h;
      zb[j] -= h;
      a.SetInternalState(za);
      b.SetInternalState(zb);
      a.FreezeCovariance(true);
      b.FreezeCovariance(true);
      a.Predict(1.2e-4, p.supply_pressure, kDt);
      b.Predict(1.2e-4, p.supply_pressure, kDt);
      col = (a.InternalState() - b.InternalState()) / (2 * h);
    }
    for (std::size_t i = 0; i < kFourWayObserverStateSize; ++i) {
      const double r = kScale[j] / kScale[i];  // nondimensional entries
      EXPECT_NEAR(f(i, j) * r, col[i] * r, 1e-6 * (std::abs(col[i] * r) + 1.0)) << i << "," << j;
    }
  }
}

// Output feedback: the force law on the observer's estimate reads neither velocity channel and
// still tracks the 2 Hz, 20 mm sine under rig noise far better than the PD (1.10 mm RMS).
TEST(FourWayObserver, BacksteppingOnTheEstimateTracks) {
  const auto p = Example();
  BacksteppingConfig c;
  c.model = p;
  c.gains = FourWayDefaultGains();
  c.observer = ObserverConfig{};
  const auto law = MakeBackstepping(c);
  EXPECT_EQ(law->ReadsChannels(), 0u);
  RunSettings s;
  s.duration = 2.0;
  s.seed = 7;
  s.sensors.x.noise = 1e-6;
  s.sensors.pc.noise = 1e4;
  s.sensors.xv.noise = 1e-7;
  s.sensors.v.source = "none";
  s.sensors.xv_dot.source = "none";
  const double x0 = p.retracted_length + 0.15;
  s.reference = std::shared_ptr<const Signal>(MakeSine(0.02, 2.0, 0.0, x0));
  s.initial_four_way = FourWayEquilibrium(p, x0, p.supply_pressure);
  const RunTrace tr = SimulateRun(p, *law, s);
  const std::size_t cx = tr.Column("x"), cr = tr.Column("ref"), cv = tr.Column("v"),
                    ch = tr.Column("v_hat");
  double se = 0.0, sv = 0.0;
  std::size_t n = 0;
  for (std::size_t i = 0; i < tr.rows(); ++i) {
    if (tr.at(i, 0) < 1.0) continue;
    se += std::pow(tr.at(i, cx) - tr.at(i, cr), 2);
    sv += std::pow(tr.at(i, ch) - tr.at(i, cv), 2);
    ++n;
  }
  const double rms = std::sqrt(se / n), vrms = std::sqrt(sv / n);
  std::printf("backstepping on the four-way observer, rig noise: %.4g um RMS, v_hat error %.3g "
              "m/s RMS\n", rms * 1e6, vrms);
  EXPECT_LT(rms, 2e-5);
}

}  // namespace
}  // namespace hydtune
