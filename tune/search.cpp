// The search: NLopt stages (a global one, then a local one from the best point so far) or the
// deterministic log grid, over the free gains in log10, with the objective and the constraint
// of each point taken from one evaluation (tune/evaluation.h); and the Pareto sweep over the
// delay-margin floor (RunTune, tune/optimize.h).
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <exception>
#include <limits>

#include <nlopt.h>

#include "core/errors.h"
#include "tune/optimize.h"

namespace hydtune::tune {
namespace {

// Failing drawn plants that a re-search of the Monte Carlo stage must pass as well: each runs
// as in its draw (the same plant, the same noise streams; MonteCarlo).
struct CutGroup {
  std::uint64_t seed = 0;            // the draw's seed
  std::vector<DrawnPlant> plants;
  std::vector<std::size_t> streams;  // each plant's index in the draw
};
using CutSet = std::vector<CutGroup>;  // one group per draw the plants came from

std::vector<double> Log10(const std::vector<double>& g) {
  std::vector<double> x;
  for (double v : g) x.push_back(std::log10(v));
  return x;
}

// Objective and constraint share one evaluation per point: NLopt asks for both at the same x.
class Evaluator {
 public:
  Evaluator(const TuneConfig& c, const ControllerSpec& s, const TuneOptions& o, TunedController& out,
            long budget, std::chrono::steady_clock::time_point start, const CutSet* cuts)
      : c_(c), s_(s), o_(o), out_(out), budget_(budget), start_(start), cuts_(cuts) {}

  const Evaluation& At(const double* x) {
    std::vector<double> lx(x, x + s_.free.size());
    if (has_last_ && lx == last_x_) return last_;
    std::vector<double> g;
    for (double v : lx) g.push_back(std::pow(10.0, v));
    return Record(lx, g);
  }
  // The gains themselves (not through log10 and back): a tune with no stage judges its start.
  const Evaluation& AtGains(const std::vector<double>& g) { return Record(Log10(g), g); }
  void SetStage(const std::string& s, long done_before) {
    stage_ = s;
    done_before_ = done_before;
    stage_evals_ = 0;
  }
  long stage_evals() const { return stage_evals_; }
  std::exception_ptr error;

 private:
  const Evaluation& Record(const std::vector<double>& lx, const std::vector<double>& g) {
    last_ = EvaluateCandidate(c_, s_, g, o_.threads);
    if (cuts_ && !cuts_->empty() && last_.feasible) ApplyCuts(g);
    last_x_ = lx;
    has_last_ = true;
    ++out_.evaluations;
    ++stage_evals_;
    if (!last_.feasible) ++out_.infeasible;
    if (last_.feasible) out_.feasible.push_back({last_.cost, g});
    if (last_.feasible && (!out_.best || last_.cost < out_.best->cost)) {
      out_.best = last_;
      out_.convergence.push_back({out_.evaluations, last_.cost});
    }
    if (out_.evaluations == 1 || last_.violation < out_.least_violating.violation ||
        (last_.violation == out_.least_violating.violation &&
         last_.cost < out_.least_violating.cost))
      out_.least_violating = last_;
    if (o_.progress) o_.progress(Report());
    return last_;
  }

  // A corner-feasible candidate must pass every cut plant too: the constraint is the worst of
  // theirs as well; the objective stays the tune's cost.
  void ApplyCuts(const std::vector<double>& g) {
    const auto law = MakeController(CandidateConfig(s_, g));
    for (const CutGroup& group : *cuts_) {
      const MonteCarloResult m = MonteCarlo(c_, *law, s_.stability, group.plants, group.seed,
                                            o_.threads, {}, group.streams);
      for (const Evaluation& e : m.samples) {
        double v =
            std::isnan(e.violation) ? kMaxViolation : std::clamp(e.violation, -1.0, kMaxViolation);
        if (!e.feasible && v <= 0.0) v = kMaxViolation;
        last_.violation = std::max(last_.violation, v);
        last_.feasible = last_.feasible && e.feasible;
      }
    }
  }

  Progress Report() const {
    Progress p;
    p.stage = stage_;
    p.evaluations = done_before_ + stage_evals_;
    p.budget = budget_;
    p.infeasible = out_.infeasible;
    if (out_.best) p.best_feasible_cost = out_.best->cost;
    p.elapsed_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    p.eta_s = p.evaluations > 0 ? p.elapsed_s * (budget_ - p.evaluations) / p.evaluations : 0.0;
    if (p.eta_s < 0.0) p.eta_s = 0.0;
    return p;
  }

