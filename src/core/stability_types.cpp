#include "core/stability_types.h"

#include <algorithm>
#include <cmath>

namespace hydtune::tune {
namespace {

// A point that failed to linearise, or whose margins are not finite: the optimizer's largest
// violation.
constexpr double kFailViolation = 10.0;

}  // namespace

double PointReport::violation() const {
  if (!error.empty()) return kFailViolation;
  double v = -radius_margin;
  if (criterion != Criterion::kMargins) v = std::max(v, -damping_margin);
  if (criterion != Criterion::kDamping)
    v = std::max({v, -gain_margin_margin, -delay_margin_margin});
  if (!std::isfinite(v)) return kFailViolation;
  return std::clamp(v, -1.0, kFailViolation);
}

const char* MarginKindName(MarginKind k) {
  switch (k) {
    case MarginKind::kRest:
      return "rest";
    case MarginKind::kFloquet:
      return "floquet";
    case MarginKind::kFrozenTime:
      return "frozen-time";
  }
  return "?";
}

const char* CriterionName(Criterion c) {
  switch (c) {
    case Criterion::kDamping:
      return "damping";
    case Criterion::kMargins:
      return "margins";
    case Criterion::kBoth:
      return "both";
  }
  return "?";
}

}  // namespace hydtune::tune
