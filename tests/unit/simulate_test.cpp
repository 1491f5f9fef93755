// The simulator: integrators agree with a fine fixed-step reference; zero-order hold and delay.
#include <gtest/gtest.h>

#include <sundials/sundials_dense.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <random>

#include "core/controller.h"
#include "core/errors.h"
#include "core/fixed_lu.h"
#include "core/integrators.h"
#include "core/sensors.h"
#include "io/plant_config.h"
#include "core/signals.h"
#include "core/simulate.h"
#include "test_util.h"
#include "test_paths.h"

namespace hydtune {
namespace {

using testing::NanAfter;

PlantParams<double> Paper() {
  return LoadPlantFile(hydtune::test::Source("/models/paper_rig.json")).params;
}

RunSettings PdSine(const PlantParams<double>& p, const std::string& integrator) {
  RunSettings s;
  s.duration = 0.5;
  s.sample_rate = 1000.0;
  s.integrator.type = integrator;
  s.integrator.substeps = integrator == "rk" ? 10 : 1;
  s.supply = MakeConstant(p.supply_pressure);
  const double x0 = p.retracted_length + 0.15;
  std::vector<std::unique_ptr<Signal>> terms;
  terms.push_back(MakeSine(0.01, 6.0, 0.0, 0.0));
  terms.push_back(MakeConstant(x0));
  s.reference = MakeSum(std::move(terms));
  s.initial = Equilibrium(p, x0, p.supply_pressure);
  return s;
}

double MaxDiff(const RunTrace& a, const RunTrace& b, const char* col) {
  double m = 0.0;
  const std::size_t c = a.Column(col);
  for (std::size_t i = 0; i < a.rows(); ++i) m = std::max(m, std::abs(a.at(i, c) - b.at(i, c)));
  return m;
}

TEST(Simulate, CvodeAndArkodeAgreeWithFineFixedStepReference) {
  const auto p = Paper();
  auto pd = MakePd({0.3, 0.0005});
  RunSettings fine = PdSine(p, "rk");
  fine.integrator.substeps = 200;  // h = 5 us: RK4 error far below 1e-9 m
  const RunTrace ref = SimulateRun(p, *pd, fine);
  for (const char* type : {"cvode", "arkode"}) {
    RunSettings s = PdSine(p, type);
    s.integrator.rtol = 1e-10;
    const RunTrace tr = SimulateRun(p, *pd, s);
    ASSERT_EQ(tr.rows(), ref.rows());
    EXPECT_LT(MaxDiff(tr, ref, "x"), 1e-8) << type;
    EXPECT_LT(MaxDiff(tr, ref, "pc"), 1e-4 * p.supply_pressure) << type;
  }
  const RunTrace fast = SimulateRun(p, *pd, PdSine(p, "rk"));
  EXPECT_LT(MaxDiff(fast, ref, "x"), 1e-6);  // the fast path's default, 10 substeps
}

TEST(Simulate, CvodeWarmStartAgreesWithTheReferenceAndSavesRightHandSides) {
  const auto p = Paper();
  auto pd = MakePd({0.3, 0.0005});
  RunSettings fine = PdSine(p, "rk");
  fine.integrator.substeps = 200;
  const RunTrace ref = SimulateRun(p, *pd, fine);
  RunSettings s = PdSine(p, "cvode");
  s.integrator.rtol = 1e-10;
  s.integrator.warm_start = true;
  const RunTrace warm = SimulateRun(p, *pd, s);
  EXPECT_LT(MaxDiff(warm, ref, "x"), 1e-8);
  EXPECT_LT(MaxDiff(warm, ref, "pc"), 1e-4 * p.supply_pressure);
  EXPECT_EQ(SimulateRun(p, *pd, s).data, warm.data);  // deterministic

  // The same held commands through both CVODE variants at the default tolerances.
  const auto supply = MakeConstant(p.supply_pressure);
  IntegratorConfig c;
  c.type = "cvode";
  auto cold = MakeIntegrator(c, p, *supply);
  c.warm_start = true;
  auto hot = MakeIntegrator(c, p, *supply);
  State<double> a = Equilibrium(p, p.retracted_length + 0.15, p.supply_pressure), b = a;
  for (int i = 0; i < 300; ++i) {
    const double u = 2e-4 * std::sin(2.0 * M_PI * 6.0 * i * 1e-3);
    cold->Advance(i * 1e-3, (i + 1) * 1e-3, u, a);
    hot->Advance(i * 1e-3, (i + 1) * 1e-3, u, b);
  }
  EXPECT_NEAR(b[kX], a[kX], 1e-8);
  EXPECT_NEAR(b[kPc], a[kPc], 1e-6 * p.supply_pressure);
  EXPECT_LT(hot->rhs_evaluations(), 0.9 * cold->rhs_evaluations());
}

TEST(Simulate, CommandIsHeldAndSaturatedInThePlant) {
  const auto p = Paper();
  auto ol = MakeOpenLoop(MakeConstant(1.0));  // 1 m: far past the 5 mm limit
  RunSettings s = PdSine(p, "rk");
  s.duration = 0.01;
  const RunTrace tr = SimulateRun(p, *ol, s);
  const std::size_t cu = tr.Column("u");
  for (std::size_t i = 0; i < tr.rows(); ++i) {
    EXPECT_DOUBLE_EQ(tr.at(i, cu), p.valve.spool_limit);
    EXPECT_DOUBLE_EQ(tr.u_raw[i], 1.0);
  }
}

TEST(Simulate, CommandDelayShiftsTheResponse) {
  auto p = Paper();
  auto ol = MakeOpenLoop(MakeSmoothStep(0.0, 1e-4, 200.0, 6));
  RunSettings s = PdSine(p, "rk");
  s.duration = 0.05;
  s.initial[kXv] = 0.0;  // the valve at rest under u = 0, so that the delay is a pure shift
  const RunTrace a = SimulateRun(p, *ol, s);
  p.valve.delay = 0.003;  // 3 samples
  const RunTrace b = SimulateRun(p, *ol, s);
  const std::size_t cxv = a.Column("xv");
  // Delayed by exactly 3 samples: the spool of b at row i+3 equals a's at row i.
  for (std::size_t i = 0; i + 3 < a.rows(); ++i)
    EXPECT_NEAR(b.at(i + 3, cxv), a.at(i, cxv), 1e-12) << i;
}

TEST(Simulate, LeavingTheDomainIsANumericalErrorWithTime) {
  const auto p = Paper();
  auto ol = MakeOpenLoop(MakeConstant(-p.valve.spool_limit));  // full retraction
  RunSettings s = PdSine(p, "rk");
  s.duration = 5.0;
  try {
    SimulateRun(p, *ol, s);
    FAIL() << "expected a domain error";
  } catch (const NumericalError& e) {
    EXPECT_GT(e.time(), 0.0);
    EXPECT_NE(std::string(e.what()).find("end stop"), std::string::npos) << e.what();
  }
}

TEST(Simulate, NanCommandIsANumericalErrorWithTime) {
  const auto p = Paper();
  NanAfter c(0.0505);
  try {
    SimulateRun(p, c, PdSine(p, "cvode"));
    FAIL() << "expected a numerical error";
  } catch (const NumericalError& e) {
    EXPECT_NEAR(e.time(), 0.051, 1e-12);  // the first sample at or after 0.0505 s
    EXPECT_NE(std::string(e.what()).find("non-finite command"), std::string::npos) << e.what();
  }
}

TEST(Sensors, WithoutNoiseTheyReturnTheTrueStateAsChannelsWithZeroNoiseWould) {
  // A channel returns v + noise * n with one normal draw n per channel and sample, also at zero
  // noise. Exact sensors skip the draws; only a -0 (where the sign of n shows) needs them.
  Sensors sensors(SensorsConfig{}, 42);
  std::mt19937_64 rng(42);
  std::normal_distribution<double> normal(0.0, 1.0);
  int signs[2] = {0, 0};
  for (int k = 0; k < 200; ++k) {
    const double z = k % 3 == 0 ? -0.0 : 1e-3 * k;
    const State<double> y{1.5 + 1e-4 * k, k % 5 == 0 ? -0.0 : 0.01 * k, 5e6, z, z};
    const double ps = 1.0342e7;
    const Measurement m = sensors.Measure(y, ps, 1e-3);
    double n[6];
    for (double& d : n) d = normal(rng);
    const double want[] = {y[kX] + 0.0 * n[0], y[kPc] + 0.0 * n[1], ps + 0.0 * n[2],
                           y[kXv] + 0.0 * n[3], y[kV] + 0.0 * n[4], y[kXvDot] + 0.0 * n[5]};
    const double got[] = {m.x, m.pc, m.ps, m.xv, m.v, m.xv_dot};
    for (int i = 0; i < 6; ++i) {
      EXPECT_EQ(std::signbit(got[i]), std::signbit(want[i])) << "sample " << k << " channel " << i;
      EXPECT_EQ(got[i], want[i]) << "sample " << k << " channel " << i;
    }
    if (z == 0.0) ++signs[std::signbit(m.xv) ? 1 : 0];
  }
  EXPECT_GT(signs[0], 0);  // both outcomes of -0 + 0 n occurred
  EXPECT_GT(signs[1], 0);
}

TEST(FixedLu, SameBitsAsSundialsDenseLu) {
  // Random 5 x 5 matrices, some with zeros (the a_kj == 0 skip), ties and pivoting, a few
  // singular; factors, pivots, the zero-pivot flag and solutions must match bit for bit.
  constexpr int n = 5;
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  int singular = 0, swaps = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    double ours[n * n], theirs[n * n];
    for (int k = 0; k < n * n; ++k) {
      const int kind = static_cast<int>(rng() % 8);
      const int scale = static_cast<int>(rng() % 40) - 20;
      ours[k] = kind == 0 ? 0.0 : kind == 1 ? 0.5 : std::ldexp(uni(rng), scale);
    }
    if (trial % 50 == 7)
      for (int i = 0; i < n; ++i) ours[2 * n + i] = 3.0 * ours[4 * n + i];  // singular
    std::copy(ours, ours + n * n, theirs);
    double* cols[n];
    for (int j = 0; j < n; ++j) cols[j] = theirs + j * n;
    int piv[n];
    sunindextype spiv[n];
    const int flag = FixedLuFactor<n>(ours, piv);
    const sunindextype sflag = SUNDlsMat_denseGETRF(cols, n, n, spiv);
    ASSERT_EQ(flag, sflag) << "trial " << trial;
    if (flag != 0) {
      ++singular;
      continue;
    }
    ASSERT_EQ(std::memcmp(ours, theirs, sizeof ours), 0) << "trial " << trial;
    for (int k = 0; k < n; ++k) {
      ASSERT_EQ(piv[k], spiv[k]);
      swaps += piv[k] != k;
    }
    double b[n], sb[n];
    for (int i = 0; i < n; ++i) b[i] = sb[i] = uni(rng);
    FixedLuSolve<n>(ours, piv, b);
    SUNDlsMat_denseGETRS(cols, n, spiv, sb);
    ASSERT_EQ(std::memcmp(b, sb, sizeof b), 0) << "trial " << trial;
  }
  EXPECT_GT(singular, 0);
  EXPECT_GT(swaps, 0);
}

TEST(Signals, SmoothStepDerivativesMatchFiniteDifferences) {
  auto s = MakeSmoothStep(0.1, 0.02, 40.0, 7);
  for (double t : {0.12, 0.15, 0.3}) {
    const SignalSample a = s->Eval(t);
    for (int k = 0; k + 1 < kSignalOrder; ++k) {
      const double h = 1e-5;
      const double fd = (s->Eval(t + h)[k] - s->Eval(t - h)[k]) / (2 * h);
      EXPECT_NEAR(a[k + 1], fd, 1e-5 * std::max(1.0, std::abs(fd))) << t << " " << k;
    }
  }
  EXPECT_NEAR(s->Eval(10.0)[0], 0.02, 1e-15);
  EXPECT_EQ(s->Eval(0.05)[5], 0.0);
}

}  // namespace
}  // namespace hydtune
