#include "tune/plant_variation_reader.h"

#include <algorithm>
#include <string_view>

#include "core/errors.h"
#include "hydtune/plant_fields.h"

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
std::string SuggestVariableField(const std::string& name) {
  const std::vector<std::string>& names = VariableFieldNames();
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

// `name` must be a variable field: InputError at `r`'s key `name` otherwise.
void RequireVariableField(const ObjectReader& r, const std::string& name) {
  const auto field = FindField(name);
  if (field && field->variable) return;
  std::string list;
  for (const std::string& n : VariableFieldNames()) list += (list.empty() ? "" : ", ") + n;
  if (field) {
    r.Fail(name, "not a variable plant parameter; the variable ones (plant-file keys) are " + list);
  }
  const std::string near = SuggestVariableField(name);
  r.Fail(name, "unknown plant parameter" +
                   (near.empty() ? std::string() : " (did you mean '" + near + "'?)") +
                   "; the variable ones (plant-file keys) are " + list);
}

}  // namespace

PlantParams<double> VaryPlant(const PlantParams<double>& nominal, ObjectReader r) {
  std::vector<FieldScale> scales;
  for (const auto& [name, value] : r.json().items()) {
    RequireVariableField(r, name);
    scales.push_back({name, r.Positive(name, Dimension::kDimensionless)});
  }
  r.Finish();
  PlantParams<double> q;
  if (const auto issue = ScalePlant(nominal, scales, &q))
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
  for (const auto& [name, v] : cj->items()) {
    if (!v.is_array() || v.size() != 2 || !v[0].is_number() || !v[1].is_number())
      stability.Fail(key, "'" + name + "': expected [low, high] scale factors");
    RequireVariableField(corners, name);
    axes.push_back({name, v[0].get<double>(), v[1].get<double>()});
  }
  if (axes.size() > 6) stability.Fail(key, "at most 6 parameters (2^6 corners)");
  for (const CornerAxis& a : axes) {
    for (const double f : {a.low, a.high})
      if (!(f > 0.0))
        corners.Fail(a.name, "expected a positive dimensionless number, got " + Json(f).dump());
  }
  std::vector<NamedPlant> out;
  if (const auto issue = CornerPlants(nominal, axes, &out))
    throw InputError(PlantIssueText(*issue, stability.file(), corners.path()));
  return out;
}

}  // namespace hydtune::tune
