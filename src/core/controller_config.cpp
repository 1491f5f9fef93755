#include "core/controller_config.h"

#include "core/controller_fields.h"
#include "core/errors.h"

namespace hydtune {
namespace {
std::unique_ptr<Controller> MakeLaw(const ControllerConfig& c) {
  const int delay = c.computation_delay;
  if (c.type == "pd") return MakePd(c.pd, delay);
  if (c.type == "pd_ff") return MakePdFf(c.pd_ff, delay);
  if (c.type == "open_loop") return MakeOpenLoop(c.command->Clone(), delay);
  if (c.type == "backstepping") return MakeBackstepping(c.backstepping, delay);
  if (c.type == "adaptive_backstepping")
    return MakeAdaptiveBackstepping(c.backstepping, c.adaptive, delay);
  HYDTUNE_CHECK(false, "unknown controller type " + c.type);
  return nullptr;
}
}  // namespace

std::unique_ptr<Controller> MakeController(const ControllerConfig& c) {
  HYDTUNE_CHECK(c.computation_delay == 0 || c.computation_delay == 1,
                "computation_delay must be 0 or 1");
  return MakeValveCompensated(MakeLaw(c), c.valve_compensation);
}

std::vector<std::string> GainNames(const std::string& type) {
  ControllerConfig probe;
  probe.type = type;
  return GainNames(probe);
}

std::vector<std::string> GainNames(const ControllerConfig& c) {
  std::vector<std::string> n;
  VisitGains(c, [&](const GainInfo& info, const double&) { n.emplace_back(info.key); });
  return n;
}

const double* GainByName(const ControllerConfig& c, std::string_view name) {
  const double* found = nullptr;
  VisitGains(c, [&](const GainInfo& info, const double& field) {
    if (info.key == name) found = &field;
  });
  return found;
}

double* GainByName(ControllerConfig& c, std::string_view name) {
  double* found = nullptr;
  VisitGains(c, [&](const GainInfo& info, double& field) {
    if (info.key == name) found = &field;
  });
  return found;
}

double GainValue(const ControllerConfig& c, std::string_view name) {
  const double* g = GainByName(c, name);
  HYDTUNE_CHECK(g != nullptr,
                "a " + c.type + " controller has no gain '" + std::string(name) + "'");
  return *g;
}

}  // namespace hydtune
