// Deploy runtime: no heap allocation in Step (counting operator new), the same commands as a
// simulate run bit for bit, and the safe spool null with a fault flag on a NaN measurement.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <memory>
#include <new>

#include "core/controller.h"
#include "core/plant_config.h"
#include "core/signals.h"
#include "core/simulate.h"
#include "deploy/runtime.h"

namespace {
std::atomic<long> g_allocations{0};
}  // namespace

// Counts every allocation of the test binary; the deploy test looks at the count around Step.
void* operator new(std::size_t n) {
  ++g_allocations;
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace hydtune::deploy {
namespace {

std::string WriteControllerFile() {
  const PlantConfig plant = LoadPlantFile(HYDTUNE_SOURCE_DIR "/models/paper_rig.json");
  Json ctl = {{"type", "backstepping"}, {"k1", 4e5}, {"k2", 1e4}, {"k3", 100.0}, {"k4", 200.0},
              {"k5", 200.0}, {"gamma3", 1e-10}, {"gamma4", 3e10}, {"gamma5", 3e7},
              {"derivatives", "analytic"}, {"model", PlantToJson(plant)}};
  Json j = {{"schema", "hydtune.controller/1"}, {"sample_rate", 1000.0},
            {"saturation", {{"spool_limit", plant.params.valve.spool_limit}}},
            {"controller", ctl},
            {"pd_baseline", {{"controller", {{"type", "pd"}, {"kp", 0.2}, {"kd", 1e-5}}}}}};
  const std::string path = ::testing::TempDir() + "/deploy_test_controller.json";
  WriteFileAtomic(path, DumpJson(j));
  return path;
}

TEST(Deploy, ReplaysASimulateRunBitForBitWithoutAllocating) {
  const std::string file = WriteControllerFile();
  const auto p = LoadPlantFile(HYDTUNE_SOURCE_DIR "/models/paper_rig.json").params;
  for (const char* use : {"controller", "pd_baseline"}) {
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
    const RunTrace tr = SimulateRun(p, *sim_law, s);

    Runtime rt = Runtime::Load(file, use);
    const std::size_t cx = tr.Column("x"), cv = tr.Column("v"), cpc = tr.Column("pc"),
                      cps = tr.Column("ps"), cxv = tr.Column("xv"), cxd = tr.Column("xv_dot"),
                      cu = tr.Column("u"), ct = tr.Column("t");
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
      const Measurement m{tr.at(i, cx), tr.at(i, cv), tr.at(i, cpc), tr.at(i, cps),
                          tr.at(i, cxv), tr.at(i, cxd)};
      const Command c = rt.Step(tr.at(i, ct), m, refs[i]);
      mismatches += (c.u != tr.at(i, cu)) || c.faults != kFaultNone;
    }
    EXPECT_EQ(g_allocations.load() - before, 0) << use;
    EXPECT_EQ(mismatches, 0) << use;
  }
}

TEST(Deploy, NanMeasurementGivesTheSafeNullWithAFault) {
  Runtime rt = Runtime::Load(WriteControllerFile());
  const auto p = LoadPlantFile(HYDTUNE_SOURCE_DIR "/models/paper_rig.json").params;
  const State<double> y = Equilibrium(p, p.retracted_length + 0.15, p.supply_pressure);
  SignalSample ref{};
  ref[0] = y[kX];
  Measurement m{y[kX], 0.0, y[kPc], p.supply_pressure, y[kXv], 0.0};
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
  const auto p = LoadPlantFile(HYDTUNE_SOURCE_DIR "/models/paper_rig.json").params;
  SignalSample ref{};
  ref[0] = p.retracted_length + 0.2;  // 5 cm away: the PD asks for a saturated command
  const Measurement m{p.retracted_length + 0.15, 0.0, 5.48e6, p.supply_pressure, 0.0, 0.0};
  const double u0 = rt.Step(0.0, m, ref).u;
  const double u1 = rt.Step(1e-3, m, ref).u;
  EXPECT_NEAR(u0 - rt.safe_command(), 1e-4, 1e-12);  // bumpless: from the null
  EXPECT_NEAR(u1 - u0, 1e-4, 1e-12);
}

}  // namespace
}  // namespace hydtune::deploy
