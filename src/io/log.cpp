#include "io/log.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <map>
#include <optional>
#include <stdexcept>
#include <string_view>
#include <system_error>

#include "core/errors.h"
#include "io/replace_file.h"
#include "io/units.h"

namespace hydtune {
namespace {

struct Signal {
  const char* key;
  Dimension dim;
  bool required;
  std::vector<double> LogData::*member;
};

constexpr Signal kSignals[] = {
    {"t", Dimension::kTime, true, &LogData::t},
    {"x", Dimension::kLength, true, &LogData::x},
    {"xv", Dimension::kLength, true, &LogData::xv},
    {"pc", Dimension::kPressure, true, &LogData::pc},
    {"ps", Dimension::kPressure, false, &LogData::ps},
    {"u", Dimension::kLength, true, &LogData::u},
    {"v", Dimension::kVelocity, false, &LogData::v},
    {"xv_dot", Dimension::kVelocity, false, &LogData::xv_dot},
    // A four-way plant's chamber pressures, required in place of pc (ReadLog).
    {"pa", Dimension::kPressure, false, &LogData::pa},
    {"pb", Dimension::kPressure, false, &LogData::pb},
};

bool IsFourWayPressure(std::string_view key) { return key == "pa" || key == "pb"; }

std::vector<std::string> SignalKeys() {
  std::vector<std::string> keys;
  for (const auto& s : kSignals) keys.emplace_back(s.key);
  return keys;
}

const Signal* FindSignal(const std::string& key) {
  for (const auto& s : kSignals)
    if (key == s.key) return &s;
  return nullptr;
}

std::string Num(double v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

std::string_view Trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r'))
    s.remove_suffix(1);
  return s;
}

void Split(std::string_view line, std::vector<std::string_view>& fields) {
  fields.clear();
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = line.find(',', start);
    if (comma == std::string_view::npos) {
      fields.push_back(line.substr(start));
      return;
    }
    fields.push_back(line.substr(start, comma - start));
    start = comma + 1;
  }
}

// SI factor of `unit` for `dim` ("" = SI). All units in the table are linear without offset.
double UnitFactor(const std::string& unit, Dimension dim) {
  if (unit.empty()) return 1.0;
  return ParseQuantity("1 " + unit, dim);
}

// Reads lines in fixed chunks so that an overlong line is refused after at most
// max_line + chunk bytes, never held whole.
class LineReader {
 public:
  LineReader(std::FILE* f, const std::string& path, const LogLimits& limits)
      : f_(f), path_(path), limits_(limits), buf_(1 << 16) {}

  // false at end of file. `line` excludes the line end ("\n" or "\r\n").
  bool Next(std::string& line) {
    line.clear();
    bool any = false;
    while (true) {
      if (pos_ == end_) {
        if (eof_ || !Fill()) break;
      }
      any = true;
      const char* start = buf_.data() + pos_;
      const auto* nl = static_cast<const char*>(std::memchr(start, '\n', end_ - pos_));
      const std::size_t n = nl ? static_cast<std::size_t>(nl - start) : end_ - pos_;
      // +1 leaves room for the '\r' of a CRLF line end.
      if (line.size() + n > limits_.max_line_bytes + 1) TooLong();
      line.append(start, n);
      pos_ += n;
      if (nl) {
        ++pos_;
        break;
      }
    }
    if (!any) return false;
    ++line_number_;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.size() > limits_.max_line_bytes) TooLong();
    return true;
  }

  std::size_t line_number() const { return line_number_; }

 private:
  bool Fill() {
    pos_ = 0;
    end_ = std::fread(buf_.data(), 1, buf_.size(), f_);
    if (end_ == 0) {
      if (std::ferror(f_)) throw InputError(path_ + ": read error (" + std::strerror(errno) + ")");
      eof_ = true;
      return false;
    }
    total_ += end_;
    if (total_ > limits_.max_file_bytes) {
      throw InputError(path_ + ": file is over the limit of " +
                       std::to_string(limits_.max_file_bytes) + " bytes");
    }
    return true;
  }

