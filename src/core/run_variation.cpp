#include "core/run_variation.h"

#include <cmath>

#include "core/errors.h"
#include "hydtune/plant_fields.h"

namespace hydtune::tune {

const std::vector<RunFieldInfo>& RunFields() {
  using enum Dimension;
  static const std::vector<RunFieldInfo> kFields = {
      {"sensors.x.bias", kLength, "m", false, false},
      {"sensors.pc.bias", kPressure, "Pa", false, false},
      {"sensors.pa.bias", kPressure, "Pa", false, true},
      {"sensors.pb.bias", kPressure, "Pa", false, true},
      {"sensors.ps.bias", kPressure, "Pa", false, false},
      {"sensors.xv.bias", kLength, "m", false, false},
      {"jitter.amplitude", kTime, "s", true, false},
  };
  return kFields;
}

std::optional<RunFieldInfo> FindRunField(std::string_view name) {
  for (const RunFieldInfo& f : RunFields())
    if (f.name == name) return f;
  return std::nullopt;
}

std::string VariationUnit(std::string_view name) {
  if (const auto f = FindField(name)) return std::string(f->unit);
  if (const auto r = FindRunField(name)) return std::string(r->unit);
  return "";
}

std::optional<PlantIssue> CheckRunValue(const std::string& name, double value, Configuration c) {
  const auto f = FindRunField(name);
  if (!f) return PlantIssue{name, "not a run setting a range can vary"};
  if (f->four_way_only && c != Configuration::kFourWay)
    return PlantIssue{name, "a chamber channel of a \"four_way\" plant; this \"" +
                                std::string(ConfigurationName(c)) +
                                "\" plant's control pressure is \"sensors.pc.bias\""};
  if (!std::isfinite(value)) return PlantIssue{name, "expected a finite value"};
  if (f->non_negative && value < 0.0)
    return PlantIssue{name, "expected a non-negative value [" + std::string(f->unit) + "]"};
  return std::nullopt;
}

namespace {

// The run setting named `name` in *s.
double* RunFieldOf(RunSettings* s, std::string_view name) {
  SensorsConfig& c = s->sensors;
  if (name == "sensors.x.bias") return &c.x.bias;
  if (name == "sensors.pc.bias") return &c.pc.bias;
  if (name == "sensors.pa.bias") {
    if (!c.pa) c.pa = c.pc;
    return &c.pa->bias;
  }
  if (name == "sensors.pb.bias") {
    if (!c.pb) c.pb = c.pc;
    return &c.pb->bias;
  }
  if (name == "sensors.ps.bias") return &c.ps.bias;
  if (name == "sensors.xv.bias") return &c.xv.bias;
  if (name == "jitter.amplitude") return &s->jitter.amplitude;
  return nullptr;
}

}  // namespace

void ApplyRunValues(const std::vector<FieldValue>& values, RunSettings* s) {
  for (const FieldValue& v : values) {
    if (!FindRunField(v.name)) continue;
    double* field = RunFieldOf(s, v.name);
    HYDTUNE_CHECK(field != nullptr, "run field without its setting: " + v.name);
    *field = v.value;
  }
}

}  // namespace hydtune::tune
