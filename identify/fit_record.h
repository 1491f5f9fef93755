// The stretches of measured data the fits use: each log, or the part of it that is not held
// out, cut where bad rows were dropped. The supply pressure is the measured p_s when the log
// has it.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "core/identification_record.h"  // LogFitInfo
#include "core/log_data.h"
#include "hydtune/plant.h"

namespace hydtune {

struct FitRecord {
  std::string source;  // log path
  std::vector<double> t, x, xv, pc, ps, u;  // pc empty for a four-way plant
  std::vector<double> pa, pb;               // a four-way plant's chambers; else empty
  std::size_t rows() const { return t.size(); }
};

// Rows [begin, end) of `log`; p_s from the log or, if it has none, the plant's nominal supply.
inline FitRecord MakeRecord(const LogData& log, const PlantParams<double>& plant,
                            std::size_t begin, std::size_t end) {
  FitRecord r;
  r.source = log.path;
  for (std::size_t k = begin; k < end; ++k) {
    r.t.push_back(log.t[k]);
    r.x.push_back(log.x[k]);
    r.xv.push_back(log.xv[k]);
    if (!log.pc.empty()) r.pc.push_back(log.pc[k]);
    if (!log.pa.empty()) r.pa.push_back(log.pa[k]);
    if (!log.pb.empty()) r.pb.push_back(log.pb[k]);
    r.ps.push_back(log.ps.empty() ? plant.supply_pressure : log.ps[k]);
    r.u.push_back(log.u[k]);
  }
  return r;
}

struct RecordCut {
  std::vector<FitRecord> records;
  std::vector<LogFitInfo> logs;    // one per log, in order
  std::vector<std::string> notes;  // one per log with dropped rows
  std::size_t holdout_begin = 0;   // the last log's first held-out row (its rows() if none)
};

// Every log into records: the last one without its last `holdout_fraction` (in [0, 1)), each
// split at its dropped rows into pieces of at least 50 rows (each gets its own shooting
// states). InputError if a log leaves fewer than 100 rows to fit.
RecordCut CutRecords(const std::vector<LogData>& logs, const PlantParams<double>& plant,
                     double holdout_fraction);

}  // namespace hydtune
