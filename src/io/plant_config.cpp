#include "io/plant_config.h"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <string>

#include "core/errors.h"

namespace hydtune {
namespace {

constexpr const char* kPlantSchema = "hydtune.plant/1";

// Shortest text that reads back to the same double.
std::string Num(double v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

// A required key whose value must be >= 0 (the reader has this only with a default).
double RequiredNonNegative(ObjectReader& r, const std::string& key, Dimension dim) {
  const double v = r.Number(key, dim);
  if (!(v >= 0.0)) {
    const Json& raw = r.json().at(key);
    r.Fail(key, "expected a non-negative " + std::string(DimensionName(dim)) + ", got " +
                    (raw.is_string() ? raw.get<std::string>() : raw.dump()));
  }
  return v;
}

// Range checks on SI values; messages name file, key path, the expected range and the value.
class Checker {
 public:
  Checker(const std::string& file, const std::string& path) : file_(file), path_(path) {}

  [[noreturn]] void Fail(const std::string& key, const std::string& message) const {
    const std::string key_path = path_.empty() ? key : path_ + "." + key;
    throw InputError((file_.empty() ? "" : file_ + ": ") + "key '" + key_path + "': " + message);
  }
  void Positive(const std::string& key, double v, const char* unit) const {
    if (!(std::isfinite(v) && v > 0.0))
      Fail(key, std::string("expected a positive value [") + unit + "]" + Got(v, unit));
  }
  void NonNegative(const std::string& key, double v, const char* unit) const {
    if (!(std::isfinite(v) && v >= 0.0))
      Fail(key, std::string("expected a non-negative value [") + unit + "]" + Got(v, unit));
  }
  void Finite(const std::string& key, double v, const char* unit) const {
    if (!std::isfinite(v))
      Fail(key, std::string("expected a finite value [") + unit + "]" + Got(v, unit));
  }
  // v < bound, where bound is the value of key `bound_key`.
  void Below(const std::string& key, double v, const std::string& bound_key, double bound,
             const char* unit) const {
    if (!(std::isfinite(v) && v < bound)) {
      Fail(key,
           "expected a value below " + bound_key + " = " + Num(bound) + " " + unit + Got(v, unit));
    }
  }
  static std::string Got(double v, const char* unit) { return ", got " + Num(v) + " " + unit; }

 private:
  const std::string& file_;
  const std::string& path_;
};

}  // namespace

PlantConfig PlantFromJson(const Json& j, const std::string& file, const std::string& path) {
  const PlantParams<double> def;
  PlantConfig out;
  PlantParams<double>& p = out.params;
  ObjectReader r(j, file, path);

  r.RequireSchema(kPlantSchema);
  out.name = r.String("name");
  r.String("description", "");

  p.piston_area = r.Positive("piston_area", Dimension::kArea);
  p.annulus_area = r.Positive("annulus_area", Dimension::kArea);
  p.retracted_length = RequiredNonNegative(r, "retracted_length", Dimension::kLength);
  p.stroke = r.Positive("stroke", Dimension::kLength);
  p.dead_volume = r.NonNegative("dead_volume", Dimension::kVolume, def.dead_volume);
  p.supply_pressure = r.Positive("supply_pressure", Dimension::kPressure);
  p.tank_pressure = r.Number("tank_pressure", Dimension::kPressure, def.tank_pressure);
  p.bulk_modulus = r.Positive("bulk_modulus", Dimension::kPressure);
  // m^2/(s sqrt(Pa)) and m^3/(s Pa) have no unit strings: plain SI numbers. Or c from a valve
  // datasheet: rated flow Q_N through one metering edge opened by x_N at a drop of dp_N across
  // that edge, so Q_N = c x_N sqrt(dp_N) by eq. (3) outside the underlap.
  if (const Json* fc = r.OptionalRaw("flow_coefficient"); fc && fc->is_object()) {
    ObjectReader d = r.Object("flow_coefficient");
    const double qn = d.Positive("rated_flow", Dimension::kFlow);
    const double dpn = d.Positive("rated_pressure_drop", Dimension::kPressure);
    const double xn = d.Positive("rated_opening", Dimension::kLength);
    d.Finish();
    p.flow_coefficient = qn / (xn * std::sqrt(dpn));
    char note[256];
    std::snprintf(note, sizeof note,
                  "flow_coefficient from the valve datasheet: c = Q_N / (x_N sqrt(dp_N)) = "
                  "%.6g m^3/s / (%.6g m x sqrt(%.6g Pa)) = %.6g m^2/(s sqrt(Pa)); dp_N is the "
                  "drop across one metering edge (half a 4-way valve's total rated drop)",
                  qn, xn, dpn, p.flow_coefficient);
    out.notes.push_back(note);
  } else {
    p.flow_coefficient = r.Positive("flow_coefficient", Dimension::kDimensionless);
  }
  p.underlap = RequiredNonNegative(r, "underlap", Dimension::kLength);
  p.leakage = r.NonNegative("leakage", Dimension::kDimensionless, def.leakage);
  p.mass = r.Positive("mass", Dimension::kMass);
  p.gravity = r.Number("gravity", Dimension::kAcceleration, def.gravity);
  p.laminar_pressure = r.Positive("laminar_pressure", Dimension::kPressure, def.laminar_pressure);
  p.cavitation_pressure =
      r.Number("cavitation_pressure", Dimension::kPressure, def.cavitation_pressure);
  p.cavitation_width = r.Positive("cavitation_width", Dimension::kPressure, def.cavitation_width);

  {
    ObjectReader v = r.Object("valve");
    p.valve.natural_frequency = v.Positive("natural_frequency", Dimension::kFrequency);
    p.valve.damping = v.Positive("damping", Dimension::kDimensionless);
    p.valve.spool_limit = v.Positive("spool_limit", Dimension::kLength);
    p.valve.delay = v.NonNegative("delay", Dimension::kTime, def.valve.delay);
    v.Finish();
  }
  {
    ObjectReader f = r.Object("friction");
    const auto& d = def.friction;
    p.friction.viscous = RequiredNonNegative(f, "viscous", Dimension::kViscousFriction);
    p.friction.coulomb = f.NonNegative("coulomb", Dimension::kForce, d.coulomb);
    p.friction.stribeck = f.NonNegative("stribeck", Dimension::kForce, d.stribeck);
    p.friction.stribeck_velocity =
        f.Positive("stribeck_velocity", Dimension::kVelocity, d.stribeck_velocity);
    p.friction.smoothing_velocity =
        f.Positive("smoothing_velocity", Dimension::kVelocity, d.smoothing_velocity);
    f.Finish();
  }
  if (auto e = r.OptionalObject("end_stops")) {
    const auto& d = def.end_stops;
    p.end_stops.modelled = e->Bool("modelled", d.modelled);
    // N/m has no unit string: a plain SI number.
    p.end_stops.stiffness = e->NonNegative("stiffness", Dimension::kDimensionless, d.stiffness);
    p.end_stops.damping = e->NonNegative("damping", Dimension::kViscousFriction, d.damping);
    p.end_stops.cushion = e->NonNegative("cushion", Dimension::kLength, d.cushion);
    e->Finish();
  }
  if (const Json* id = r.OptionalRaw("identification")) {
    if (!id->is_object())
      r.Fail("identification", std::string("expected an object, got ") + id->type_name());
    out.identification = *id;
  }
  r.Finish();

  ValidatePlant(p, file, path);
  return out;
}

void ValidatePlant(const PlantParams<double>& p, const std::string& file, const std::string& path) {
  const Checker c(file, path);
  c.Positive("piston_area", p.piston_area, "m^2");
  c.Positive("annulus_area", p.annulus_area, "m^2");
  c.Below("annulus_area", p.annulus_area, "piston_area", p.piston_area, "m^2");
  c.NonNegative("retracted_length", p.retracted_length, "m");
  c.NonNegative("end_stops.cushion", p.end_stops.cushion, "m");
  c.Positive("stroke", p.stroke, "m");
  if (!(p.stroke > p.end_stops.cushion)) {
    c.Fail("stroke", "expected a value above end_stops.cushion = " + Num(p.end_stops.cushion) +
                         " m" + Checker::Got(p.stroke, "m"));
  }
  c.NonNegative("dead_volume", p.dead_volume, "m^3");
  c.Positive("supply_pressure", p.supply_pressure, "Pa");
  c.Below("tank_pressure", p.tank_pressure, "supply_pressure", p.supply_pressure, "Pa");
  c.Positive("bulk_modulus", p.bulk_modulus, "Pa");
  c.Positive("flow_coefficient", p.flow_coefficient, "m^2/(s sqrt(Pa))");
  c.NonNegative("underlap", p.underlap, "m");
  c.NonNegative("leakage", p.leakage, "m^3/(s Pa)");
  c.Positive("mass", p.mass, "kg");
  c.Finite("gravity", p.gravity, "m/s^2");
  c.Positive("laminar_pressure", p.laminar_pressure, "Pa");
  c.Positive("cavitation_width", p.cavitation_width, "Pa");
  c.Below("cavitation_pressure", p.cavitation_pressure, "tank_pressure", p.tank_pressure, "Pa");
  c.Positive("valve.natural_frequency", p.valve.natural_frequency, "rad/s");
  c.Positive("valve.damping", p.valve.damping, "-");
  c.Positive("valve.spool_limit", p.valve.spool_limit, "m");
  c.NonNegative("valve.delay", p.valve.delay, "s");
  c.NonNegative("friction.viscous", p.friction.viscous, "N s/m");
  c.NonNegative("friction.coulomb", p.friction.coulomb, "N");
  c.NonNegative("friction.stribeck", p.friction.stribeck, "N");
  c.Positive("friction.stribeck_velocity", p.friction.stribeck_velocity, "m/s");
  c.Positive("friction.smoothing_velocity", p.friction.smoothing_velocity, "m/s");
  c.NonNegative("end_stops.stiffness", p.end_stops.stiffness, "N/m");
  c.NonNegative("end_stops.damping", p.end_stops.damping, "N s/m");

  // Eq. (5) at rest: the control pressure that holds the load must be reachable.
  const double pc = StaticPressure(p, p.supply_pressure);
  if (!(pc > p.tank_pressure && pc < p.supply_pressure)) {
    const std::string where =
        (file.empty() ? "" : file + ": ") + (path.empty() ? "" : "key '" + path + "': ");
    throw InputError(where + "the plant cannot hold its load: the static control pressure " +
                     "(a p_s - m g) / A = " + Num(pc) + " Pa is outside (tank_pressure, " +
                     "supply_pressure) = (" + Num(p.tank_pressure) + ", " + Num(p.supply_pressure) +
                     ") Pa; check mass, gravity, piston_area, " +
                     "annulus_area and supply_pressure");
  }
}

Json PlantToJson(const PlantConfig& plant) {
  const PlantParams<double>& p = plant.params;
  // nlohmann::json keeps keys sorted, so "schema" lands in alphabetical place.
  Json j = {
      {"schema", kPlantSchema},
      {"name", plant.name},
      {"piston_area", p.piston_area},
      {"annulus_area", p.annulus_area},
      {"retracted_length", p.retracted_length},
      {"stroke", p.stroke},
      {"dead_volume", p.dead_volume},
      {"supply_pressure", p.supply_pressure},
      {"tank_pressure", p.tank_pressure},
      {"bulk_modulus", p.bulk_modulus},
      {"flow_coefficient", p.flow_coefficient},
      {"underlap", p.underlap},
      {"leakage", p.leakage},
      {"mass", p.mass},
      {"gravity", p.gravity},
      {"laminar_pressure", p.laminar_pressure},
      {"cavitation_pressure", p.cavitation_pressure},
      {"cavitation_width", p.cavitation_width},
      {"valve",
       {{"natural_frequency", p.valve.natural_frequency},
        {"damping", p.valve.damping},
        {"spool_limit", p.valve.spool_limit},
        {"delay", p.valve.delay}}},
      {"friction",
       {{"viscous", p.friction.viscous},
        {"coulomb", p.friction.coulomb},
        {"stribeck", p.friction.stribeck},
        {"stribeck_velocity", p.friction.stribeck_velocity},
        {"smoothing_velocity", p.friction.smoothing_velocity}}},
      {"end_stops",
       {{"modelled", p.end_stops.modelled},
        {"stiffness", p.end_stops.stiffness},
        {"damping", p.end_stops.damping},
        {"cushion", p.end_stops.cushion}}},
  };
  if (plant.identification.is_object()) j["identification"] = plant.identification;
  return j;
}

PlantConfig LoadPlantFile(const std::string& path) {
  PlantConfig plant = PlantFromJson(LoadJsonFile(path), path, "");
  plant.source = path;
  return plant;
}

PlantConfig PlantFromReference(const Json& j, const std::string& base_dir,
                               const std::string& file, const std::string& key) {
  if (j.is_string()) {
    std::string f = j.get<std::string>();
    if (f.empty()) throw InputError(file + ": key '" + key + "': empty plant file path");
    if (f[0] != '/') f = base_dir + "/" + f;
    return LoadPlantFile(f);
  }
  if (j.is_object()) return PlantFromJson(j, file, key);
  throw InputError(file + ": key '" + key + "': expected a plant file path or an inline plant object, got " +
                   j.type_name());
}

}  // namespace hydtune
