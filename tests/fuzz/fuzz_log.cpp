// libFuzzer target: rig logs (ReadLog) from a file in this process's scratch folder, read three
// ways: plain; with the paper rig's plant (domain check x > L); and through a column map with
// units, gain and offset and tight size limits (the overlong-line and file-limit paths). Also
// ReadCsvColumns, the reader behind "csv" signals.
#include <cstdint>
#include <string>

#include "io/log.h"
#include "io/plant_config.h"
#include "fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const std::string path = hydtune::fuzz::ScratchDir() + "/log.csv";
  static const hydtune::PlantConfig plant =
      hydtune::LoadPlantFile(HYDTUNE_SOURCE_DIR "/models/paper_rig.json");
  // Matches the mapped_rig.csv seed.
  static const hydtune::ColumnMap mapped = {
      {"x", {"pos_mm", "mm", 1.0, 0.0}},
      {"pc", {"P_A", "bar", 2.5, -1.0}},
      {"u", {"cmd_V", "mm", 1e-3, 0.0}},
  };
  hydtune::LogLimits tight;
  tight.max_line_bytes = 64;
  tight.max_file_bytes = 4096;

  hydtune::fuzz::WriteBytes(path, data, size);
  hydtune::fuzz::ExpectOnlyHydtuneErrors([&] { hydtune::ReadLog(path); });
  hydtune::fuzz::ExpectOnlyHydtuneErrors([&] { hydtune::ReadLog(path, {}, &plant.params); });
  hydtune::fuzz::ExpectOnlyHydtuneErrors(
      [&] { hydtune::ReadLog(path, mapped, &plant.params, tight); });
  hydtune::fuzz::ExpectOnlyHydtuneErrors([&] { hydtune::ReadCsvColumns(path, {"t", "x"}); });
  return 0;
}
