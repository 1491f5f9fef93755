#include "io/tune_csv.h"

#include <cmath>
#include <cstdio>

namespace hydtune::tune {
namespace {

// A number for the CSV: %.12g, inf as "inf", NaN (missing) as an empty field.
std::string Field(double v) {
  if (std::isnan(v)) return "";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.12g", v);
  return buf;
}

void ConvergenceRows(const ConvergenceSeries& s, std::string* out) {
  char buf[64];
  for (const ConvergencePoint& p : s.points) {
    std::snprintf(buf, sizeof buf, ",%ld,%.12g\n", p.evaluation, p.cost);
    *out += s.search + buf;
  }
  // The closing row: the search's last evaluation, and its own best then (none: empty).
  if (s.points.empty() || s.points.back().evaluation < s.evaluations) {
    if (!s.points.empty())
      std::snprintf(buf, sizeof buf, ",%ld,%.12g\n", s.evaluations, s.points.back().cost);
    else
      std::snprintf(buf, sizeof buf, ",%ld,\n", s.evaluations);
    *out += s.search + buf;
  }
}

}  // namespace

std::string ParetoCsv(const std::vector<ParetoRow>& rows) {
  std::string out = "min_delay_margin_s,feasible,cost,delay_margin_s,gain_margin,evaluations\n";
  for (const ParetoRow& row : rows)
    out += Field(row.min_delay_margin) + "," + (row.feasible ? "1" : "0") + "," + Field(row.cost) +
           "," + Field(row.delay_margin_s) + "," + Field(row.gain_margin) + "," +
           std::to_string(row.evaluations) + "\n";
  return out;
}

std::string ConvergenceCsv(const std::vector<ConvergenceSeries>& searches) {
  std::string out = "search,evaluation,best_feasible_cost\n";
  for (const ConvergenceSeries& s : searches) ConvergenceRows(s, &out);
  return out;
}

}  // namespace hydtune::tune
