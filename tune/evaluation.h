// One candidate of the search: its gains written into a copy of the spec's typed config, the
// controller built once (MakeController), then the sampled-data stability check at every point
// and, if it passes, the scenarios' simulations. No JSON per evaluation.
#pragma once

#include <string>
#include <vector>

#include "core/controller.h"
#include "core/controller_config.h"
#include "core/metrics.h"
#include "io/tune_file.h"
#include "tune/stability.h"

namespace hydtune::tune {

inline constexpr double kPenalty = 1e3;       // objective of a candidate that was not simulated
inline constexpr double kMaxViolation = 10.0;  // constraint values are clamped to [-1, 10]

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

// The constraint value of an evaluation: the largest violation over its stability points and
// its scenarios, clamped to [-1, kMaxViolation] (a non-finite one is kMaxViolation).
double CombinedViolation(const Evaluation& e);

// What limits a candidate, in words: its most violated stability point (which point and which
// of radius, damping, gain margin or delay margin) and its most violated scenario limit, with
// the figures; "" if nothing is violated. For a failed search's report.
std::string DescribeViolation(const Evaluation& e, const StabilityOptions& o, double sample_rate);
// The stability requirement that limits a controller: at the point nearest failing (the
// largest violation, passing or not) the term nearest its floor, with its value, the floor and
// the point, e.g. "gain margin 2.31 above the floor 2 at 'along sine_6hz'" (an unstable or
// failed point: what failed).
std::string LimitingMargin(const std::vector<PointReport>& pts, const StabilityOptions& o,
                           double sample_rate);

// One scenario simulated with a clone of `proto` on the scenario's plant: its cost (c.cost's
// weights), metrics and violation of the scenario's limits. A NumericalError (including a
// channel the controller reads that the scenario's sensors do not provide) is caught: the
// result is not simulated, with the error text and the maximum violation.
ScenarioResult RunScenario(const TuneConfig& c, const Scenario& s, const Controller& proto);

// The free gains' start values, in the order of spec.free.
std::vector<double> StartGains(const ControllerSpec& spec);
// The spec's config with its free gains set to `gains` (in the order of spec.free).
ControllerConfig CandidateConfig(const ControllerSpec& spec, const std::vector<double>& gains);

// The stability check of one controller: at rest at every stroke point and corner, then along
// every scenario's reference (in that order, names "rest ..." and "along ...").
std::vector<PointReport> StabilityPoints(const TuneConfig& c, const Controller& proto,
                                         const StabilityOptions& o, int threads);

// Evaluates a built controller (`gains` only recorded): stability first, simulations only if it
// passes (or if `simulate`, so that an infeasible baseline still reports its costs).
Evaluation EvaluateController(const TuneConfig& c, const Controller& proto,
                              const StabilityOptions& o, const std::vector<double>& gains,
                              int threads, bool simulate = false);
// EvaluateController of MakeController(CandidateConfig(spec, gains)) under spec.stability.
Evaluation EvaluateCandidate(const TuneConfig& c, const ControllerSpec& spec,
                             const std::vector<double>& gains, int threads,
                             bool simulate = false);

}  // namespace hydtune::tune
