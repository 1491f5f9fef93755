#include "identify/log_check.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <vector>

#include "core/errors.h"
#include "io/units.h"

namespace hydtune {
namespace {

constexpr int kMinRun = 5;            // rows a condition must last (one outlier is noise)
constexpr double kNoiseSigmas = 4.0;  // how far past a limit, in noise sigmas
constexpr int kMinSwings = 6;         // limit to limit, for a limit cycle
constexpr double kSaturated = 0.95;   // of the spool limit

std::string Num(double v) { return ShortNumber(4, v); }

// The measurement noise of y, robust to the condition itself: Rice's k-th differences (as
// DifferenceNoise, k = 1..8, the smallest wins) but each scaled by its median absolute value
// (1.4826 MAD) instead of its RMS, so that a few rows at vacuum or a jump to an end stop do not
// inflate the noise that their threshold is measured in.
double NoiseOf(const std::vector<double>& y) {
  if (y.size() < 20) return 0.0;
  std::vector<double> d = y;
  double best = std::numeric_limits<double>::infinity(), binom = 1.0;  // C(2k, k)
  for (int k = 1; k <= 8 && d.size() > 10; ++k) {
    for (std::size_t i = 0; i + 1 < d.size(); ++i) d[i] = d[i + 1] - d[i];
    d.pop_back();
    binom *= 2.0 * (2.0 * k - 1.0) / k;
    std::vector<double> a(d.size());
    std::transform(d.begin(), d.end(), a.begin(), [](double v) { return std::abs(v); });
    std::nth_element(a.begin(), a.begin() + a.size() / 2, a.end());
    best = std::min(best, 1.4826 * a[a.size() / 2] / std::sqrt(binom));
  }
  return std::isfinite(best) ? best : 0.0;
}

// The first run of at least kMinRun consecutive rows where `bad` holds: its first row and
// length, and the row (in it) where `excess` is largest.
struct Run {
  std::size_t begin = 0, length = 0, worst = 0;
};
std::optional<Run> FirstRun(std::size_t n, const std::function<double(std::size_t)>& excess) {
  Run run;
  double worst = 0.0;
  for (std::size_t k = 0; k <= n; ++k) {
    const double e = k < n ? excess(k) : -1.0;
    if (e > 0.0) {
      if (run.length == 0) {
        run.begin = k;
        worst = -1.0;
      }
      ++run.length;
      if (e > worst) {
        worst = e;
        run.worst = k;
      }
      continue;
    }
    if (run.length >= static_cast<std::size_t>(kMinRun)) {
      // The run may go on after kMinRun rows: report its whole length.
      return run;
    }
    run.length = 0;
  }
  return std::nullopt;
}

std::string Duration(const LogData& log, const Run& r) {
  return std::to_string(r.length) + " rows, to t = " + Num(log.t[r.begin + r.length - 1]) + " s";
}

// One chamber against tank and supply.
void CheckChamber(const LogData& log, const PlantParams<double>& p, const std::vector<double>& pc,
                  const std::string& column, std::vector<LogCondition>* out) {
  const double s = NoiseOf(pc);
  const double floor = std::min(0.0, p.tank_pressure) - kNoiseSigmas * s;
  if (const auto r = FirstRun(pc.size(), [&](std::size_t k) { return floor - pc[k]; })) {
    out->push_back({"cavitates", column, log.t[r->begin],
                    column + " is below " + Num(std::min(0.0, p.tank_pressure)) +
                        " Pa gauge by more than " + Num(kNoiseSigmas) + " noise sigmas (" +
                        Num(s) + " Pa each), lowest " + Num(pc[r->worst]) + " Pa at t = " +
                        Num(log.t[r->worst]) + " s (" + Duration(log, *r) + ")", ""});
  }
  const double sp = log.ps.empty() ? 0.0 : NoiseOf(log.ps);
  const double margin = kNoiseSigmas * std::hypot(s, sp);
  auto supply = [&](std::size_t k) { return log.ps.empty() ? p.supply_pressure : log.ps[k]; };
  if (const auto r = FirstRun(pc.size(),
                              [&](std::size_t k) { return pc[k] - supply(k) - margin; })) {
    out->push_back({"exceeds the supply", column, log.t[r->begin],
                    column + " is above " + (log.ps.empty() ? "the nominal supply" : "ps") +
                        " by more than " + Num(margin) + " Pa (" + Num(kNoiseSigmas) +
                        " sigmas of their noise), highest " + Num(pc[r->worst]) +
                        " Pa against " + Num(supply(r->worst)) + " Pa at t = " +
                        Num(log.t[r->worst]) + " s (" + Duration(log, *r) + ")", ""});
  }
}

void CheckStroke(const LogData& log, const PlantParams<double>& p,
                 std::vector<LogCondition>* out) {
  const double tol = kNoiseSigmas * NoiseOf(log.x);
  const double lo = p.end_stops.cushion + tol, hi = p.stroke - tol;
  auto ext = [&](std::size_t k) { return log.x[k] - p.retracted_length; };
  if (const auto r = FirstRun(log.rows(), [&](std::size_t k) { return lo - ext(k); }))
    out->push_back({"hits the retracted end stop", "x", log.t[r->begin],
                    "x - L = " + Num(ext(r->worst)) + " m at t = " + Num(log.t[r->worst]) +
                        " s, within " + Num(tol) + " m (4 noise sigmas) of the cushion " +
                        Num(p.end_stops.cushion) + " m or past it (" + Duration(log, *r) + ")",
                    ""});
  if (const auto r = FirstRun(log.rows(), [&](std::size_t k) { return ext(k) - hi; }))
    out->push_back({"hits the extended end stop", "x", log.t[r->begin],
                    "x - L = " + Num(ext(r->worst)) + " m at t = " + Num(log.t[r->worst]) +
                        " s, within " + Num(tol) + " m (4 noise sigmas) of the stroke " +
                        Num(p.stroke) + " m or past it (" + Duration(log, *r) + ")", ""});
}

// The times at which the command reaches one spool limit after the other.
std::vector<double> Swings(const LogData& log, double lim) {
  std::vector<double> out;
  int side = 0;
  for (std::size_t k = 0; k < log.rows(); ++k) {
    const int s = log.u[k] >= lim ? 1 : log.u[k] <= -lim ? -1 : 0;
    if (s == 0 || s == side) continue;
    if (side != 0) out.push_back(log.t[k]);
    side = s;
  }
  return out;
}

// Swings of the command from one spool limit to the other that go on to the end of the log:
// at least kMinSwings in its last quarter (at least 0.5 s), the last within two half-periods of
// the end. The oscillation is dated from the first swing of the unbroken chain that ends there.
void CheckLimitCycle(const LogData& log, const PlantParams<double>& p,
                     std::vector<LogCondition>* out) {
  if (log.rows() < 20) return;
  const std::vector<double> sw = Swings(log, kSaturated * p.valve.spool_limit);
  const double t_end = log.t.back();
  const double t0 = t_end - std::max(0.5, 0.25 * (t_end - log.t.front()));
  const auto in_tail = std::count_if(sw.begin(), sw.end(), [&](double t) { return t >= t0; });
  if (in_tail < kMinSwings) return;
  const double half = (sw.back() - sw[sw.size() - in_tail]) / static_cast<double>(in_tail - 1);
  if (t_end - sw.back() > 2.0 * half + 1e-9) return;
  std::size_t first = sw.size() - 1;
  while (first > 0 && sw[first] - sw[first - 1] <= 3.0 * half) --first;
  out->push_back({"limit-cycles", "u", sw[first],
                  "the command swings between the spool limits (+-" + Num(p.valve.spool_limit) +
                      " m) " + std::to_string(sw.size() - first) + " times from t = " +
                      Num(sw[first]) + " s to the end, about " + Num(0.5 / half) +
                      " Hz: the loop oscillates on the valve's saturation", ""});
}

}  // namespace

std::optional<LogCondition> FindLogCondition(const LogData& log,
                                             const PlantParams<double>& plant) {
  std::vector<LogCondition> found;
  if (plant.configuration == Configuration::kFourWay) {
    CheckChamber(log, plant, log.pa, "pa", &found);
    CheckChamber(log, plant, log.pb, "pb", &found);
  } else {
    CheckChamber(log, plant, log.pc, "pc", &found);
  }
  CheckStroke(log, plant, &found);
  CheckLimitCycle(log, plant, &found);
  if (found.empty()) return std::nullopt;
  std::stable_sort(found.begin(), found.end(),
                   [](const LogCondition& a, const LogCondition& b) { return a.t < b.t; });
  LogCondition c = found.front();
  for (std::size_t i = 1; i < found.size(); ++i)
    c.also += (c.also.empty() ? "" : "; ") + found[i].condition + " (column " + found[i].column +
              ", from t = " + Num(found[i].t) + " s)";
  return c;
}

void CheckLogConditions(const LogData& log, const PlantParams<double>& plant) {
  const auto c = FindLogCondition(log, plant);
  if (!c) return;
  throw InputError("identify: " + log.path + ": the log " + c->condition + " (column " +
                   c->column + ", from t = " + Num(c->t) + " s): " + c->detail +
                   ". The model is not valid there, so the fit would fail or bend its "
                   "parameters to it; identify a log (or the part of one, before t = " +
                   Num(c->t) + " s) without it" +
                   (c->also.empty() ? std::string() : ". The log also " + c->also));
}

}  // namespace hydtune
