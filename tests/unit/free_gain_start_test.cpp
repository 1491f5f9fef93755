// A free gain's start in a tune file may carry its unit (io/tune_file.h): "kd": "2 ms" starts
// the PD's kd at 0.002 s, read in the gain's own dimension; a unit of another dimension, or a
// start outside the gain's free bounds, is refused naming the file and key.
#include <gtest/gtest.h>

#include <string>

#include "io/json_reader.h"
#include "io/tune_file.h"
#include "test_util.h"
#include "test_paths.h"

namespace hydtune::tune {
namespace {

using ::hydtune::testing::Contains;
using ::hydtune::testing::FailureOf;

// A PD tune with kd free in [1e-6, 0.1] s and the start `kd`.
std::string TuneWithKd(const Json& kd) {
  Json j = Json::parse(R"({
    "schema": "hydtune.tune/1", "name": "free_gain_start",
    "plant": ")" + hydtune::test::SourceDir() + R"(/models/paper_rig.json",
    "sample_rate": "1000 Hz",
    "defaults": { "duration": "0.3 s" },
    "controller": { "type": "pd", "kp": 0.3, "free": { "kp": [0.01, 10], "kd": [1e-6, 0.1] } },
    "scenarios": [ { "name": "sine", "reference": { "type": "sine", "amplitude": "5 mm",
                     "frequency": "4 Hz", "offset": "0.15 m" } } ],
    "algorithm": { "global": "GRID", "global_maxeval": 4, "local": "none" }
  })");
  j["controller"]["kd"] = kd;
  const std::string path = ::testing::TempDir() + "/free_gain_start.json";
  WriteFileAtomic(path, DumpJson(j));
  return path;
}

double KdStart(const TuneConfig& c) {
  for (const FreeGain& g : c.controller.free)
    if (g.key == "kd") return g.initial;
  return -1.0;
}

TEST(FreeGainStart, AStartWithItsUnitIsReadInTheGainsDimension) {
  const TuneConfig c = LoadTune(TuneWithKd("2 ms"));
  EXPECT_DOUBLE_EQ(KdStart(c), 0.002);
  EXPECT_DOUBLE_EQ(c.controller.base.pd.kd, 0.002);  // the start candidate's config
  // A plain number is SI, as before.
  EXPECT_DOUBLE_EQ(KdStart(LoadTune(TuneWithKd(0.002))), 0.002);
}

TEST(FreeGainStart, AUnitOfAnotherDimensionIsRefused) {
  const std::string path = TuneWithKd("2 kg");
  const std::string msg = FailureOf([&] { LoadTune(path); });
  EXPECT_TRUE(Contains(msg, path)) << msg;
  EXPECT_TRUE(Contains(msg, "key 'controller.kd'")) << msg;
  EXPECT_TRUE(Contains(msg, "expected a time")) << msg;
}

TEST(FreeGainStart, AStartOutsideItsBoundsIsRefusedWithBoth) {
  const std::string msg = FailureOf([&] { LoadTune(TuneWithKd("200 ms")); });
  EXPECT_TRUE(Contains(msg, "key 'controller.kd': start value 0.2 outside its free bounds [1e-6, "
                            "0.1] (SI)"))
      << msg;
  EXPECT_TRUE(Contains(FailureOf([&] { LoadTune(TuneWithKd(Json::array())); }),
                       "a free gain's start must be a number or a quantity with its unit"));
}

}  // namespace
}  // namespace hydtune::tune
