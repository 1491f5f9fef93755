#include "tune/optimize.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <limits>
#include <mutex>
#include <thread>

#include <nlopt.h>

#include "core/backstepping.h"
#include "core/errors.h"
#include "io/controller_reader.h"
#include "io/experiment.h"
#include "io/sha256.h"

namespace hydtune::tune {
namespace {

constexpr double kPenalty = 1e3;     // objective of a candidate that was not simulated
constexpr double kMaxViolation = 10.0;

const std::vector<std::string>& GainKeys(const std::string& type) {
  static const std::vector<std::string> pd = {"kp", "kd"};
  static const std::vector<std::string> bs = {"k1", "k2", "k3", "k4", "k5",
                                              "gamma3", "gamma4", "gamma5"};
  static const std::vector<std::string> ad = {"k1", "k2", "k3", "k4", "k5", "gamma3", "gamma4",
                                              "gamma5", "gamma_theta1", "gamma_theta2"};
  return type == "pd" ? pd : (type == "backstepping" ? bs : ad);
}

}  // namespace

ControllerSpec ControllerSpecFromJson(ObjectReader r, const std::string& default_type,
                                      const PlantParams<double>& plant,
                                      const std::string& base_dir) {
  ControllerSpec s;
  s.path = r.path();
  s.type = r.Choice("type", {"backstepping", "adaptive_backstepping", "pd"}, default_type);
  s.base = r.json();
  s.base.erase("free");
  s.base.erase("stability");
  s.base["type"] = s.type;
  if (auto st = r.OptionalObject("stability")) {
    s.stability_override = st->json();
    ReadStabilityOptions(*st, StabilityOptions{});  // validated now; applied by LoadTune
    st->Finish();
  }
  const auto& keys = GainKeys(s.type);
  if (auto f = r.OptionalObject("free")) {
    for (const auto& [key, val] : f->json().items()) {
      if (std::find(keys.begin(), keys.end(), key) == keys.end()) {
        const std::string near = NearestName(key, keys);
        f->Fail(key, "not a gain of " + s.type + (near.empty() ? "" : " (did you mean '" + near + "'?)"));
      }
      if (!val.is_array() || val.size() != 2 || !val[0].is_number() || !val[1].is_number())
        f->Fail(key, "expected [min, max] (positive numbers)");
      FreeGain g{key, val[0].get<double>(), val[1].get<double>(), 0.0};
      if (!(std::isfinite(g.lo) && std::isfinite(g.hi) && g.lo > 0.0 && g.hi > g.lo &&
            g.lo >= 1e-15 && g.hi <= 1e15))
        f->Fail(key, "expected 1e-15 <= min < max <= 1e15");
      g.initial = std::sqrt(g.lo * g.hi);
      if (s.base.contains(key)) {
        if (!s.base[key].is_number()) r.Fail(key, "a free gain's start must be a plain number");
        g.initial = s.base[key].get<double>();
        if (!(g.initial >= g.lo && g.initial <= g.hi))
          r.Fail(key, "start value outside its free bounds");
      }
      s.free.push_back(g);
      f->Has(key);
    }
    f->Finish();
  }
  if (s.free.empty()) r.Fail("free", "missing: expected at least one free gain with [min, max]");
  // Validate the fixed options once, with the start gains.
  std::vector<double> g0;
  for (const auto& g : s.free) g0.push_back(g.initial);
  ControllerFromJson(ObjectReader(ControllerJson(s, g0), r.file(), r.path()), plant, base_dir);
  return s;
}

namespace {

// Runs fn(i) for i in [0, n) on `threads` threads; results are placed by index, so the outcome
// does not depend on the thread count. The first exception is rethrown after the join.
template <class F>
void ParallelFor(std::size_t n, int threads, const F& fn) {
  const int t = std::max(1, std::min<int>(threads, static_cast<int>(n)));
  if (t == 1) {
    for (std::size_t i = 0; i < n; ++i) fn(i);
    return;
  }
  std::atomic<std::size_t> next{0};
  std::exception_ptr err;
  std::mutex mu;
  auto work = [&] {
    for (std::size_t i; (i = next.fetch_add(1)) < n;) {
      try {
        fn(i);
      } catch (...) {
        std::lock_guard<std::mutex> lock(mu);
        if (!err) err = std::current_exception();
      }
    }
  };
  std::vector<std::thread> pool;
  for (int k = 0; k < t; ++k) pool.emplace_back(work);
  for (auto& th : pool) th.join();
  if (err) std::rethrow_exception(err);
}

double Clamp(double v) {
  if (!std::isfinite(v)) return kMaxViolation;
  return std::clamp(v, -1.0, kMaxViolation);
}

ScenarioResult RunScenario(const TuneConfig& c, const Scenario& s, const Controller& proto) {
  ScenarioResult r;
  r.name = s.name;
  auto k = proto.Clone();
  try {
    const RunTrace tr = SimulateRun(s.plant, *k, s.settings);
    r.metrics = ComputeMetrics(s.name, tr, s.plant, s.settings, s.step);
    r.metrics.controller = k->type();
    // RMS command over the metrics window, for the effort weight.
    const std::size_t cu = tr.Column("u"), ct = tr.Column("t");
    double su = 0.0;
    long nu = 0;
    for (std::size_t i = 0; i < tr.rows(); ++i) {
      const double t = tr.at(i, ct);
      if (t >= r.metrics.window.first && t <= r.metrics.window.second) {
        su += tr.at(i, cu) * tr.at(i, cu);
        ++nu;
      }
    }
    const double u_rms = nu ? std::sqrt(su / nu) : 0.0;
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

// Objective and constraint share one evaluation per point: NLopt asks for both at the same x.
class Evaluator {
 public:
  Evaluator(const TuneConfig& c, const ControllerSpec& s, const TuneOptions& o, TunedController& out,
            long budget, std::chrono::steady_clock::time_point start)
      : c_(c), s_(s), o_(o), out_(out), budget_(budget), start_(start) {}

  const Evaluation& At(const double* x) {
    std::vector<double> lx(x, x + s_.free.size());
    if (has_last_ && lx == last_x_) return last_;
    std::vector<double> g;
    for (double v : lx) g.push_back(std::pow(10.0, v));
    last_ = EvaluateCandidate(c_, s_, g, o_.threads);
    last_x_ = lx;
    has_last_ = true;
    ++out_.evaluations;
    ++stage_evals_;
    if (!last_.feasible) ++out_.infeasible;
    if (last_.feasible && (!out_.best || last_.cost < out_.best->cost)) out_.best = last_;
    if (out_.evaluations == 1 || last_.violation < out_.least_violating.violation ||
        (last_.violation == out_.least_violating.violation &&
         last_.cost < out_.least_violating.cost))
      out_.least_violating = last_;
    if (o_.progress) {
      Progress p;
      p.stage = stage_;
      p.evaluations = done_before_ + stage_evals_;
      p.budget = budget_;
      p.infeasible = out_.infeasible;
      if (out_.best) p.best_feasible_cost = out_.best->cost;
      p.elapsed_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
      p.eta_s = p.evaluations > 0 ? p.elapsed_s * (budget_ - p.evaluations) / p.evaluations : 0.0;
      if (p.eta_s < 0.0) p.eta_s = 0.0;
      o_.progress(p);
    }
    return last_;
  }
  void SetStage(const std::string& s, long done_before) {
    stage_ = s;
    done_before_ = done_before;
    stage_evals_ = 0;
  }
  long stage_evals() const { return stage_evals_; }
  std::exception_ptr error;

 private:
  const TuneConfig& c_;
  const ControllerSpec& s_;
  const TuneOptions& o_;
  TunedController& out_;
  long budget_;
  std::chrono::steady_clock::time_point start_;
  std::string stage_;
  long done_before_ = 0, stage_evals_ = 0;
  bool has_last_ = false;
  std::vector<double> last_x_;
  Evaluation last_;
};

struct Trampoline {
  Evaluator* e;
  nlopt_opt opt;
  const std::atomic<bool>* interrupt;
  bool Interrupted() const { return interrupt && interrupt->load(); }
};

// C trampolines: NLopt has no std::function overload. Exceptions never cross into C: they stop
// the run and are rethrown after nlopt_optimize returns. On a stop the value is `on_stop`
// (finite: NLopt never sees inf or NaN).
double Guarded(void* data, const double* x, double Evaluation::*field, double on_stop) {
  auto* t = static_cast<Trampoline*>(data);
  if (t->Interrupted()) {
    nlopt_force_stop(t->opt);
    return on_stop;
  }
  try {
    return t->e->At(x).*field;
  } catch (...) {
    if (!t->e->error) t->e->error = std::current_exception();
    nlopt_force_stop(t->opt);
    return on_stop;
  }
}
double ObjectiveFn(unsigned, const double* x, double*, void* data) {
  return Guarded(data, x, &Evaluation::cost, kPenalty);
}
double ConstraintFn(unsigned, const double* x, double*, void* data) {
  return Guarded(data, x, &Evaluation::violation, kMaxViolation);
}

// "GN_ISRES", "LN_COBYLA" take the constraint directly; "AUGLAG:<inner>" wraps one that does not.
struct OptHandle {
  nlopt_opt opt = nullptr, inner = nullptr;
  ~OptHandle() {
    if (inner) nlopt_destroy(inner);
    if (opt) nlopt_destroy(opt);
  }
};

void MakeOpt(const std::string& name, unsigned n, OptHandle& h) {
  if (name == "GN_ISRES") {
    h.opt = nlopt_create(NLOPT_GN_ISRES, n);
  } else if (name == "LN_COBYLA") {
    h.opt = nlopt_create(NLOPT_LN_COBYLA, n);
  } else {
    nlopt_algorithm inner;
    if (name == "AUGLAG:GN_CRS2_LM") inner = NLOPT_GN_CRS2_LM;
    else if (name == "AUGLAG:LN_BOBYQA") inner = NLOPT_LN_BOBYQA;
    else if (name == "AUGLAG:LN_SBPLX") inner = NLOPT_LN_SBPLX;
    else throw InputError("unknown algorithm " + name);
    h.opt = nlopt_create(NLOPT_AUGLAG, n);
    h.inner = nlopt_create(inner, n);
    nlopt_set_xtol_abs1(h.inner, 1e-4);
    nlopt_set_ftol_rel(h.inner, 1e-6);
    nlopt_set_local_optimizer(h.opt, h.inner);
  }
  if (!h.opt) throw NumericalError("nlopt_create failed for " + name, 0.0);
}

// Runs one stage from x (log10 gains) and leaves x at the stage's best.
StageResult RunStage(const StageSpec& st, const ControllerSpec& spec, Evaluator& ev,
                     const TuneConfig& c, std::vector<double>& x, double time_left,
                     bool& maxtime_hit, const std::atomic<bool>* interrupt) {
  StageResult r;
  r.algorithm = st.algorithm;
  const unsigned n = static_cast<unsigned>(spec.free.size());
  OptHandle h;
  MakeOpt(st.algorithm, n, h);
  std::vector<double> lb, ub, dx;
  for (const auto& g : spec.free) {
    lb.push_back(std::log10(g.lo));
    ub.push_back(std::log10(g.hi));
    dx.push_back(0.1 * (ub.back() - lb.back()));
  }
  Trampoline t{&ev, h.opt, interrupt};
  nlopt_set_lower_bounds(h.opt, lb.data());
  nlopt_set_upper_bounds(h.opt, ub.data());
  nlopt_set_min_objective(h.opt, ObjectiveFn, &t);
  nlopt_add_inequality_constraint(h.opt, ConstraintFn, &t, 0.0);
  nlopt_set_maxeval(h.opt, static_cast<int>(st.maxeval));
  if (st.population > 0)
    nlopt_set_population(h.inner ? h.inner : h.opt, static_cast<unsigned>(st.population));
  nlopt_set_maxtime(h.opt, std::max(1e-3, time_left));
  nlopt_set_xtol_abs1(h.opt, 1e-5);
  if (st.algorithm[1] == 'N') nlopt_set_initial_step(h.opt, dx.data());
  nlopt_srand(c.seed);  // each stage restarts the generator: deterministic under maxeval
  for (unsigned i = 0; i < n; ++i) x[i] = std::clamp(x[i], lb[i], ub[i]);
  double f = 0.0;
  const nlopt_result res = nlopt_optimize(h.opt, x.data(), &f);
  if (ev.error) std::rethrow_exception(ev.error);
  r.result = nlopt_result_to_string(res);
  r.evaluations = ev.stage_evals();
  if (res == NLOPT_MAXTIME_REACHED) maxtime_hit = true;
  return r;
}

// The log-grid baseline ("GRID"): per-axis counts as equal as possible with a product within
// maxeval (all floor(N^(1/d)), then axes raised one at a time in order while it fits); points
// at the cell centres in log10, so no point sits on a bound. Deterministic, no NLopt.
StageResult RunGrid(const StageSpec& st, const ControllerSpec& spec, Evaluator& ev,
                    const TuneConfig& c, std::chrono::steady_clock::time_point start,
                    bool& maxtime_hit, const std::atomic<bool>* interrupt) {
  StageResult r;
  r.algorithm = st.algorithm;
  const std::size_t d = spec.free.size();
  std::vector<long> m(d, std::max(1L, static_cast<long>(std::floor(
                                          std::pow(static_cast<double>(st.maxeval), 1.0 / d) + 1e-9))));
  auto product = [&] {
    long p = 1;
    for (long v : m) p *= v;
    return p;
  };
  for (bool grew = true; grew;) {
    grew = false;
    for (std::size_t a = 0; a < d; ++a) {
      ++m[a];
      if (product() <= st.maxeval) {
        grew = true;
      } else {
        --m[a];
      }
    }
  }
  const long total = product();
  std::vector<double> x(d);
  r.result = "grid";
  for (long k = 0; k < total; ++k) {
    if (interrupt && interrupt->load()) {
      r.result = "interrupted";
      break;
    }
    if (std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() >=
        c.maxtime) {
      maxtime_hit = true;
      r.result = "maxtime";
      break;
    }
    long rest = k;
    for (std::size_t a = 0; a < d; ++a) {
      const double lo = std::log10(spec.free[a].lo), hi = std::log10(spec.free[a].hi);
      x[a] = lo + (static_cast<double>(rest % m[a]) + 0.5) / m[a] * (hi - lo);
      rest /= m[a];
    }
    ev.At(x.data());
  }
  std::string shape;
  for (std::size_t a = 0; a < d; ++a) {
    if (a) shape += 'x';
    shape += std::to_string(m[a]);
  }
  r.result += " " + shape;
  r.evaluations = ev.stage_evals();
  return r;
}

std::vector<double> Log10(const std::vector<double>& g) {
  std::vector<double> x;
  for (double v : g) x.push_back(std::log10(v));
  return x;
}

TunedController Tune(const TuneConfig& c, const ControllerSpec& spec, const TuneOptions& o,
                     std::chrono::steady_clock::time_point start, long budget, long& done) {
  TunedController out;
  out.spec = spec;
  out.least_violating.violation = std::numeric_limits<double>::infinity();
  Evaluator ev(c, spec, o, out, budget, start);
  std::vector<double> g0;
  for (const auto& g : spec.free) g0.push_back(g.initial);
  std::vector<double> x = Log10(g0);
  for (const StageSpec* st : {&c.global, &c.local}) {
    if (o.interrupt && o.interrupt->load()) {
      out.interrupted = true;
      break;
    }
    if (st->algorithm.empty() || st->maxeval <= 0) continue;
    const double elapsed =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (elapsed >= c.maxtime) {
      out.stopped_by_maxtime = true;
      break;
    }
    ev.SetStage(spec.type + " " + st->algorithm, done);
    // The local stage starts from the best feasible point so far (or the least violating).
    // (Without a global stage, from the start gains.)
    if (st == &c.local && out.evaluations > 0)
      x = Log10(out.best ? out.best->gains : out.least_violating.gains);
    if (st->algorithm == "GRID")
      out.stages.push_back(RunGrid(*st, spec, ev, c, start, out.stopped_by_maxtime, o.interrupt));
    else
      out.stages.push_back(RunStage(*st, spec, ev, c, x, c.maxtime - elapsed,
                                    out.stopped_by_maxtime, o.interrupt));
    done += ev.stage_evals();
  }
  if (o.interrupt && o.interrupt->load()) out.interrupted = true;
  return out;
}

// A margin with no crossing is infinite; JSON has no infinity, so it is written as null.
Json Finite(double v) { return std::isfinite(v) ? Json(v) : Json(nullptr); }

Json StabilityJson(const TuneConfig& c, const StabilityOptions& o,
                   const std::vector<PointReport>& pts) {
  Json j;
  bool pass = true;
  double worst = -std::numeric_limits<double>::infinity();
  Json arr = Json::array();
  for (const auto& p : pts) {
    Json e;
    e["name"] = p.name;
    e["spectral_radius"] = p.spectral_radius;
    e["min_damping"] = p.min_damping;
    e["radius_margin"] = p.radius_margin;
    e["damping_margin"] = p.damping_margin;
    if (p.has_loop) {
      e["gain_margin"] = Finite(p.gain_margin);
      e["phase_margin_deg"] = Finite(p.phase_margin_deg);
      e["delay_margin_s"] = Finite(p.delay_margin_s);
      e["crossover_rad_s"] = p.crossover_rad_s;
      e["modulus_margin"] = p.modulus_margin;
    }
    e["pass"] = p.pass;
    if (!p.error.empty()) e["error"] = p.error;
    arr.push_back(e);
    pass = pass && p.pass;
    worst = std::max(worst, p.violation());
  }
  j["pass"] = pass;
  j["criterion"] = CriterionName(o.criterion);
  j["radius_limit"] = 1.0 - o.margin;
  if (o.criterion != Criterion::kMargins) j["damping_floor"] = o.min_damping;
  if (o.criterion != Criterion::kDamping) {
    j["gain_margin_floor"] = o.min_gain_margin;
    j["delay_margin_floor_s"] = o.min_delay_margin > 0.0 ? o.min_delay_margin : 1.0 / c.sample_rate;
  }
  j["worst_violation"] = worst;
  j["points"] = arr;
  return j;
}

Json CostJson(const Evaluation& e) {
  Json j;
  // The sum of scenario costs, also for an infeasible baseline (whose objective was a penalty).
  double total = 0.0;
  for (const auto& s : e.scenarios) total += s.cost;
  j["total"] = e.scenarios.empty() ? e.cost : total;
  Json arr = Json::array();
  for (const auto& s : e.scenarios) {
    Json o;
    o["name"] = s.name;
    o["cost"] = s.cost;
    o["rms_error_m"] = s.metrics.rms_error_m;
    o["max_error_m"] = s.metrics.max_error_m;
    o["saturation_fraction"] = s.metrics.saturation_fraction;
    o["residual_motion_m"] = s.metrics.residual_motion_m;
    if (s.metrics.force_rms_error_N) o["force_rms_error_N"] = *s.metrics.force_rms_error_N;
    o["violation"] = s.violation;
    if (!s.error.empty()) o["error"] = s.error;
    arr.push_back(o);
  }
  j["scenarios"] = arr;
  return j;
}

Json OptimizerJson(const TunedController& t) {
  Json j;
  j["evaluations"] = t.evaluations;
  j["infeasible"] = t.infeasible;
  j["stopped_by_maxtime"] = t.stopped_by_maxtime;
  j["interrupted"] = t.interrupted;
  Json st = Json::array();
  for (const auto& s : t.stages)
    st.push_back({{"algorithm", s.algorithm}, {"evaluations", s.evaluations}, {"result", s.result}});
  j["stages"] = st;
  return j;
}

}  // namespace

Json ControllerJson(const ControllerSpec& spec, const std::vector<double>& gains) {
  Json j = spec.base;
  for (std::size_t i = 0; i < spec.free.size(); ++i) j[spec.free[i].key] = gains[i];
  return j;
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
      pts[i] = CheckAlongReference(s.plant, proto, *s.settings.reference, s.settings.initial,
                                   s.settings.duration, s.settings.sample_rate, o,
                                   "along " + s.name);
    }
  });
  return pts;
}

