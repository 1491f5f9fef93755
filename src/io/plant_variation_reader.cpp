#include "io/plant_variation_reader.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <optional>
#include <stdexcept>
#include <string_view>

#include "core/errors.h"
#include "core/run_variation.h"
#include "hydtune/plant_fields.h"
#include "io/units.h"

namespace hydtune::tune {
namespace {

// "valve_frequency" -> {"valve", "frequency"}: the words of a name, split at '.' and '_'.
std::vector<std::string_view> Words(std::string_view name) {
  std::vector<std::string_view> words;
  while (!name.empty()) {
    const auto end = name.find_first_of("._");
    if (end != 0) words.push_back(name.substr(0, end));
    if (end == std::string_view::npos) break;
    name.remove_prefix(end + 1);
  }
  return words;
}

// The variable field a name most likely means: the nearest spelling, or else the one field whose
// words include all of the name's, which catches a key written without its group or with a word
// left out ("viscous" -> friction.viscous, "valve_frequency" -> valve.natural_frequency).
std::string SuggestVariableField(const std::string& name, Configuration c) {
  const std::vector<std::string>& names = VariableFieldNames(c);
  if (std::string near = NearestName(name, names); !near.empty()) return near;
  const std::vector<std::string_view> words = Words(name);
  std::string found;
  for (const std::string& candidate : names) {
    const std::vector<std::string_view> has = Words(candidate);
    bool all = !words.empty();
    for (std::string_view w : words) all = all && std::find(has.begin(), has.end(), w) != has.end();
    if (!all) continue;
    if (!found.empty()) return "";  // ambiguous
    found = candidate;
  }
  return found;
}

// `name` must be a variable field of a plant of configuration c: InputError at `r`'s key `name`
// otherwise (a field of the other configuration names this plant's).
// `also` ends the list of names in the messages (the run settings of a range).
void RequireVariableField(const ObjectReader& r, const std::string& name, Configuration c,
                          const std::string& also = "") {
  const auto field = FindField(name);
  if (field && field->variable && field->AppliesTo(c)) return;
  std::string list;
  for (const std::string& n : VariableFieldNames(c)) list += (list.empty() ? "" : ", ") + n;
  list += also;
  if (field && !field->AppliesTo(c))
    r.Fail(name, OtherConfigurationKey(*field, c) + " The variable ones of a \"" +
                     ConfigurationName(c) + "\" plant are " + list);
  if (field) {
    r.Fail(name, "not a variable plant parameter; the variable ones (plant-file keys) are " + list);
  }
  const std::string near = SuggestVariableField(name, c);
  r.Fail(name, "unknown plant parameter" +
                   (near.empty() ? std::string() : " (did you mean '" + near + "'?)") +
                   "; the variable ones (plant-file keys) are " + list);
}

// A range's name: a run setting (run_variation.h), or a variable field as RequireVariableField
// wants, whose messages then list the run settings too. Its dimension.
Dimension RequireRangeName(const ObjectReader& r, const std::string& name, Configuration c) {
  if (const auto f = FindRunField(name)) return f->dimension;
  for (const RunFieldInfo& f : RunFields())  // "jitter" for "jitter.amplitude"
    if (f.name.substr(0, name.size() + 1) == name + ".")
      r.Fail(name, "unknown range parameter (did you mean '" + std::string(f.name) + "'?)");
  std::string runs = "; or a run setting:";
  for (const RunFieldInfo& f : RunFields()) runs += " " + std::string(f.name);
  RequireVariableField(r, name, c, runs);
  return FindField(name)->dimension;
}

}  // namespace

PlantParams<double> VaryPlant(const PlantParams<double>& nominal, ObjectReader r) {
  std::vector<FieldScale> scales;
  for (const auto& [name, value] : r.json().items()) {
    RequireVariableField(r, name, nominal.configuration);
    scales.push_back({name, r.Positive(name, Dimension::kDimensionless)});
  }
  r.Finish();
  PlantParams<double> q;
  if (const auto issue = ScalePlant(nominal, scales, &q))
    throw InputError(PlantIssueText(*issue, r.file(), r.path()));
  return q;
}

PlantParams<double> SetPlantFields(const PlantParams<double>& nominal, ObjectReader r) {
  std::vector<FieldValue> values;
  for (const auto& [name, value] : r.json().items()) {
    RequireVariableField(r, name, nominal.configuration);
    values.push_back({name, r.Number(name, FindField(name)->dimension)});
  }
  r.Finish();
  PlantParams<double> q;
  if (const auto issue = SetPlant(nominal, values, &q))
    throw InputError(PlantIssueText(*issue, r.file(), r.path()));
  return q;
}

std::vector<NamedPlant> ReadCornerPlants(const PlantParams<double>& nominal,
                                         ObjectReader& stability, const std::string& key) {
  const Json* cj = stability.OptionalRaw(key);
  if (cj == nullptr) return {};
  if (!cj->is_object()) stability.Fail(key, "expected {parameter: [low, high] scale factors}");
  const ObjectReader corners(*cj, stability.file(), stability.KeyPath(key));
  std::vector<CornerAxis> axes;
  // [low, high]: numbers are factors on the nominal value; quantities with a unit ("60 N")
  // are absolute values, for a nominal 0 that no factor moves.
  for (const auto& [name, v] : cj->items()) {
    const bool factors = v.is_array() && v.size() == 2 && v[0].is_number() && v[1].is_number();
    const bool values = v.is_array() && v.size() == 2 && v[0].is_string() && v[1].is_string();
    if (!factors && !values)
      stability.Fail(key, "'" + name + "': expected [low, high] scale factors, or [low, high] " +
                              "values with units (\"0 N\", \"60 N\")");
    RequireVariableField(corners, name, nominal.configuration);
    if (factors) {
      axes.push_back({name, v[0].get<double>(), v[1].get<double>()});
      for (const double f : {axes.back().low, axes.back().high})
        if (!(f > 0.0))
          corners.Fail(name, "expected a positive dimensionless number, got " + Json(f).dump());
    } else {
      const Dimension dim = FindField(name)->dimension;
      double lh[2];
      for (int i = 0; i < 2; ++i) {
        try {
          lh[i] = ParseQuantity(v[i].get<std::string>(), dim);
        } catch (const std::invalid_argument& e) {
          corners.Fail(name, e.what());
        }
      }
      axes.push_back({name, lh[0], lh[1], true});
    }
  }
  if (axes.size() > 6) stability.Fail(key, "at most 6 parameters (2^6 corners)");
  std::vector<NamedPlant> out;
  if (const auto issue = CornerPlants(nominal, axes, &out))
    throw InputError(PlantIssueText(*issue, stability.file(), corners.path()));
  return out;
}

namespace {

// "-20 %", "+20%", "0 %": the fraction (-0.2, 0.2, 0); nullopt if `text` is not a percentage.
std::optional<double> ParsePercent(const std::string& text) {
  const auto pct = text.find_last_not_of(" \t");
  if (pct == std::string::npos || text[pct] != '%') return std::nullopt;
  const std::string num = text.substr(0, pct);
  const char* begin = num.c_str();
  while (*begin == ' ' || *begin == '\t') ++begin;
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(begin, &end);
  if (end == begin || errno == ERANGE) return std::nullopt;
  for (; *end; ++end)
    if (*end != ' ' && *end != '\t') return std::nullopt;
  if (!std::isfinite(v)) return std::nullopt;
  return v / 100.0;
}

}  // namespace

std::vector<ParameterRange> ReadParameterRanges(const PlantParams<double>& nominal, ObjectReader& r,
                                                const std::string& key) {
  const Json* rj = r.OptionalRaw(key);
  if (rj == nullptr) return {};
  const char* expected =
      "expected [low, high]: percentages of the nominal value (\"-20 %\", \"+20 %\") or values "
      "(numbers in SI, or with units: \"0 N\", \"60 N\")";
  if (!rj->is_object() || rj->empty())
    r.Fail(key, "expected {parameter: [low, high], ...} with at least one parameter");
  const ObjectReader ranges(*rj, r.file(), r.KeyPath(key));
  std::vector<ParameterRange> out;
  for (const auto& [name, v] : rj->items()) {
    const Dimension dimension = RequireRangeName(ranges, name, nominal.configuration);
    if (!v.is_array() || v.size() != 2) ranges.Fail(name, expected);
    ParameterRange range{name, {}, {}};
    RangeBound* bounds[2] = {&range.low, &range.high};
    for (int i = 0; i < 2; ++i) {
      const Json& b = v[i];
      if (b.is_number()) {
        *bounds[i] = {b.get<double>(), false};
      } else if (b.is_string()) {
        const std::string text = b.get<std::string>();
        if (const auto f = ParsePercent(text)) {
          *bounds[i] = {*f, true};
        } else {
          try {
            *bounds[i] = {ParseQuantity(text, dimension), false};
          } catch (const std::invalid_argument& e) {
            ranges.Fail(name, std::string(i == 0 ? "low" : "high") + " bound: " + e.what() +
                                  " (or a percentage of the nominal value, \"-20 %\")");
          }
        }
      } else {
        ranges.Fail(name, expected);
      }
      if (!std::isfinite(bounds[i]->value)) ranges.Fail(name, "expected finite bounds");
    }
    if (auto issue = CheckRange(range, nominal))
      throw InputError(PlantIssueText(*issue, ranges.file(), ranges.path()));
    out.push_back(std::move(range));
  }
  return out;
}

}  // namespace hydtune::tune