  [[noreturn]] void TooLong() const {
    throw InputError(path_ + ":" + std::to_string(line_number_ + 1) + ": line longer than " +
                     std::to_string(limits_.max_line_bytes) + " bytes");
  }

  std::FILE* f_;
  const std::string& path_;
  const LogLimits& limits_;
  std::vector<char> buf_;
  std::size_t pos_ = 0;
  std::size_t end_ = 0;
  std::size_t total_ = 0;
  std::size_t line_number_ = 0;
  bool eof_ = false;
};

// An open CSV file with its header read: rows are read one at a time with their fields split
// (views into the current line) and numbers parsed with the checks every log gets.
class CsvReader {
 public:
  CsvReader(const std::string& path, const LogLimits& limits)
      : path_(path), limits_(limits), file_{Open(path, limits)}, reader_(file_.f, path_, limits_) {
    if (!reader_.Next(line_)) throw InputError(path_ + ": empty file; expected a CSV header line");
    if (line_.rfind("\xEF\xBB\xBF", 0) == 0) line_.erase(0, 3);
    Split(line_, fields_);
    for (std::size_t i = 0; i < fields_.size(); ++i) {
      std::string_view name = Trim(fields_[i]);
      if (name.size() >= 2 && name.front() == '"' && name.back() == '"')
        name = name.substr(1, name.size() - 2);
      names_.emplace_back(name);
      if (!header_.emplace(std::string(name), i).second) duplicated_.emplace_back(name);
    }
  }

  // Index of a header column, or nullopt; a duplicated name is ambiguous and refused.
  std::optional<std::size_t> Find(const std::string& name) const {
    const auto it = header_.find(name);
    if (it == header_.end()) return std::nullopt;
    for (const auto& d : duplicated_)
      if (d == name) throw InputError(path_ + ":1: column '" + name + "' appears more than once");
    return it->second;
  }

  std::string HeaderList() const {
    std::string out;
    for (const auto& n : names_) out += (out.empty() ? "'" : ", '") + n + "'";
    return out;
  }

  // Next data row; false at the end. Blank lines are allowed only at the end.
  bool NextRow() {
    while (reader_.Next(line_)) {
      if (Trim(line_).empty()) {
        if (blank_line_ == 0) blank_line_ = reader_.line_number();
        continue;
      }
      if (blank_line_ != 0) {
        throw InputError(path_ + ":" + std::to_string(blank_line_) +
                         ": blank line inside the data");
      }
      Split(line_, fields_);
      if (fields_.size() != names_.size()) {
        Fail(std::to_string(fields_.size()) + " fields, expected " + std::to_string(names_.size()) +
             " as in the header");
      }
      return true;
    }
    return false;
  }

  // Field `i` of the current row as a finite double; `label` ("column 'pc'") names it.
  double Number(std::size_t i, const std::string& label) const {
    const std::string_view text = Trim(fields_[i]);
    if (text.empty()) Fail(label + ": empty field");
    const char* begin = text.data();
    const char* end = text.data() + text.size();
    if (*begin == '+') ++begin;  // from_chars takes no '+'
    double raw = 0.0;
    const auto [ptr, ec] = std::from_chars(begin, end, raw);
    if (ec == std::errc::invalid_argument || ptr != end)
      Fail(label + ": '" + std::string(text) + "' is not a number");
    if (ec == std::errc::result_out_of_range)
      Fail(label + ": '" + std::string(text) + "' is outside the range of a double");
    if (!std::isfinite(raw)) Fail(label + ": '" + std::string(text) + "' is not a finite number");
    return raw;
  }

  std::string_view Field(std::size_t i) const { return Trim(fields_[i]); }

  // "path:line: message" for the current line.
  [[noreturn]] void Fail(const std::string& message) const {
    throw InputError(path_ + ":" + std::to_string(reader_.line_number()) + ": " + message);
  }

