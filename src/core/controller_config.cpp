#include "core/controller_config.h"

#include "core/errors.h"

namespace hydtune {
namespace {

bool IsBackstepping(const std::string& type) {
  return type == "backstepping" || type == "adaptive_backstepping";
}

}  // namespace

std::unique_ptr<Controller> MakeController(const ControllerConfig& c) {
  HYDTUNE_CHECK(c.computation_delay == 0 || c.computation_delay == 1,
                "computation_delay must be 0 or 1");
  const int delay = c.computation_delay;
  if (c.type == "pd") return MakePd(c.pd, delay);
  if (c.type == "open_loop") return MakeOpenLoop(c.command->Clone(), delay);
  if (c.type == "backstepping") return MakeBackstepping(c.backstepping, delay);
  if (c.type == "adaptive_backstepping")
    return MakeAdaptiveBackstepping(c.backstepping, c.adaptive, delay);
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

std::vector<std::string> GainNames(const ControllerConfig& c) {
  std::vector<std::string> n = GainNames(c.type);
  if (c.type == "pd" && c.pd.velocity == PdVelocity::kFilter) n.push_back("velocity_filter");
  if (IsBackstepping(c.type) && c.backstepping.observer)
    for (const char* o : {"observer.x_process", "observer.v_process", "observer.pc_process",
                          "observer.xv_process", "observer.xv_dot_process",
                          "observer.disturbance_process"})
      n.push_back(o);
  return n;
}

double* GainByName(ControllerConfig& c, std::string_view n) {
  if (c.type == "pd") {
    if (n == "kp") return &c.pd.kp;
    if (n == "kd") return &c.pd.kd;
    if (n == "velocity_filter" && c.pd.velocity == PdVelocity::kFilter)
      return &c.pd.velocity_filter;
    return nullptr;
  }
  if (!IsBackstepping(c.type)) return nullptr;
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
  if (auto& o = c.backstepping.observer) {
    if (n == "observer.x_process") return &o->x_process;
    if (n == "observer.v_process") return &o->v_process;
    if (n == "observer.pc_process") return &o->pc_process;
    if (n == "observer.xv_process") return &o->xv_process;
    if (n == "observer.xv_dot_process") return &o->xv_dot_process;
    if (n == "observer.disturbance_process") return &o->disturbance_process;
  }
  return nullptr;
}

}  // namespace hydtune
