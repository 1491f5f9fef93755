// Deploy runtime: no heap allocation in Step (counting operator new), the same commands as a
// simulate run bit for bit, and the safe spool null with a fault flag on a NaN measurement.
// Set-point streams: the prefilter reproduces MakeSmoothStep at the samples, allocates nothing,
// and Start continues from the measured state. The rig measures x, p_c, p_s, x_v only: a law
// that reads a velocity is refused at Load; the file's laws use an observer (backstepping) and
// their own velocity filter (PD), with and without a computation delay.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <limits>
#include <memory>
#include <new>
#include <vector>

#include "core/controller.h"
#include "core/errors.h"
#include "core/integrators.h"
#include "core/signals.h"
#include "core/simulate.h"
#include "deploy/runtime.h"
#include "io/controller_reader.h"
#include "io/plant_config.h"
#include "hydtune/rk.h"
#include "test_paths.h"

namespace {
std::atomic<long> g_allocations{0};
}  // namespace

// Counts every allocation of the test binary; the deploy test looks at the count around Step.
// new and delete are replaced as a pair over malloc/free; GCC cannot see that once inlined.
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
void* operator new(std::size_t n) {
  ++g_allocations;
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
// Every form that pairs with the replaced delete must be replaced too, or ASan sees its own
// allocator's block freed by ours (alloc-dealloc-mismatch).
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  ++g_allocations;
  return std::malloc(n ? n : 1);
}
void* operator new[](std::size_t n) { return operator new(n); }
void* operator new[](std::size_t n, const std::nothrow_t& t) noexcept { return operator new(n, t); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { std::free(p); }

namespace hydtune::deploy {
namespace {

// observer: the backstepping law on an observer (else it reads v and x_v'); filter: the PD
// differentiates x itself (else it reads v).
std::string WriteControllerFile(bool observer = true, bool filter = true, int delay = 0) {
  const PlantConfig plant = LoadPlantFile(hydtune::test::Source("/models/paper_rig.json"));
  Json ctl = {{"type", "backstepping"}, {"k1", 4e5}, {"k2", 1e4}, {"k3", 100.0}, {"k4", 200.0},
              {"k5", 200.0}, {"gamma3", 1e-10}, {"gamma4", 3e10}, {"gamma5", 3e7},
              {"derivatives", "analytic"}, {"model", PlantToJson(plant)}};
  if (observer) ctl["observer"] = Json::object();
  Json pd = {{"type", "pd"}, {"kp", 0.2}, {"kd", 1e-5}};
  if (filter) pd["velocity"] = "filter";
  Json ff = {{"type", "pd_ff"}, {"kp", 20.0}, {"ki", 200.0}, {"ff_acceleration", 4.7e-3},
             {"ff_jerk", 1.5e-5}, {"pressure_feedback", true}, {"kf", 1e-5},
             {"model", PlantToJson(plant)}};
  if (delay) ctl["computation_delay"] = pd["computation_delay"] = ff["computation_delay"] = delay;
  Json j = {{"schema", "hydtune.controller/1"}, {"sample_rate", 1000.0},
            {"saturation", {{"spool_limit", plant.params.valve.spool_limit}}},
            {"controller", ctl},
            {"baseline", {{"controller", ff}}},
            {"pd_baseline", {{"controller", pd}}}};
  const std::string path = ::testing::TempDir() + "/deploy_test_controller_" +
                           std::to_string(observer) + std::to_string(filter) +
                           std::to_string(delay) + ".json";
  WriteFileAtomic(path, DumpJson(j));
  return path;
}

RigMeasurement Rig(const State<double>& s, double ps) { return {s[kX], s[kPc], ps, s[kXv]}; }

TEST(Deploy, ReplaysASimulateRunBitForBitWithoutAllocating) {
  const auto p = LoadPlantFile(hydtune::test::Source("/models/paper_rig.json")).params;
  for (int delay : {0, 1})
  for (const char* use : {"controller", "baseline", "pd_baseline"}) {
    const std::string file = WriteControllerFile(true, true, delay);
    const Json spec = {{"file", file}, {"use", use}};
    auto sim_law = ControllerFromJson(ObjectReader(spec, "test", "controller"), p, ".");
    RunSettings s;
    s.duration = 0.5;
    s.sample_rate = 1000.0;
    s.integrator.substeps = 4;
    s.supply = MakeConstant(p.supply_pressure);
    std::vector<std::unique_ptr<Signal>> terms;
    terms.push_back(MakeSine(0.01, 6.0, 0.0, 0.0));
    terms.push_back(MakeConstant(p.retracted_length + 0.15));
    s.reference = MakeSum(std::move(terms));
    s.initial = Equilibrium(p, s.reference->Value(0.0), p.supply_pressure);
    s.sensors.v.source = s.sensors.xv_dot.source = "none";  // as on the rig
    const RunTrace tr = SimulateRun(p, *sim_law, s);

    Runtime rt = Runtime::Load(file, use);
    const std::size_t cx = tr.Column("x"), cpc = tr.Column("pc"), cps = tr.Column("ps"),
                      cxv = tr.Column("xv"), cu = tr.Column("u"), ct = tr.Column("t");
    std::vector<SignalSample> refs;
    for (std::size_t i = 0; i < tr.rows(); ++i) refs.push_back(s.reference->Eval(tr.at(i, ct)));
    {  // the counter sees allocations (so a zero below means something)
      const long a0 = g_allocations.load();
      auto probe = std::make_unique<double>(1.0);
      EXPECT_GT(g_allocations.load() - a0, 0);
    }
    long mismatches = 0;
    const long before = g_allocations.load();
    for (std::size_t i = 0; i < tr.rows(); ++i) {
      const RigMeasurement m{tr.at(i, cx), tr.at(i, cpc), tr.at(i, cps), tr.at(i, cxv)};
      const Command c = rt.Step(tr.at(i, ct), m, refs[i]);
      mismatches += (c.u != tr.at(i, cu)) || c.faults != kFaultNone;
    }
    EXPECT_EQ(g_allocations.load() - before, 0) << use << " delay " << delay;
    EXPECT_EQ(mismatches, 0) << use << " delay " << delay;
  }
}

TEST(Deploy, NanMeasurementGivesTheSafeNullWithAFault) {
  Runtime rt = Runtime::Load(WriteControllerFile());
  const auto p = LoadPlantFile(hydtune::test::Source("/models/paper_rig.json")).params;
  const State<double> y = Equilibrium(p, p.retracted_length + 0.15, p.supply_pressure);
  SignalSample ref{};
  ref[0] = y[kX];
  RigMeasurement m = Rig(y, p.supply_pressure);
  m.pc = std::nan("");
  const Command c = rt.Step(0.0, m, ref);
  EXPECT_TRUE(c.faults & kFaultNonFinite);
  EXPECT_EQ(c.u, rt.safe_command());
  EXPECT_NEAR(c.u, y[kXv], 1e-12);  // the null spool holds the load at rest
  m.pc = y[kPc];
  m.x = p.retracted_length - 0.01;  // below the retracted length: out of range
  EXPECT_TRUE(rt.Step(1e-3, m, ref).faults & kFaultOutOfRange);
}

TEST(Deploy, RateLimitBoundsTheCommandStep) {
  RuntimeOptions o;
  o.rate_limit = 0.1;  // 0.1 m/s -> 1e-4 m per 1 ms sample
  Runtime rt = Runtime::Load(WriteControllerFile(), "pd_baseline", o);
  const auto p = LoadPlantFile(hydtune::test::Source("/models/paper_rig.json")).params;
  SignalSample ref{};
  ref[0] = p.retracted_length + 0.2;  // 5 cm away: the PD asks for a saturated command
  const RigMeasurement m{p.retracted_length + 0.15, 5.48e6, p.supply_pressure, 0.0};
  const double u0 = rt.Step(0.0, m, ref).u;
  const double u1 = rt.Step(1e-3, m, ref).u;
  EXPECT_NEAR(u0 - rt.safe_command(), 1e-4, 1e-12);  // bumpless: from the null
  EXPECT_NEAR(u1 - u0, 1e-4, 1e-12);
}

PlantParams<double> PaperRig() {
  return LoadPlantFile(hydtune::test::Source("/models/paper_rig.json")).params;
}
// At rest at x (the static pressure, the null spool), as the sensors would report it.
RigMeasurement AtRest(const PlantParams<double>& p, double x) {
  return Rig(Equilibrium(p, x, p.supply_pressure), p.supply_pressure);
}

// t is the sample's real time: the interval since the previous Step reaches the rate limit
// (and the law); a timestamp rounded in its last bits is the nominal period, bit for bit.
TEST(Deploy, ALateSampleLimitsOverTheIntervalThatPassed) {
  RuntimeOptions o;
  o.rate_limit = 0.1;  // 1e-4 m per 1 ms sample
  const auto p = PaperRig();
  SignalSample ref{};
  ref[0] = p.retracted_length + 0.2;
  const RigMeasurement m{p.retracted_length + 0.15, 5.48e6, p.supply_pressure, 0.0};
  Runtime rt = Runtime::Load(WriteControllerFile(), "pd_baseline", o);
  const double u0 = rt.Step(0.0, m, ref).u;
  const double u1 = rt.Step(4e-3, m, ref).u;  // three periods lost
  EXPECT_NEAR(u1 - u0, 4e-4, 1e-12);
  const double u2 = rt.Step(4e-3, m, ref).u;  // t does not advance: one nominal period
  EXPECT_NEAR(u2 - u1, 1e-4, 1e-12);
  Runtime a = Runtime::Load(WriteControllerFile()), b = Runtime::Load(WriteControllerFile());
  const RigMeasurement rest = AtRest(p, p.retracted_length + 0.1);
  for (int k = 0; k < 50; ++k) {
    const double ua = a.StepSetpoint(k * 1e-3, rest, p.retracted_length + 0.11).u;
    const double ub = b.StepSetpoint(k * 1e-3 * (1 + 1e-10), rest, p.retracted_length + 0.11).u;
    ASSERT_EQ(ua, ub) << "sample " << k;
  }
}

// A loop that loses periods on a 6 Hz, 5 mm sine (every 97th sample wakes 4 ms late; the plant
// runs on under the held command, as a rig does). Told the interval that passed (the sample's
// real t), the observer law predicts over it: the error stays near the loop's without lost
// periods. Told one period (t counting the samples run), the law's model falls 3 ms behind the
// plant at every late sample (measured: 0.30 mm clean, 0.34 told, 1.56 untold).
struct LostPeriodsRun {
  long faults = 0;
  double rms = 0.0;  // tracking error over the last second [m]
};
LostPeriodsRun RunLosingPeriods(long every, long lost, bool tell_time,
                                const RuntimeOptions& o = {}) {
  const auto p = PaperRig();
  Runtime rt = Runtime::Load(WriteControllerFile(), "controller", o);
  const double dt = rt.sample_period(), x0 = p.retracted_length + 0.10;
  const auto ref = MakeSine(0.005, 6.0, 0.0, x0);
  State<double> y = Equilibrium(p, x0, p.supply_pressure);
  const auto supply = MakeConstant(p.supply_pressure);
  auto plant = MakeIntegrator(IntegratorConfig{}, p, *supply);
  LostPeriodsRun r;
  double sum = 0.0;
  long n = 0, told = 0;
  for (long k = 0; k < 2000; ++k, ++told) {
    const double t = k * dt;
    const Command c = rt.Step(tell_time ? t : told * dt, Rig(y, p.supply_pressure), ref->Eval(t));
    r.faults += c.faults != kFaultNone;
    const long periods = (k % every == every - 1) ? lost : 1;
    plant->Advance(t, t + periods * dt, c.u, y);
    k += periods - 1;
    const double e = y[kX] - ref->Value(t + periods * dt);
    if (t >= 1.0) sum += e * e, ++n;
  }
  r.rms = std::sqrt(sum / n);
  return r;
}

TEST(Deploy, LostPeriodsKeepTheLoopTracking) {
  const LostPeriodsRun clean = RunLosingPeriods(1L << 30, 1, true);
  const LostPeriodsRun told = RunLosingPeriods(97, 4, true), untold = RunLosingPeriods(97, 4, false);
  std::printf("6 Hz sine RMS: no lost periods %.3e m; 4 ms late every 97th: %.3e m (told the "
              "time), %.3e m (one period assumed)\n", clean.rms, told.rms, untold.rms);
  EXPECT_EQ(clean.faults, 0);
  EXPECT_EQ(told.faults, 0);
  EXPECT_LT(told.rms, 1.5 * clean.rms);
  EXPECT_GT(untold.rms, 3.0 * clean.rms);
}

// The position-jump bound allows for the time since the last accepted x. With a tight bound
// (0.5 mm per period; the 6 Hz, 5 mm sine moves at most 0.19 mm per period) a sample 4 ms late
// moved 0.76 mm: told the time, no fault; told one period, it is a jump, and since every later
// sample is compared with the last accepted x, the fault persists until the sine comes back.
TEST(Deploy, ALateSampleIsNoPositionJump) {
  RuntimeOptions o;
  o.max_position_step = 5e-4;
  const LostPeriodsRun told = RunLosingPeriods(97, 4, true, o);
  const LostPeriodsRun untold = RunLosingPeriods(97, 4, false, o);
  std::printf("faulted samples with a 0.5 mm jump bound: %ld told the time, %ld told one "
              "period\n", told.faults, untold.faults);
  EXPECT_EQ(told.faults, 0);
  EXPECT_GT(untold.faults, 0);
}

// A law with deadband compensation: the safe null is the command that puts the spool at the
// null through the compensated deadband (eq. C1), and the law's commands are compensated.
TEST(Deploy, TheSafeNullGoesThroughTheDeadbandCompensation) {
  const std::string plain = WriteControllerFile();
  Json j = LoadJsonFile(plain);
  j["controller"]["deadband_compensation"] = {{"positive", 20e-6}, {"negative", 10e-6}};
  const std::string file = plain + ".compensated.json";
  WriteFileAtomic(file, DumpJson(j));
  Runtime a = Runtime::Load(plain), b = Runtime::Load(file);
  ASSERT_GT(a.null_command(), 0.0);
  EXPECT_DOUBLE_EQ(b.null_command(), a.null_command() + 20e-6);
  EXPECT_DOUBLE_EQ(b.safe_command(), b.null_command());
  const auto p = PaperRig();
  const RigMeasurement rest = AtRest(p, p.retracted_length + 0.1);
  const double ua = a.StepSetpoint(0.0, rest, p.retracted_length + 0.1).u;
  const double ub = b.StepSetpoint(0.0, rest, p.retracted_length + 0.1).u;
  EXPECT_DOUBLE_EQ(ub, ua > 0.0 ? ua + 20e-6 : ua - 10e-6);
}

TEST(Deploy, SetpointStepGivesTheSmoothStepReferenceAtEverySample) {
  const std::string file = WriteControllerFile();
  const auto p = PaperRig();
  const double x0 = p.retracted_length + 0.10, amplitude = 0.05, w = 50.0;
  const int k0 = 100;  // the set-point steps at sample 100 (t0 = 0.1 s)
  for (int order : {6, 7, 12}) {
    RuntimeOptions o;
    o.prefilter_bandwidth = w;
    o.prefilter_order = order;
    Runtime rt = Runtime::Load(file, "pd_baseline", o);  // the law is irrelevant to the reference
    const double dt = rt.sample_period();
    const auto step = MakeSmoothStep(k0 * dt, amplitude, w, order);
    const RigMeasurement m = AtRest(p, x0);
    // Error per component relative to its peak (position: to the step amplitude), and in the
    // tail (from 0.4 s after the step; by 2 s the derivatives are 1e-26 of their peak or less)
    // relative to the value itself: the prefilter's gap state keeps decaying derivatives precise.
    std::array<double, kSignalOrder> peak{}, err{}, tail{};
    std::vector<SignalSample> got, want;
    for (int k = 0; k < 2000; ++k) {
      const double t = k * dt;
      const Command c = rt.StepSetpoint(t, m, k < k0 ? x0 : x0 + amplitude);
      ASSERT_EQ(c.faults, kFaultNone) << "order " << order << " sample " << k;
      got.push_back(rt.last_reference());
      want.push_back(step->Eval(t));
      want.back()[0] += x0;
      for (int j = 0; j < kSignalOrder; ++j)
        peak[j] = std::max(peak[j], std::fabs(j == 0 ? want[k][0] - x0 : want[k][j]));
    }
    for (int k = 0; k < 2000; ++k)
      for (int j = 0; j < kSignalOrder; ++j) {
        const double e = std::fabs(got[k][j] - want[k][j]);
        err[j] = std::max(err[j], e / peak[j]);
        if (j > 0 && k >= k0 + 400) tail[j] = std::max(tail[j], e / std::fabs(want[k][j]));
      }
    for (int j = 0; j < kSignalOrder; ++j) {
      std::printf("order %2d  d^%d: max |error| / peak %.2e, tail |error| / |value| %.2e\n",
                  order, j, err[j], tail[j]);
      EXPECT_LT(err[j], 1e-11) << "order " << order << " derivative " << j;
      EXPECT_LT(tail[j], 1e-11) << "order " << order << " derivative " << j;
    }
    // Before the step the reference rests at the set-point exactly (no derivatives).
    EXPECT_EQ(got[k0][0], x0);
    for (int j = 1; j < kSignalOrder; ++j) EXPECT_EQ(got[k0][j], 0.0);
  }
}

// A failed search writes its least-violating gains with "feasible": false (optimize exits 3):
// the runtime refuses that block, naming the key, and still runs the feasible PD baseline.
TEST(Deploy, InfeasibleBlockIsRefusedAndThePdBaselineStillLoads) {
  Json j = LoadJsonFile(WriteControllerFile());
  j["feasible"] = false;
  j["pd_baseline"]["feasible"] = true;
  const std::string path = ::testing::TempDir() + "/deploy_test_infeasible.json";
  WriteFileAtomic(path, DumpJson(j));
  try {
    Runtime::Load(path);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("key 'feasible'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("refusing"), std::string::npos) << e.what();
  }
  EXPECT_NO_THROW(Runtime::Load(path, "pd_baseline"));
  j["pd_baseline"]["feasible"] = false;
  WriteFileAtomic(path, DumpJson(j));
  EXPECT_THROW(Runtime::Load(path, "pd_baseline"), InputError);
}

TEST(Deploy, BadPrefilterOptionsAreRejected) {
  const std::string file = WriteControllerFile();
  const auto load = [&](double w, int n) {
    RuntimeOptions o;
    o.prefilter_bandwidth = w;
    o.prefilter_order = n;
    return Runtime::Load(file, "controller", o);
  };
  EXPECT_NO_THROW(load(50.0, 6));
  EXPECT_NO_THROW(load(50.0, 12));
  EXPECT_THROW(load(50.0, 5), InputError);
  EXPECT_THROW(load(50.0, 13), InputError);
  EXPECT_THROW(load(0.0, 7), InputError);
  EXPECT_THROW(load(-50.0, 7), InputError);
  EXPECT_THROW(load(std::nan(""), 7), InputError);
  EXPECT_THROW(load(std::numeric_limits<double>::infinity(), 7), InputError);
  try {
    load(50.0, 5);
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("prefilter_order"), std::string::npos) << e.what();
  }
}

TEST(Deploy, StepSetpointDoesNotAllocate) {
  const auto p = PaperRig();
  RuntimeOptions o;
  o.rate_limit = 0.1;
  o.prefilter_order = 12;
  Runtime rt = Runtime::Load(WriteControllerFile(), "controller", o);
  const RigMeasurement m = AtRest(p, p.retracted_length + 0.10);
  {  // the counter sees allocations (so a zero below means something)
    const long a0 = g_allocations.load();
    auto probe = std::make_unique<double>(1.0);
    EXPECT_GT(g_allocations.load() - a0, 0);
  }
  long faults = 0;
  const long before = g_allocations.load();
  rt.Start(m);
  for (int k = 0; k < 500; ++k)
    faults += rt.StepSetpoint(k * 1e-3, m, p.retracted_length + (k < 10 ? 0.10 : 0.15)).faults !=
              kFaultNone;
  faults += rt.StepSetpoint(0.5, m, std::nan("")).faults == kFaultNone;  // the fault path too
  EXPECT_EQ(g_allocations.load() - before, 0);
  EXPECT_EQ(faults, 0);
}

TEST(Deploy, StartIsBumplessAndTheLoopReachesTheSetpoint) {
  const auto p = PaperRig();
  RuntimeOptions o;
  o.rate_limit = 1.0;  // 1 mm of spool per 1 ms sample
  Runtime rt = Runtime::Load(WriteControllerFile(), "controller", o);
  const double dt = rt.sample_period(), du = o.rate_limit * dt;
  const double target = p.retracted_length + 0.15;
  // At rest at 0.10 m extension, the spool measured 2.5 mm off the null (many rate steps away).
  State<double> y = Equilibrium(p, p.retracted_length + 0.10, p.supply_pressure);
  y[kXv] = rt.safe_command() + 2.5e-3;
  const auto measure = [&](const State<double>& s) { return Rig(s, p.supply_pressure); };
  rt.Start(measure(y));
  const auto supply = MakeConstant(p.supply_pressure);
  auto plant = MakeIntegrator(IntegratorConfig{}, p, *supply);
  int saturated = 0;
  long faults = 0;
  for (int k = 0; k < 2000; ++k) {
    const double t = k * dt;
    const Command c = rt.StepSetpoint(t, measure(y), target);
    faults += c.faults != kFaultNone;
    if (k == 0) {
      EXPECT_EQ(rt.last_reference()[0], y[kX]);  // the reference starts where the load is
      for (int j = 1; j < kSignalOrder; ++j) EXPECT_EQ(rt.last_reference()[j], 0.0);
      EXPECT_LE(std::fabs(c.u - y[kXv]), du * (1 + 1e-12));  // continues from the spool
    }
    saturated += std::fabs(c.u) >= p.valve.spool_limit;
    plant->Advance(t, t + dt, c.u, y);
  }
  std::printf("final error %.3e m, saturated samples %d\n", y[kX] - target, saturated);
  EXPECT_EQ(faults, 0);
  EXPECT_LT(std::fabs(y[kX] - target), 1e-4);
  EXPECT_LE(saturated, 20);  // at most 20 ms at the spool limit
}

// Sensor faults injected into a closed loop on the paper's plant (observer law, 1 kHz): a NaN
// burst, a 5 mm spike on x, a frozen x, the supply falling to 20 %. Within the sample the
// fault arrives the command is the safe null and the fault is reported; the actuator stays
// inside the stroke; a transient fault clears and the loop holds again.
struct FaultRun {
  std::vector<unsigned> faults;  // per sample
  std::vector<double> u;
  double min_ext = 1e9, max_ext = -1e9, final_error = 0.0;
};
FaultRun RunWithFault(const std::function<void(int, RigMeasurement&, double&, double&)>& inject) {
  const auto p = PaperRig();
  Runtime rt = Runtime::Load(WriteControllerFile());
  const double dt = rt.sample_period(), target = p.retracted_length + 0.15;
  State<double> y = Equilibrium(p, target, p.supply_pressure);
  const auto supply = MakeConstant(p.supply_pressure);
  auto plant = MakeIntegrator(IntegratorConfig{}, p, *supply);
  rt.Start(Rig(y, p.supply_pressure));
  FaultRun r;
  for (int k = 0; k < 1500; ++k) {
    RigMeasurement m = Rig(y, p.supply_pressure);
    double ps = p.supply_pressure, sp = target;  // the plant's supply, the set-point
    inject(k, m, ps, sp);
    const Command c = rt.StepSetpoint(k * dt, m, sp);
    r.faults.push_back(c.faults);
    r.u.push_back(c.u);
    auto rhs = [&](double, const State<double>& s) { return Derivatives(p, s, c.u, ps); };
    y = Rk4Integrate(rhs, k * dt, (k + 1) * dt, y, 10);
    const double ext = y[kX] - p.retracted_length;
    r.min_ext = std::min(r.min_ext, ext);
    r.max_ext = std::max(r.max_ext, ext);
  }
  r.final_error = y[kX] - target;
  (void)plant;
  return r;
}

TEST(Deploy, SensorFaultsGiveTheSafeNullWithinOneSampleAndAreReported) {
  const auto p = PaperRig();
  const double null = Runtime::Load(WriteControllerFile()).safe_command();
  const double stroke = p.stroke;
  // Each fault from sample 500 on for 50 samples (the frozen x and the supply loss for the rest
  // of the run), with the bit that must be reported and whether the loop holds again after it.
  struct Case {
    const char* name;
    unsigned bit;
    std::function<void(int, RigMeasurement&, double&, double&)> inject;
    int last;  // last faulted sample expected (-1: to the end)
  };
  double frozen_x = 0.0;
  const std::vector<Case> cases = {
      {"NaN burst", kFaultNonFinite,
       [](int k, RigMeasurement& m, double&, double&) { if (k >= 500 && k < 550) m.x = std::nan(""); },
       549},
      {"5 mm spike", kFaultPositionJump,
       [](int k, RigMeasurement& m, double&, double&) { if (k == 500) m.x += 5e-3; }, 500},
      {"frozen x", kFaultFrozenPosition,
       [&](int k, RigMeasurement& m, double&, double& sp) {
         // The sensor sticks at sample 400, when a 20 mm set-point step makes the law open the
         // spool: the load moves, x does not.
         if (k == 400) frozen_x = m.x;
         if (k >= 400) {
           m.x = frozen_x;
           sp += 0.02;
         }
       },
       -1},
      {"supply to 20 %", kFaultSupplyLoss,
       [&](int k, RigMeasurement& m, double& ps, double&) {
         if (k >= 500) ps = m.ps = 0.2 * p.supply_pressure;
       },
       -1},
  };
  for (const Case& c : cases) {
    const FaultRun r = RunWithFault(c.inject);
    int first = -1, last = -1;
    for (int k = 0; k < static_cast<int>(r.faults.size()); ++k)
      if (r.faults[k] & c.bit) {
        if (first < 0) first = k;
        last = k;
        EXPECT_EQ(r.u[k], null) << c.name << " sample " << k;  // the safe null at once
      }
    std::printf("%-16s faults %s at samples %d..%d, stroke used %.4f..%.4f m, final error %.3g m\n",
                c.name, FaultNames(c.bit).c_str(), first, last, r.min_ext, r.max_ext,
                r.final_error);
    if (c.bit == kFaultFrozenPosition) {
      // Declared after frozen_samples (20) samples with the spool open (> 2 % of its limit),
      // before the load has moved 5 mm on the sensor's blind side.
      EXPECT_GT(first, 400) << c.name;
      EXPECT_LT(first, 400 + 100) << c.name;
      EXPECT_LT(r.max_ext - 0.15, 5e-3) << c.name;
    } else {
      EXPECT_EQ(first, 500) << c.name;
    }
    EXPECT_GT(r.min_ext, 0.0) << c.name;
    EXPECT_LT(r.max_ext, stroke) << c.name;
    if (c.last >= 0) {
      EXPECT_EQ(last, c.last) << c.name;
      EXPECT_LT(std::fabs(r.final_error), 1e-4) << c.name << ": the loop holds again";
    } else {
      EXPECT_EQ(last, 1499) << c.name << ": latched or persisting to the end";
    }
  }
  EXPECT_EQ(FaultNames(kFaultPositionJump | kFaultSupplyLoss), "position_jump,supply_loss");
}

TEST(Deploy, NanSetpointGivesTheSafeNullWithAFault) {
  const auto p = PaperRig();
  const std::string file = WriteControllerFile();
  Runtime a = Runtime::Load(file), b = Runtime::Load(file);
  const RigMeasurement m = AtRest(p, p.retracted_length + 0.10);
  a.Start(m);
  b.Start(m);
  const double sp = p.retracted_length + 0.15;
  for (int k = 0; k < 20; ++k) {
    a.StepSetpoint(k * 1e-3, m, sp);
    b.StepSetpoint(k * 1e-3, m, sp);
  }
  for (double bad : {std::nan(""), std::numeric_limits<double>::infinity()}) {
    const Command c = a.StepSetpoint(0.02, m, bad);
    EXPECT_TRUE(c.faults & kFaultNonFinite);
    EXPECT_EQ(c.u, a.safe_command());
  }
  // The faulted samples did not advance the prefilter: a's next reference is b's.
  a.StepSetpoint(0.02, m, sp);
  b.StepSetpoint(0.02, m, sp);
  for (int j = 0; j < kSignalOrder; ++j) EXPECT_EQ(a.last_reference()[j], b.last_reference()[j]);
  EXPECT_GT(a.last_reference()[1], 0.0);  // mid-transient, so the comparison means something
}

TEST(Deploy, StartWithABadMeasurementIsReset) {
  const auto p = PaperRig();
  RuntimeOptions o;
  o.rate_limit = 0.1;
  Runtime rt = Runtime::Load(WriteControllerFile(), "controller", o);
  const RigMeasurement m = AtRest(p, p.retracted_length + 0.10);
  const double sp = p.retracted_length + 0.15;
  for (int bad = 0; bad < 2; ++bad) {
    RigMeasurement start = m;
    start.xv = rt.safe_command() + 2e-3;
    if (bad == 0) start.x = std::nan("");
    if (bad == 1) start.x = p.retracted_length - 0.01;  // out of the stroke
    rt.Start(start);
    const Command c = rt.StepSetpoint(0.0, m, sp);
    EXPECT_EQ(rt.last_reference()[0], sp);  // rests at the first set-point, as after Reset
    EXPECT_LE(std::fabs(c.u - rt.safe_command()), 1e-4 * (1 + 1e-12));  // from the null
  }
}

}  // namespace
}  // namespace hydtune::deploy

namespace hydtune::deploy {
namespace {

// A controller file without the block asked for is an InputError naming the key, not a crash.
TEST(Deploy, MissingBlocksAreInputErrors) {
  const std::string path = ::testing::TempDir() + "/deploy_test_missing.json";
  WriteFileAtomic(path, R"({"schema": "hydtune.controller/1", "sample_rate": 1000,
                            "saturation": {"spool_limit": 0.005}})");
  try {
    Runtime::Load(path);
    FAIL() << "loaded a file without a controller block";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("'controller'"), std::string::npos) << e.what();
  }
  EXPECT_THROW(Runtime::Load(path, "baseline"), InputError);
  EXPECT_THROW(Runtime::Load(WriteControllerFile(), "pd_ff"), InputError);  // not a block
}

}  // namespace
}  // namespace hydtune::deploy

