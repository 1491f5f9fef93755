#include "identify/fit_record.h"

#include <cmath>

#include "core/errors.h"

namespace hydtune {
namespace {

constexpr std::size_t kMinPiece = 50, kMinRowsFitted = 100;

// Rows [0, end) of one log as records, cut where rows were dropped (a gap in the source lines
// that holds a skipped line).
void CutLog(const LogData& log, const PlantParams<double>& plant, std::size_t end,
            RecordCut* cut) {
  LogFitInfo info;
  info.path = log.path;
  info.rows = log.rows();
  info.skipped_rows = log.skipped_lines.size();
  std::size_t begin = 0, skip = 0, short_pieces = 0;
  for (std::size_t k = 1; k <= end; ++k) {
    bool gap = k == end;
    while (!gap && skip < log.skipped_lines.size() && log.skipped_lines[skip] < log.line[k]) {
      gap = log.skipped_lines[skip] > log.line[k - 1];
      ++skip;
    }
    if (!gap) continue;
    if (k - begin >= kMinPiece) {
      cut->records.push_back(MakeRecord(log, plant, begin, k));
      info.rows_fitted += k - begin;
      ++info.pieces;
    } else {
      ++short_pieces;
    }
    begin = k;
  }
  if (!log.skipped_lines.empty()) {
    cut->notes.push_back(log.path + ": " + std::to_string(log.skipped_lines.size()) +
                         " bad rows skipped (first: " + log.first_skip_reason + "); fitted in " +
                         std::to_string(info.pieces) + " pieces" +
                         (short_pieces ? ", " + std::to_string(short_pieces) +
                                             " pieces under 50 rows left out"
                                       : ""));
  }
  if (info.rows_fitted < kMinRowsFitted)
    throw InputError(log.path + ": " + std::to_string(info.rows_fitted) +
                     " rows to fit; identification needs at least 100");
  cut->logs.push_back(info);
}

}  // namespace

RecordCut CutRecords(const std::vector<LogData>& logs, const PlantParams<double>& plant,
                     double holdout_fraction) {
  RecordCut cut;
  for (std::size_t i = 0; i < logs.size(); ++i) {
    std::size_t end = logs[i].rows();
    if (i + 1 == logs.size()) {
      end = static_cast<std::size_t>(std::floor((1.0 - holdout_fraction) * end));
      cut.holdout_begin = end;
    }
    CutLog(logs[i], plant, end, &cut);
  }
  return cut;
}

}  // namespace hydtune
