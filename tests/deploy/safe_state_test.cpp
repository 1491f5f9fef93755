// The safe state is the controller file's choice ("safe_state"): the spool null (default; it
// drifts) or a configured fail-safe spool command. Each fault bit, injected through the C ABI
// into a loop at rest, gives that command within the sample it arrives in, for both choices.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <functional>
#include <string>

#include "hydtune/hydtune_runtime.h"
#include "io/json_reader.h"
#include "io/plant_config.h"

namespace {

const char* const kController = HYDTUNE_SOURCE_DIR "/tests/data/deploy_observer.controller.json";

// deploy_observer.controller.json with "safe_state" (null json: none) and, for the PD baseline
// as the main law, an extreme gain so that its command overflows.
std::string WriteController(const hydtune::Json& safe, const std::string& tag) {
  hydtune::Json j = hydtune::LoadJsonFile(kController);
  if (!safe.is_null()) j["safe_state"] = safe;
  j["pd_baseline"]["controller"]["kp"] = 1e300;
  const std::string path = ::testing::TempDir() + "/safe_state_" + tag + ".json";
  hydtune::WriteFileAtomic(path, hydtune::DumpJson(j));
  return path;
}

bool SameBits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

struct Rest {
  hydtune_measurement m;
  double ref[6];
};

// The law's model at rest mid-stroke: x = L + 0.15, its static p_c, the spool at its null.
Rest AtRest(hydtune_runtime* rt) {
  const auto law = hydtune::LoadJsonFile(kController)["controller"]["model"];
  const double L = law["retracted_length"], A = law["piston_area"], a = law["annulus_area"];
  const double ps = law["supply_pressure"], m = law["mass"], g = law["gravity"];
  Rest r{{L + 0.15, (ps * a - m * g) / A, ps, hydtune_runtime_null_command(rt), NAN, NAN},
         {L + 0.15, 0, 0, 0, 0, 0}};
  return r;
}

struct FaultCase {
  const char* name;
  unsigned bit;
  // Changes sample k's measurement and reference (k counts from 0 after start).
  std::function<void(int k, hydtune_measurement&, double*)> inject;
  int first;        // the first faulted sample
  int last = 1000;  // the last (a transient fault clears)
};

std::vector<FaultCase> Cases() {
  return {
      {"nonfinite", HYDTUNE_FAULT_NONFINITE,
       [](int k, hydtune_measurement& m, double*) {
         if (k >= 5) m.x = NAN;
       },
       5},
      {"out_of_range", HYDTUNE_FAULT_OUT_OF_RANGE,
       [](int k, hydtune_measurement& m, double*) {
         if (k >= 5) m.x -= 0.2;
       },
       5},
      {"position_jump", HYDTUNE_FAULT_POSITION_JUMP,
       [](int k, hydtune_measurement& m, double*) {
         if (k == 5) m.x += 0.01;
       },
       5, 5},
      // x frozen while the measured spool is 1 mm open: declared after 20 samples.
      {"frozen_position", HYDTUNE_FAULT_FROZEN_POSITION,
       [](int k, hydtune_measurement& m, double*) { m.xv += 1e-3; }, 20},
      {"supply_loss", HYDTUNE_FAULT_SUPPLY_LOSS,
       [](int k, hydtune_measurement& m, double*) {
         if (k >= 5) m.ps *= 0.3;
       },
       5},
      {"missing_channel", HYDTUNE_FAULT_MISSING_CHANNEL,
       [](int k, hydtune_measurement& m, double*) {
         if (k >= 5) m.pa = m.pb = m.pc, m.pc = NAN;
       },
       5},
  };
}

// Steps 30 samples; outside [first, last] the bit is clear, inside it is set and the command
// is the safe one, bit for bit.
void ExpectSafeCommands(hydtune_runtime* rt, const FaultCase& c) {
  Rest r = AtRest(rt);
  hydtune_runtime_start(rt, &r.m);
  const double dt = hydtune_runtime_sample_period(rt), safe = hydtune_runtime_safe_command(rt);
  for (int k = 0; k < 30; ++k) {
    hydtune_measurement m = r.m;
    double ref[6];
    std::memcpy(ref, r.ref, sizeof ref);
    // A moving x (no frozen-sensor fault) unless that is the fault.
    if (c.bit != HYDTUNE_FAULT_FROZEN_POSITION) m.x += 1e-7 * (k % 2);
    c.inject(k, m, ref);
    const hydtune_command u = hydtune_runtime_step(rt, k * dt, &m, ref);
    if (k < c.first || k > c.last) {
      EXPECT_EQ(u.faults & c.bit, 0u) << c.name << " sample " << k;
    } else {
      EXPECT_NE(u.faults & c.bit, 0u) << c.name << " sample " << k << ": faults " << u.faults;
      EXPECT_TRUE(SameBits(u.u, safe))
          << c.name << " sample " << k << ": " << u.u << " vs " << safe;
    }
  }
}

TEST(SafeState, EachFaultBitGivesTheNullByDefault) {
  hydtune_runtime* rt =
      hydtune_runtime_load(WriteController(nullptr, "default").c_str(), "controller", nullptr, 0);
  ASSERT_NE(rt, nullptr);
  EXPECT_TRUE(SameBits(hydtune_runtime_safe_command(rt), hydtune_runtime_null_command(rt)));
  for (const FaultCase& c : Cases()) ExpectSafeCommands(rt, c);
  hydtune_runtime_free(rt);
}

TEST(SafeState, EachFaultBitGivesTheConfiguredFailSafeSpool) {
  const hydtune::Json safe = {{"mode", "spool"}, {"spool", "-1.5 mm"}};
  char err[512];
  hydtune_runtime* rt =
      hydtune_runtime_load(WriteController(safe, "spool").c_str(), "controller", err, sizeof err);
  ASSERT_NE(rt, nullptr) << err;
  EXPECT_EQ(hydtune_runtime_safe_command(rt), -1.5e-3);
  EXPECT_NE(hydtune_runtime_null_command(rt), -1.5e-3);
  for (const FaultCase& c : Cases()) ExpectSafeCommands(rt, c);
  hydtune_runtime_free(rt);
}

// kFaultBadCommand: the PD baseline with kp = 1e300 overflows on a 0.15 m error.
TEST(SafeState, ANonFiniteLawCommandGivesTheSafeCommand) {
  for (const bool spool : {false, true}) {
    const hydtune::Json safe =
        spool ? hydtune::Json{{"mode", "spool"}, {"spool", "-1 mm"}} : hydtune::Json();
    hydtune_runtime* rt = hydtune_runtime_load(
        WriteController(safe, spool ? "bad_spool" : "bad_null").c_str(), "pd_baseline", nullptr, 0);
    ASSERT_NE(rt, nullptr);
    Rest r = AtRest(rt);
    hydtune_runtime_start(rt, &r.m);
    r.ref[0] = 1e300;  // a finite reference whose error term overflows
    const hydtune_command u = hydtune_runtime_step(rt, 0.0, &r.m, r.ref);
    EXPECT_EQ(u.faults, HYDTUNE_FAULT_BAD_COMMAND);
    EXPECT_TRUE(SameBits(u.u, hydtune_runtime_safe_command(rt)));
    EXPECT_EQ(u.u, spool ? -1e-3 : hydtune_runtime_null_command(rt));
    hydtune_runtime_free(rt);
  }
}

TEST(SafeState, BadSafeStatesAreErrorsNamingTheKey) {
  char err[512];
  const struct {
    hydtune::Json safe;
    const char* expect;
  } cases[] = {
      {{{"mode", "spool"}, {"spool", "6 mm"}}, "safe_state.spool"},
      {{{"mode", "spool"}}, "safe_state.spool"},
      {{{"mode", "retract"}}, "safe_state.mode"},
      {{{"mode", "null"}, {"spool", "1 mm"}}, "safe_state.spool"},
      {{{"mode", "null"}, {"spol", "1 mm"}}, "spol"},
  };
  int i = 0;
  for (const auto& c : cases) {
    const std::string f = WriteController(c.safe, "bad" + std::to_string(i++));
    EXPECT_EQ(hydtune_runtime_load(f.c_str(), nullptr, err, sizeof err), nullptr) << c.safe;
    EXPECT_NE(std::string(err).find(c.expect), std::string::npos) << err;
  }
}

}  // namespace
