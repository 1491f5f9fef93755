#include "io/claims.h"

#include <cmath>

#include "core/errors.h"

namespace hydtune {
namespace {

double Lookup(const std::string& ref, const Json& runs, const std::string& file,
              const std::string& id) {
  const auto dot = ref.find('.');
  if (dot == std::string::npos)
    throw InputError(file + ": claim '" + id + "': expected \"run.metric\", got \"" + ref + "\"");
  const std::string run = ref.substr(0, dot);
  const Json* cur = nullptr;
  for (const auto& r : runs)
    if (r.value("name", "") == run) cur = &r;
  if (!cur) throw InputError(file + ": claim '" + id + "': no run named '" + run + "'");
  std::string rest = ref.substr(dot + 1);
  while (true) {
    const auto d = rest.find('.');
    const std::string key = rest.substr(0, d);
    if (!cur->is_object() || !cur->contains(key))
      throw InputError(file + ": claim '" + id + "': run '" + run + "' has no metric '" + key +
                       "'");
    cur = &(*cur)[key];
    if (d == std::string::npos) break;
    rest = rest.substr(d + 1);
  }
  if (cur->is_boolean()) return cur->get<bool>() ? 1.0 : 0.0;
  if (!cur->is_number()) return NAN;  // e.g. a settling time that never settled (null)
  return cur->get<double>();
}

bool Compare(double a, const std::string& op, double b) {
  if (op == "<=") return a <= b;
  if (op == ">=") return a >= b;
  if (op == "<") return a < b;
  return a > b;
}

}  // namespace

std::vector<Claim> ClaimsFromJson(const Json& j, const std::string& file) {
  std::vector<Claim> out;
  if (j.is_null()) return out;
  if (!j.is_array()) throw InputError(file + ": key 'claims': expected an array of claims");
  for (std::size_t i = 0; i < j.size(); ++i) {
    ObjectReader r(j[i], file, "claims[" + std::to_string(i) + "]");
    Claim c;
    c.id = r.String("id");
    c.figure = r.String("figure", "");
    c.text = r.String("claim");
    if (r.Has("value")) {
      c.value = r.String("value");
    } else {
      const Json& ratio = r.Raw("ratio");
      if (!ratio.is_array() || ratio.size() != 2 || !ratio[0].is_string() || !ratio[1].is_string())
        r.Fail("ratio", "expected [\"run.metric\", \"run.metric\"]");
      c.ratio_of = ratio[0];
      c.ratio_to = ratio[1];
    }
    c.op = r.Choice("op", {"<=", ">=", "<", ">"}, "<=");
    c.threshold = r.Number("threshold", Dimension::kDimensionless);
    c.expected_holds = r.Choice("expected", {"holds", "fails"}, "holds") == "holds";
    c.margin = r.NonNegative("margin", Dimension::kDimensionless, c.margin);
    r.Finish();
    out.push_back(c);
  }
  return out;
}

std::vector<ClaimResult> EvaluateClaims(const std::vector<Claim>& claims, const Json& runs,
                                        const std::string& file) {
  std::vector<ClaimResult> out;
  for (const Claim& c : claims) {
    ClaimResult r{c};
    r.measured = c.value.empty() ? Lookup(c.ratio_of, runs, file, c.id) /
                                       Lookup(c.ratio_to, runs, file, c.id)
                                 : Lookup(c.value, runs, file, c.id);
    r.holds = std::isfinite(r.measured) && Compare(r.measured, c.op, c.threshold);
    // Robust: the same verdict with the threshold moved by the margin toward the measured value.
    const bool upper = c.op[0] == '<';
    const double scale = std::abs(c.threshold) > 0.0 ? std::abs(c.threshold) : 1.0;
    const double shifted = c.threshold + (r.holds == upper ? -1.0 : 1.0) * c.margin * scale;
    r.robust = !std::isfinite(r.measured) ? !r.holds
                                          : Compare(r.measured, c.op, shifted) == r.holds;
    out.push_back(r);
  }
  return out;
}

Json ClaimResultsToJson(const std::vector<ClaimResult>& rs) {
  Json a = Json::array();
  for (const auto& r : rs) {
    Json j;
    j["id"] = r.claim.id;
    j["figure"] = r.claim.figure;
    j["claim"] = r.claim.text;
    j["metric"] = r.claim.value.empty() ? r.claim.ratio_of + " / " + r.claim.ratio_to
                                        : r.claim.value;
    j["op"] = r.claim.op;
    j["threshold"] = r.claim.threshold;
    j["measured"] = std::isfinite(r.measured) ? Json(r.measured) : Json(nullptr);
    j["expected"] = r.claim.expected_holds ? "holds" : "fails";
    j["holds"] = r.holds;
    j["as_expected"] = r.holds == r.claim.expected_holds;
    j["robust"] = r.robust;
    a.push_back(j);
  }
  return a;
}

}  // namespace hydtune
