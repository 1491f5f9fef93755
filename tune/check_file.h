// CHECK.json ("schema": "hydtune.check/1"): what `hydtune check` found for one controller block.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "io/json_reader.h"
#include "tune/robustness.h"

namespace hydtune::tune {

struct MonteCarloRun {
  std::string source;  // "ranges" or "identification covariance"
  std::uint64_t seed = 1;
  std::vector<ParameterRange> ranges;  // source "ranges"
  std::vector<DrawnPlant> plants;
  MonteCarloResult result;
  MonteCarloSummary summary;
};

struct CheckRun {
  std::string controller_file, use, controller_type;
  std::string setup;  // the tune file, or "defaults"
  const TuneConfig* config = nullptr;
  StabilityOptions stability;
  CheckResult nominal;
  std::optional<MonteCarloRun> samples;
  // Nominal and every drawn plant pass.
  bool pass() const { return nominal.pass && (!samples || samples->summary.pass_fraction == 1.0); }
};

// {"schema", "controller_file", "use", "controller_type", "setup", "plant", "sample_rate",
//  "pass", "nominal_pass", "why" (when failing), "stability" (criterion and floors), "points",
//  "scenarios", and with samples "samples" (the draw and the spread) and "worst"}. No wall
// times or thread counts: the same inputs and seed give the same bytes.
Json CheckFileJson(const CheckRun& run);

}  // namespace hydtune::tune
