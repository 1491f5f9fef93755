#include "core/controller_config.h"

#include "core/errors.h"

namespace hydtune {

std::unique_ptr<Controller> MakeController(const ControllerConfig& c) {
  if (c.type == "pd") return MakePd(c.pd);
  if (c.type == "open_loop") return MakeOpenLoop(c.command->Clone());
  if (c.type == "backstepping") return MakeBackstepping(c.backstepping);
  if (c.type == "adaptive_backstepping")
    return MakeAdaptiveBackstepping(c.backstepping, c.adaptive);
  HYDTUNE_CHECK(false, "unknown controller type " + c.type);
  return nullptr;
}

std::vector<std::string> GainNames(const std::string& type) {
  if (type == "pd") return {"kp", "kd"};
  if (type == "backstepping")
    return {"k1", "k2", "k3", "k4", "k5", "gamma3", "gamma4", "gamma5"};
  if (type == "adaptive_backstepping")
    return {"k1", "k2", "k3", "k4", "k5", "gamma3", "gamma4", "gamma5", "gamma_theta1",
            "gamma_theta2"};
  return {};
}

double* GainByName(ControllerConfig& c, std::string_view n) {
  if (c.type == "pd") {
    if (n == "kp") return &c.pd.kp;
    if (n == "kd") return &c.pd.kd;
    return nullptr;
  }
  if (c.type != "backstepping" && c.type != "adaptive_backstepping") return nullptr;
  auto& g = c.backstepping.gains;
  if (n == "k1") return &g.k1;
  if (n == "k2") return &g.k2;
  if (n == "k3") return &g.k3;
  if (n == "k4") return &g.k4;
  if (n == "k5") return &g.k5;
  if (n == "gamma3") return &g.gamma3;
  if (n == "gamma4") return &g.gamma4;
  if (n == "gamma5") return &g.gamma5;
  if (c.type == "adaptive_backstepping") {
    if (n == "gamma_theta1") return &c.adaptive.gamma_theta1;
    if (n == "gamma_theta2") return &c.adaptive.gamma_theta2;
  }
  return nullptr;
}

}  // namespace hydtune
