// `hydtune optimize`: NLopt tunes a controller's free gains (log space) and the PD baseline with
// the same cost, under the sampled-data stability check and the scenarios' simulation checks as
// one nonlinear inequality constraint. Library code never prints: progress goes to a callback.
//   tune/tune_config.h   the tune file as a typed config (LoadTune)
//   tune/evaluation.h    one candidate: stability points, scenario simulations, cost
//   tune/search.cpp      the NLopt stages and the grid (RunTune)
//   tune/controller_file_writer.cpp   CONTROLLER.json (ControllerFileJson)
#pragma once

#include <atomic>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "io/json_reader.h"
#include "tune/evaluation.h"
#include "tune/plant_variation.h"
#include "tune/stability.h"
#include "tune/tune_config.h"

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

struct TunedController {
  ControllerSpec spec;
  std::optional<Evaluation> best;  // best feasible; empty if none
  Evaluation least_violating;
  std::vector<StageResult> stages;
  long evaluations = 0, infeasible = 0;
  bool stopped_by_maxtime = false;
  bool interrupted = false;
};

struct TuneResult {
  TunedController controller, pd;
};

TuneResult RunTune(const TuneConfig& c, const TuneOptions& o);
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
// CONTROLLER.json ("schema": "hydtune.controller/1"). If the main controller found no feasible
// gains, its block holds the least-violating ones with "feasible": false and "diagnosis", and
// the PD baseline is kept.
// "complete" is false (with "incomplete_reason") when the run was interrupted.
Json ControllerFileJson(const TuneConfig& c, const TuneResult& r);

}  // namespace hydtune::tune
