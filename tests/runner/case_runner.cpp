// Runs one JSON-driven case (tests/cases/*.json): writes its inline files into a fresh temporary
// folder, runs the hydtune binary with the case's command, and checks the exit code, stderr, and
// bounds on numbers in the JSON or CSV files it wrote. Exit 0 = pass.
//
// Case keys:
//   "description": text
//   "labels": ["quick"]  the case's test tier (tests/tiers.cmake; read by CMake, not here)
//   "files": {"name": <JSON value written as JSON> | "<text written verbatim>"}
//   "command": ["simulate", "{source}/experiments/x.json", "--out", "{tmp}/out"]  (or a list of
//              such lists, run in order; each must exit 0 except the last)
//   "interrupt_after_s": send SIGINT to the last command after this many seconds
//   "exit_code": expected status of the (last) command (default 0)
//   "stderr_contains": ["substring", ...]   (the last command's stderr)
//   "stdout_contains": ["substring", ...]   (every command's stdout)
//   "checks": [{"file": "...", "path": "runs/name=pd/rms_error_m", "min": a, "max": b,
//               "equals": v}, {"file": "...", "exists": false},
//              {"csv_a": "...", "csv_b": "...", "column": "x", "abs": 1e-6, "rel": 1e-4},
//              (optional "column_b", "offset", "min_abs": CheckCsvPair)
//              {"csv": "...", "column": "ps", "stat": "last", "min": a, "max": b} (CheckCsvStat)
//              {"same_bytes": ["{tmp}/a/metrics.json", "{tmp}/b/metrics.json"]},
//              {"no_files_matching": "{tmp}/out/*.tmp*"}]  (a glob(3) pattern)
//              {"json_a": "...", "path_a": "...", "json_b": "...", "path_b": "...", "rel": r}
//              (two numbers in two JSON files agree to a relative tolerance; with
//              "max_ratio": q instead of "rel", a / b <= q; two strings must be equal)
//              {"file": "...", "path": "...", "target": v, "max_rel_error": r}
//              (|value - v| <= r |v|: an estimate against the true value)
//              {"sigma_honesty": ["{tmp}/a.json", ...], "path": "identification/parameters/x",
//               "target": v, "min_within_2": 3, "min_within_4": 5}  (an object with value and
//               std: how many of the files have the true value within 2 and 4 sigma)
//              {"estimates_a": "...", "estimates_b": "...", "path": "...", "sigmas": k}
//              (two {value, std} estimates agree within k combined sigmas)
//              {"rows": "{tmp}/x.csv" | "{tmp}/x.json", "path": "pareto/points" (JSON only),
//               "where": "feasible", "min_rows": 2, "non_decreasing": "cost",
//               "at_least": ["delay_margin_s", "min_delay_margin_s"]}
//              (the rows of a CSV, or the objects of a JSON array: of those whose "where" field
//              is true or nonzero, at least min_rows; a column that never falls from row to row;
//              a column at least another in every row; a missing or null number fails)
//              {"response": "{tmp}/a/analysis.json", "point": "x0.150_nominal", "metrics":
//               "{tmp}/s/metrics.json", "run": "pd_6hz", "frequency_hz": 6, "max_db": 1,
//               "max_deg": 5}  (analyze's closed loop against simulate's sine fit)
// Placeholders: {tmp} (the case's folder), {source} (the source tree).
#include <spawn.h>
#include <fcntl.h>
#include <glob.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

extern char** environ;
using Json = nlohmann::json;

