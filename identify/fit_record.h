// A contiguous stretch of measured data the fit uses: one log, or the part of it that is not
// held out. The supply pressure is the measured p_s when the log has it.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "io/log.h"
#include "hydtune/plant.h"

namespace hydtune {

struct FitRecord {
  std::string source;  // log path
  std::vector<double> t, x, xv, pc, ps, u;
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
    r.pc.push_back(log.pc[k]);
    r.ps.push_back(log.ps.empty() ? plant.supply_pressure : log.ps[k]);
    r.u.push_back(log.u[k]);
  }
  return r;
}

}  // namespace hydtune
