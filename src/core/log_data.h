// A log as typed columns (SI), as io's ReadLog gives it: what replay and identify work on.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

namespace hydtune {

struct LogData {
  std::string path;
  std::vector<double> t, x, xv, pc, u;      // required [s, m, m, Pa, m]; pc empty for four-way
  std::vector<double> pa, pb;               // a four-way plant's chambers [Pa]; else empty
  std::vector<double> ps;                   // empty if the log has no ps column
  std::vector<double> v, xv_dot;            // empty if absent
  std::vector<std::size_t> line;            // 1-based source line of each row
  std::vector<std::size_t> skipped_lines;   // with LogLimits::skip_bad_rows: dropped rows' lines
  std::string first_skip_reason;            // the first dropped row's error message
  std::size_t rows() const { return t.size(); }
};

}  // namespace hydtune
