#include "tune/evaluation.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <exception>
#include <iterator>
#include <mutex>
#include <thread>

#include "core/errors.h"
#include "tune/parallel.h"

namespace hydtune::tune {
namespace {

double Clamp(double v) {
  if (!std::isfinite(v)) return kMaxViolation;
  return std::clamp(v, -1.0, kMaxViolation);
}

// RMS command over the metrics window, for the effort weight.
double RmsCommand(const RunTrace& tr, const RunMetrics& m) {
  const std::size_t cu = tr.Column("u"), ct = tr.Column("t");
  double su = 0.0;
  long nu = 0;
  for (std::size_t i = 0; i < tr.rows(); ++i) {
    const double t = tr.at(i, ct);
    if (t >= m.window.first && t <= m.window.second) {
      su += tr.at(i, cu) * tr.at(i, cu);
      ++nu;
    }
  }
  return nu ? std::sqrt(su / nu) : 0.0;
}

}  // namespace

ScenarioResult RunScenario(const TuneConfig& c, const Scenario& s, const Controller& proto) {
  ScenarioResult r;
  r.name = s.name;
  auto k = proto.Clone();
  try {
    const RunTrace tr = SimulateRun(s.plant, *k, s.settings);
    r.metrics = ComputeMetrics(s.name, tr, s.plant, s.settings, s.step);
    r.metrics.controller = k->type();
    const double u_rms = RmsCommand(tr, r.metrics);
    const auto& m = r.metrics;
    double cost = 1e3 * m.rms_error_m + c.cost.effort * 1e3 * u_rms +
                  c.cost.saturation * m.saturation_fraction +
                  c.cost.force * 1e-3 * m.force_rms_error_N.value_or(0.0);
    r.cost = s.weight * cost;
    double v = std::max(m.saturation_fraction / s.max_saturation - 1.0,
                        m.rms_error_m / s.max_rms_error - 1.0);
    if (s.max_residual_motion) v = std::max(v, m.residual_motion_m / *s.max_residual_motion - 1.0);
    r.violation = Clamp(v);
    if (!std::isfinite(r.cost)) r.violation = kMaxViolation;
    r.simulated = true;
  } catch (const NumericalError& e) {
    r.error = e.what();
    r.violation = kMaxViolation;
  }
  return r;
}

std::vector<double> StartGains(const ControllerSpec& spec) {
  std::vector<double> g;
  for (const FreeGain& f : spec.free) g.push_back(f.initial);
  return g;
}

ControllerConfig CandidateConfig(const ControllerSpec& spec, const std::vector<double>& gains) {
  HYDTUNE_CHECK(gains.size() == spec.free.size(), "one value per free gain");
  ControllerConfig k = spec.base;
  for (std::size_t i = 0; i < spec.free.size(); ++i) {
    double* g = GainByName(k, spec.free[i].key);
    HYDTUNE_CHECK(g != nullptr, "free gain " + spec.free[i].key + " not in " + k.type);
    *g = gains[i];
  }
  return k;
}

std::vector<PointReport> StabilityPoints(const TuneConfig& c, const Controller& proto,
                                         const StabilityOptions& o, int threads) {
  // Equilibria across the stroke at each parameter corner, then along each scenario's
  // reference on its own plant.
  const std::size_t neq = c.corners.size() * c.extensions.size();
  std::vector<PointReport> pts(neq + c.scenarios.size());
  ParallelFor(pts.size(), threads, [&](std::size_t i) {
    if (i < neq) {
      const auto& [cname, plant] = c.corners[i / c.extensions.size()];
      const double ext = c.extensions[i % c.extensions.size()];
      char buf[96];
      std::snprintf(buf, sizeof buf, "rest %.4g m, %s", ext, cname.c_str());
      pts[i] = CheckEquilibrium(plant, proto, ext, c.sample_rate, o, buf);
    } else {
      const Scenario& s = c.scenarios[i - neq];
      if (s.plant.configuration == Configuration::kFourWay)
        pts[i] = CheckAlongReference(s.plant, proto, *s.settings.reference,
                                     s.settings.initial_four_way, s.settings.duration,
                                     s.settings.sample_rate, o, "along " + s.name);
      else
        pts[i] = CheckAlongReference(s.plant, proto, *s.settings.reference, s.settings.initial,
                                     s.settings.duration, s.settings.sample_rate, o,
                                     "along " + s.name);
    }
  });
  return pts;
}

// A NaN violation (a scenario whose metric could not be computed) counts as the worst one:
// std::max alone would drop it and let the candidate pass.
double CombinedViolation(const Evaluation& e) {
  double v = -1.0;
  auto worst = [&v](double x) { v = std::isnan(x) ? kMaxViolation : std::max(v, x); };
  for (const auto& p : e.stability) worst(p.violation());
  for (const auto& s : e.scenarios) worst(s.violation);
  return Clamp(v);
}

Evaluation EvaluateController(const TuneConfig& c, const Controller& proto,
                              const StabilityOptions& o, const std::vector<double>& gains,
                              int threads, bool simulate) {
  Evaluation e;
  e.gains = gains;
  e.stability = StabilityPoints(c, proto, o, threads);
  const double v = CombinedViolation(e);  // the stability points alone, so far
  e.violation = v;
  e.cost = kPenalty;
  if (v > 0.0 && !simulate) return e;  // unstable: not worth simulating
  e.scenarios.resize(c.scenarios.size());
  ParallelFor(c.scenarios.size(), threads,
              [&](std::size_t i) { e.scenarios[i] = RunScenario(c, c.scenarios[i], proto); });
  double cost = 0.0;
  bool all = true;
  for (const auto& s : e.scenarios) {
    cost += s.cost;
    all = all && s.simulated;
  }
  e.cost = all && std::isfinite(cost) && v <= 0.0 ? std::min(cost, kPenalty) : kPenalty;
  e.violation = CombinedViolation(e);
  e.feasible = all && e.violation <= 0.0;
  return e;
}

namespace {

// The requirement of a stable point nearest its floor (or furthest past it): 0 decay rate,
// 1 damping, 2 gain margin, 3 delay margin, among those the point's criterion judges.
int ActiveTerm(const PointReport& p) {
  const double terms[] = {-p.radius_margin,
                          p.criterion != Criterion::kMargins ? -p.damping_margin : -INFINITY,
                          p.criterion != Criterion::kDamping ? -p.gain_margin_margin : -INFINITY,
                          p.criterion != Criterion::kDamping ? -p.delay_margin_margin : -INFINITY};
  return static_cast<int>(std::max_element(std::begin(terms), std::end(terms)) - terms);
}

// "Floquet " or "frozen-time " ahead of a margin along a reference; "" at rest.
const char* KindPrefix(const PointReport& p) {
  switch (p.kind) {
    case MarginKind::kFloquet:
      return "Floquet ";
    case MarginKind::kFrozenTime:
      return "frozen-time ";
    default:
      return "";
  }
}

// A point's active requirement in words, "<what> <value> <relation> the floor <floor>".
std::string TermText(const PointReport& p, const StabilityOptions& o, double sample_rate,
                     const char* relation, int term) {
  char buf[256];
  const double floor_dm = o.min_delay_margin > 0.0 ? o.min_delay_margin : 1.0 / sample_rate;
  switch (term) {
    case 0:
      std::snprintf(buf, sizeof buf, "decay rate %.3g 1/s %s the floor %.3g 1/s", p.decay_rate,
                    relation, o.min_decay_rate);
      break;
    case 1:
      std::snprintf(buf, sizeof buf, "damping %.3g %s the floor %.3g", p.min_damping, relation,
                    o.min_damping);
      break;
    case 2:
      std::snprintf(buf, sizeof buf, "%sgain margin %.3g %s the floor %.3g", KindPrefix(p),
                    p.gain_margin, relation,
                    o.min_gain_margin);
      break;
    default:
      if (p.kind == MarginKind::kFloquet)  // the periodic loop has no single crossover
        std::snprintf(buf, sizeof buf, "Floquet delay margin %.3g ms %s the floor %.3g ms",
                      1e3 * p.delay_margin_s, relation, 1e3 * floor_dm);
      else
        std::snprintf(buf, sizeof buf,
                      "%sdelay margin %.3g ms %s the floor %.3g ms (crossover %.0f "
                      "rad/s)",
                      KindPrefix(p), 1e3 * p.delay_margin_s, relation, 1e3 * floor_dm,
                      p.crossover_rad_s);
  }
  return buf;
}

// An unstable or failed point in words; "" for a stable one.
std::string FailureText(const PointReport& p) {
  if (!p.error.empty()) return p.error;
  if (p.spectral_radius < 1.0) return "";
  char buf[160];
  std::snprintf(buf, sizeof buf, "unstable (spectral radius %.4f, growing at %.3g 1/s)",
                p.spectral_radius, -p.decay_rate);
  return buf;
}

// The relative margin of each requirement a stable point's criterion judges (value / floor - 1;
// +inf for one it does not judge or without a floor), as a person reads "how close".
std::array<double, 4> RelativeMargins(const PointReport& p, const StabilityOptions& o) {
  constexpr double kNone = INFINITY;
  const bool damping = p.criterion != Criterion::kMargins,
             margins = p.criterion != Criterion::kDamping;
  return {o.min_decay_rate > 0.0 ? p.decay_rate / o.min_decay_rate - 1.0 : kNone,
          damping && o.min_damping > 0.0 ? p.min_damping / o.min_damping - 1.0 : kNone,
          margins ? p.gain_margin_margin : kNone, margins ? p.delay_margin_margin : kNone};
}

}  // namespace

std::string LimitingMargin(const std::vector<PointReport>& pts, const StabilityOptions& o,
                           double sample_rate) {
  if (pts.empty()) return "no stability points";
  for (const auto& p : pts) {  // a failed or unstable point is what limits
    const std::string failed = FailureText(p);
    if (!failed.empty()) return "'" + p.name + "': " + failed;
  }
  const PointReport* at = nullptr;
  int term = 0;
  double least = INFINITY;
  for (const auto& p : pts) {
    const std::array<double, 4> m = RelativeMargins(p, o);
    for (int k = 0; k < 4; ++k)
      if (m[k] < least) least = m[k], at = &p, term = k;
  }
  if (!at) return "no requirement with a floor";
  return TermText(*at, o, sample_rate, least < 0.0 ? "below" : "above", term) + " at '" + at->name +
         "'";
}

std::string DescribeViolation(const Evaluation& e, const StabilityOptions& o, double sample_rate) {
  std::string out;
  char buf[512];
  const PointReport* worst = nullptr;
  for (const auto& p : e.stability)
    if (p.violation() > 0.0 && (!worst || p.violation() > worst->violation())) worst = &p;
  if (worst) {
    const std::string failed = FailureText(*worst);
    out +=
        "stability point '" + worst->name + "': " +
        (failed.empty() ? TermText(*worst, o, sample_rate, "below", ActiveTerm(*worst)) : failed);
  }
  const ScenarioResult* ws = nullptr;
  for (const auto& s : e.scenarios)
    if (s.violation > 0.0 && (!ws || s.violation > ws->violation)) ws = &s;
  if (ws) {
    if (!out.empty()) out += "; ";
    if (!ws->error.empty()) {
      out += "scenario '" + ws->name + "': " + ws->error;
    } else {
      const RunMetrics& m = ws->metrics;
      std::snprintf(buf, sizeof buf,
                    "scenario '%s': rms error %.3g m, saturated %.1f %% of the time, residual "
                    "motion %.3g m",
                    ws->name.c_str(), m.rms_error_m, 100.0 * m.saturation_fraction,
                    m.residual_motion_m);
      out += buf;
    }
  }
  return out;
}

Evaluation EvaluateCandidate(const TuneConfig& c, const ControllerSpec& spec,
                             const std::vector<double>& gains, int threads, bool simulate) {
  const auto proto = MakeController(CandidateConfig(spec, gains));
  return EvaluateController(c, *proto, spec.stability, gains, threads, simulate);
}

}  // namespace hydtune::tune
