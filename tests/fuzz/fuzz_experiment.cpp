// libFuzzer target: experiment files (ParseJsonText + ExperimentFromJson). The file is named as
// if it lived in a private scratch folder, so relative paths (plant files, csv signals) resolve
// there: it holds a valid plant and a reference CSV so that seeds can get past the plant.
#include <cstdint>
#include <fstream>
#include <sstream>
#include <string>

#include "io/experiment.h"
#include "io/json_reader.h"
#include "fuzz_util.h"

namespace {

std::string ExperimentPath() {
  static const std::string path = [] {
    const std::string dir = hydtune::fuzz::ScratchDir();
    std::ifstream in(HYDTUNE_SOURCE_DIR "/models/paper_rig.json", std::ios::binary);
    std::stringstream plant;
    plant << in.rdbuf();
    std::ofstream(dir + "/paper_rig.json", std::ios::binary) << plant.str();
    std::ofstream(dir + "/reference.csv", std::ios::binary)
        << "t,x\n0,0.15\n0.5,0.16\n1,0.15\n";
    return dir + "/experiment.json";
  }();
  return path;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  const std::string& path = ExperimentPath();
  hydtune::fuzz::ExpectOnlyHydtuneErrors([&] {
    const hydtune::Json j = hydtune::ParseJsonText(text, path);
    hydtune::ExperimentFromJson(j, path);
  });
  return 0;
}
