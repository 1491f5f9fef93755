// A paper's claim as a checked number: an experiment's "claims" array names a metric (or the
// ratio of two), a comparison and a threshold, and the status expected under the experiment's
// honest conditions ("holds" or "fails"). The result is written to metrics.json; a test asserts
// that the status is the expected one, with a margin, so a change that moves a claim either way
// fails.
#pragma once

#include <string>
#include <vector>

#include "io/json_reader.h"

namespace hydtune {

struct Claim {
  std::string id, figure, text;
  std::string value;                     // "run.metric" (nested: "run.step.settling_time_s")
  std::string ratio_of, ratio_to;        // or a ratio of two metrics
  std::string op;                        // "<=" | ">=" | "<" | ">"
  double threshold = 0.0;
  bool expected_holds = true;
  double margin = 0.1;  // relative distance from the threshold the measured value must keep
};

std::vector<Claim> ClaimsFromJson(const Json& j, const std::string& file);

struct ClaimResult {
  Claim claim;
  double measured = 0.0;
  bool holds = false;
  bool robust = false;  // measured is at least `margin` (relative) from the threshold
};

// `runs` is metrics.json's "runs" array. InputError if a claim names a missing run or metric.
std::vector<ClaimResult> EvaluateClaims(const std::vector<Claim>& claims, const Json& runs,
                                        const std::string& file);
Json ClaimResultsToJson(const std::vector<ClaimResult>& r);

}  // namespace hydtune