namespace hydtune::deploy {
namespace {

// A rig measures no velocities: a law that reads one is refused when loaded, naming the file,
// the key to add and what to put there.
TEST(Deploy, LawsThatReadVelocitiesAreRefusedAtLoad) {
  const std::string bs = WriteControllerFile(false, true);
  try {
    Runtime::Load(bs);
    FAIL() << "loaded a backstepping law without an observer";
  } catch (const InputError& e) {
    const std::string w = e.what();
    EXPECT_NE(w.find(bs), std::string::npos) << w;
    EXPECT_NE(w.find("key 'controller.observer'"), std::string::npos) << w;
    EXPECT_NE(w.find("reads v and xv_dot"), std::string::npos) << w;
  }
  EXPECT_NO_THROW(Runtime::Load(bs, "pd_baseline"));  // its PD filters x itself
  const std::string pd = WriteControllerFile(true, false);
  EXPECT_NO_THROW(Runtime::Load(pd));
  try {
    Runtime::Load(pd, "pd_baseline");
    FAIL() << "loaded a PD that reads v";
  } catch (const InputError& e) {
    const std::string w = e.what();
    EXPECT_NE(w.find("key 'pd_baseline.controller.velocity'"), std::string::npos) << w;
    EXPECT_NE(w.find("\"filter\""), std::string::npos) << w;
  }
  // The committed tuned files predate the observer: simulate still runs them, the runtime
  // does not.
  EXPECT_THROW(Runtime::Load(hydtune::test::Source("/experiments/tuned/tune_identified_ideal.controller.json")),
               InputError);
}

}  // namespace
}  // namespace hydtune::deploy
