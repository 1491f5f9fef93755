// The search over excitation designs (tune/excite.h): a coarse candidate set of frequency
// grids, each design's four amplitudes (three reference sines, the dither's peak) refined by
// NLopt's COBYLA, maximising log det of the Fisher information (D-optimal) with the limits as
// inequality constraints.
#include <nlopt.h>

#include <algorithm>
#include <cstdio>
#include <cmath>
#include <exception>
#include <limits>

#include "core/errors.h"
#include "tune/excite.h"

namespace hydtune::tune {
namespace {

constexpr double kPeriod = 2.0;      // [s]: design frequencies on a 1/kPeriod grid
constexpr double kRamp = 0.5;        // [s]: the fade-in of both signals
constexpr int kDitherLines = 5;      // the dither's components, log-spaced over a factor 3
constexpr int kRefined = 3;          // candidates refined after the screening
constexpr int kMaxEvaluations = 20;  // COBYLA's budget per refined candidate
constexpr int kConstraints = 8;
constexpr double kFailed = 1e3;  // objective and constraints of a run that failed

struct Candidate {
  std::vector<double> reference_hz, dither_hz;
};

// Reference bases 0.5, 1, 2 Hz (components x1, x2.5, x6) by dither bands from 10, 20, 40, 80 Hz,
// all snapped to the 0.5 Hz grid so one design period is kPeriod; bands reaching above a quarter
// of the sample rate are left out (at least the lowest is kept, moved below it).
std::vector<Candidate> Candidates(double sample_rate) {
  const double grid = 1.0 / kPeriod, top = 0.25 * sample_rate;
  auto snap = [&](double f) { return std::max(grid, std::round(f / grid) * grid); };
  std::vector<Candidate> out;
  for (double base : {0.5, 1.0, 2.0}) {
    for (double band : {10.0, 20.0, 40.0, 80.0}) {
      if (3.0 * band > top && band != 10.0) continue;
      const double lo = std::min(band, top / 3.0);
      Candidate c;
      for (double m : {1.0, 2.5, 6.0}) c.reference_hz.push_back(snap(base * m));
      for (int k = 0; k < kDitherLines; ++k)
        c.dither_hz.push_back(snap(lo * std::pow(3.0, k / double(kDitherLines - 1))));
      out.push_back(std::move(c));
    }
  }
  return out;
}

// x in [0, 1]^4: the three reference amplitudes over max_reference_amplitude, the dither's peak
// over max_dither_amplitude. Schroeder phases in both.
ExcitationDesign MakeDesign(const ExciteSetup& s, const Candidate& c, const double* x) {
  ExcitationDesign d;
  d.ramp_s = kRamp;
  d.offset = 0.5 * (s.limits.min_extension + s.limits.max_extension);
  const std::vector<double> pr = SchroederPhases(3), pd = SchroederPhases(kDitherLines);
  for (int k = 0; k < 3; ++k)
    d.reference.push_back({x[k] * s.limits.max_reference_amplitude, c.reference_hz[k], pr[k]});
  for (int k = 0; k < kDitherLines; ++k) d.dither.push_back({1.0, c.dither_hz[k], pd[k]});
  double peak = 0.0;  // of the unit-amplitude multisine over one period, at the sample instants
  const ExcitationSamples one = SampleDesign({0.0, 1e-9, {}, d.dither, 0.0}, s.sample_rate, kPeriod);
  for (double v : one.dither) peak = std::max(peak, std::abs(v));
  const double a = x[3] * s.limits.max_dither_amplitude / std::max(peak, 1e-12);
  for (SineComponent& k : d.dither) k.amplitude = a;
  d.dither_peak = x[3] * s.limits.max_dither_amplitude;
  return d;
}

// The normalised margins of a check: <= 0 inside every limit, with kReserve to spare (a short
// run's extremes, noise included, fall short of a long run's).
constexpr double kReserve = 0.03;
std::vector<double> Margins(const ExciteSetup& s, const ExcitationCheck& c, const double* x) {
  const ExcitationLimits& l = s.limits;
  const double stroke = s.plant.stroke, spool = s.plant.valve.spool_limit;
  const double span = s.plant.supply_pressure - s.plant.tank_pressure;
  std::vector<double> m = {
      (l.min_extension - c.min_extension) / stroke, (c.max_extension - l.max_extension) / stroke,
      (c.max_spool - l.max_spool) / spool,          (l.min_pressure - c.min_pressure) / span,
      (c.max_pressure - l.max_pressure) / span,     (c.max_error - l.max_error) / stroke,
      (c.error_growth - l.max_error_growth) / l.max_error_growth};
  for (double& v : m) v += kReserve;
  m.push_back(x[0] + x[1] + x[2] - 1.0);
  return m;
}

struct Scored {
  std::vector<double> x;
  double objective = kFailed;  // -log det, kFailed when the run failed or F is singular
  std::vector<double> margins = std::vector<double>(kConstraints, kFailed);
  double Violation() const {
    double v = 0.0;
    for (double m : margins) v += std::max(m, 0.0);
    return v;
  }
};

// One candidate's search state: the last point evaluated (NLopt asks for the objective and the
// constraints at the same point), the best feasible one, the evaluations.
struct Search {
  Search(const ExciteSetup& setup, const Candidate& candidate) : s(setup), c(candidate) {}
  const ExciteSetup& s;
  const Candidate& c;
  Scored last, best;
  int evaluations = 0;
  nlopt_opt opt = nullptr;
  std::exception_ptr error;