  std::size_t line_number() const { return reader_.line_number(); }

 private:
  static std::FILE* Open(const std::string& path, const LogLimits& limits) {
    std::FILE* f = std::fopen(path.c_str(), "rb");
    if (f == nullptr) throw InputError(path + ": cannot open (" + std::strerror(errno) + ")");
    struct stat st {};
    if (::fstat(::fileno(f), &st) == 0) {
      std::string error;
      if (S_ISDIR(st.st_mode)) {
        error = path + ": cannot open (" + std::strerror(EISDIR) + ")";
      } else if (S_ISREG(st.st_mode) &&
                 static_cast<unsigned long long>(st.st_size) > limits.max_file_bytes) {
        error = path + ": file is " + std::to_string(st.st_size) + " bytes, over the limit of " +
                std::to_string(limits.max_file_bytes) + " bytes";
      }
      if (!error.empty()) {
        std::fclose(f);
        throw InputError(error);
      }
    }
    return f;
  }

  // A member, not a destructor: it must also close when the constructor throws.
  struct File {
    explicit File(std::FILE* file) : f(file) {}
    ~File() { std::fclose(f); }
    File(const File&) = delete;
    File& operator=(const File&) = delete;
    std::FILE* f;
  };

  const std::string path_;
  const LogLimits limits_;
  File file_;
  LineReader reader_;
  std::string line_;
  std::vector<std::string_view> fields_;
  std::vector<std::string> names_;
  std::map<std::string, std::size_t> header_;
  std::vector<std::string> duplicated_;
  std::size_t blank_line_ = 0;
};

// One signal's source column and scaling.
struct Binding {
  std::size_t index;
  std::string label;  // for messages: "column 'pc'", or "column 'P_A' (pc)" when mapped
  double factor;
  double gain;
  double offset;
  std::vector<double>* out;
  const Signal* signal;
  std::string column;  // its name in the file
};