Evaluation EvaluateCandidate(const TuneConfig& c, const ControllerSpec& spec,
                             const std::vector<double>& gains, int threads, bool simulate) {
  Evaluation e;
  e.gains = gains;
  const std::string base = DirName(c.file);
  auto proto = ControllerFromJson(ObjectReader(ControllerJson(spec, gains), c.file, spec.path),
                                  c.plant.params, base);
  e.stability = StabilityPoints(c, *proto, spec.stability, threads);
  double v = -1.0;
  for (const auto& p : e.stability) v = std::max(v, p.violation());
  e.violation = v;
  e.cost = kPenalty;
  if (v > 0.0 && !simulate) return e;  // unstable: not worth simulating
  e.scenarios.resize(c.scenarios.size());
  ParallelFor(c.scenarios.size(), threads,
              [&](std::size_t i) { e.scenarios[i] = RunScenario(c, c.scenarios[i], *proto); });
  double cost = 0.0;
  bool all = true;
  for (const auto& s : e.scenarios) {
    cost += s.cost;
    all = all && s.simulated;
    e.violation = std::max(e.violation, s.violation);
  }
  e.cost = all && std::isfinite(cost) && v <= 0.0 ? std::min(cost, kPenalty) : kPenalty;
  e.violation = Clamp(e.violation);
  e.feasible = all && e.violation <= 0.0;
  return e;
}

