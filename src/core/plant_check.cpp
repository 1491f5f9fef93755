// The plant's physical domain, field by field from the field list (plant_fields.h), then as a
// whole (eq. (5) at rest; (F6) for a four-way plant).
#include "core/plant_check.h"

#include <charconv>
#include <cmath>
#include <string_view>

#include "hydtune/four_way.h"
#include "hydtune/plant_fields.h"

namespace hydtune {
namespace {

// Shortest text that reads back to the same double.
std::string Num(double v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

std::string Got(double v, const std::string& unit) { return ", got " + Num(v) + " " + unit; }

// One scalar field against its own bound, in SI.
std::optional<PlantIssue> CheckBound(const FieldInfo& f, double v) {
  const std::string unit(f.unit);
  const auto issue = [&](const std::string& expected) {
    return PlantIssue{std::string(f.name), expected + " [" + unit + "]" + Got(v, unit)};
  };
  switch (f.bound) {
    case Bound::kPositive:
      if (!(std::isfinite(v) && v > 0.0)) return issue("expected a positive value");
      break;
    case Bound::kNonNegative:
      if (!(std::isfinite(v) && v >= 0.0)) return issue("expected a non-negative value");
      break;
    case Bound::kFinite:
      // A relation below another field says "finite" too, in its own words.
      if (f.below.empty() && !std::isfinite(v)) return issue("expected a finite value");
      break;
  }
  return std::nullopt;
}

// One scalar field against the field it must lie below or above, once both are valid alone.
std::optional<PlantIssue> CheckRelation(const PlantParams<double>& p, const FieldInfo& f,
                                        double v) {
  const std::string unit(f.unit);
  const auto issue = [&](const char* side, std::string_view other, double bound) {
    return PlantIssue{std::string(f.name), std::string("expected a value ") + side + " " +
                                               std::string(other) + " = " + Num(bound) + " " +
                                               unit + Got(v, unit)};
  };
  if (!f.below.empty()) {
    const double bound = *ScalarField(p, f.below);
    if ((f.below_inclusive_in & static_cast<unsigned>(p.configuration)) != 0) {
      if (!(std::isfinite(v) && v <= bound)) return issue("at most", f.below, bound);
    } else if (!(std::isfinite(v) && v < bound)) {
      return issue("below", f.below, bound);
    }
  }
  if (!f.above.empty()) {
    const double bound = *ScalarField(p, f.above);
    if (!(v > bound)) return issue("above", f.above, bound);
  }
  return std::nullopt;
}

}  // namespace

std::optional<PlantIssue> CheckPlant(const PlantParams<double>& p) {
  // Every field alone first, then the relations between them, then the plant as a whole.
  std::optional<PlantIssue> issue;
  VisitFields(p, [&](const FieldInfo& f, const auto& v) {
    if constexpr (!IsFlag<decltype(v)>) {
      if (!issue && f.AppliesTo(p.configuration)) issue = CheckBound(f, v);
    }
  });
  VisitFields(p, [&](const FieldInfo& f, const auto& v) {
    if constexpr (!IsFlag<decltype(v)>) {
      if (!issue && f.AppliesTo(p.configuration)) issue = CheckRelation(p, f, v);
    }
  });
  if (issue) return issue;

  if (p.configuration == Configuration::kFourWay) {
    // (F6) at rest (four_way.h): both chamber pressures that hold the load must be reachable.
    const auto [pa, pb] = FourWayStaticPressures(p, p.supply_pressure);
    const auto inside = [&](double q) { return q > p.tank_pressure && q < p.supply_pressure; };
    if (!inside(pa) || !inside(pb)) {
      return PlantIssue{"",
                        "the plant cannot hold its load: the static chamber pressures "
                        "p_a = (a (p_s + p_t) - m g) / (A + a) = " +
                            Num(pa) + " Pa and p_b = p_s + p_t - p_a = " + Num(pb) +
                            " Pa must lie in (tank_pressure, supply_pressure) = (" +
                            Num(p.tank_pressure) + ", " + Num(p.supply_pressure) +
                            ") Pa; check mass, gravity, piston_area, annulus_area and "
                            "supply_pressure"};
    }
    return std::nullopt;
  }

  // Eq. (5) at rest: the control pressure that holds the load must be reachable.
  const double pc = StaticPressure(p, p.supply_pressure);
  if (!(pc > p.tank_pressure && pc < p.supply_pressure)) {
    return PlantIssue{"",
                      "the plant cannot hold its load: the static control pressure "
                      "(a p_s - m g) / A = " +
                          Num(pc) +
                          " Pa is outside (tank_pressure, "
                          "supply_pressure) = (" +
                          Num(p.tank_pressure) + ", " + Num(p.supply_pressure) +
                          ") Pa; check mass, gravity, piston_area, "
                          "annulus_area and supply_pressure"};
  }
  return std::nullopt;
}

std::string PlantIssueText(const PlantIssue& issue, const std::string& file,
                           const std::string& path) {
  const std::string key_path =
      issue.key.empty() ? path : (path.empty() ? issue.key : path + "." + issue.key);
  return (file.empty() ? "" : file + ": ") + (key_path.empty() ? "" : "key '" + key_path + "': ") +
         issue.message;
}

const char* ConfigurationName(Configuration c) {
  return c == Configuration::kFourWay ? "four_way" : "three_way";
}

// Why a key of the other configuration is not read, and what this one calls it.
std::string OtherConfigurationKey(const FieldInfo& f, Configuration plant) {
  std::string m = "is no key of a \"" + std::string(ConfigurationName(plant)) +
                  "\" plant (\"configuration\"); ";
  if (f.name == "dead_volume")
    return m + "did you mean \"dead_volume_a\" and \"dead_volume_b\" (one per chamber)?";
  if (f.name == "leakage")
    return m + "did you mean \"leakage_internal\" (laminar, across the piston A -> B)?";
  if (f.name == "dead_volume_a" || f.name == "dead_volume_b")
    return m +
           "did you mean \"dead_volume\" (the control chamber's), or \"configuration\": "
           "\"four_way\"?";
  if (f.name == "leakage_internal")
    return m +
           "did you mean \"leakage\" (supply to control chamber), or \"configuration\": "
           "\"four_way\"?";
  return m + "it belongs to the \"" +
         ConfigurationName(plant == Configuration::kFourWay ? Configuration::kThreeWay
                                                            : Configuration::kFourWay) +
         "\" configuration";
}

}  // namespace hydtune