double Median(std::vector<double> v) {
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

double MaxAbs(const std::vector<double>& v) {
  double m = 0.0;
  for (double x : v) m = std::max(m, std::fabs(x));
  return m;
}

// The unit of the signal's dimension, other than the one it was read in, that brings `value`
// (as read, SI) into [lo, hi], nearest `target`; "" if none does.
std::string LikelyUnit(const Binding& b, double value, double lo, double hi, double target) {
  std::string best;
  double best_distance = INFINITY;
  for (const std::string& unit : UnitSymbols(b.signal->dim)) {
    const double f = UnitFactor(unit, b.signal->dim);
    // A spool is logged in mm or um: "cm" would only be a coincidence of the factors.
    if (f == b.factor || (std::string_view(b.signal->key) == "xv" && unit == "cm")) continue;
    const double v = value / b.factor * f;
    if (!(v >= lo && v <= hi) || v == 0.0) continue;
    const double d = std::fabs(std::log(std::fabs(v) / target));
    if (d < best_distance) {
      best_distance = d;
      best = unit;
    }
  }
  return best;
}

// A column map that reads `bindings` (by their signal key) in `unit`, as --columns takes it.
// Appended piece by piece (GCC 12 warns falsely on the temporaries of `a + b + c`).
std::string MapExample(const std::vector<const Binding*>& bindings, const std::string& unit) {
  std::string out = "{";
  for (const Binding* b : bindings) {
    if (out.size() > 1) out += ", ";
    out += '"';
    out += b->signal->key;
    out += "\": {\"column\": \"";
    out += b->column;
    out += "\", \"unit\": \"";
    out += unit;
    out += "\"}";
  }
  out += '}';
  return out;
}

// The end of a unit message: the likely unit and how to say it with --columns.
std::string ColumnsPointer(const std::vector<const Binding*>& bindings, const std::string& unit) {
  if (unit.empty()) {
    return "; a log is read in SI units unless `--columns MAP.json` maps its columns (JSON: "
           "signal -> {\"column\": NAME, \"unit\": UNIT, \"gain\": G, \"offset\": O})";
  }
  const bool several = bindings.size() > 1;
  return std::string(several ? "; the pressures look" : "; it looks") + " like " + unit +
         ": a log is read in SI units unless `--columns MAP.json` maps " +
         (several ? "them" : "it") + ", here MAP.json = " + MapExample(bindings, unit);
}

// The log's bindings by signal key, and its failures: InputError naming the log and column.
struct LogColumns {
  const std::string& path;
  const std::vector<Binding>& bindings;
  const Binding* Find(const char* key) const {
    for (const Binding& b : bindings)
      if (std::string_view(b.signal->key) == key) return &b;
    return nullptr;
  }
  [[noreturn]] void Fail(const Binding& b, const std::string& message) const {
    throw InputError(path + ": " + b.label + ": " + message);
  }
};

// Time: 10 Hz to 100 kHz covers every servo log; a time in ms (or us) is 1e3 (1e6) too slow.
void CheckSampleInterval(const LogColumns& c, const LogData& log) {
  std::vector<double> dt;
  for (std::size_t k = 1; k < log.t.size(); ++k) dt.push_back(log.t[k] - log.t[k - 1]);
  const double dt_median = Median(dt);
  if (const Binding* b = c.Find("t"); !(dt_median >= 1e-5 && dt_median <= 0.1)) {
    const std::string unit = LikelyUnit(*b, dt_median, 1e-5, 0.1, 1e-3);
    c.Fail(*b, "the median sample interval is " + ShortNumber(4, dt_median) +
                   " s, outside 1e-5 to 0.1 s (10 Hz to 100 kHz) for a servo log" +
                   ColumnsPointer({b}, unit));
  }
}

// A pressure a log of this plant holds: p_c, or a four-way plant's p_a and p_b.
struct LoggedPressure {
  const Binding* b;
  double median, max;
  const char* symbol;
};

// A control (chamber) pressure is a fraction of the supply; it is implausible above 3 p_s or
// when it never reaches 1 % of p_s.
bool PlausiblePressure(const LoggedPressure& q, double scale, double ps_ref) {
  return q.median * scale <= 3.0 * ps_ref && q.max * scale >= 0.01 * ps_ref;
}

// Supply pressure: within a factor 2 of the plant's nominal one. The failure's column map also
// rescales the pressures that the supply's likely unit makes plausible. Returns the logged
// supply's median, the reference of the pressures' check.
double CheckSupplyPressure(const LogColumns& c, const LogData& log,
                           const std::vector<LoggedPressure>& pressures, double ps_plant) {
  const Binding* ps = c.Find("ps");
  const double ps_median = Median(log.ps);
  if (!(ps_median >= 0.5 * ps_plant && ps_median <= 2.0 * ps_plant)) {
    const std::string unit = LikelyUnit(*ps, ps_median, 0.5 * ps_plant, 2.0 * ps_plant, ps_plant);
    std::vector<const Binding*> mapped = {ps};
    for (auto q = pressures.rbegin(); q != pressures.rend(); ++q) {
      if (!unit.empty() && !PlausiblePressure(*q, 1.0, ps_plant)) {
        const double scale = UnitFactor(unit, Dimension::kPressure) / q->b->factor;
        if (PlausiblePressure(*q, scale, ps_plant)) mapped.insert(mapped.begin(), q->b);
      }
    }
    c.Fail(*ps, "median " + ShortNumber(4, ps_median) +
                    " Pa is far from the plant's supply_pressure " + ShortNumber(4, ps_plant) +
                    " Pa (expected within a factor 2)" + ColumnsPointer(mapped, unit));
  }
  return ps_median;
}

// The supply pressure, then the control (or chamber) pressures against it.
void CheckPressures(const LogColumns& c, const LogData& log, const PlantParams<double>& plant) {
  const bool four_way = plant.configuration == Configuration::kFourWay;
  std::vector<LoggedPressure> pressures;
  if (four_way) {
    pressures.push_back({c.Find("pa"), Median(log.pa), MaxAbs(log.pa), "p_a"});
    pressures.push_back({c.Find("pb"), Median(log.pb), MaxAbs(log.pb), "p_b"});
  } else {
    pressures.push_back({c.Find("pc"), Median(log.pc), MaxAbs(log.pc), "p_c"});
  }
  const double ps_ref = log.ps.empty()
                            ? plant.supply_pressure
                            : CheckSupplyPressure(c, log, pressures, plant.supply_pressure);
  for (const LoggedPressure& q : pressures) {
    if (PlausiblePressure(q, 1.0, ps_ref)) continue;
    const std::string unit = LikelyUnit(*q.b, q.median, 0.01 * ps_ref, 1.5 * ps_ref, 0.5 * ps_ref);
    c.Fail(*q.b, "median " + ShortNumber(4, q.median) + " Pa, largest |" + q.symbol + "| " +
                     ShortNumber(4, q.max) + " Pa: a " + (four_way ? "chamber" : "control") +
                     " pressure between 1 % and 3 x the supply pressure " + ShortNumber(4, ps_ref) +
                     " Pa was expected" + ColumnsPointer({q.b}, unit));
  }
}

// Position: x includes L; the extension must fit the stroke (3 x, for logs past a stop).
void CheckPosition(const LogColumns& c, const LogData& log, const PlantParams<double>& plant) {
  const Binding* x = c.Find("x");
  const double x_median = Median(log.x);
  const double L = plant.retracted_length, stroke = plant.stroke;
  if (x_median - L <= 3.0 * stroke) return;
  // The extension x - L in the likely unit lies in (0, stroke].
  std::string unit;
  double best = INFINITY;
  for (const std::string& u : UnitSymbols(Dimension::kLength)) {
    const double f = UnitFactor(u, Dimension::kLength);
    const double ext = x_median / x->factor * f - L;
    if (f == x->factor || !(ext > 0.0 && ext <= stroke)) continue;
    const double d = std::fabs(std::log(ext / (0.5 * stroke)));
    if (d < best) best = d, unit = u;
  }
  c.Fail(*x, "median " + ShortNumber(4, x_median) + " m puts the piston " +
                 ShortNumber(4, x_median - L) + " m past the retracted length L = " +
                 ShortNumber(4, L) + " m, beyond the stroke " + ShortNumber(4, stroke) + " m" +
                 ColumnsPointer({x}, unit));
}

// A log a user would not mean for this plant: a sample interval no servo log has, a supply
// pressure far from the plant's, pressures, positions or spool strokes a unit away from the
// plant's. The values are SI as read (after the column map); InputError naming the log, the
// column, the likely unit and --columns.
void CheckLogUnits(const std::string& path, const LogData& log,
                   const std::vector<Binding>& bindings, const PlantParams<double>& plant) {
  const LogColumns c{path, bindings};
  CheckSampleInterval(c, log);
  CheckPressures(c, log, plant);
  CheckPosition(c, log, plant);
  // Spool: |x_v| stays within the spool limit (3 x for sensor offsets and noise).
  const Binding* xv = c.Find("xv");
  const double xv_max = MaxAbs(log.xv), limit = plant.valve.spool_limit;
  if (!(xv_max <= 3.0 * limit)) {
    const std::string unit = LikelyUnit(*xv, xv_max, 1e-3 * limit, 1.5 * limit, 0.5 * limit);
    c.Fail(*xv, "largest |x_v| " + ShortNumber(4, xv_max) +
                    " m is beyond the plant's valve.spool_limit " + ShortNumber(4, limit) + " m" +
                    ColumnsPointer({xv}, unit));
  }
}

// The column map's signals: known, and of this plant's configuration (a four-way plant's log
// has pa and pb in place of pc).
void CheckColumnMap(const std::string& path, const ColumnMap& columns, bool four_way) {
  const std::vector<std::string> keys = SignalKeys();
  for (const auto& [key, spec] : columns) {
    if (FindSignal(key) == nullptr) {
      const std::string near = NearestName(key, keys);
      throw InputError(path + ": column map: unknown signal '" + key + "'" +
                       (near.empty() ? "" : " (did you mean '" + near + "'?)"));
    }
  }
  for (const auto& [key, spec] : columns) {
    if (four_way && key == "pc")
      throw InputError(path + ": column map: signal 'pc' is no signal of a four_way plant (did "
                       "you mean 'pa' and 'pb', the chamber pressures?)");
    if (!four_way && IsFourWayPressure(key))
      throw InputError(path + ": column map: signal '" + key + "' is a four_way plant's (did you "
                       "mean 'pc', the control pressure?)");
  }
}

// Each signal of the configuration to its column of `csv` and scaling, into `log`'s member.
// InputError for a missing required (or mapped) column or a bad unit.
std::vector<Binding> BindColumns(const std::string& path, const ColumnMap& columns, bool four_way,
                                 const CsvReader& csv, LogData* log) {
  std::vector<Binding> bindings;
  for (const auto& s : kSignals) {
    const std::string_view key = s.key;
    if (four_way ? key == "pc" : IsFourWayPressure(key)) continue;  // the other configuration's
    const bool required = s.required || (four_way && IsFourWayPressure(key));
    const auto it = columns.find(s.key);
    const ColumnSpec* spec = it == columns.end() ? nullptr : &it->second;
    const std::string name = spec && !spec->column.empty() ? spec->column : s.key;
    const std::optional<std::size_t> col = csv.Find(name);
    if (!col) {
      if (!required && spec == nullptr) continue;
      std::string msg = path + ":1: missing column '" + name + "'";
      if (name != s.key) msg += " (mapped to '" + std::string(s.key) + "' by the column map)";
      if (required)
        msg += four_way ? "; required columns of a four_way plant's log: t, x, xv, pa, pb, u"
                        : "; required columns: t, x, xv, pc, u";
      throw InputError(msg);
    }
    double factor = 1.0;
    if (spec != nullptr) {
      try {
        factor = UnitFactor(spec->unit, s.dim);
      } catch (const std::invalid_argument& e) {
        throw InputError(path + ": column map '" + s.key + "': " + e.what());
      }
    }
    const std::string label =
        "column '" + name + "'" + (name == s.key ? "" : " (" + std::string(s.key) + ")");
    bindings.push_back({*col, label, factor, spec ? spec->gain : 1.0, spec ? spec->offset : 0.0,
                        &(log->*s.member), &s, name});
  }
  return bindings;
}

// The current row into the bindings' columns: finite after scaling, time strictly increasing,
// and (with a plant) x > L. InputError naming the line.
void ReadRow(CsvReader& csv, const std::vector<Binding>& bindings, const PlantParams<double>* plant,
             const LogData& log) {
  for (const Binding& b : bindings) {
    const double value = b.factor * (csv.Number(b.index, b.label) * b.gain + b.offset);
    if (!std::isfinite(value))
      csv.Fail(b.label + ": '" + std::string(csv.Field(b.index)) + "' is not finite after scaling");
    b.out->push_back(value);
  }
  const std::vector<double>& t = log.t;
  if (t.size() >= 2 && !(t.back() > t[t.size() - 2])) {
    csv.Fail("time " + Num(t.back()) + " is not after the previous row's " + Num(t[t.size() - 2]) +
             " (time must be strictly increasing)");
  }
  if (plant != nullptr && !(log.x.back() > plant->retracted_length)) {
    csv.Fail("x = " + Num(log.x.back()) + " m is at or below the retracted length L = " +
             Num(plant->retracted_length) + " m: outside the model's domain (x > L)");
  }
}

}  // namespace

