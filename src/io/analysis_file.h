// `hydtune analyze`'s files, from its typed results (core/analysis_types.h): DIR/analysis.json
// ("hydtune.analysis/1": every point's margins, responses and poles) and one state-space export
// per point ("hydtune.statespace/1": A, B, C, D, sample time; inputs the reference and its
// derivatives), named by PointLabel.
#pragma once

#include <string>
#include <vector>

#include "core/analysis_types.h"
#include "io/json_reader.h"

namespace hydtune::tune {

Json AnalysisJson(const std::string& use, double sample_rate,
                  const std::vector<AnalysisPoint>& points);
Json StateSpaceJson(const AnalysisPoint& p);
// A file-name-safe label for a point: "x0.150_nominal".
std::string PointLabel(const AnalysisPoint& p);

}  // namespace hydtune::tune