  const Scored& At(const double* x) {
    if (!last.x.empty() && std::equal(last.x.begin(), last.x.end(), x)) return last;
    last = Scored{std::vector<double>(x, x + 4)};
    ++evaluations;
    try {
      const ExciteEvaluation e =
          EvaluateDesign(s, MakeDesign(s, c, x), std::min(s.duration_s, kRamp + kPeriod),
                         Differences::kForward);
      last.margins = Margins(s, e.check, x);
      if (std::isfinite(e.log_det)) last.objective = -e.log_det;
    } catch (const NumericalError&) {
      // a design the closed loop does not survive: infeasible, the search goes on
    }
    if (last.Violation() == 0.0 && (best.x.empty() || best.Violation() > 0.0 ||
                                    last.objective < best.objective))
      best = last;
    else if (best.x.empty() || (best.Violation() > 0.0 && last.Violation() < best.Violation()))
      best = last;
    return last;
  }
};

double ObjectiveFn(unsigned, const double* x, double*, void* data) {
  auto* t = static_cast<Search*>(data);
  try {
    return t->At(x).objective;
  } catch (...) {
    if (!t->error) t->error = std::current_exception();
    nlopt_force_stop(t->opt);
    return kFailed;
  }
}

void ConstraintsFn(unsigned m, double* out, unsigned, const double* x, double*, void* data) {
  auto* t = static_cast<Search*>(data);
  try {
    const Scored& sc = t->At(x);
    std::copy(sc.margins.begin(), sc.margins.begin() + m, out);
  } catch (...) {
    if (!t->error) t->error = std::current_exception();
    nlopt_force_stop(t->opt);
    std::fill(out, out + m, kFailed);
  }
}

// COBYLA from x0 within [0, 1]^4; the best point it met (feasible first).
Scored Refine(const ExciteSetup& s, const Candidate& c, const std::vector<double>& x0,
              int* evaluations) {
  Search t{s, c};
  t.opt = nlopt_create(NLOPT_LN_COBYLA, 4);
  if (!t.opt) throw NumericalError("excite: the optimizer could not be created", 0.0);
  const double lb[4] = {0, 0, 0, 0}, ub[4] = {1, 1, 1, 1}, tol[kConstraints] = {};
  const double step[4] = {0.05, 0.05, 0.05, 0.1};
  nlopt_set_lower_bounds(t.opt, lb);
  nlopt_set_upper_bounds(t.opt, ub);
  nlopt_set_min_objective(t.opt, ObjectiveFn, &t);
  nlopt_add_inequality_mconstraint(t.opt, kConstraints, ConstraintsFn, &t, tol);
  nlopt_set_initial_step(t.opt, step);
  nlopt_set_maxeval(t.opt, kMaxEvaluations);
  nlopt_set_xtol_abs1(t.opt, 1e-3);
  std::vector<double> x = x0;
  double f = 0.0;
  nlopt_optimize(t.opt, x.data(), &f);  // its status: the best point met is what counts
  nlopt_destroy(t.opt);
  if (t.error) std::rethrow_exception(t.error);
  *evaluations += t.evaluations;
  return t.best;
}

}  // namespace

namespace {

ExcitationDesign Scaled(ExcitationDesign d, double f) {
  for (SineComponent& c : d.reference) c.amplitude *= f;
  for (SineComponent& c : d.dither) c.amplitude *= f;
  d.dither_peak *= f;
  return d;
}

std::string Number(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%g", v);
  return b;
}

void Say(const ExciteSetup& s, const std::string& line) {
  if (s.progress) s.progress(line);
}

// The design over the whole duration, played from its samples as simulate plays EXCITE.csv,
// scaled by the first of `scales` whose run keeps the limits (the last if none does), with its
// sigma from central differences.
ExcitationPrediction Predict(const ExciteSetup& s, const ExcitationDesign& d,
                             const std::vector<double>& scales) {
  ExcitationPrediction p;
  for (double f : scales) {
    p.scale = f;
    p.design = Scaled(d, f);
    try {
      if (EvaluateDesign(s, p.design, s.duration_s, Differences::kNone, true).check.feasible())
        break;
    } catch (const NumericalError&) {
      // the loop does not survive this scale (an end stop, say): try the next one
    }
  }
  const ExciteEvaluation e = EvaluateDesign(s, p.design, s.duration_s, Differences::kCentral, true);
  p.check = e.check;
  p.sigma = e.sigma;
  p.log_det = e.log_det;
  return p;
}

// The candidates scored at the start point, best first (feasible, then larger log det).
std::vector<std::size_t> Screen(const ExciteSetup& s, const std::vector<Candidate>& cands,
                                const std::vector<double>& x0, int* evaluations) {
  std::vector<Scored> score;
  for (const Candidate& c : cands) {
    Search t{s, c};
    score.push_back(t.At(x0.data()));
    *evaluations += t.evaluations;
  }
  std::vector<std::size_t> order(cands.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    const double va = score[a].Violation(), vb = score[b].Violation();
    return va != vb ? va < vb : score[a].objective < score[b].objective;
  });
  return order;
}

}  // namespace