namespace {

std::string g_tmp, g_source;
std::string g_stdout;  // every command's stdout, in order
double g_interrupt_after_s = 0.0;  // > 0: send SIGINT to the last command after this long
int g_failures = 0;

std::string Expand(std::string s) {
  for (const auto& [k, v] : {std::pair<std::string, std::string>{"{tmp}", g_tmp},
                             std::pair<std::string, std::string>{"{source}", g_source}}) {
    for (std::size_t pos; (pos = s.find(k)) != std::string::npos;) s.replace(pos, k.size(), v);
  }
  return s;
}

std::string ReadFile(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

void Fail(const std::string& msg) {
  std::cerr << "FAIL: " << msg << "\n";
  ++g_failures;
}

// Parses a JSON file the case wrote or names; a parse error is a failure naming the file.
bool ReadJson(const std::string& file, Json* out) {
  try {
    *out = Json::parse(ReadFile(file));
    return true;
  } catch (const std::exception& e) {
    Fail(file + ": " + e.what());
    return false;
  }
}

int Run(const std::vector<std::string>& args, std::string& err_text) {
  std::vector<std::string> argv = {HYDTUNE_BINARY};
  for (const auto& a : args) argv.push_back(Expand(a));
  std::vector<char*> cargs;
  for (auto& a : argv) cargs.push_back(a.data());
  cargs.push_back(nullptr);
  const std::string out = g_tmp + "/stdout.txt", err = g_tmp + "/stderr.txt";
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&fa, 1, out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addopen(&fa, 2, err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  pid_t pid;
  std::cout << "$";
  for (const auto& a : argv) std::cout << " " << a;
  std::cout << std::endl;
  if (posix_spawn(&pid, cargs[0], &fa, nullptr, cargs.data(), environ) != 0) {
    Fail("cannot start " + argv[0]);
    return -1;
  }
  posix_spawn_file_actions_destroy(&fa);
  if (g_interrupt_after_s > 0.0) {
    usleep(static_cast<useconds_t>(g_interrupt_after_s * 1e6));
    kill(pid, SIGINT);
  }
  int status = 0;
  waitpid(pid, &status, 0);
  err_text = ReadFile(err);
  const std::string out_text = ReadFile(out);
  g_stdout += out_text;
  std::cout << out_text << err_text;
  if (WIFSIGNALED(status)) {
    Fail("hydtune was killed by signal " + std::to_string(WTERMSIG(status)) + " (a crash)");
    return -1;
  }
  return WEXITSTATUS(status);
}

// "runs/name=pd/rms_error_m": object keys, array indices, or name=value selectors.
const Json* Select(const Json& root, const std::string& path) {
  const Json* cur = &root;
  std::stringstream ss(path);
  for (std::string seg; std::getline(ss, seg, '/');) {
    if (seg.empty()) continue;
    if (cur->is_array()) {
      const auto eq = seg.find('=');
      if (eq != std::string::npos) {
        const std::string k = seg.substr(0, eq), v = seg.substr(eq + 1);
        const Json* found = nullptr;
        for (const auto& e : *cur)
          if (e.is_object() && e.contains(k) && e[k].is_string() && e[k] == v) found = &e;
        if (!found) return nullptr;
        cur = found;
      } else {
        const std::size_t i = std::stoul(seg);
        if (i >= cur->size()) return nullptr;
        cur = &(*cur)[i];
      }
    } else if (cur->is_object() && cur->contains(seg)) {
      cur = &(*cur)[seg];
    } else {
      return nullptr;
    }
  }
  return cur;
}

std::vector<double> CsvColumn(const std::string& path, const std::string& name) {
  std::ifstream f(path);
  std::string line;
  std::vector<double> out;
  if (!std::getline(f, line)) return out;
  std::vector<std::string> header;
  std::stringstream hs(line);
  for (std::string h; std::getline(hs, h, ',');) header.push_back(h);
  std::size_t col = header.size();
  for (std::size_t i = 0; i < header.size(); ++i)
    if (header[i] == name) col = i;
  if (col == header.size()) return out;
  while (std::getline(f, line)) {
    std::stringstream ls(line);
    std::string field;
    for (std::size_t i = 0; i <= col && std::getline(ls, field, ','); ++i) {
    }
    out.push_back(std::strtod(field.c_str(), nullptr));
  }
  return out;
}

// Rows as field -> number: a CSV's (a header row, then numbers; empty is NaN) or a JSON array's
// objects (numbers, booleans as 1/0; null and anything else NaN).
bool ReadRows(const std::string& file, const Json& c, std::vector<std::map<std::string, double>>* rows) {
  if (file.size() > 4 && file.compare(file.size() - 4, 4, ".csv") == 0) {
    std::ifstream f(file);
    std::string line;
    if (!std::getline(f, line)) {
      Fail(file + ": no header");
      return false;
    }
    std::vector<std::string> header;
    std::stringstream hs(line);
    for (std::string h; std::getline(hs, h, ',');) header.push_back(h);
    while (std::getline(f, line)) {
      std::map<std::string, double> row;
      std::stringstream ls(line + ",");  // a trailing empty field still counts
      std::string field;
      for (std::size_t i = 0; i < header.size() && std::getline(ls, field, ','); ++i)
        row[header[i]] = field.empty() ? NAN : std::strtod(field.c_str(), nullptr);
      rows->push_back(row);
    }
    return true;
  }
  Json j;
  if (!ReadJson(file, &j)) return false;
  const Json* a = Select(j, c.value("path", std::string()));
  if (!a || !a->is_array()) {
    Fail(file + ": no array at " + c.value("path", std::string()));
    return false;
  }
  for (const auto& e : *a) {
    std::map<std::string, double> row;
    if (e.is_object())
      for (const auto& [k, v] : e.items())
        row[k] = v.is_number() ? v.get<double>() : v.is_boolean() ? (v.get<bool>() ? 1.0 : 0.0) : NAN;
    rows->push_back(row);
  }
  return true;
}

void CheckRows(const Json& c) {
  const std::string file = Expand(c["rows"]);
  std::vector<std::map<std::string, double>> all, rows;
  if (!ReadRows(file, c, &all)) return;
  auto get = [](const std::map<std::string, double>& r, const std::string& k) {
    const auto it = r.find(k);
    return it == r.end() ? NAN : it->second;
  };
  for (const auto& r : all) {
    const double w = c.contains("where") ? get(r, c["where"]) : 1.0;
    if (!std::isnan(w) && w != 0.0) rows.push_back(r);
  }
  std::cout << file << ": " << rows.size() << " of " << all.size() << " rows"
            << (c.contains("where") ? " with " + c["where"].get<std::string>() : "") << "\n";
  if (rows.size() < c.value("min_rows", 1u))
    Fail(file + ": " + std::to_string(rows.size()) + " rows, expected at least " +
         std::to_string(c.value("min_rows", 1u)));
  if (c.contains("non_decreasing")) {
    const std::string k = c["non_decreasing"];
    for (std::size_t i = 0; i < rows.size(); ++i) {
      const double v = get(rows[i], k);
      std::cout << "  " << k << "[" << i << "] = " << v << "\n";
      if (std::isnan(v)) Fail(file + ": row " + std::to_string(i) + " has no number " + k);
      else if (i > 0 && !(v >= get(rows[i - 1], k)))
        Fail(file + ": " + k + " falls at row " + std::to_string(i));
    }
  }
  if (c.contains("at_least")) {
    const std::string a = c["at_least"][0], b = c["at_least"][1];
    for (std::size_t i = 0; i < rows.size(); ++i) {
      const double x = get(rows[i], a), y = get(rows[i], b);
      std::cout << "  " << a << " = " << x << " >= " << b << " = " << y << "\n";
      if (!(x >= y)) Fail(file + ": row " + std::to_string(i) + ": " + a + " below " + b);
    }
  }
}

// analyze's closed loop x / x^d at one frequency against simulate's sine fit of the same run:
// {"response": analysis.json, "point": label, "metrics": metrics.json, "run": name,
//  "frequency_hz": f, "max_db": 1, "max_deg": 5}.
void CheckResponse(const Json& c) {
  Json ja, jm;
  const std::string a = Expand(c["response"]), m = Expand(c["metrics"]);
  if (!ReadJson(a, &ja) || !ReadJson(m, &jm)) return;
  const Json* pt = Select(ja, "points/label=" + c["point"].get<std::string>());
  const Json* run = Select(jm, "runs/name=" + c["run"].get<std::string>());
  if (!pt || !pt->contains("closed_loop")) return Fail(a + ": no point " + c["point"].dump());
  if (!run || !run->contains("amplitude_ratio") || !run->contains("phase_lag_deg"))
    return Fail(m + ": no sine fit for run " + c["run"].dump());
  const double f = c["frequency_hz"].get<double>();
  const Json* best = nullptr;
  for (const auto& q : (*pt)["closed_loop"])
    if (!best || std::abs(q["frequency_hz"].get<double>() - f) <
                     std::abs((*best)["frequency_hz"].get<double>() - f))
      best = &q;
  if (!best || std::abs((*best)["frequency_hz"].get<double>() - f) > 1e-9 * f)
    return Fail(a + ": no response at " + std::to_string(f) + " Hz (analyze --frequencies)");
  const double db_a = (*best)["magnitude_db"].get<double>(),
               db_s = 20.0 * std::log10((*run)["amplitude_ratio"].get<double>());
  const double lag_a = -(*best)["phase_deg"].get<double>(),
               lag_s = (*run)["phase_lag_deg"].get<double>();
  std::cout << c["run"].get<std::string>() << " at " << f << " Hz: analyze " << db_a << " dB, lag "
            << lag_a << " deg; simulate " << db_s << " dB, lag " << lag_s << " deg\n";
  if (!(std::abs(db_a - db_s) <= c["max_db"].get<double>()))
    Fail("magnitudes differ by " + std::to_string(db_a - db_s) + " dB");
  if (!(std::abs(lag_a - lag_s) <= c["max_deg"].get<double>()))
    Fail("phases differ by " + std::to_string(lag_a - lag_s) + " deg");
}

// Two CSV columns row by row: column in csv_a against column_b (default: the same name) in
// csv_b, less "offset" (default 0): the largest |a - b - offset| at most "abs" and at least
// "min_abs" (the files differ), the largest relative difference at most "rel".
void CheckCsvPair(const Json& c) {
  const std::string a = Expand(c["csv_a"]), b = Expand(c["csv_b"]), col = c["column"];
  const std::string col_b = c.value("column_b", col);
  const double offset = c.value("offset", 0.0);
  const auto va = CsvColumn(a, col), vb = CsvColumn(b, col_b);
  if (va.empty() || va.size() != vb.size())
    return Fail("column " + col + ": " + std::to_string(va.size()) + " vs " +
                std::to_string(vb.size()) + " rows");
  double worst_abs = 0.0, worst_rel = 0.0;
  for (std::size_t i = 0; i < va.size(); ++i) {
    const double d = std::abs(va[i] - vb[i] - offset);
    worst_abs = std::max(worst_abs, d);
    worst_rel = std::max(worst_rel, d / std::max(std::abs(va[i]), 1e-300));
  }
  std::cout << "column " << col << " - " << col_b << " - " << offset << ": max |.| = " << worst_abs
            << ", max rel = " << worst_rel << "\n";
  if (c.contains("abs") && !(worst_abs <= c["abs"].get<double>()))
    Fail("column " + col + " differs by " + std::to_string(worst_abs));
  if (c.contains("min_abs") && !(worst_abs >= c["min_abs"].get<double>()))
    Fail("column " + col + " differs by only " + std::to_string(worst_abs));
  if (c.contains("rel") && !(worst_rel <= c["rel"].get<double>()))
    Fail("column " + col + " differs by relative " + std::to_string(worst_rel));
}

// {"csv": file, "column": c, "stat": "last" | "min" | "max" | "mean", "from_row": k, "min": a,
//  "max": b}: a statistic of one column (over the rows from from_row, default 0) within bounds.
void CheckCsvStat(const Json& c) {
  const std::string file = Expand(c["csv"]), col = c["column"], stat = c["stat"];
  const auto all = CsvColumn(file, col);
  const std::size_t from = c.value("from_row", 0u);
  if (all.size() <= from) return Fail(file + ": no rows of column " + col);
  const std::vector<double> v(all.begin() + static_cast<long>(from), all.end());
  double x = v.back();
  if (stat == "min") x = *std::min_element(v.begin(), v.end());
  if (stat == "max") x = *std::max_element(v.begin(), v.end());
  if (stat == "mean") {
    x = 0.0;
    for (const double e : v) x += e / static_cast<double>(v.size());
  }
  std::cout << file << ": " << stat << " of " << col << " = " << x << "\n";
  if (c.contains("min") && !(x >= c["min"].get<double>()))
    Fail(col + " " + stat + " " + std::to_string(x) + " < min " + c["min"].dump());
  if (c.contains("max") && !(x <= c["max"].get<double>()))
    Fail(col + " " + stat + " " + std::to_string(x) + " > max " + c["max"].dump());
}

void Check(const Json& c) {
  if (c.contains("response")) return CheckResponse(c);
  if (c.contains("rows")) return CheckRows(c);
  if (c.contains("same_bytes")) {
    // Determinism: reruns must reproduce files exactly, not just within a tolerance.
    const std::string a = Expand(c["same_bytes"][0]), b = Expand(c["same_bytes"][1]);
    struct stat sa {}, sb {};
    if (stat(a.c_str(), &sa) != 0) return Fail(a + " was not written");
    if (stat(b.c_str(), &sb) != 0) return Fail(b + " was not written");
    const std::string ta = ReadFile(a), tb = ReadFile(b);
    if (ta != tb) {
      std::size_t i = 0;
      while (i < ta.size() && i < tb.size() && ta[i] == tb[i]) ++i;
      return Fail(a + " and " + b + " differ (sizes " + std::to_string(ta.size()) + ", " +
                  std::to_string(tb.size()) + "; first difference at byte " + std::to_string(i) +
                  ")");
    }
    std::cout << a << " == " << b << " (" << ta.size() << " bytes)\n";
    return;
  }
  if (c.contains("no_files_matching")) {
    // Leftover temporaries mean a write was not atomic or a failed run did not clean up.
    const std::string pattern = Expand(c["no_files_matching"]);
    glob_t g{};
    const int rc = glob(pattern.c_str(), 0, nullptr, &g);
    if (rc == 0) {
      for (std::size_t i = 0; i < g.gl_pathc; ++i) Fail(std::string(g.gl_pathv[i]) + " exists");
    } else if (rc != GLOB_NOMATCH) {
      Fail("glob failed on " + pattern);
    } else {
      std::cout << "no files match " << pattern << "\n";
    }
    globfree(&g);
    return;
  }
  if (c.contains("sigma_honesty")) {
    // A standard deviation is honest if the true value falls inside k sigma as often as a
    // Gaussian says: over several noise seeds, most within 2 sigma, all within 4.
    const std::string path = c["path"];
    const double target = c["target"].get<double>();
    int n2 = 0, n4 = 0, n = 0;
    double sum_z = 0.0, max_z = 0.0;
    for (const auto& f : c["sigma_honesty"]) {
      const std::string file = Expand(f);
      Json j;
      if (!ReadJson(file, &j)) return;
      const Json* v = Select(j, path);
      if (!v || !v->contains("value") || !v->contains("std") || !(*v)["std"].is_number())
        return Fail(file + ": no value and std at " + path);
      const double x = (*v)["value"].get<double>(), sd = (*v)["std"].get<double>();
      const double z = std::abs(x - target) / sd;
      std::cout << file << ": " << path << " = " << x << " +- " << sd << " (|z| = " << z
                << ")\n";
      sum_z += (x - target) / sd;
      max_z = std::max(max_z, z);
      ++n;
      n2 += z <= 2.0;
      n4 += z <= 4.0;
    }
    std::cout << path << ": " << n2 << " of " << n << " within 2 sigma, " << n4 << " within 4, mean z "
              << (n ? sum_z / n : 0.0) << ", max |z| " << max_z << "\n";
    if (n2 < c.value("min_within_2", n)) Fail(path + ": only " + std::to_string(n2) + " within 2 sigma");
    if (n4 < c.value("min_within_4", n)) Fail(path + ": only " + std::to_string(n4) + " within 4 sigma");
    return;
  }
  if (c.contains("estimates_a")) {
    // Two fits of the same quantity agree within k combined sigmas.
    const std::string a = Expand(c["estimates_a"]), b = Expand(c["estimates_b"]);
    Json ja, jb;
    if (!ReadJson(a, &ja) || !ReadJson(b, &jb)) return;
    const std::string path = c["path"];
    const Json* va = Select(ja, path);
    const Json* vb = Select(jb, path);
    if (!va || !va->contains("value") || !va->contains("std")) return Fail(a + ": no estimate at " + path);
    if (!vb || !vb->contains("value") || !vb->contains("std")) return Fail(b + ": no estimate at " + path);
    const double xa = (*va)["value"], sa = (*va)["std"], xb = (*vb)["value"], sb = (*vb)["std"];
    const double z = std::abs(xa - xb) / std::sqrt(sa * sa + sb * sb);
    std::cout << path << ": " << xa << " +- " << sa << " vs " << xb << " +- " << sb
              << " (" << z << " combined sigma)\n";
    if (!(z <= c["sigmas"].get<double>())) Fail(path + " differs by " + std::to_string(z) + " sigma");
    return;
  }
  if (c.contains("json_a")) {
    // Cross-file agreement, e.g. a re-simulated cost against the cost optimize reported.
    const std::string a = Expand(c["json_a"]), b = Expand(c["json_b"]);
    Json ja, jb;
    if (!ReadJson(a, &ja) || !ReadJson(b, &jb)) return;
    const Json* va = Select(ja, c["path_a"]);
    const Json* vb = Select(jb, c["path_b"]);
    if (va && vb && va->is_string() && vb->is_string()) {
      // Strings (a hash, a type) must be equal.
      std::cout << c["path_a"].get<std::string>() << " = " << *va << " vs " << *vb << "\n";
      if (*va != *vb) Fail("strings differ");
      return;
    }
    if (!va || !va->is_number()) return Fail(a + ": no number at " + c["path_a"].dump());
    if (!vb || !vb->is_number()) return Fail(b + ": no number at " + c["path_b"].dump());
    const double x = va->get<double>(), y = vb->get<double>();
    if (c.contains("max_ratio")) {
      // One result beats another: a / b <= max_ratio (e.g. tuned cost against a grid's).
      const double r = x / y;
      std::cout << c["path_a"].get<std::string>() << " = " << x << " vs " << y << " (ratio " << r
                << ")\n";
      if (!(r <= c["max_ratio"].get<double>()))
        Fail("ratio " + std::to_string(r) + " above " + c["max_ratio"].dump());
      return;
    }
    const double rel = std::abs(x - y) / std::max(std::abs(y), 1e-300);
    std::cout << c["path_a"].get<std::string>() << " = " << x << " vs " << y << " (rel " << rel
              << ")\n";
    if (!(rel <= c.value("rel", 0.0))) Fail("values differ by relative " + std::to_string(rel));
    return;
  }
  if (c.contains("csv_a")) return CheckCsvPair(c);
  if (c.contains("csv")) return CheckCsvStat(c);
  const std::string file = Expand(c["file"]);
  struct stat st {};
  const bool exists = stat(file.c_str(), &st) == 0;
  if (c.contains("exists")) {
    if (exists != c["exists"].get<bool>())
      Fail(file + (exists ? " exists" : " does not exist"));
    return;
  }
  if (!exists) return Fail(file + " was not written");
  Json j;
  if (!ReadJson(file, &j)) return;
  const std::string path = c["path"];
  const Json* v = Select(j, path);
  if (!v) return Fail(file + ": no value at " + path);
  std::cout << path << " = " << v->dump() << "\n";
  if (c.contains("equals") && *v != c["equals"]) Fail(path + " != " + c["equals"].dump());
  if (c.contains("min") || c.contains("max")) {
    if (!v->is_number()) return Fail(path + " is not a number: " + v->dump());
    const double x = v->get<double>();
    if (c.contains("min") && !(x >= c["min"].get<double>()))
      Fail(path + " = " + std::to_string(x) + " < min " + c["min"].dump());
    if (c.contains("max") && !(x <= c["max"].get<double>()))
      Fail(path + " = " + std::to_string(x) + " > max " + c["max"].dump());
  }
  if (c.contains("target")) {
    if (!v->is_number()) return Fail(path + " is not a number: " + v->dump());
    const double x = v->get<double>(), t = c["target"].get<double>();
    const double rel = std::abs(x - t) / std::abs(t);
    std::cout << path << ": relative error " << rel << " against " << t << "\n";
    if (!(rel <= c["max_rel_error"].get<double>()))
      Fail(path + " = " + std::to_string(x) + " is " + std::to_string(100 * rel) +
           " % from " + c["target"].dump());
  }
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: hydtune_case_runner CASE.json\n";
    return 2;
  }
  g_source = HYDTUNE_SOURCE_DIR;
  char tmpl[] = "/tmp/hydtune_case_XXXXXX";
  if (!mkdtemp(tmpl)) return 2;
  g_tmp = tmpl;
  const Json c = Json::parse(ReadFile(argv[1]));
  if (c.contains("files")) {
    for (const auto& [name, content] : c["files"].items()) {
      std::ofstream f(g_tmp + "/" + name, std::ios::binary);
      f << Expand(content.is_string() ? content.get<std::string>() : content.dump(2));
    }
  }
  std::vector<std::vector<std::string>> commands;
  if (c["command"][0].is_array()) {
    for (const auto& cmd : c["command"]) commands.push_back(cmd.get<std::vector<std::string>>());
  } else {
    commands.push_back(c["command"].get<std::vector<std::string>>());
  }
  std::string err;
  int code = 0;
  for (std::size_t i = 0; i < commands.size(); ++i) {
    if (i + 1 == commands.size()) g_interrupt_after_s = c.value("interrupt_after_s", 0.0);
    code = Run(commands[i], err);
    if (i + 1 < commands.size() && code != 0) {
      Fail("setup command exited " + std::to_string(code));
      break;
    }
  }
  const int want = c.value("exit_code", 0);
  if (code != want) Fail("exit code " + std::to_string(code) + ", expected " + std::to_string(want));
  for (const auto& s : c.value("stderr_contains", std::vector<std::string>{}))
    if (err.find(Expand(s)) == std::string::npos) Fail("stderr lacks \"" + s + "\"");
  for (const auto& s : c.value("stdout_contains", std::vector<std::string>{}))
    if (g_stdout.find(Expand(s)) == std::string::npos) Fail("stdout lacks \"" + s + "\"");
  if (c.contains("checks"))
    for (const auto& chk : c["checks"]) Check(chk);
  if (g_failures == 0) std::system(("rm -rf '" + g_tmp + "'").c_str());
  else std::cerr << "case folder kept: " << g_tmp << "\n";
  std::cout << (g_failures == 0 ? "PASS" : "FAIL") << "\n";
  return g_failures == 0 ? 0 : 1;
}