LogData ReadLog(const std::string& path, const ColumnMap& columns, const PlantParams<double>* plant,
                const LogLimits& limits) {
  // Without a plant, a three-way log.
  const bool four_way = plant != nullptr && plant->configuration == Configuration::kFourWay;
  CheckColumnMap(path, columns, four_way);
  CsvReader csv(path, limits);
  LogData log;
  log.path = path;
  const std::vector<Binding> bindings = BindColumns(path, columns, four_way, csv, &log);
  while (csv.NextRow()) {
    const std::size_t kept = log.t.size();  // every bound column holds `kept` rows
    try {
      ReadRow(csv, bindings, plant, log);
    } catch (const InputError& e) {
      if (!limits.skip_bad_rows) throw;
      for (const Binding& b : bindings) b.out->resize(kept);
      if (log.skipped_lines.empty()) log.first_skip_reason = e.what();
      log.skipped_lines.push_back(csv.line_number());
      continue;
    }
    log.line.push_back(csv.line_number());
  }
  if (log.rows() < 2) {
    throw InputError(path + ": " + std::to_string(log.rows()) +
                     " data rows; a log needs at least 2");
  }
  if (plant != nullptr) CheckLogUnits(path, log, bindings, *plant);
  return log;
}

std::vector<std::vector<double>> ReadCsvColumns(const std::string& path,
                                                const std::vector<std::string>& names,
                                                const LogLimits& limits) {
  CsvReader csv(path, limits);
  std::vector<std::size_t> index;
  std::vector<std::string> labels;
  for (const auto& name : names) {
    labels.push_back("column '" + name + "'");
    const std::optional<std::size_t> col = csv.Find(name);
    if (!col) {
      throw InputError(path + ":1: missing column '" + name + "'; the header has " +
                       csv.HeaderList());
    }
    index.push_back(*col);
  }
  std::vector<std::vector<double>> out(names.size());
  while (csv.NextRow()) {
    for (std::size_t k = 0; k < names.size(); ++k)
      out[k].push_back(csv.Number(index[k], labels[k]));
  }
  if (!names.empty() && out[0].empty()) throw InputError(path + ": no data rows");
  return out;
}