  const TuneConfig& c_;
  const ControllerSpec& s_;
  const TuneOptions& o_;
  TunedController& out_;
  long budget_;
  std::chrono::steady_clock::time_point start_;
  const CutSet* cuts_;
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

// The log grid's per-axis counts: as equal as possible with a product within maxeval (all
// floor(N^(1/d)), then axes raised one at a time in order while it fits).
std::vector<long> GridShape(long maxeval, std::size_t d) {
  std::vector<long> m(d, std::max(1L, static_cast<long>(std::floor(
                                          std::pow(static_cast<double>(maxeval), 1.0 / d) + 1e-9))));
  auto product = [&] {
    long p = 1;
    for (long v : m) p *= v;
    return p;
  };
  for (bool grew = true; grew;) {
    grew = false;
    for (std::size_t a = 0; a < d; ++a) {
      ++m[a];
      if (product() <= maxeval) {
        grew = true;
      } else {
        --m[a];
      }
    }
  }
  return m;
}

// The log-grid baseline ("GRID"): the points of GridShape at the cell centres in log10, so no
// point sits on a bound. Deterministic, no NLopt.
StageResult RunGrid(const StageSpec& st, const ControllerSpec& spec, Evaluator& ev,
                    const TuneConfig& c, std::chrono::steady_clock::time_point start,
                    bool& maxtime_hit, const std::atomic<bool>* interrupt) {
  StageResult r;
  r.algorithm = st.algorithm;
  const std::size_t d = spec.free.size();
  const std::vector<long> m = GridShape(st.maxeval, d);
  long total = 1;
  for (long v : m) total *= v;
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

// One controller's stages. `warm` (the Pareto sweep): a stricter floor's search, whose best
// feasible gains, if any, are the start and the incumbent (feasible under a looser floor, at the
// same cost: only a better feasible point replaces them); without any, the search is the one a
// tune with this floor alone would run (from the spec's start gains). Progress names the stages
// `label` + algorithm.
TunedController Tune(const TuneConfig& c, const ControllerSpec& spec, const TuneOptions& o,
                     std::chrono::steady_clock::time_point start, long budget, long& done,
                     const std::string& label, const TunedController* warm = nullptr,
                     const CutSet* cuts = nullptr) {
  TunedController out;
  out.spec = spec;
  out.least_violating.violation = std::numeric_limits<double>::infinity();
  Evaluator ev(c, spec, o, out, budget, start, cuts);
  std::vector<double> x = Log10(StartGains(spec));
  if (warm && warm->best) {
    out.best = warm->best;
    out.convergence.push_back({0, warm->best->cost});  // the incumbent, before any evaluation
    x = Log10(warm->best->gains);
  }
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
    ev.SetStage(label + " " + st->algorithm, done);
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
  // No stage at all ("global" and "local" both "none"): the start gains, evaluated once, are
  // the result (a tune that only judges given gains, as check does).
  if (out.evaluations == 0 && !out.best && !out.interrupted && !out.stopped_by_maxtime) {
    ev.SetStage(label + " start", done);
    ev.AtGains(StartGains(spec));  // (a warm start has its best already: not this branch)
    done += ev.stage_evals();
  }
  if (o.interrupt && o.interrupt->load()) out.interrupted = true;
  return out;
}

// The chosen point of a sweep: "choose", else the largest floor, else the largest feasible one.
void ChoosePoint(const TuneConfig& c, TuneResult& r) {
  const std::size_t last = r.pareto.size() - 1;
  if (c.pareto->choose) {
    r.chosen = *c.pareto->choose;
    r.chosen_by = "\"choose\" in the tune file";
    return;
  }
  r.chosen = last;
  r.chosen_by = "the default: the largest floor (the most robust)";
  if (r.pareto[last].tuned.best) return;
  for (std::size_t k = last; k-- > 0;) {
    if (r.pareto[k].tuned.best) {
      r.chosen = k;
      r.chosen_by = "the default: the largest floor (" +
                    DelayFloorLabel(r.pareto[last].min_delay_margin) +
                    ") has no feasible gains; the largest floor that has";
      return;
    }
  }
  r.chosen_by += "; no floor has feasible gains";
}

// ---- The Monte Carlo stage ----
// (a) the corner search (Tune) as before; (b) its corner-feasible points, cheapest first, run
// over the search draw (`samples` plants within "ranges", seed `seed`), `candidates` per
// round: the first that meets the fraction wins; else the failing plants of the round (most
// violated first, `cuts` of them) become constraints of a local re-search from the last
// re-search's best (the corner winner in round 1), whose feasible points are the next round's
// candidates, for `rounds` rounds; (c) the winner (else the most passing candidate) on
// `verify_samples` fresh plants (seed `verify_seed`): the pass fraction the file reports.

bool Stop(const TuneOptions& o) { return o.interrupt && o.interrupt->load(); }

// The points of a search, cheapest first (evaluation order among equals), each gains once.
std::vector<FeasiblePoint> Ranked(std::vector<FeasiblePoint> pts) {
  std::stable_sort(pts.begin(), pts.end(),
                   [](const FeasiblePoint& a, const FeasiblePoint& b) { return a.cost < b.cost; });
  std::vector<FeasiblePoint> out;
  for (FeasiblePoint& p : pts) {
    bool seen = false;
    for (const FeasiblePoint& q : out) seen = seen || q.gains == p.gains;
    if (!seen) out.push_back(std::move(p));
  }
  return out;
}

// `gains` of `spec` on `plants` (the same runs as `hydtune check --samples`), with progress.
MonteCarloResult RunPlants(const TuneConfig& c, const ControllerSpec& spec,
                           const std::vector<double>& gains, const std::vector<DrawnPlant>& plants,
                           std::uint64_t seed, const TuneOptions& o, const std::string& stage,
                           std::chrono::steady_clock::time_point start) {
  const auto law = MakeController(CandidateConfig(spec, gains));
  auto progress = [&](std::size_t done, std::size_t total) {
    if (!o.progress) return;
    Progress p;
    p.stage = stage;
    p.evaluations = static_cast<long>(done);
    p.budget = static_cast<long>(total);
    p.elapsed_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    o.progress(p);
  };
  return MonteCarlo(c, *law, spec.stability, plants, seed, o.threads, progress);
}

std::size_t Passed(const MonteCarloResult& r) {
  std::size_t n = 0;
  for (const Evaluation& e : r.samples) n += e.feasible;
  return n;
}

// Round `round`'s candidates from `pool` (those not run yet), each over the search draw, until
// one meets the fraction (m.winner). Returns their runs, in order.
std::vector<MonteCarloResult> CheckCandidates(const TuneConfig& c, const ControllerSpec& spec,
                                              const TuneOptions& o,
                                              const std::vector<DrawnPlant>& plants,
                                              const std::vector<FeasiblePoint>& pool, int round,
                                              const std::string& label,
                                              std::chrono::steady_clock::time_point start,
                                              MonteCarloStage& m) {
  std::vector<MonteCarloResult> runs;
  for (const FeasiblePoint& p : pool) {
    if (static_cast<int>(runs.size()) >= m.spec.candidates || m.winner || Stop(o)) break;
    bool run_before = false;
    for (const McCandidate& k : m.candidates) run_before = run_before || k.gains == p.gains;
    if (run_before) continue;
    runs.push_back(RunPlants(c, spec, p.gains, plants, m.spec.seed, o,
                             label + " MC round " + std::to_string(round), start));
    McCandidate k{round, p.cost, p.gains, Passed(runs.back()), plants.size(), false};
    k.meets = k.passed >= RequiredPasses(m.spec.pass_fraction, k.count);
    m.candidates.push_back(std::move(k));
    if (m.candidates.back().meets) m.winner = m.candidates.size() - 1;
  }
  return runs;
}

// The failing plants of `runs` (over `plants`, drawn with `seed`) not cut yet, most violated
// first (then by index), at most m.spec.cuts of them, added to m.cuts and `cuts` for re-search
// `round`. False if none.
bool AddCuts(const TuneConfig& c, const ControllerSpec& spec, const std::vector<DrawnPlant>& plants,
             std::uint64_t seed, const std::vector<MonteCarloResult>& runs, int round,
             MonteCarloStage& m, CutSet& cuts) {
  auto group = std::find_if(cuts.begin(), cuts.end(), [&](const CutGroup& g) { return g.seed == seed; });
  if (group == cuts.end()) group = cuts.insert(cuts.end(), CutGroup{seed, {}, {}});
  std::vector<McCut> fresh;
  for (const MonteCarloResult& r : runs)
    for (std::size_t k = 0; k < r.samples.size(); ++k) {
      const Evaluation& e = r.samples[k];
      if (e.feasible) continue;
      bool known = std::find(group->streams.begin(), group->streams.end(), k) != group->streams.end();
      for (McCut& f : fresh)
        if (f.sample == k) known = true, f.violation = std::max(f.violation, e.violation);
      if (!known)
        fresh.push_back({round, seed, k, e.violation,
                         DescribeViolation(e, spec.stability, c.sample_rate), plants[k].values});
    }
  std::stable_sort(fresh.begin(), fresh.end(), [](const McCut& a, const McCut& b) {
    return a.violation > b.violation || (a.violation == b.violation && a.sample < b.sample);
  });
  if (fresh.size() > static_cast<std::size_t>(m.spec.cuts)) fresh.resize(m.spec.cuts);
  for (McCut& f : fresh) {
    group->plants.push_back(plants[f.sample]);
    group->streams.push_back(f.sample);
    m.cuts.push_back(std::move(f));
  }
  return !fresh.empty();
}

// One local re-search of `round_maxeval` evaluations from `from`, under the tune's checks and
// every cut plant.
TunedController ReSearch(const TuneConfig& c, const ControllerSpec& spec, const TuneOptions& o,
                         std::chrono::steady_clock::time_point start, long& done,
                         const std::string& label, const std::vector<double>& from,
                         const CutSet& cuts, const MonteCarloSpec& mc) {
  TuneConfig cr = c;
  cr.global = {};
  cr.local.maxeval = mc.round_maxeval;
  if (cr.local.algorithm.empty()) cr.local.algorithm = "LN_COBYLA";
  ControllerSpec s = spec;
  for (std::size_t i = 0; i < s.free.size(); ++i) s.free[i].initial = from[i];
  return Tune(cr, s, o, start, done + mc.round_maxeval, done, label, nullptr, &cuts);
}

// The seed of fresh draw `attempt` (0, 1, ...): verify_seed, then the next seeds, never the
// search draw's.
std::uint64_t VerifySeed(const MonteCarloSpec& mc, int attempt) {
  std::uint64_t seed = mc.verify_seed;
  for (int k = 0; k < attempt; ++k)
    if (++seed == mc.seed) ++seed;
  return seed;
}

// The chosen candidate on verify_samples fresh plants (draw `attempt`); the draw and its run
// are left in *plants and *run for the cuts of a further round.
void Verify(const TuneConfig& c, const ControllerSpec& spec, const TuneOptions& o,
            const std::string& label, std::chrono::steady_clock::time_point start, int attempt,
            MonteCarloStage& m, std::vector<DrawnPlant>* plants, MonteCarloResult* run) {
  const McCandidate& k = m.candidates[m.chosen];
  if (m.spec.verify_samples <= 0 || Stop(o)) {
    m.pass = m.winner.has_value() && m.spec.verify_samples <= 0;
    return;
  }
  if (m.verify) m.earlier_verifies.push_back({m.verify_seed, m.verify_passed, m.verify->count});
  m.verify_seed = VerifySeed(m.spec, attempt);
  *plants = DrawRangeSamples(c.ranges, c.plant.params, m.spec.verify_samples, m.verify_seed,
                             c.file, "ranges");
  *run = RunPlants(c, spec, k.gains, *plants, m.verify_seed, o, label + " MC verify", start);
  m.verify = SummarizeMonteCarlo(*run);
  m.verify_passed = Passed(*run);
  m.verify_worst = run->worst;
  const Evaluation& w = run->samples[run->worst];
  m.verify_worst_why = w.feasible ? "" : DescribeViolation(w, spec.stability, c.sample_rate);
  m.verify_worst_values = (*plants)[run->worst].values;
  m.pass = m.winner.has_value() &&
           m.verify_passed >= RequiredPasses(m.spec.pass_fraction, plants->size());
}

// The winner, else the most passing candidate (the cheapest among equals: the first run).
std::size_t Chosen(const MonteCarloStage& m) {
  if (m.winner) return *m.winner;
  std::size_t best = 0;
  for (std::size_t i = 1; i < m.candidates.size(); ++i) {
    const McCandidate &a = m.candidates[i], &b = m.candidates[best];
    if (a.passed > b.passed || (a.passed == b.passed && a.cost < b.cost)) best = i;
  }
  return best;
}

// What the rounds carry from one to the next.
struct McState {
  std::vector<DrawnPlant> plants;   // the search draw
  std::vector<FeasiblePoint> pool;  // the next candidates, cheapest first
  CutSet cuts;
  std::vector<double> from;  // where the next re-search starts
  int round = 0;
};

// Re-search round s.round + 1 under the cuts so far; false if it found nothing feasible (or
// was the last allowed).
bool NextRound(const TuneConfig& c, TunedController& t, const TuneOptions& o,
               std::chrono::steady_clock::time_point start, long& done, const std::string& label,
               MonteCarloStage& m, McState& s) {
  ++s.round;
  std::size_t added = 0;
  for (const CutGroup& g : s.cuts) added += g.plants.size();
  // Its own progress count: the outer searches' budget line does not count re-searches.
  long re_done = done;
  TunedController rs = ReSearch(c, t.spec, o, start, re_done,
                                label + " MC re-search " + std::to_string(s.round), s.from, s.cuts,
                                m.spec);
  for (StageResult st : rs.stages) {
    st.algorithm += " (re-search " + std::to_string(s.round) + ", " + std::to_string(added) +
                    " plants added)";
    m.rounds.push_back(std::move(st));
  }
  m.evaluations += rs.evaluations;
  if (!rs.best) return false;  // nothing passes the tune and the cut plants
  s.from = rs.best->gains;
  s.pool = Ranked(rs.feasible);
  return true;
}

// (b): rounds of candidates and cuts over the search draw, until a winner or the last round.
void SearchRounds(const TuneConfig& c, TunedController& t, const TuneOptions& o,
                  std::chrono::steady_clock::time_point start, long& done,
                  const std::string& label, MonteCarloStage& m, McState& s) {
  for (;;) {
    const auto runs = CheckCandidates(c, t.spec, o, s.plants, s.pool, s.round, label, start, m);
    if (m.winner || s.round >= m.spec.rounds || Stop(o)) break;
    if (!AddCuts(c, t.spec, s.plants, m.spec.seed, runs, s.round + 1, m, s.cuts)) break;
    if (!NextRound(c, t, o, start, done, label, m, s)) break;
  }
}

// (b) and (c): the rounds, then the chosen gains on a fresh draw; while it misses the fraction
// and rounds are left, its failing plants are cut too and the rounds go on, each verification
// on a draw of its own, so the one reported never chose the gains it judges.
void RoundsAndVerify(const TuneConfig& c, TunedController& t, const TuneOptions& o,
                     std::chrono::steady_clock::time_point start, long& done,
                     const std::string& label, MonteCarloStage& m) {
  McState s;
  s.plants =
      DrawRangeSamples(c.ranges, c.plant.params, m.spec.samples, m.spec.seed, c.file, "ranges");
  s.pool = t.feasible;
  s.pool.push_back({t.best->cost, t.best->gains});  // a sweep's incumbent may not be in its points
  s.pool = Ranked(std::move(s.pool));
  s.from = t.best->gains;
  // A winner whose verification failed: it stays the block's gains, with that verification,
  // unless a later round finds another winner.
  std::optional<std::size_t> verified;
  for (int attempt = 0;; ++attempt) {
    SearchRounds(c, t, o, start, done, label, m, s);
    if (m.candidates.empty()) break;  // interrupted
    if (!m.winner && verified) {
      m.winner = m.chosen = *verified;
      break;
    }
    m.chosen = Chosen(m);
    std::vector<DrawnPlant> fresh;
    MonteCarloResult run;
    Verify(c, t.spec, o, label, start, attempt, m, &fresh, &run);
    if (m.pass || !m.winner || !m.verify || s.round >= m.spec.rounds || Stop(o)) break;
    if (!AddCuts(c, t.spec, fresh, m.verify_seed, {run}, s.round + 1, m, s.cuts)) break;
    verified = m.winner;
    m.winner.reset();
    if (!NextRound(c, t, o, start, done, label, m, s)) {
      m.winner = m.chosen = *verified;
      break;
    }
  }
  m.interrupted = Stop(o);
}

// The Monte Carlo stage of `t` (after its corner search): t.best becomes its winner
// re-evaluated on the tune, or is emptied if no gains meet the fraction on both draws (then
// t.least_violating is the chosen candidate's evaluation, for the file).
void MonteCarloStageOf(const TuneConfig& c, TunedController& t, const TuneOptions& o,
                       std::chrono::steady_clock::time_point start, long& done,
                       const std::string& label) {
  MonteCarloStage m;
  m.spec = c.monte_carlo;
  m.verify_seed = m.spec.verify_seed;
  m.skipped = m.spec.skipped;
  if (m.spec.enabled && !t.best) m.skipped = "no gains passed the corner search";
  if (m.spec.enabled && t.best && Stop(o)) m.skipped = "interrupted before it began";
  if (!m.skipped.empty()) {
    t.monte_carlo = std::move(m);
    return;
  }
  m.ran = true;
  m.corner_cost = t.best->cost;
  const auto t0 = std::chrono::steady_clock::now();
  RoundsAndVerify(c, t, o, start, done, label, m);
  if (m.candidates.empty()) {  // interrupted before the first candidate ran
    m.ran = false;
    m.skipped = "interrupted before it began";
    t.interrupted = true;
    t.monte_carlo = std::move(m);
    return;
  }
  if (Stop(o)) t.interrupted = m.interrupted = true;
  const Evaluation e = EvaluateCandidate(c, t.spec, m.candidates[m.chosen].gains, o.threads);
  if (m.pass) {
    t.best = e;
  } else {
    t.best.reset();
    t.least_violating = e;
  }
  m.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  t.monte_carlo = std::move(m);
}

}  // namespace

TuneResult RunTune(const TuneConfig& c, const TuneOptions& o) {
  const auto start = std::chrono::steady_clock::now();
  const long per = (c.global.algorithm.empty() ? 0 : c.global.maxeval) +
                   (c.local.algorithm.empty() ? 0 : c.local.maxeval);
  long done = 0;
  TuneResult r;
  if (c.pareto) {
    // Strictest floor first: each floor's best feasible gains are feasible at the next one.
    const std::vector<double>& floors = c.pareto->floors;
    const long budget = static_cast<long>(floors.size() + 1 + (c.baseline ? 1 : 0)) * per;
    r.pareto.resize(floors.size());
    const TunedController* warm = nullptr;
    for (std::size_t k = floors.size(); k-- > 0;) {
      ControllerSpec spec = c.controller;
      spec.stability.min_delay_margin = floors[k];
      r.pareto[k].min_delay_margin = floors[k];
      r.pareto[k].tuned = Tune(c, spec, o, start, budget, done,
                               spec.base.type + " DM " + DelayFloorLabel(floors[k]), warm);
      warm = &r.pareto[k].tuned;
    }
    ShareAcrossFloors(r);
    ChoosePoint(c, r);
    r.controller = r.pareto[r.chosen].tuned;
    MonteCarloStageOf(c, r.controller, o, start, done, c.controller.base.type);
    r.pd = Tune(c, c.pd, o, start, budget, done, c.pd.base.type);
    if (c.baseline) r.baseline = Tune(c, *c.baseline, o, start, budget, done, "baseline pd_ff");
  } else {
    const long budget = (c.baseline ? 3 : 2) * per;
    r.controller = Tune(c, c.controller, o, start, budget, done, c.controller.base.type);
    MonteCarloStageOf(c, r.controller, o, start, done, c.controller.base.type);
    r.pd = Tune(c, c.pd, o, start, budget, done, c.pd.base.type);
    if (c.baseline) r.baseline = Tune(c, *c.baseline, o, start, budget, done, "baseline pd_ff");
  }
  if (r.baseline) MonteCarloStageOf(c, *r.baseline, o, start, done, "baseline pd_ff");
  // Interrupted before a baseline was tuned: report it at its starting gains.
  auto at_start = [&](TunedController& t, const ControllerSpec& spec) {
    if (t.evaluations != 0) return;
    t.spec = spec;
    t.least_violating = EvaluateCandidate(c, spec, StartGains(spec), o.threads, true);
  };
  at_start(r.pd, c.pd);
  if (r.baseline) at_start(*r.baseline, *c.baseline);
  return r;
}

}  // namespace hydtune::tune
