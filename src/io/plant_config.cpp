#include "io/units.h"
#include "io/plant_config.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <cstdio>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "core/errors.h"
#include "hydtune/four_way.h"

namespace hydtune {
namespace {

constexpr const char* kPlantSchema = "hydtune.plant/1";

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

// c from a valve datasheet: rated flow Q_N through one metering edge opened by x_N at a drop of
// dp_N across that edge. Eq. (3) as coded (Flow in plant.h) passes c (x_v + d) sqrt(dp) through
// the supply edge, so Q_N = c (x_N + d) sqrt(dp_N): c needs the underlap d, which the file gives
// after flow_coefficient, so the datasheet is read here and converted once d is known.
// The opening x_N may be left out when the plant's valve gives its rated signal and opening:
// the datasheet's flow is then the one at the rated signal (x_N = valve.rated_opening), or at the
// datasheet's own `rated_signal` (x_N = its share of valve.rated_opening).
struct Datasheet {
  double qn = 0.0, dpn = 0.0, xn = 0.0;
  bool has_xn = false;
  double signal = 0.0;  // the signal rated_flow is quoted at; 0: the rated one
  SignalUnit signal_unit = SignalUnit::kNone;
};

Datasheet ReadDatasheet(ObjectReader& r) {
  ObjectReader d = r.Object("flow_coefficient");
  Datasheet s;
  s.qn = d.Positive("rated_flow", Dimension::kFlow);
  s.dpn = d.Positive("rated_pressure_drop", Dimension::kPressure);
  s.has_xn = d.OptionalRaw("rated_opening") != nullptr;
  if (s.has_xn) s.xn = d.Positive("rated_opening", Dimension::kLength);
  if (d.OptionalRaw("rated_signal") != nullptr) {
    s.signal = ReadRatedSignal(d, "rated_signal", &s.signal_unit);
    if (s.has_xn)
      d.Fail("rated_signal", "given with rated_opening: expected one of them, the spool opening or "
                             "the signal at which rated_flow is quoted");
  }
  d.Finish();
  return s;
}

// x_N: the datasheet's rated_opening, else the valve's opening at the datasheet's signal (the
// rated one unless it names another). InputError naming the key when neither is given.
double DatasheetOpening(Datasheet* s, const ValveParams<double>& v, const ObjectReader& r,
                        std::vector<std::string>* notes) {
  if (s->has_xn) return s->xn;
  if (!(v.rated_opening > 0.0)) {
    if (s->signal > 0.0)
      r.Fail("flow_coefficient.rated_signal",
             "needs valve.rated_signal and valve.rated_opening in the plant, which turn the signal "
             "into a spool opening");
    r.Fail("flow_coefficient",
           "expected rated_opening, the spool opening at which rated_flow is quoted (a length, "
           "e.g. \"1 mm\"), or valve.rated_signal and valve.rated_opening in the plant (rated_flow "
           "is then the flow at the rated signal)");
  }
  double share = 1.0;
  if (s->signal > 0.0) {
    if (s->signal_unit != v.signal_unit)
      r.Fail("flow_coefficient.rated_signal",
             std::string("a ") + (s->signal_unit == SignalUnit::kVolt ? "voltage" : "current") +
                 ", but valve.rated_signal is a " +
                 (v.signal_unit == SignalUnit::kVolt ? "voltage" : "current"));
    share = s->signal / v.rated_signal;
  }
  char note[300];
  std::snprintf(note, sizeof note,
                "flow_coefficient's rated opening from the valve: x_N = %.6g x valve.rated_opening "
                "= %.6g m (rated_flow at %.6g %s; valve.rated_signal %.6g %s)",
                share, share * v.rated_opening, share * v.rated_signal,
                SignalUnitSymbol(v.signal_unit), v.rated_signal, SignalUnitSymbol(v.signal_unit));
  notes->push_back(note);
  s->xn = share * v.rated_opening;
  return s->xn;
}

// A four-way plant's datasheet rates the whole valve: Q_N passes P -> A and B -> T, two edges
// in series opened alike, so each edge drops dp_N / 2 and c = Q_N / ((x_N + d) sqrt(dp_N / 2)).
double FlowCoefficientFromDatasheet(const Datasheet& s, double underlap, Configuration config,
                                    std::vector<std::string>* notes) {
  char note[400];
  if (config == Configuration::kFourWay) {
    const double c = s.qn / ((s.xn + underlap) * std::sqrt(0.5 * s.dpn));
    std::snprintf(note, sizeof note,
                  "flow_coefficient from the four-way valve datasheet: c = Q_N / ((x_N + d) "
                  "sqrt(dp_N / 2)) = %.6g m^3/s / ((%.6g m + %.6g m) x sqrt(%.6g Pa / 2)) = %.6g "
                  "m^2/(s sqrt(Pa)); dp_N is the whole valve's rated drop (P -> A and B -> T in "
                  "series, dp_N / 2 per edge), d the underlap",
                  s.qn, s.xn, underlap, s.dpn, c);
    notes->push_back(note);
    return c;
  }
  const double c = s.qn / ((s.xn + underlap) * std::sqrt(s.dpn));
  std::snprintf(note, sizeof note,
                "flow_coefficient from the valve datasheet: c = Q_N / ((x_N + d) sqrt(dp_N)) = "
                "%.6g m^3/s / ((%.6g m + %.6g m) x sqrt(%.6g Pa)) = %.6g m^2/(s sqrt(Pa)); dp_N is "
                "the drop across one metering edge (half a 4-way valve's total rated drop), d the "
                "underlap",
                s.qn, s.xn, underlap, s.dpn, c);
  notes->push_back(note);
  return c;
}

// One field's key, with the bound of the field list checked as it is read (the message quotes
// the value as written, "-700 MPa"). A user's plain number for an angular frequency is refused
// (PlantAuthor).
double ReadScalar(ObjectReader& r, const FieldInfo& f, double default_value, PlantAuthor author) {
  const std::string key(f.leaf());
  if (author == PlantAuthor::kUser && f.dimension == Dimension::kFrequency) {
    const Json* raw = r.OptionalRaw(key);
    if (raw != nullptr && raw->is_number()) {
      const std::string n = raw->dump();
      r.Fail(key, "a plain number (" + n +
                      ") is ambiguous for a frequency: a datasheet quotes "
                      "Hz, the model works in rad/s; write the unit, \"" +
                      n + " Hz\" or \"" + n + " rad/s\"");
    }
  }
  switch (f.bound) {
    case Bound::kPositive:
      return f.required ? r.Positive(key, f.dimension)
                        : r.Positive(key, f.dimension, default_value);
    case Bound::kNonNegative:
      return f.required ? RequiredNonNegative(r, key, f.dimension)
                        : r.NonNegative(key, f.dimension, default_value);
    case Bound::kFinite:
      break;
  }
  return f.required ? r.Number(key, f.dimension) : r.Number(key, f.dimension, default_value);
}

// Both electrical keys or neither (`prefix`: "valve." in a plant, "" in a "valve_signal" block).
void RequireSignalPair(const ObjectReader& o, const ValveSignal& s, const std::string& prefix) {
  if (s.rated_signal > 0.0 && !(s.rated_opening > 0.0))
    o.Fail(prefix + "rated_signal",
           "given without " + prefix +
               "rated_opening: expected the spool opening at the rated signal too (a length, "
               "e.g. \"1 mm\"), which turns a command [m] into the valve's signal");
  if (s.rated_opening > 0.0 && !(s.rated_signal > 0.0))
    o.Fail(prefix + "rated_opening",
           "given without " + prefix +
               "rated_signal: expected the rated signal too (a current or a voltage, e.g. "
               "\"10 mA\" or \"10 V\")");
}

// One scalar field's key. Three have their own form: flow_coefficient may be a valve datasheet
// (kept in `datasheet`, converted once the underlap is known), valve.rated_signal carries its
// unit (a current or a voltage), and the valve's electrical keys are positive when given.
double ReadField(ObjectReader& o, const FieldInfo& f, double default_value, PlantAuthor author,
                 SignalUnit* signal_unit, std::optional<Datasheet>* datasheet) {
  const std::string key(f.leaf());
  if (f.name == "flow_coefficient") {
    const Json* fc = o.OptionalRaw(key);
    if (fc && fc->is_object()) {
      *datasheet = ReadDatasheet(o);
      return default_value;
    }
  }
  if (f.name == "valve.rated_signal")
    return o.OptionalRaw(key) ? ReadRatedSignal(o, key, signal_unit) : default_value;
  if (f.name == "valve.rated_opening") return o.Positive(key, f.dimension, default_value);
  return ReadScalar(o, f, default_value, author);
}

// A group ("valve") is required in the file when one of its fields is.
bool GroupRequired(std::string_view group) {
  bool required = false;
  VisitFieldInfo([&](const FieldInfo& f) { required |= f.group() == group && f.required; });
  return required;
}

// The object a field's key lives in: the plant object, or its group's, opened when the group's
// first field comes and finished (unknown keys refused) when the next group starts.
class GroupReaders {
 public:
  explicit GroupReaders(ObjectReader& top) : top_(top) {}