ColumnMap LoadColumnMap(const std::string& path) {
  const Json root_json = LoadJsonFile(path);
  ObjectReader root(root_json, path, "");
  ColumnMap map;
  for (const auto& s : kSignals) {
    auto r = root.OptionalObject(s.key);
    if (!r) continue;
    ColumnSpec spec;
    spec.column = r->String("column");
    if (spec.column.empty()) r->Fail("column", "expected a column name, got an empty string");
    spec.unit = r->String("unit", "");
    try {
      UnitFactor(spec.unit, s.dim);
    } catch (const std::invalid_argument& e) {
      r->Fail("unit", e.what());
    }
    spec.gain = r->Number("gain", Dimension::kDimensionless, 1.0);
    if (spec.gain == 0.0) r->Fail("gain", "expected a non-zero number, got 0");
    spec.offset = r->Number("offset", Dimension::kDimensionless, 0.0);
    r->Finish();
    map.emplace(s.key, std::move(spec));
  }
  root.Finish();
  return map;
}

namespace {

// Room for one field: the longest shortest-round-trip double ("-2.2250738585072014e-308", 24
// characters) and its separator, rounded up.
constexpr std::size_t kMaxFieldBytes = 32;
// The file writer's buffer; a row wider than it is written through a larger one. Each write(2)
// costs about 20 us here (a VM): 1.8 MB took 1.7 ms in 64 KiB writes, 1.1 ms in 256 KiB ones.
constexpr std::size_t kFileBufferBytes = 256 * 1024;

std::string HeaderLine(const char* who, const std::vector<std::string>& header) {
  if (header.empty()) throw std::logic_error(std::string(who) + ": empty header");
  std::string line;
  for (std::size_t i = 0; i < header.size(); ++i) {
    if (header[i].find_first_of(",\r\n\"") != std::string::npos)
      throw std::logic_error(std::string(who) + ": column name '" + header[i] + "' needs quoting");
    if (i > 0) line += ',';
    line += header[i];
  }
  line += '\n';
  return line;
}

void CheckRowSize(const char* who, std::size_t n, std::size_t columns) {
  if (n != columns) {
    throw std::logic_error(std::string(who) + "::Row: " + std::to_string(n) + " values for " +
                           std::to_string(columns) + " columns");
  }
}

// Writes one row at `p`, which has room for n * kMaxFieldBytes bytes; returns its end. Each
// number is the shortest text that reads back to the same double.
char* FormatRow(char* p, const double* values, std::size_t n) {
  char* const end = p + n * kMaxFieldBytes;
  for (std::size_t i = 0; i < n; ++i) {
    if (i > 0) *p++ = ',';
    p = std::to_chars(p, end, values[i]).ptr;
  }
  *p++ = '\n';
  return p;
}

}  // namespace

