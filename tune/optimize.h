// `hydtune optimize`: NLopt tunes a controller's free gains (log space) and the PD baseline with
// the same cost, under the sampled-data stability check and the scenarios' simulation checks as
// one nonlinear inequality constraint. Library code never prints: progress goes to a callback.
//   io/tune_file.h       the tune file as a typed config (LoadTune)
//   tune/evaluation.h    one candidate: stability points, scenario simulations, cost
//   tune/search.cpp      the NLopt stages and the grid, the Monte Carlo stage (RunTune)
//   tune/controller_file_writer.cpp   CONTROLLER.json (ControllerFileJson)
//   tune/pareto.cpp      the Pareto sweep's rows (ParetoRows; their CSV: io/tune_csv.h)
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "core/plant_variation.h"
#include "core/tune_results.h"
#include "io/json_reader.h"
#include "io/tune_file.h"
#include "tune/evaluation.h"
#include "tune/robustness.h"
#include "tune/stability.h"

namespace hydtune::tune {

struct Progress {
  std::string stage;
  long evaluations = 0, budget = 0, infeasible = 0;
  std::optional<double> best_feasible_cost;
  double elapsed_s = 0.0, eta_s = 0.0;
};

struct TuneOptions {
  int threads = 1;
  std::function<void(const Progress&)> progress;  // main thread only
  // Set asynchronously (SIGINT): the run stops at the next evaluation and returns what it has.
  const std::atomic<bool>* interrupt = nullptr;
};

struct StageResult {
  std::string algorithm, result;
  long evaluations = 0;
};

// A corner-feasible point of a search: its cost and gains (in the order of spec.free).
struct FeasiblePoint {
  double cost = 0.0;
  std::vector<double> gains;
};

// One candidate the Monte Carlo stage ran over the search draws.
struct McCandidate {
  int round = 0;  // 0: from the corner search; r: from re-search r
  double cost = 0.0;
  std::vector<double> gains;
  std::size_t passed = 0, count = 0;
  bool meets = false;  // passed >= RequiredPasses(pass_fraction, count)
};

// A failing drawn plant added as a constraint of the re-searches.
struct McCut {
  int round = 0;           // the re-search it was added for (1, 2, ...)
  std::uint64_t seed = 0;  // its draw's: the search draw's, or a verification's
  std::size_t sample = 0;  // its index in that draw (its noise streams too)
  double violation = 0.0;
  std::string why;         // DescribeViolation of the candidate it failed
  std::vector<FieldValue> values;
};

// The Monte Carlo stage of one controller (RunTune): the candidates run over the search draws
// in order, the failing plants added as constraints, the re-searches, and the final check on
// fresh draws of the gains the block carries.
struct MonteCarloStage {
  bool ran = false;
  std::string skipped;  // why it did not run (no ranges, switched off, nothing feasible)
  MonteCarloSpec spec;
  std::vector<McCandidate> candidates;
  std::vector<McCut> cuts;
  std::vector<StageResult> rounds;  // the re-searches
  long evaluations = 0;             // of the re-searches
  double corner_cost = 0.0;         // the corner search's best feasible cost
  std::optional<std::size_t> winner;  // into candidates: the first that meets the fraction
  std::size_t chosen = 0;  // into candidates: the winner, else the most passing (then cheapest)
  // The chosen gains on verify_samples fresh plants (seed verify_seed: the spec's, or the next
  // ones after a failed verification whose plants were cut); empty with 0 samples.
  std::optional<MonteCarloSummary> verify;
  std::uint64_t verify_seed = 0;
  struct EarlierVerify {
    std::uint64_t seed;
    std::size_t passed, count;
  };
  std::vector<EarlierVerify> earlier_verifies;  // failed, their plants cut, in order
  std::size_t verify_passed = 0, verify_worst = 0;
  std::string verify_worst_why;
  std::vector<FieldValue> verify_worst_values;
  bool pass = false;  // a winner, and its verification (if any) meets the fraction too
  bool interrupted = false;
  double seconds = 0.0;  // wall time of the stage (printed, not written: the file is the same)
};

struct TunedController {
  ControllerSpec spec;
  std::optional<Evaluation> best;  // best feasible; empty if none
  std::vector<ConvergencePoint> convergence;
  Evaluation least_violating;
  std::vector<StageResult> stages;
  long evaluations = 0, infeasible = 0;
  bool stopped_by_maxtime = false;
  bool interrupted = false;
  std::vector<FeasiblePoint> feasible;  // every corner-feasible point, in evaluation order
  // The Monte Carlo stage (the main controller and the "baseline"; not the bare PD). When it
  // ran, `best` is its winner re-evaluated on the tune (empty if no gains met the fraction on
  // both draws) and `least_violating` the gains the block carries otherwise.
  std::optional<MonteCarloStage> monte_carlo;
};

// One floor of the Pareto sweep: the main controller's search with that delay-margin floor.
// Its `best` may be the incumbent carried over from a stricter floor (feasible there, so here).
struct ParetoPoint {
  double min_delay_margin = 0.0;  // the floor [s]
  TunedController tuned;          // spec.stability.min_delay_margin = the floor
  double found_at = 0.0;  // the floor whose search found tuned.best [s] (ShareAcrossFloors)
};

struct TuneResult {
  // With "pareto": the chosen point's search (a copy of pareto[chosen].tuned).
  TunedController controller, pd;
  std::optional<TunedController> baseline;  // the tune's "baseline" (pd_ff), if it has one
  std::vector<ParetoPoint> pareto;  // ascending floor; empty without "pareto"
  std::size_t chosen = 0;           // index into pareto
  std::string chosen_by;            // why that point, in words
};

// Without "pareto": the main controller, then the PD baseline, then the "baseline" (pd_ff)
// if the tune has one, each by the tune's stages
// (global, then local from the best point so far). With "pareto": the main controller once per
// floor, from the strictest to the loosest, each floor with the tune's full stage budget
// (global + local), starting from the previous floor's best feasible gains and keeping them
// unless its own search beats them, so the best cost cannot rise as the floor loosens (with no
// feasible gains at the previous floor, from the spec's start gains, as a tune of that floor
// alone); then the PD baseline once. SIGINT and "maxtime" (over the whole run)
// stop the sweep as they stop a search: floors not searched keep the incumbent.
TuneResult RunTune(const TuneConfig& c, const TuneOptions& o);
// After a sweep: gains feasible at one floor whose every loop has a delay margin at least a
// stricter floor are feasible there too (the floor is the only requirement that differs
// between floors), so each floor keeps the cheapest feasible gains any floor's search found
// that meet it, re-judged at its floor (the points' delay-margin terms and the violation).
// Without it a stricter floor can report "no feasible gains" although a looser floor's search
// found gains with margin to spare. Sets found_at.
void ShareAcrossFloors(TuneResult& r);
// Evaluations of the whole run (every floor of a sweep, and the PD baseline).
long TotalEvaluations(const TuneResult& r);

// The sweep's rows (core/tune_results.h), ascending floor; written by io/tune_csv.h.
std::vector<ParetoRow> ParetoRows(const TuneResult& r);
// Each search's convergence in the order it ran (the main controller, or each floor of a sweep
// from the strictest, labelled as in the progress line: "backstepping", "backstepping DM 0.8
// ms"; then the PD baseline, then the "baseline pd_ff" if tuned), for `<out stem>_convergence.csv` (io/tune_csv.h).
std::vector<ConvergenceSeries> ConvergenceSearches(const TuneResult& r);
// A controller block's "margin" report: pass, criterion and floors, worst violation, and
// "points" (name, spectral_radius, decay_rate_per_s, stable, min_damping, radius_margin,
// damping_margin, the loop margins when reported (null: none or unstable), pass, error).
Json StabilityJson(const TuneConfig& c, const StabilityOptions& o,
                   const std::vector<PointReport>& pts);
// One scenario's cost, metrics and violation, as in a controller block's "cost.scenarios".
Json ScenarioJson(const ScenarioResult& s);

// What limits a search that found no feasible gains for the main controller (its least-
// violating gains and most violated point or scenario, in words); "" if it found some.
std::string FailedSearchDiagnosis(const TuneConfig& c, const TuneResult& r);
// The same for one tuned controller (the main one, or a baseline); after a Monte Carlo stage
// that found no gains meeting its fraction, MonteCarloDiagnosis.
std::string FailedSearchDiagnosis(const TuneConfig& c, const TunedController& t);
// Why a Monte Carlo stage that ran did not pass: no candidate met the fraction on the search
// draw (how many the most passing one passed), or the winner missed it on the fresh draw, with
// the worst plant.
std::string MonteCarloDiagnosis(const TuneConfig& c, const TunedController& t);
// CONTROLLER.json ("schema": "hydtune.controller/1"). If the main controller found no feasible
// gains, its block holds the least-violating ones with "feasible": false and "diagnosis", and
// the PD baseline is kept. A tune with a "baseline" gets a "baseline" block beside
// "pd_baseline", of the same form (with its own "diagnosis" when it found no feasible gains).
// "complete" is false (with "incomplete_reason") when the run was interrupted.
// With "pareto": a "pareto" block (every point: floor, feasibility, cost, margins, gains,
// evaluations; "chosen" and "chosen_by"), and the controller block is the chosen point's, its
// stability report judged at that point's floor.
Json ControllerFileJson(const TuneConfig& c, const TuneResult& r);

}  // namespace hydtune::tune
