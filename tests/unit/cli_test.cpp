// The command line as a user meets it: the built hydtune binary run on bad flags and bad input
// files, each refused with exit 2 (kExitInputError) and a message that names the file, the key
// and the fix.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <fstream>
#include <functional>
#include <string>

#include "io/json_reader.h"
#include "test_util.h"
#include "test_paths.h"

namespace hydtune {
namespace {

using testing::Contains;

const std::string kSource = hydtune::test::SourceDir();

struct Outcome {
  int exit_code = -1;
  std::string output;  // stdout and stderr
};

// Runs `hydtune ARGS` through the shell; ARGS are quoted by the caller.
Outcome Hydtune(const std::string& args) {
  Outcome o;
  const std::string command = std::string("'") + hydtune::test::Binary() + "' " + args + " 2>&1";
  FILE* p = ::popen(command.c_str(), "r");
  if (p == nullptr) return o;
  std::array<char, 4096> buf;
  std::size_t n;
  while ((n = std::fread(buf.data(), 1, buf.size(), p)) > 0) o.output.append(buf.data(), n);
  const int status = ::pclose(p);
  if (WIFEXITED(status)) o.exit_code = WEXITSTATUS(status);
  return o;
}

std::string Write(const std::string& name, const Json& j) {
  const std::string path = ::testing::TempDir() + "/" + name;
  std::ofstream(path) << DumpJson(j);
  return path;
}

// models/paper_rig.json with `edit` applied.
std::string PaperRigWith(const std::string& name, const std::function<void(Json&)>& edit) {
  Json j = LoadJsonFile(kSource + "/models/paper_rig.json");
  edit(j);
  return Write(name, j);
}

const std::string kGuess = kSource + "/experiments/examples/identify/guess.json";

TEST(Cli, UnknownFlagIsAnInputError) {
  const Outcome o = Hydtune("simulate --no-such-flag x.json");
  EXPECT_EQ(o.exit_code, 2) << o.output;
  EXPECT_TRUE(Contains(o.output, "--no-such-flag")) << o.output;
}

TEST(Cli, IdentifyNamesAnUnknownFreeParameterAndTheNearestOne) {
  const Outcome o = Hydtune("identify --model '" + kGuess + "' --log x.csv --out '" +
                            ::testing::TempDir() + "/id.json' --free bulk_modulos");
  EXPECT_EQ(o.exit_code, 2) << o.output;
  EXPECT_TRUE(Contains(o.output, "--free: unknown parameter 'bulk_modulos'")) << o.output;
  EXPECT_TRUE(Contains(o.output, "did you mean 'bulk_modulus'?")) << o.output;
}

TEST(Cli, IdentifyRefusesAPlainFrequencyInTheGuess) {
  const std::string guess = PaperRigWith("plain_frequency.json", [](Json& j) {
    j["valve"]["natural_frequency"] = 110;
  });
  const Outcome o = Hydtune("identify --model '" + guess + "' --log x.csv --out '" +
                            ::testing::TempDir() + "/id.json'");
  EXPECT_EQ(o.exit_code, 2) << o.output;
  EXPECT_TRUE(Contains(o.output, guess + ": key 'valve.natural_frequency'")) << o.output;
  EXPECT_TRUE(Contains(o.output, "\"110 Hz\" or \"110 rad/s\"")) << o.output;
}

TEST(Cli, ASupplyPressureInBarWrittenPlainIsBlamedOnTheSupply) {
  // 180 (Pa) under a 2 bar tank: the supply's unit slipped, not the tank's value.
  const std::string plant = PaperRigWith("supply_180.json", [](Json& j) {
    j["supply_pressure"] = 180;
    j["tank_pressure"] = "2 bar";
  });
  const Outcome o = Hydtune("identify --model '" + plant + "' --log x.csv --out '" +
                            ::testing::TempDir() + "/id.json'");
  EXPECT_EQ(o.exit_code, 2) << o.output;
  EXPECT_TRUE(Contains(o.output, plant + ": key 'supply_pressure'")) << o.output;
  EXPECT_TRUE(Contains(o.output, "did you mean \"180 bar\"?")) << o.output;
  EXPECT_FALSE(Contains(o.output, "tank_pressure")) << o.output;
}

TEST(Cli, BulkModulusInGPaIsRead) {
  // The log is missing: the plant file (with its GPa) was read before the log was looked for.
  const std::string plant = PaperRigWith("gpa.json", [](Json& j) {
    j["bulk_modulus"] = "1.4 GPa";
  });
  const Outcome o = Hydtune("identify --model '" + plant + "' --log '" + ::testing::TempDir() +
                            "/missing.csv' --out '" + ::testing::TempDir() + "/id.json'");
  EXPECT_EQ(o.exit_code, 2) << o.output;
  EXPECT_TRUE(Contains(o.output, "missing.csv")) << o.output;
  EXPECT_FALSE(Contains(o.output, "GPa")) << o.output;
}

}  // namespace
}  // namespace hydtune
