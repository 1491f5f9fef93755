// TUNE.json ("schema": "hydtune.tune/1") as a typed config: what to tune (controller specs with
// their free gains), on what (scenarios, stability points and corners), at what cost, by which
// search. Read once by LoadTune, here at the edge; the tuner (tune/) takes the typed config and
// never sees the file's JSON. Inside the tuner, gains travel as typed ControllerConfigs. The
// types keep the tune's namespace: they are the tuner's vocabulary, wherever the file is read.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "core/controller_config.h"
#include "core/metrics.h"
#include "core/plant_variation.h"
#include "core/simulate.h"
#include "core/stability_types.h"
#include "io/json_reader.h"
#include "io/plant_config.h"

namespace hydtune::tune {

struct FreeGain {
  std::string key;         // one of GainNames(type)
  double lo, hi, initial;  // gain bounds and start (searched as log10)
};

struct ControllerSpec {
  // The controller as read ("backstepping", "adaptive_backstepping", "pd_ff" or "pd"): fixed options
  // and gains, the free gains at their start values.
  ControllerConfig base;
  std::vector<FreeGain> free;
  // The law's model as read (name and identification record, for CONTROLLER.json); its
  // parameters are base.backstepping.model (base.pd_ff.model). The model-based types only.
  PlantConfig model;
  std::string path;  // key path in the tune file ("controller", "baseline", "pd_baseline")
  StabilityOptions stability;  // the tune's "stability" block with the spec's own applied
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

// "pareto": {"min_delay_margin": ["0.25 ms", "0.5 ms", ...], "choose": "0.5 ms"}: the main
// controller is tuned once per delay-margin floor (the floors replace its stability block's
// min_delay_margin; the PD baseline is tuned once, as without "pareto"), strictest floor first,
// each floor's search warm-started from the previous floor's best (tune/search.cpp). The
// controller block of CONTROLLER.json is the point "choose" names. Without "choose": the largest
// floor (the most robust); if it has no feasible gains, the largest floor that has, and the file
// says so ("pareto.chosen_by"). Needs a criterion that judges the delay margin ("margins" or
// "both"): with "damping", a floor would not constrain anything, and the tune is refused.
struct ParetoSpec {
  std::vector<double> floors;         // [s], > 0, strictly increasing
  std::optional<std::size_t> choose;  // index into floors; empty: the default above
};

// "monte_carlo": after each search (the main controller's and the "baseline"'s), its gains are
// checked over plants drawn within "ranges" exactly as `hydtune check --samples` draws and runs
// them (tune/robustness.h); a candidate is feasible only if at least `pass_fraction` of the
// `samples` plants pass, and the winner is re-checked on `verify_samples` fresh draws
// (`verify_seed`). Failing plants become constraints of `rounds` local re-searches of
// `round_maxeval` evaluations each (tune/search.cpp). On by default when the tune has
// "ranges"; "monte_carlo": "none" switches it off.
struct MonteCarloSpec {
  bool enabled = false;
  std::string skipped;           // why it does not run, in words ("" when enabled)
  int samples = 200;
  double pass_fraction = 1.0;    // in (0, 1]
  std::uint64_t seed = 1;        // default: the tune's seed
  int verify_samples = 1000;     // 0: no verification
  std::uint64_t verify_seed = 2;  // default: seed + 1
  int rounds = 3;                // re-searches with the failing plants added
  int candidates = 1;            // candidates checked per round, cheapest first
  int cuts = 4;                  // failing plants added per round
  long round_maxeval = 100;      // default: the local stage's maxeval (else 100)
};

// Plants of `count` that must pass for a pass fraction `fraction` (ceil, all for 1).
std::size_t RequiredPasses(double fraction, std::size_t count);

struct TuneConfig {
  std::string file, name;
  PlantConfig plant;
  std::string plant_file;  // resolved path; "" if inline
  double sample_rate = 1000.0;  // [Hz]
  ControllerSpec controller, pd;
  // "baseline": the industrial controller ("pd_ff", core/pd_ff.h) tuned beside the main one
  // with the same cost, scenarios, rig conditions and checks; absent: none is tuned.
  std::optional<ControllerSpec> baseline;
  std::vector<Scenario> scenarios;
  CostWeights cost;
  StabilityOptions stability;
  std::vector<double> extensions;  // equilibria checked across the stroke [m]
  std::vector<std::pair<std::string, PlantParams<double>>> corners;  // nominal first
  // "ranges": the parameters `hydtune check --samples` draws plants within (uniformly);
  // empty: the plant's identification covariance, if any.
  std::vector<ParameterRange> ranges;
  MonteCarloSpec monte_carlo;  // "monte_carlo", over `ranges`
  StageSpec global, local;
  std::uint64_t seed = 1;
  double maxtime = 600.0;  // [s] safety stop
  double scenario_wall_budget = 60.0;  // [s] per scenario simulation; past it: infeasible
  std::optional<ParetoSpec> pareto;    // "pareto": a sweep over the delay-margin floor
};

// The check's options in a "stability" object (margin, criterion, min_damping, min_gain_margin,
// min_delay_margin, substeps) over `base`; other keys are left to the caller.
StabilityOptions ReadStabilityOptions(ObjectReader& r, StabilityOptions base);

// The default stroke points of the check: both ends, 1 % of the stroke inside the cushions
// (where a chamber is smallest and its hydraulic mode fastest), and mid-stroke [m].
std::vector<double> DefaultRestPoints(const PlantParams<double>& p);

// A delay-margin floor as the tables and files name it: "0.5 ms" (%g of the milliseconds).
std::string DelayFloorLabel(double floor_s);

// Parses "schema": "hydtune.tune/1"; InputError naming the file and key.
// `plant_file` (optional, from the working directory) replaces the tune's "plant": the same
// tune against a newly identified plant.
// A controller spec is {"type": ..., fixed options..., "free": {"k3": [min, max], ...},
// "stability": {...}}; a fixed value of a free gain is its start (default: the geometric mean
// of the bounds).
TuneConfig LoadTune(const std::string& path, const std::string& plant_file = "");

}  // namespace hydtune::tune
