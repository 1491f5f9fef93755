// Rig and simulation logs: CSV with a header. Canonical SI columns t,x,xv,pc,ps,u (any order);
// optional v and xv_dot; extra columns are ignored, so a run CSV is also a valid log. A
// four-way plant's log (ReadLog with that plant) has pa and pb in place of pc.
#pragma once

#include <cstddef>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "core/large_allocator.h"
#include "core/log_data.h"
#include "io/json_reader.h"
#include "hydtune/plant.h"

namespace hydtune {

// How a canonical signal is found in a rig's CSV: its column name, its unit (same table as the
// plant file; "" = SI), then an optional linear scale for signals logged in V or mA:
// SI value = (raw * gain + offset) converted from `unit`.
struct ColumnSpec {
  std::string column;
  std::string unit;
  double gain = 1.0;
  double offset = 0.0;
};
// Keys: t, x, xv, pc, ps, u, v, xv_dot; pa and pb in place of pc for a four-way plant. Missing
// keys map to the canonical name in SI.
using ColumnMap = std::map<std::string, ColumnSpec>;
ColumnMap LoadColumnMap(const std::string& path);

struct LogLimits {
  std::size_t max_line_bytes = 1u << 20;   // a longer line is refused without reading it whole
  std::size_t max_file_bytes = 1u << 30;   // configurable
  // identify --skip-bad-rows: a row with a bad value (not a number, NaN/inf, time not after the
  // previous kept row, x <= L) is dropped and its line recorded instead of being an error.
  // Structural errors (field count, blank lines inside the data, over-long lines) still throw.
  bool skip_bad_rows = false;
};


// Reads a log. InputError naming file and line for: a missing file or column, a non-numeric
// field, NaN or inf, time not strictly increasing, a line over the limit, and (when `plant` is
// given) a row with x <= L, which is outside the model's domain.
LogData ReadLog(const std::string& path, const ColumnMap& columns = {},
                const PlantParams<double>* plant = nullptr, const LogLimits& limits = {});

// Reads the named columns of any CSV with a header (same line limits and number checks as
// ReadLog); returns one vector per name, in order. InputError naming file and line.
std::vector<std::vector<double>> ReadCsvColumns(const std::string& path,
                                                const std::vector<std::string>& names,
                                                const LogLimits& limits = {});

// CSV text builder with round-trip precision: each number is the shortest text that reads back
// to the same double (std::to_chars). For small outputs; files go through CsvFileWriter.
class CsvWriter {
 public:
  explicit CsvWriter(const std::vector<std::string>& header);
  void Row(const std::vector<double>& values);
  void Row(const double* values, std::size_t n);
  const std::string& text() const { return text_; }

 private:
  std::size_t columns_;
  std::string text_;
};

// The same CSV text as CsvWriter, streamed through a fixed 256 KiB buffer into a temporary file
// beside `path` (path + ".tmp.<pid>") and put in place by Commit() (ReplaceFile): the text is
// never held whole, and `path` is either the old file or the complete new one. No fsync, as
// WriteFileAtomic. Destroyed without Commit() (an exception on the way), the temporary file is
// removed. InputError "<path>: cannot write (<reason>)" on any failure.
class CsvFileWriter {
 public:
  CsvFileWriter(const std::string& path, const std::vector<std::string>& header);
  ~CsvFileWriter();
  CsvFileWriter(const CsvFileWriter&) = delete;
  CsvFileWriter& operator=(const CsvFileWriter&) = delete;

  void Row(const double* values, std::size_t n);
  void Commit();

 private:
  void Flush();
  [[noreturn]] void Fail(int err, const char* what);

  std::string path_, tmp_;
  std::size_t columns_;
  int fd_ = -1;
  std::vector<char, LargeAllocator<char>> buf_;  // one huge page, not 64 faults (a VM's)
  std::size_t used_ = 0;
};

}  // namespace hydtune