TuneResult RunTune(const TuneConfig& c, const TuneOptions& o) {
  const auto start = std::chrono::steady_clock::now();
  const long per = (c.global.algorithm.empty() ? 0 : c.global.maxeval) +
                   (c.local.algorithm.empty() ? 0 : c.local.maxeval);
  long done = 0;
  TuneResult r;
  r.controller = Tune(c, c.controller, o, start, 2 * per, done);
  r.pd = Tune(c, c.pd, o, start, 2 * per, done);
  if (r.pd.evaluations == 0) {
    // Interrupted before the baseline was tuned: report it at its starting gains.
    r.pd.spec = c.pd;
    std::vector<double> g0;
    for (const auto& g : c.pd.free) g0.push_back(g.initial);
    r.pd.least_violating = EvaluateCandidate(c, c.pd, g0, o.threads, true);
  }
  return r;
}

Json ControllerFileJson(const TuneConfig& c, const TuneResult& r) {
  if (!r.controller.best)
    throw NumericalError(
        "optimize: no feasible " + c.controller.type + " gains in " +
            std::to_string(r.controller.evaluations) +
            " evaluations (least violation " + std::to_string(r.controller.least_violating.violation) +
            "); widen the bounds or raise maxeval",
        0.0);
  auto block = [&](const TunedController& t) {
    const Evaluation& e0 = t.best ? *t.best : t.least_violating;
    const Evaluation e =
        e0.scenarios.empty() ? EvaluateCandidate(c, t.spec, e0.gains, 1, true) : e0;
    Json ctl = ControllerJson(t.spec, e.gains);
    if (t.spec.type != "pd") {
      // Everything the law needs, explicit: gains, derivative mode, filter, model parameters.
      const BacksteppingGains d;
      const std::pair<const char*, double> defaults[] = {
          {"k1", d.k1}, {"k2", d.k2}, {"k3", d.k3}, {"k4", d.k4}, {"k5", d.k5},
          {"gamma3", d.gamma3}, {"gamma4", d.gamma4}, {"gamma5", d.gamma5}};
      for (const auto& [k, v] : defaults)
        if (!ctl.contains(k)) ctl[k] = v;
      if (!ctl.contains("derivatives")) ctl["derivatives"] = "analytic";
      if (!ctl.contains("flow")) ctl["flow"] = "exact";
      if (!ctl.contains("guard")) ctl["guard"] = 0.02;
      if (!ctl.contains("filter"))
        ctl["filter"] = {{"method", "alpha_beta"}, {"alpha", 0.5}, {"beta", 0.1}};
      const PlantConfig model =
          ctl.contains("model")
              ? PlantFromReference(ctl["model"], DirName(c.file), c.file, t.spec.path + ".model")
              : c.plant;
      ctl["model"] = PlantToJson(model);
    }
    Json b;
    b["controller"] = ctl;
    b["feasible"] = e.feasible;
    b["cost"] = CostJson(e);
    // The final gains' check again, with the loop margins at the valve command reported for
    // every point whatever the criterion (pass/fail is the criterion's, as in the search).
    StabilityOptions report = t.spec.stability;
    report.report_loop = true;
    const auto law = ControllerFromJson(ObjectReader(ControllerJson(t.spec, e.gains), c.file,
                                                     t.spec.path),
                                        c.plant.params, DirName(c.file));
    b["margin"] = StabilityJson(c, t.spec.stability, StabilityPoints(c, *law, report, 1));
    b["optimizer"] = OptimizerJson(t);
    return b;
  };
  Json j;
  j["schema"] = "hydtune.controller/1";
  j["name"] = c.name;
  const Json main = block(r.controller);
  j["controller"] = main["controller"];
  j["feasible"] = main["feasible"];
  j["cost"] = main["cost"];
  j["margin"] = main["margin"];
  j["optimizer"] = main["optimizer"];
  const bool interrupted = r.controller.interrupted || r.pd.interrupted;
  j["complete"] = !interrupted;
  if (interrupted)
    j["incomplete_reason"] = "interrupted (SIGINT) after " +
                             std::to_string(r.controller.evaluations + r.pd.evaluations) +
                             " evaluations: best feasible gains so far";
  j["sample_rate"] = c.sample_rate;
  j["saturation"] = {{"spool_limit", c.plant.params.valve.spool_limit}};
  j["pd_baseline"] = block(r.pd);
  Json prov;
  const std::string tune_name = c.file.substr(c.file.find_last_of('/') + 1);
  prov["tune"] = {{"file", tune_name}, {"sha256", Sha256File(c.file)}};
  if (!c.plant_file.empty())
    prov["plant"] = {{"file", c.plant_file.substr(c.plant_file.find_last_of('/') + 1)},
                     {"sha256", Sha256File(c.plant_file)}};
  else
    prov["plant"] = {{"file", "(inline in " + tune_name + ")"},
                     {"sha256", Sha256Hex(DumpJson(PlantToJson(c.plant)))}};
  prov["hydtune_version"] = HYDTUNE_VERSION;
  prov["seed"] = c.seed;
  j["provenance"] = prov;
  return j;
}

}  // namespace hydtune::tune
