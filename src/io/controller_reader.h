// Controller and sensor objects of experiment, tune and controller files <-> typed core configs.
#pragma once

#include <memory>
#include <string>

#include "core/controller_config.h"
#include "core/sensors.h"
#include "io/json_reader.h"
#include "io/plant_config.h"

namespace hydtune {

// A "controller" object: {"type": ..., gains...}, or {"file": CONTROLLER.json, "use":
// "controller" | "baseline" | "pd_baseline"} for a tuned controller file. The law's model defaults to
// `plant`; "model" (a path relative to base_dir, or an inline plant) overrides it.
ControllerConfig ControllerConfigFromJson(ObjectReader r, const PlantParams<double>& plant,
                                          const std::string& base_dir);
inline std::unique_ptr<Controller> ControllerFromJson(ObjectReader r,
                                                      const PlantParams<double>& plant,
                                                      const std::string& base_dir) {
  return MakeController(ControllerConfigFromJson(std::move(r), plant, base_dir));
}

// The controller object of a CONTROLLER.json block: every gain and option explicit (SI numbers),
// so that ControllerConfigFromJson reads back the same config without defaults; the model-based
// types carry their law's model inline ("model"), so the file stands alone. `model` is the law's
// model as read (its name and identification record go into the inline copy); its parameters
// must be c.backstepping.model. Unused for "pd". An "open_loop" command signal has no writer.
Json ControllerConfigToJson(const ControllerConfig& c, const PlantConfig& model);

SensorsConfig SensorsFromJson(ObjectReader r);

// Reads "alpha" and "beta" (defaults: the given values) and checks the filter is stable:
// 0 < alpha < 1, 0 < beta < 4 - 2 alpha. InputError naming the key otherwise.
void ReadAlphaBeta(ObjectReader& r, double& alpha, double& beta);

}  // namespace hydtune