CsvWriter::CsvWriter(const std::vector<std::string>& header)
    : columns_(header.size()), text_(HeaderLine("CsvWriter", header)) {}

void CsvWriter::Row(const std::vector<double>& values) { Row(values.data(), values.size()); }

void CsvWriter::Row(const double* values, std::size_t n) {
  CheckRowSize("CsvWriter", n, columns_);
  const std::size_t old = text_.size();
  text_.resize(old + n * kMaxFieldBytes);
  text_.resize(FormatRow(text_.data() + old, values, n) - text_.data());
}

CsvFileWriter::CsvFileWriter(const std::string& path, const std::vector<std::string>& header)
    : path_(path),
      tmp_(path + ".tmp." + std::to_string(::getpid())),
      columns_(header.size()),
      buf_(std::max(kFileBufferBytes, 2 * columns_ * kMaxFieldBytes)) {
  const std::string line = HeaderLine("CsvFileWriter", header);
  fd_ = ::open(tmp_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0666);
  if (fd_ < 0) Fail(errno, nullptr);
  if (line.size() > buf_.size()) buf_.resize(line.size());
  std::memcpy(buf_.data(), line.data(), line.size());
  used_ = line.size();
}

CsvFileWriter::~CsvFileWriter() {
  if (fd_ >= 0) {
    ::close(fd_);
    ::unlink(tmp_.c_str());
  }
}

