// libFuzzer target: plant files (ParseJsonText + PlantFromJson). A plant that is accepted must
// also survive PlantToJson -> PlantFromJson, since that is how `identify` writes plants back.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "io/json_reader.h"
#include "io/plant_config.h"
#include "fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  hydtune::fuzz::ExpectOnlyHydtuneErrors([&] {
    const hydtune::Json j = hydtune::ParseJsonText(text, "fuzz_plant.json");
    const hydtune::PlantConfig plant = hydtune::PlantFromJson(j, "fuzz_plant.json", "");
    const hydtune::Json written = hydtune::PlantToJson(plant);
    try {
      hydtune::PlantFromJson(written, "written.json", "");
    } catch (const hydtune::InputError& e) {
      std::fprintf(stderr, "accepted plant does not read back: %s\n%s\n", e.what(),
                   written.dump(2).c_str());
      std::abort();
    }
  });
  return 0;
}