  // nullptr: the field's group is optional and absent (the field keeps its default).
  ObjectReader* For(const FieldInfo& f) {
    const std::string_view g = f.group();
    if (g.empty()) return &top_;
    if (g != name_) {
      Finish();
      name_ = g;
      const std::string key(g);
      if (GroupRequired(g)) {
        group_.emplace(top_.Object(key));
      } else {
        group_ = top_.OptionalObject(key);
      }
    }
    return group_ ? &*group_ : nullptr;
  }
  void Finish() {
    if (group_) group_->Finish();
    group_.reset();
  }

 private:
  ObjectReader& top_;
  std::string_view name_;
  std::optional<ObjectReader> group_;
};

constexpr const char* kNoCovariance =
    "the plant has no identification covariance (an \"identification\" block with "
    "\"parameters\" and \"correlation\", as `hydtune identify` writes)";

// The covariance in an identification block, or why there is none (the checks, their order and
// their words are those of DrawParameterSamples, which reported them before it was typed).
std::optional<IdentifiedCovariance> ReadCovariance(const Json& id, std::string* reason) {
  const auto none = [&](const std::string& why) {
    *reason = why;
    return std::nullopt;
  };
  if (!id.is_object() || !id.contains("correlation") || !id.contains("parameters"))
    return none(kNoCovariance);
  const Json& corr = id.at("correlation");
  const std::string bad_shape = "identification.correlation: expected {parameters: [...], matrix: [[...]]}";
  if (!corr.contains("parameters") || !corr.at("parameters").is_array() || !corr.contains("matrix"))
    return none(bad_shape);
  IdentifiedCovariance c;
  for (const Json& name : corr.at("parameters")) {
    if (!name.is_string()) return none(bad_shape);
    c.names.push_back(name.get<std::string>());
  }
  const std::size_t n = c.names.size();
  if (n == 0) return none("identification.correlation lists no parameters");
  const Json& params = id.at("parameters");
  const Json& mj = corr.at("matrix");
  c.correlation.resize(n * n);
  for (std::size_t i = 0; i < n; ++i) {
    const std::string& name = c.names[i];
    const Json* pj = params.contains(name) ? &params.at(name) : nullptr;
    if (!pj || !pj->contains("std") || !pj->at("std").is_number() ||
        !(pj->at("std").get<double>() >= 0.0))
      return none("identification.parameters." + name + ".std: expected a number >= 0");
    c.std_dev.push_back(pj->at("std").get<double>());
    if (!mj.is_array() || mj.size() != n || !mj[i].is_array() || mj[i].size() != n) {
      return none("identification.correlation.matrix: expected " + std::to_string(n) + " x " +
                  std::to_string(n) + " numbers");
    }
    for (std::size_t j = 0; j < n; ++j) {
      if (!mj[i][j].is_number())
        return none("identification.correlation.matrix: a null entry (the fit's covariance failed)");
      c.correlation[i * n + j] = mj[i][j].get<double>();
    }
  }
  reason->clear();
  return c;
}

// "5 %" -> 0.05; nullopt if `text` is not a percentage.
std::optional<double> Percent(const std::string& text) {
  const auto last = text.find_last_not_of(" \t");
  if (last == std::string::npos || text[last] != '%') return std::nullopt;
  char* end = nullptr;
  const std::string num = text.substr(0, last);
  const double v = std::strtod(num.c_str(), &end);
  if (end == num.c_str()) return std::nullopt;
  for (; *end; ++end)
    if (*end != ' ' && *end != '\t') return std::nullopt;
  return v / 100.0;
}

// identification.priors into plant->priors, folded into the covariance (see PlantConfig).
void ReadPriors(const ObjectReader& r, PlantConfig* plant) {
  const Json& id = plant->identification;
  if (!id.is_object() || !id.contains("priors")) return;
  const Json& pj = id.at("priors");
  if (!pj.is_object())
    r.Fail("identification.priors", "expected an object {\"mass\": \"5 %\", ...}");
  const bool fitted = id.contains("correlation");
  for (const auto& [name, value] : pj.items()) {
    const std::string key = "identification.priors." + name;
    const PriorSigma ps = ParsePrior(name, value, plant->params);
    if (!ps.error.empty()) r.Fail(key, ps.error);
    if (plant->covariance) {
      const auto& n = plant->covariance->names;
      if (std::find(n.begin(), n.end(), name) != n.end())
        r.Fail(key, "'" + name + "' was fitted: its sigma comes from the identification; a "
                    "prior is for a parameter that was not fitted");
    }
    plant->priors.push_back({name, ps.sigma});
  }
  if (plant->priors.empty()) return;
  // A fit whose covariance failed keeps no covariance: priors alone would drop its parameters'
  // uncertainty without a word.
  if (!plant->covariance && fitted) return;
  IdentifiedCovariance c = plant->covariance.value_or(IdentifiedCovariance{});
  const std::size_t n0 = c.names.size(), n = n0 + plant->priors.size();
  std::vector<double> corr(n * n, 0.0);
  for (std::size_t i = 0; i < n; ++i) corr[i * n + i] = 1.0;
  for (std::size_t i = 0; i < n0; ++i)
    for (std::size_t j = 0; j < n0; ++j) corr[i * n + j] = c.correlation[i * n0 + j];
  for (const auto& [name, sigma] : plant->priors) {
    c.names.push_back(name);
    c.std_dev.push_back(sigma);
  }
  c.correlation = std::move(corr);
  plant->covariance = std::move(c);
  plant->no_covariance_reason.clear();
}

}  // namespace

namespace {
std::optional<PlantIssue> ImplausibleRelation(const PlantParams<double>& p, const std::string& key,
                                              const Json* raw);

// A plant as read from `j`: a field outside its own physical bound or a relation first; then
// what a user would not mean, before the plant as a whole: `supply_pressure: 210` (Pa) is a
// unit slip before it is a load the supply cannot hold.
void ValidateRead(const PlantParams<double>& p, const Json& j, const std::string& file,
                  const std::string& path) {
  const std::optional<PlantIssue> physical = CheckPlant(p);
  if (physical && !physical->key.empty()) {
    // A relation broken by the other field's slip names that one: `supply_pressure: 180` (Pa)
    // below a 2 bar tank is the supply's unit, not the tank's value.
    if (const auto other = ImplausibleRelation(p, physical->key, &j))
      throw InputError(PlantIssueText(*other, file, path));
    throw InputError(PlantIssueText(*physical, file, path));
  }
  if (const auto issue = CheckPlausible(p, &j))
    throw InputError(PlantIssueText(*issue, file, path));
  if (physical) throw InputError(PlantIssueText(*physical, file, path));
}
}  // namespace

PlantConfig PlantFromJson(const Json& j, const std::string& file, const std::string& path,
                          PlantAuthor author) {
  const PlantParams<double> def;
  PlantConfig out;
  ObjectReader r(j, file, path);

  r.RequireSchema(kPlantSchema);
  out.name = r.String("name");
  r.String("description", "");

  // Before the fields: it decides which of them the file has.
  const std::string config = r.Choice("configuration", {"three_way", "four_way"}, "three_way");
  out.params.configuration =
      config == "four_way" ? Configuration::kFourWay : Configuration::kThreeWay;

  GroupReaders groups(r);
  std::optional<Datasheet> datasheet;
  VisitFields(out.params, def, [&](const FieldInfo& f, auto& value, const auto& default_value) {
    ObjectReader* o = groups.For(f);
    if (o == nullptr) return;
    if (!f.AppliesTo(out.params.configuration)) {
      // The other configuration's key: refused with this one's name for it.
      const std::string leaf(f.leaf());
      if (o->json().contains(leaf)) o->Fail(leaf, OtherConfigurationKey(f, out.params.configuration));
      return;
    }
    if constexpr (IsFlag<decltype(value)>) {
      value = o->Bool(std::string(f.leaf()), default_value);
    } else {
      value = ReadField(*o, f, default_value, author, &out.params.valve.signal_unit, &datasheet);
    }
  });
  groups.Finish();
  RequireSignalPair(r, ValveSignalOf(out.params), "valve.");
  if (datasheet) {
    // The underlap is read (it comes after flow_coefficient) but not checked yet: a negative
    // one is refused below by its own bound, whatever c it gave.
    DatasheetOpening(&*datasheet, out.params.valve, r, &out.notes);
    out.params.flow_coefficient = FlowCoefficientFromDatasheet(
        *datasheet, std::max(out.params.underlap, 0.0), out.params.configuration, &out.notes);
  }
  if (const Json* id = r.OptionalRaw("identification")) {
    if (!id->is_object())
      r.Fail("identification", std::string("expected an object, got ") + id->type_name());
    SetIdentification(*id, &out);
  } else {
    SetIdentification(Json(), &out);
  }
  r.Finish();
  ReadPriors(r, &out);

  ValidateRead(out.params, j, file, path);
  return out;
}

namespace {

// What a user may not have meant, per field without a unit to offer instead.
std::string_view PlausibleHint(std::string_view name) {
  if (name == "flow_coefficient")
    return "; it may also be given from the valve datasheet: {\"rated_flow\": \"40 L/min\", "
           "\"rated_pressure_drop\": \"35 bar\", \"rated_opening\": \"1 mm\"}";
  if (name == "leakage" || name == "leakage_internal")
    return "; in m^3/(s Pa): 1 L/min per bar is 1.67e-10";
  if (name == "valve.damping") return "; a ratio: 0.7, not 70 (%)";
  if (name == "end_stops.stiffness") return "; in N/m";
  return "";
}

// The field's value as the file wrote it, or nullptr (a default, or no JSON at hand).
const Json* WrittenValue(const Json* raw, const FieldInfo& f) {
  if (raw == nullptr || !raw->is_object()) return nullptr;
  const Json* o = raw;
  if (!f.group().empty()) {
    const auto g = o->find(std::string(f.group()));
    if (g == o->end() || !g->is_object()) return nullptr;
    o = &*g;
  }
  const auto v = o->find(std::string(f.leaf()));
  return v == o->end() ? nullptr : &*v;
}

// The number and unit of a written value: a JSON number is its text in SI; a string
// "<number> <unit>" its two parts. False for anything else (a datasheet object).
bool SplitWritten(const Json& w, const FieldInfo& f, std::string* number, std::string* unit) {
  if (w.is_number()) {
    *number = w.dump();
    *unit = std::string(f.unit);
    return true;
  }
  if (!w.is_string()) return false;
  const std::string s = w.get<std::string>();
  std::size_t b = s.find_first_not_of(" \t");
  if (b == std::string::npos) return false;
  double ignored = 0.0;
  const char* first = s.data() + b + (s[b] == '+' ? 1 : 0);
  const auto [ptr, ec] = std::from_chars(first, s.data() + s.size(), ignored);
  if (ec != std::errc()) return false;
  *number = std::string(s.data() + b, ptr);
  const std::size_t u = s.find_first_not_of(" \t", ptr - s.data());
  *unit = u == std::string::npos ? "" : s.substr(u, s.find_last_not_of(" \t") + 1 - u);
  return true;
}

// The written number in the field's other units that lands in [lo, hi], nearest the typical
// value; "" if none does.
std::string SuggestUnit(const FieldInfo& f, const std::string& number,
                        const std::string& written_unit, double lo, double hi) {
  std::string best;
  if (f.dimension == Dimension::kSignal) return best;  // "10 V" is no slip for "10 mA"
  double best_distance = INFINITY;
  double written_factor = NAN;
  try {
    written_factor = ParseQuantity("1 " + written_unit, f.dimension);
  } catch (const std::invalid_argument&) {
  }
  // A valve's lengths are in mm or um on every datasheet; "0.004 cm" of underlap is no help.
  const bool valve_length = f.name == "underlap" || f.name == "valve.spool_limit";
  for (const std::string& unit : UnitSymbols(f.dimension)) {
    if (valve_length && unit == "cm") continue;
    try {
      if (ParseQuantity("1 " + unit, f.dimension) == written_factor) continue;
      const double v = ParseQuantity(number + " " + unit, f.dimension);
      if (!(v >= lo && v <= hi) || v == 0.0) continue;
      const double distance = std::fabs(std::log(std::fabs(v) / f.plausible->typical));
      if (distance < best_distance) {
        best_distance = distance;
        best = number + " " + unit;
      }
    } catch (const std::invalid_argument&) {
    }
  }
  return best;
}

std::optional<PlantIssue> Implausible(const FieldInfo& f, double v, double lo, double hi,
                                      const std::string& why, const Json* raw) {
  if (v >= lo && v <= hi) return std::nullopt;
  const std::string unit(f.unit);
  const Json* w = WrittenValue(raw, f);
  std::string number, written_unit, shown = ShortNumber(3, v) + " " + unit;
  const bool split = w != nullptr && SplitWritten(*w, f, &number, &written_unit);
  if (split && w->is_number()) {
    shown = number + (unit == "-" ? "" : " " + unit);
  } else if (split) {
    shown = "\"" + w->get<std::string>() + "\" (" + ShortNumber(3, v) + " " + unit + ")";
  } else if (w != nullptr && w->is_object()) {
    shown = "c = " + ShortNumber(3, v) + " " + unit + " from the datasheet";
  }
  std::string message = shown + " is no plausible " + std::string(f.plausible->what) + " (" +
                        ShortNumber(3, lo) + " to " + ShortNumber(3, hi) + (unit == "-" ? "" : " " + unit) +
                        (why.empty() ? "" : ": " + why) + ")";
  const std::string suggestion = split ? SuggestUnit(f, number, written_unit, lo, hi) : "";
  if (!suggestion.empty()) {
    message += "; did you mean \"" + suggestion + "\"?";
    if (w->is_number()) message += " A plain number is read in SI units (" + unit + ")";
  } else {
    message += PlausibleHint(f.name);
  }
  return PlantIssue{std::string(f.name), message};
}

// The field that `key`'s relation (below or above) compares it with, when that field is
// implausible on its own.
std::optional<PlantIssue> ImplausibleRelation(const PlantParams<double>& p, const std::string& key,
                                              const Json* raw) {
  const std::optional<FieldInfo> f = FindField(key);
  if (!f) return std::nullopt;
  for (const std::string_view other : {f->below, f->above}) {
    const std::optional<FieldInfo> g = other.empty() ? std::nullopt : FindField(other);
    if (!g || !g->plausible) continue;
    if (auto issue =
            Implausible(*g, *ScalarField(p, other), g->plausible->lo, g->plausible->hi, "", raw))
      return issue;
  }
  return std::nullopt;
}

}  // namespace

std::optional<PlausibleSpan> PlausibleSpanOf(const PlantParams<double>& p, std::string_view name) {
  const std::optional<FieldInfo> f = FindField(name);
  if (!f || !f->plausible) return std::nullopt;
  PlausibleSpan s{f->plausible->lo, f->plausible->hi, ""};
  if (name == "dead_volume" || name == "dead_volume_a" || name == "dead_volume_b") {
    // Hoses and the valve block (1 L is metres of hose: a small rig's lines can hold several
    // times its cylinder) and long pipe runs on a big cylinder (10 x its swept volume; the
    // four-way chamber B's is annulus_area * stroke).
    const bool rod_side = name == "dead_volume_b";
    const double swept = (rod_side ? p.annulus_area : p.piston_area) * p.stroke;
    const double cap = 1e-3 + 10.0 * swept;
    if (cap < s.hi) {
      s.hi = cap;
      s.why = std::string("1 L of hoses and valve block + 10 x the swept volume ") +
              (rod_side ? "annulus_area" : "piston_area") + " * stroke = " +
              ShortNumber(3, swept) + " m^3";
    }
  } else if (name == "underlap") {
    // An underlap past the spool's travel leaves the valve open on both edges at every command.
    if (p.valve.spool_limit < s.hi) {
      s.hi = p.valve.spool_limit;
      s.why = "at most valve.spool_limit";
    }
  }
  return s;
}

std::optional<PlantIssue> CheckPlausible(const PlantParams<double>& p, const Json* raw) {
  // Every field against its own range first (the ranges set by other fields trust those).
  std::optional<PlantIssue> issue;
  VisitFields(p, [&](const FieldInfo& f, const auto& v) {
    if constexpr (!IsFlag<decltype(v)>) {
      if (!issue && f.AppliesTo(p.configuration))
        issue = Implausible(f, v, f.plausible->lo, f.plausible->hi, "", raw);
    }
  });
  VisitFields(p, [&](const FieldInfo& f, const auto& v) {
    if constexpr (!IsFlag<decltype(v)>) {
      if (issue || !f.AppliesTo(p.configuration)) return;
      const PlausibleSpan s = *PlausibleSpanOf(p, f.name);
      issue = Implausible(f, v, s.lo, s.hi, s.why, raw);
    }
  });
  return issue;
}

void ValidatePlant(const PlantParams<double>& p, const std::string& file, const std::string& path) {
  if (const auto issue = CheckPlant(p)) throw InputError(PlantIssueText(*issue, file, path));
}

Json PlantToJson(const PlantConfig& plant) {
  // nlohmann::json keeps keys sorted, so "schema" lands in alphabetical place.
  Json j = {{"schema", kPlantSchema}, {"name", plant.name}};
  // A three-way plant is written as before the key existed: the same bytes.
  if (plant.params.configuration != Configuration::kThreeWay)
    j["configuration"] = ConfigurationName(plant.params.configuration);
  VisitFields(plant.params, [&](const FieldInfo& f, const auto& v) {
    if (!f.AppliesTo(plant.params.configuration)) return;
    if constexpr (!IsFlag<decltype(v)>)
      if (f.written_if_nonzero && v == 0.0) return;
    const std::string leaf(f.leaf());
    (f.group().empty() ? j : j[std::string(f.group())])[leaf] = v;
  });
  // A current or a voltage: the number alone would not say which.
  if (const ValveSignal s = ValveSignalOf(plant.params);
      s.unit != SignalUnit::kNone || s.rated_signal != 0.0)
    j["valve"]["rated_signal"] = ValveSignalJson(s)["rated_signal"];
  if (plant.identification.is_object()) j["identification"] = plant.identification;
  return j;
}

const char* SignalUnitSymbol(SignalUnit unit) {
  switch (unit) {
    case SignalUnit::kAmpere:
      return "A";
    case SignalUnit::kVolt:
      return "V";
    case SignalUnit::kNone:
      break;
  }
  return "";
}

double ReadRatedSignal(ObjectReader& o, const std::string& key, SignalUnit* unit) {
  const Json& raw = o.Raw(key);
  if (raw.is_number()) {
    const std::string n = raw.dump();
    o.Fail(key, "a plain number (" + n + ") is ambiguous for a valve's rated signal, a current "
                "or a voltage: write the unit, \"" + n + " mA\" or \"" + n + " V\"");
  }
  if (!raw.is_string())
    o.Fail(key, std::string("expected a current (A, mA) or a voltage (V, mV), e.g. \"10 mA\" "
                            "or \"10 V\", got ") + raw.type_name());
  const std::string text = raw.get<std::string>();
  double v = 0.0;
  try {
    v = ParseQuantity(text, Dimension::kSignal);
  } catch (const std::invalid_argument& e) {
    o.Fail(key, e.what());
  }
  if (!(v > 0.0)) o.Fail(key, "expected a positive current or voltage, got \"" + text + "\"");
  // ParseQuantity took the text: its unit is A, mA, V or mV.
  *unit = text[text.find_last_not_of(" \t\r\n")] == 'V' ? SignalUnit::kVolt : SignalUnit::kAmpere;
  return v;
}

ValveSignal ReadValveSignal(ObjectReader& o) {
  ValveSignal s;
  if (o.OptionalRaw("rated_signal") != nullptr)
    s.rated_signal = ReadRatedSignal(o, "rated_signal", &s.unit);
  s.rated_opening = o.Positive("rated_opening", Dimension::kLength, 0.0);
  RequireSignalPair(o, s, "");
  return s;
}

Json ValveSignalJson(const ValveSignal& s) {
  HYDTUNE_CHECK(s.unit != SignalUnit::kNone && s.rated_signal > 0.0 && s.rated_opening > 0.0,
                "a valve signal without its unit, signal or opening");
  char buf[32];  // the shortest text that reads back to the same double
  const auto end = std::to_chars(buf, buf + sizeof buf, s.rated_signal).ptr;
  return Json{{"rated_opening", s.rated_opening},
              {"rated_signal", std::string(buf, end) + " " + SignalUnitSymbol(s.unit)}};
}

ValveSignal ValveSignalOf(const PlantParams<double>& p) {
  return {p.valve.rated_signal, p.valve.rated_opening, p.valve.signal_unit};
}

Json PlantFileJson(const PlantConfig& plant) {
  Json j = PlantToJson(plant);
  VisitFields(plant.params, [&](const FieldInfo& f, const auto& v) {
    if constexpr (!IsFlag<decltype(v)>) {
      if (f.dimension != Dimension::kFrequency || !f.AppliesTo(plant.params.configuration)) return;
      char buf[32];  // the shortest text that reads back to the same double
      const auto end = std::to_chars(buf, buf + sizeof buf, static_cast<double>(v)).ptr;
      const std::string leaf(f.leaf());
      (f.group().empty() ? j : j[std::string(f.group())])[leaf] =
          std::string(buf, end) + " " + std::string(f.unit);
    }
  });
  return j;
}

void SetIdentification(Json identification, PlantConfig* plant) {
  plant->covariance = ReadCovariance(identification, &plant->no_covariance_reason);
  plant->identification = std::move(identification);
}

PriorSigma ParsePrior(const std::string& name, const Json& value, const PlantParams<double>& p) {
  PriorSigma out;
  const auto f = FindField(name);
  if (!f || !f->variable) {
    out.error = "'" + name + "' is not an uncertain plant parameter (one of the variable fields: "
                "mass, bulk_modulus, valve.natural_frequency, friction.coulomb, ...)";
    return out;
  }
  const double nominal = *ScalarField(p, name);
  if (value.is_number()) {
    out.sigma = value.get<double>();
  } else if (value.is_string()) {
    const std::string text = value.get<std::string>();
    if (const auto pct = Percent(text)) {
      out.sigma = *pct * std::abs(nominal);
      if (nominal == 0.0) {
        out.error = "a percentage of " + name + " = 0 is 0: give the sigma as a quantity (\"10 N\")";
        return out;
      }
    } else {
      try {
        out.sigma = ParseQuantity(text, f->dimension);
      } catch (const std::exception& e) {
        out.error = std::string("expected a sigma: a percentage of the value (\"5 %\") or a "
                                "quantity; ") + e.what();
        return out;
      }
    }
  } else {
    out.error = "expected a sigma: a percentage of the value (\"5 %\"), a quantity or a number";
    return out;
  }
  if (!(out.sigma > 0.0) || !std::isfinite(out.sigma))
    out.error = "expected a positive, finite sigma";
  return out;
}

const IdentifiedCovariance& RequireCovariance(const PlantConfig& plant, const std::string& file,
                                              const std::string& key) {
  if (!plant.covariance) {
    const std::string& why =
        plant.no_covariance_reason.empty() ? kNoCovariance : plant.no_covariance_reason;
    throw InputError(file + ": key '" + key + "': " + why);
  }
  return *plant.covariance;
}

PlantConfig LoadPlantFile(const std::string& path) {
  PlantConfig plant = PlantFromJson(LoadJsonFile(path), path, "", PlantAuthor::kUser);
  plant.source = path;
  return plant;
}

PlantConfig PlantFromReference(const Json& j, const std::string& base_dir, const std::string& file,
                               const std::string& key, PlantAuthor author) {
  if (j.is_string()) {
    std::string f = j.get<std::string>();
    if (f.empty()) throw InputError(file + ": key '" + key + "': empty plant file path");
    if (f[0] != '/') f = base_dir + "/" + f;
    return LoadPlantFile(f);
  }
  if (j.is_object()) return PlantFromJson(j, file, key, author);
  throw InputError(file + ": key '" + key + "': expected a plant file path or an inline plant object, got " +
                   j.type_name());
}

}  // namespace hydtune
