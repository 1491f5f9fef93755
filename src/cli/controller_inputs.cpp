#include "cli/controller_inputs.h"

#include <cmath>
#include <cstdio>

#include "core/errors.h"
#include "io/controller_reader.h"
#include "io/experiment.h"
#include "io/json_reader.h"
#include "io/sha256.h"

namespace hydtune::cli {

ControllerInputs ReadControllerInputs(const std::string& controller_file, const std::string& use,
                                      const std::string& tune_file, const std::string& plant_file,
                                      bool as_deployed) {
  ControllerInputs in;
  const std::string file = AbsolutePath(controller_file, "controller file");
  const Json j = LoadJsonFile(file);
  ObjectReader root(j, controller_file, "");
  root.RequireSchema("hydtune.controller/1");
  in.sample_rate = root.Positive("sample_rate", Dimension::kCyclicFrequency);
  if (!(in.sample_rate >= 10.0 && in.sample_rate <= 1e6))
    root.Fail("sample_rate", "expected a controller rate from 10 Hz to 1 MHz");
  const ObjectReader main_block = root.Object("controller");
  if (use != "controller") root.Object(use).Object("controller");  // a missing block: exit 2
  if (!tune_file.empty()) {
    in.tune = tune::LoadTune(tune_file, plant_file);
    in.plant = in.tune->plant;
    if (in.tune->sample_rate != in.sample_rate)
      throw InputError(controller_file + ": key 'sample_rate': " + std::to_string(in.sample_rate) +
                       " Hz, but " + tune_file + " runs at " + std::to_string(in.tune->sample_rate) +
                       " Hz: a controller is checked at the rate it was tuned for");
  } else if (!plant_file.empty()) {
    in.plant =
        PlantFromReference(Json(AbsolutePath(plant_file, "plant file")), ".", plant_file, "plant");
  } else {
    const Json* model = main_block.json().contains("model") ? &main_block.json()["model"] : nullptr;
    // A four_way tune's file carries its plant (a pd law has no model of its own).
    if (!model && j.contains("plant")) {
      in.plant = PlantFromReference(j["plant"], DirName(file), controller_file, "plant");
    } else {
      if (!model)
        throw InputError(controller_file + ": key 'controller.model': missing: the check runs on "
                         "the law's inline model unless --plant or --tune gives a plant");
      in.plant = PlantFromReference(*model, DirName(file), controller_file, "controller.model");
    }
  }
  const Json ref = {{"file", file}, {"use", use}};
  in.controller =
      ControllerConfigFromJson(ObjectReader(ref, controller_file, ""), in.plant.params, ".");
  if (as_deployed) {
    // What the runtime needs of a file tuned on true velocities: a backstepping law on the
    // default observer, a PD that differentiates x (its default 1 ms filter).
    ControllerConfig& k = in.controller;
    const bool backstepping = k.type == "backstepping" || k.type == "adaptive_backstepping";
    if (backstepping && !k.backstepping.observer) k.backstepping.observer = ObserverConfig{};
    if (k.type == "pd" && k.pd.velocity == PdVelocity::kMeasured) k.pd.velocity = PdVelocity::kFilter;
  }
  return in;
}

std::string ProvenanceTune(const std::string& controller_file) {
  const Json j = LoadJsonFile(controller_file);
  const Json* t = j.contains("provenance") && j["provenance"].is_object() &&
                          j["provenance"].contains("tune") && j["provenance"]["tune"].is_object()
                      ? &j["provenance"]["tune"]
                      : nullptr;
  if (!t || !(*t).contains("file") || !(*t)["file"].is_string() || !(*t).contains("sha256"))
    throw InputError(controller_file + ": provenance.tune: the file does not record the tune "
                     "it was made from; pass --tune TUNE.json");
  const std::string name = (*t)["file"].get<std::string>();
  const std::string sha = (*t)["sha256"].is_string() ? (*t)["sha256"].get<std::string>() : "";
  const std::string dir = DirName(controller_file);
  std::vector<std::string> tried;
  for (const std::string& c : {dir + "/" + name, dir + "/../" + name, name}) {
    tried.push_back(c);
    std::FILE* f = std::fopen(c.c_str(), "rb");
    if (!f) continue;
    std::fclose(f);
    if (Sha256File(c) == sha) return c;
  }
  std::string list;
  for (const auto& c : tried) list += (list.empty() ? "" : ", ") + c;
  throw InputError(controller_file + ": provenance.tune: no file \"" + name + "\" with SHA-256 " +
                   sha.substr(0, 12) + "... (tried " + list + "); pass --tune TUNE.json");
}

const tune::StabilityOptions& BlockStability(const tune::TuneConfig& t, const std::string& use) {
  if (use == "pd_baseline") return t.pd.stability;
  if (use == "baseline" && t.baseline) return t.baseline->stability;
  return t.controller.stability;
}

std::string Num(double v, const char* fmt) {
  if (std::isnan(v)) return "-";
  if (std::isinf(v)) return "inf";
  char buf[32];
  std::snprintf(buf, sizeof buf, fmt, v);
  return buf;
}

void AddControllerFileOptions(CLI::App* s, std::string* controller, std::string* use,
                              std::string* plant, std::string* tune, bool* as_deployed,
                              const std::string& tune_help, const std::string& verb) {
  s->add_option("controller", *controller, "controller file (hydtune.controller/1)")->required();
  s->add_option("--use", *use,
                "which block: controller (default), baseline (the industrial pd_ff) or "
                "pd_baseline (the paper's bare PD)")
      ->check(CLI::IsMember({"controller", "baseline", "pd_baseline"}));
  s->add_option("--tune", *tune, "tune file: " + tune_help);
  s->add_option("--plant", *plant,
                "plant file to " + verb + " on (default: the tune's, else the law's inline model)");
  s->add_flag("--as-deployed", *as_deployed,
              verb + " a file tuned on true velocities as a rig would run it: backstepping on the "
              "default observer, PD on its x filter (velocity_filter)");
}

}  // namespace hydtune::cli
