// The simulator: integrators agree with a fine fixed-step reference; zero-order hold and delay.
#include <gtest/gtest.h>

#include <cmath>

#include "core/controller.h"
#include "core/errors.h"
#include "core/integrators.h"
#include "io/plant_config.h"
#include "core/signals.h"
#include "core/simulate.h"

namespace hydtune {
namespace {

PlantParams<double> Paper() {
  return LoadPlantFile(HYDTUNE_SOURCE_DIR "/models/paper_rig.json").params;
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

// A controller that goes NaN mid-run (e.g. a division by a vanishing estimate).
class NanAfter final : public Controller {
 public:
  explicit NanAfter(double t) : t_(t) {}
  std::string type() const override { return "nan_after"; }
  void Reset() override {}
  double Step(double t, const Measurement&, const SignalSample&, double) override {
    return t >= t_ ? std::nan("") : 0.0;
  }
  std::unique_ptr<Controller> Clone() const override { return std::make_unique<NanAfter>(*this); }

 private:
  double t_;
};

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
