// `hydtune optimize`: NLopt tunes a controller's free gains (log space) and the PD baseline with
// the same cost, under the sampled-data stability check and the scenarios' simulation checks as
// one nonlinear inequality constraint. Library code never prints: progress goes to a callback.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "io/json_reader.h"
#include "core/metrics.h"
#include "io/plant_config.h"
#include "core/simulate.h"
#include "tune/plant_variation.h"
#include "tune/stability.h"

namespace hydtune::tune {

struct FreeGain {
  std::string key;
  double lo, hi, initial;  // gain bounds and start (searched as log10)
};

struct ControllerSpec {
  std::string type;
  Json base;  // the controller object without "free": fixed options and fixed gains
  std::vector<FreeGain> free;
  std::string path;  // key path in the tune file ("controller", "pd_baseline")
  Json stability_override = Json::object();  // the spec's own "stability" options
  StabilityOptions stability;  // the tune's "stability" block with the override applied
};

struct Scenario {
  std::string name;
  double weight = 1.0;
  RunSettings settings;           // resolved as an experiment run would be
  std::optional<StepSpec> step;
  PlantParams<double> plant;      // simulated plant, with the scenario's variation
  double max_saturation = 0.05;   // fraction of the metrics window with |u| at the limit
  double max_rms_error = 5e-3;    // [m]
  std::optional<double> max_residual_motion;  // [m], holding-still scenarios
};

struct CostWeights {
  double effort = 0.0;      // per mm of RMS spool command
  double saturation = 0.0;  // per unit saturation fraction
  double force = 0.0;       // per kN of RMS force error
};

struct StageSpec {
  std::string algorithm;  // "" = stage skipped
  long maxeval = 0;
  long population = 0;    // GN_ISRES / GN_CRS2_LM; 0 = NLopt's default (ISRES: 20 (n + 1))
};

struct TuneConfig {
  std::string file, name;
  PlantConfig plant;
  std::string plant_file;  // resolved path; "" if inline
  double sample_rate = 1000.0;
  ControllerSpec controller, pd;
  std::vector<Scenario> scenarios;
  CostWeights cost;
  StabilityOptions stability;
  std::vector<double> extensions;  // equilibria checked across the stroke [m]
  std::vector<std::pair<std::string, PlantParams<double>>> corners;  // nominal first
  StageSpec global, local;
  std::uint64_t seed = 1;
  double maxtime = 600.0;  // [s] safety stop
  double scenario_wall_budget = 60.0;  // [s] per scenario simulation; past it: infeasible
};

// {"type": ..., fixed options..., "free": {"k3": [min, max], ...}, "stability": {...}}; a fixed
// value of a free gain is its start (default: the geometric mean of the bounds).
ControllerSpec ControllerSpecFromJson(ObjectReader r, const std::string& default_type,
                                      const PlantParams<double>& plant,
                                      const std::string& base_dir);

// The check's options in a "stability" object (margin, criterion, min_damping, min_gain_margin,
// min_delay_margin, substeps) over `base`; other keys are left to the caller.
StabilityOptions ReadStabilityOptions(ObjectReader& r, StabilityOptions base);

// Parses "schema": "hydtune.tune/1"; InputError naming the file and key.
// `plant_file` (optional, from the working directory) replaces the tune's "plant": the same
// tune against a newly identified plant.
TuneConfig LoadTune(const std::string& path, const std::string& plant_file = "");

struct ScenarioResult {
  std::string name;
  bool simulated = false;
  std::string error;  // NumericalError text
  double cost = 0.0;
  RunMetrics metrics;
  double violation = 0.0;
};

struct Evaluation {
  std::vector<double> gains;  // in the order of ControllerSpec::free
  double cost = 0.0;          // finite; a penalty when not simulated
  double violation = 0.0;     // <= 0 feasible; finite
  bool feasible = false;
  std::vector<PointReport> stability;
  std::vector<ScenarioResult> scenarios;
};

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

// The controller object for gains g (free gains set, others from the spec).
Json ControllerJson(const ControllerSpec& spec, const std::vector<double>& gains);
// The stability check of one controller: at rest at every stroke point and corner, then along
// every scenario's reference (in that order, names "rest ..." and "along ...").
std::vector<PointReport> StabilityPoints(const TuneConfig& c, const Controller& proto,
                                         const StabilityOptions& o, int threads);
// Evaluates one candidate: stability first, simulations only if it passes (or if `simulate`,
// so that an infeasible baseline still reports its costs).
Evaluation EvaluateCandidate(const TuneConfig& c, const ControllerSpec& spec,
                             const std::vector<double>& gains, int threads,
                             bool simulate = false);
TuneResult RunTune(const TuneConfig& c, const TuneOptions& o);
// CONTROLLER.json ("schema": "hydtune.controller/1"); NumericalError if nothing was feasible.
// "complete" is false (with "incomplete_reason") when the run was interrupted.
Json ControllerFileJson(const TuneConfig& c, const TuneResult& r);

}  // namespace hydtune::tune
