// The command in the valve's signal units: the controller file's "valve_signal" (written from
// the plant's valve.rated_signal and valve.rated_opening) through the C ABI, the same as the
// C++ runtime's; without it NaN and no unit; a bad block is refused naming its key.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <string>

#include "deploy/runtime.h"
#include "hydtune/hydtune_runtime.h"
#include "io/json_reader.h"

namespace {

const char* const kController = HYDTUNE_SOURCE_DIR "/tests/data/deploy_observer.controller.json";

std::string WriteController(const hydtune::Json& signal, const std::string& tag) {
  hydtune::Json j = hydtune::LoadJsonFile(kController);
  if (!signal.is_null()) j["valve_signal"] = signal;
  const std::string path = ::testing::TempDir() + "/valve_signal_" + tag + ".json";
  hydtune::WriteFileAtomic(path, hydtune::DumpJson(j));
  return path;
}

std::string LoadError(const std::string& path) {
  char err[512] = "";
  hydtune_runtime* rt = hydtune_runtime_load(path.c_str(), "controller", err, sizeof err);
  hydtune_runtime_free(rt);
  return rt ? "" : err;
}

double SpoolLimit() {
  return hydtune::LoadJsonFile(kController)["saturation"]["spool_limit"].get<double>();
}

TEST(ValveSignal, CommandInMilliampsAtTheSpoolLimitsRating) {
  const double limit = SpoolLimit();
  // 40 mA opens the spool by its limit: the signal is u / limit * 0.04 A.
  const std::string path =
      WriteController({{"rated_signal", "40 mA"}, {"rated_opening", limit}}, "ma");
  char err[512] = "";
  hydtune_runtime* rt = hydtune_runtime_load(path.c_str(), "controller", err, sizeof err);
  ASSERT_NE(rt, nullptr) << err;
  EXPECT_STREQ(hydtune_runtime_signal_unit(rt), "A");
  EXPECT_EQ(hydtune_runtime_rated_signal(rt), 0.04);
  EXPECT_EQ(hydtune_runtime_rated_opening(rt), limit);
  EXPECT_EQ(hydtune_runtime_command_signal(rt, 0.0), 0.0);
  EXPECT_EQ(hydtune_runtime_command_signal(rt, limit), 0.04);
  EXPECT_EQ(hydtune_runtime_command_signal(rt, -limit), -0.04);
  EXPECT_DOUBLE_EQ(hydtune_runtime_command_signal(rt, 0.25 * limit), 0.01);
  EXPECT_EQ(hydtune_runtime_command_signal(rt, 3.0 * limit), 0.04);  // clamped at +-rated
  EXPECT_TRUE(std::isnan(hydtune_runtime_command_signal(rt, NAN)));
  // A step's command, as the C++ runtime gives it.
  const auto cxx = hydtune::deploy::Runtime::Load(path);
  const double safe = hydtune_runtime_safe_command(rt);
  EXPECT_EQ(hydtune_runtime_command_signal(rt, safe), cxx.CommandSignal(safe));
  EXPECT_EQ(cxx.signal_unit(), hydtune::SignalUnit::kAmpere);
  hydtune_runtime_free(rt);
}

TEST(ValveSignal, VoltsWithASpoolLimitBelowTheRatedOpening) {
  const double limit = SpoolLimit();
  // 10 V opens the spool by twice its limit: the command's range is +-5 V.
  const std::string path =
      WriteController({{"rated_signal", "10 V"}, {"rated_opening", 2.0 * limit}}, "v");
  const auto rt = hydtune::deploy::Runtime::Load(path);
  EXPECT_EQ(rt.signal_unit(), hydtune::SignalUnit::kVolt);
  EXPECT_EQ(rt.CommandSignal(limit), 5.0);
  EXPECT_EQ(rt.CommandSignal(-10.0 * limit), -5.0);
}

TEST(ValveSignal, AbsentGivesNaNAndNoUnit) {
  char err[512] = "";
  hydtune_runtime* rt = hydtune_runtime_load(kController, "controller", err, sizeof err);
  ASSERT_NE(rt, nullptr) << err;
  EXPECT_STREQ(hydtune_runtime_signal_unit(rt), "");
  EXPECT_TRUE(std::isnan(hydtune_runtime_command_signal(rt, 1e-3)));
  EXPECT_EQ(hydtune_runtime_rated_signal(rt), 0.0);
  hydtune_runtime_free(rt);
  EXPECT_TRUE(std::isnan(hydtune_runtime_command_signal(nullptr, 1e-3)));
  EXPECT_STREQ(hydtune_runtime_signal_unit(nullptr), "");
}

TEST(ValveSignal, BadBlocksNameTheKey) {
  struct Case {
    hydtune::Json block;
    const char* expected;
  };
  const Case cases[] = {
      {{{"rated_signal", "10 mA"}}, "key 'valve_signal.rated_signal': given without rated_opening"},
      {{{"rated_opening", "1 mm"}}, "key 'valve_signal.rated_opening': given without rated_signal"},
      {{{"rated_signal", 0.01}, {"rated_opening", "1 mm"}},
       "key 'valve_signal.rated_signal': a plain number (0.01) is ambiguous"},
      {{{"rated_signal", "10 psi"}, {"rated_opening", "1 mm"}},
       "expected a current or voltage (A, mA, V, mV)"},
      {{{"rated_signal", "10 mA"}, {"rated_opening", "-1 mm"}},
       "key 'valve_signal.rated_opening': expected a positive length"},
      {{{"rated_signal", "10 mA"}, {"rated_opening", "1 mm"}, {"rated_flow", 1}},
       "key 'valve_signal.rated_flow'"},
      {hydtune::Json::object(), "key 'valve_signal.rated_signal': missing"},
  };
  int i = 0;
  for (const Case& c : cases) {
    const std::string e = LoadError(WriteController(c.block, "bad" + std::to_string(i++)));
    EXPECT_NE(e.find(c.expected), std::string::npos) << c.block.dump() << ": " << e;
  }
}

}  // namespace