void CsvFileWriter::Row(const double* values, std::size_t n) {
  CheckRowSize("CsvFileWriter", n, columns_);
  if (buf_.size() - used_ < n * kMaxFieldBytes) Flush();
  used_ = FormatRow(buf_.data() + used_, values, n) - buf_.data();
}

void CsvFileWriter::Flush() {
  const char* p = buf_.data();
  std::size_t left = used_;
  while (left > 0) {
    const ssize_t w = ::write(fd_, p, left);
    if (w < 0) {
      if (errno == EINTR) continue;
      Fail(errno, nullptr);
    }
    p += w;
    left -= static_cast<std::size_t>(w);
  }
  used_ = 0;
}

void CsvFileWriter::Commit() {
  if (fd_ < 0) throw std::logic_error("CsvFileWriter::Commit: already committed");
  Flush();
  const int fd = fd_;
  fd_ = -1;  // closed below whatever happens; the temporary file is still ours to remove
  if (::close(fd) != 0) {
    const int err = errno;
    ::unlink(tmp_.c_str());
    Fail(err, nullptr);
  }
  if (const int err = ReplaceFile(tmp_, path_); err != 0) {
    ::unlink(tmp_.c_str());
    Fail(err, "rename failed: ");
  }
}

void CsvFileWriter::Fail(int err, const char* what) {
  throw InputError(path_ + ": cannot write (" + (what ? what : "") +
                   std::strerror(err != 0 ? err : EIO) + ")");
}

}  // namespace hydtune