ExcitationRecord DesignExcitation(const ExciteSetup& s) {
  ExcitationRecord r;
  r.free = s.free;
  r.limits = s.limits;
  const std::vector<Candidate> cands = Candidates(s.sample_rate);
  const std::vector<double> x0 = {0.05, 0.03, 0.01, 0.05};  // the screening's, and a start
  const std::vector<double> kDitherStart = {0.02, 0.02, 0.02, 0.2};  // the other: more dither
  Say(s, "screening " + std::to_string(cands.size()) + " frequency sets");
  const std::vector<std::size_t> order = Screen(s, cands, x0, &r.evaluations);
  Scored best;
  std::size_t winner = order.front();
  for (std::size_t k = 0; k < std::min<std::size_t>(kRefined, order.size()); ++k) {
    Say(s, "refining the amplitudes of frequency set " + std::to_string(k + 1) + " (COBYLA)");
    for (const std::vector<double>& start : {x0, kDitherStart}) {
      const Scored sc = Refine(s, cands[order[k]], start, &r.evaluations);
      const bool better = best.x.empty() || sc.Violation() < best.Violation() ||
                          (sc.Violation() == best.Violation() && sc.objective < best.objective);
      if (better) best = sc, winner = order[k];
    }
  }
  r.method = "D-optimal: " + std::to_string(cands.size()) + " frequency sets screened, the best " +
             std::to_string(kRefined) + " refined by NLopt COBYLA from two starts (" +
             std::to_string(kMaxEvaluations) + " evaluations each) over " +
             Number(kRamp + kPeriod) + " s runs with forward differences; the winner and "
             "the hand-made multisine evaluated over the whole run with central differences";
  Say(s, "checking the design and the hand-made multisine over " + Number(s.duration_s) +
             " s");
  const std::vector<double> down = {1.0, 0.8, 0.64, 0.51, 0.41, 0.33};
  r.designed = Predict(s, MakeDesign(s, cands[winner], best.x.data()), down);
  r.handmade = Predict(s, HandMadeDesign(s, 1.0), {1.0, 0.5, 0.25, 0.12, 0.06, 0.03});
  return r;
}

}  // namespace hydtune::tune
