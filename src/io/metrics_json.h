// RunMetrics -> the "runs" entries of metrics.json (and the scenario figures of CONTROLLER.json).
#pragma once

#include "core/metrics.h"
#include "io/json_reader.h"

namespace hydtune {

Json MetricsToJson(const RunMetrics& m);

}  // namespace hydtune
