// Controller and sensor objects of experiment, tune and controller files -> typed core configs.
#pragma once

#include <memory>
#include <string>

#include "core/controller_config.h"
#include "core/sensors.h"
#include "io/json_reader.h"

namespace hydtune {

// A "controller" object: {"type": ..., gains...}, or {"file": CONTROLLER.json, "use":
// "controller" | "pd_baseline"} for a tuned controller file. The law's model defaults to
// `plant`; "model" (a path relative to base_dir, or an inline plant) overrides it.
ControllerConfig ControllerConfigFromJson(ObjectReader r, const PlantParams<double>& plant,
                                          const std::string& base_dir);
inline std::unique_ptr<Controller> ControllerFromJson(ObjectReader r,
                                                      const PlantParams<double>& plant,
                                                      const std::string& base_dir) {
  return MakeController(ControllerConfigFromJson(std::move(r), plant, base_dir));
}

SensorsConfig SensorsFromJson(ObjectReader r);

// Reads "alpha" and "beta" (defaults: the given values) and checks the filter is stable:
// 0 < alpha < 1, 0 < beta < 4 - 2 alpha. InputError naming the key otherwise.
void ReadAlphaBeta(ObjectReader& r, double& alpha, double& beta);

}  // namespace hydtune
