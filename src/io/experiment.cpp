#include "io/experiment.h"

#include <dirent.h>
#include <sys/stat.h>

#include <algorithm>

#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>

#include "core/errors.h"
#include "io/controller_reader.h"
#include "io/log.h"
#include "io/plot.h"
#include "io/signal_reader.h"
#include "io/simulate_report.h"
#include "io/trace_stream.h"

namespace hydtune {
namespace {

struct InitialSpec {
  std::optional<double> extension, v, pc, pa, pb, xv, xv_dot;
};

// Settings as they accumulate: experiment level first, then a run's overrides.
struct PendingSettings {
  RunSettings s;
  InitialSpec initial;
  std::shared_ptr<const Signal> reference_ext;  // in extension x - L
  bool dither_from_file = false;  // s.dither is a "file" reference's dither column
  std::optional<StepSpec> step_ext;
};

IntegratorConfig IntegratorFromJson(ObjectReader r) {
  IntegratorConfig c;
  c.type = r.Choice("type", {"rk", "cvode", "arkode"}, c.type);
  c.substeps = static_cast<int>(r.Integer("substeps", c.substeps, 1, 10000));
  c.rtol = r.Positive("rtol", Dimension::kDimensionless, c.rtol);
  c.max_steps = static_cast<long>(r.Integer("max_steps", c.max_steps, 10, 100000000));
  c.warm_start = r.Bool("warm_start", c.warm_start);
  if (c.warm_start && c.type != "cvode") r.Fail("warm_start", "applies to type \"cvode\" only");
  if (auto a = r.OptionalObject("atol")) {
    c.atol[kX] = a->Positive("x", Dimension::kLength, c.atol[kX]);
    c.atol[kV] = a->Positive("v", Dimension::kVelocity, c.atol[kV]);
    c.atol[kPc] = a->Positive("pc", Dimension::kPressure, c.atol[kPc]);
    c.atol[kXv] = a->Positive("xv", Dimension::kLength, c.atol[kXv]);
    c.atol[kXvDot] = a->Positive("xv_dot", Dimension::kVelocity, c.atol[kXvDot]);
    a->Finish();
    if (c.atol[kX] > 1e-9) a->Fail("x", "expected a position tolerance of 1e-9 m or tighter");
  }
  r.Finish();
  return c;
}

// "jitter": {"amplitude": "50 us", "timestamps": "nominal" | "measured"} (docs/model.md#rig-effects).
JitterConfig JitterFromJson(ObjectReader r) {
  JitterConfig j;
  if (!r.Has("amplitude"))
    r.Fail("amplitude", "missing: expected the largest sample-time offset (\"50 us\")");
  j.amplitude = r.NonNegative("amplitude", Dimension::kTime, 0.0);
  j.measured_timestamps = r.Choice("timestamps", {"nominal", "measured"}, "nominal") == "measured";
  r.Finish();
  return j;
}

// "reference": a signal, or hydtune excite's CSV ({"type": "file"}), whose dither column becomes
// the command dither; a later reference that is no file drops that dither again.
void ReadReference(ObjectReader& o, bool dither_beside, const std::string& base_dir,
                   PendingSettings& p) {
  const Json& j = o.json();
  p.step_ext.reset();
  if (p.dither_from_file) p.s.dither.reset();
  p.dither_from_file = false;
  if (IsExcitationFile(j)) {
    if (dither_beside)
      o.Fail("type", "a \"file\" excitation brings its own dither column, so \"command_dither\" "
                     "beside it is refused: remove one of the two");
    PlayedExcitation e = ExcitationFromJson(o, base_dir);
    p.reference_ext = std::move(e.reference_ext);
    p.s.dither = std::move(e.dither);
    p.dither_from_file = true;
    return;
  }
  if (j.contains("type") && j["type"] == "step") {
    StepSpec st{0.0, 0.0, 0.0};
    ObjectReader peek(j, o.file(), o.path());
    st.time = peek.NonNegative("time", Dimension::kTime, 0.0);
    st.initial = peek.Number("offset", Dimension::kLength, 0.0);
    st.final_value = st.initial + peek.Number("amplitude", Dimension::kLength);
    st.bandwidth = peek.Positive("bandwidth", Dimension::kFrequency, kSmoothStepBandwidth);
    st.order = static_cast<int>(
        peek.Integer("order", kSmoothStepOrder, kSmoothStepMinOrder, kSmoothStepMaxOrder));
    p.step_ext = st;
  }
  p.reference_ext = SignalFromJson(o, Dimension::kLength, base_dir);
}

void ReadSettings(ObjectReader& r, const std::string& base_dir, PendingSettings& p) {
  RunSettings& s = p.s;
  if (r.Has("duration")) s.duration = r.Positive("duration", Dimension::kTime);
  if (r.Has("sample_rate"))
    s.sample_rate = r.Positive("sample_rate", Dimension::kCyclicFrequency);
  if (r.Has("seed"))
    s.seed = static_cast<std::uint64_t>(r.Integer("seed", 1, 0, (1LL << 62)));
  if (auto o = r.OptionalObject("integrator")) s.integrator = IntegratorFromJson(*o);
  if (auto o = r.OptionalObject("sensors")) s.sensors = SensorsFromJson(*o);
  if (auto o = r.OptionalObject("jitter")) s.jitter = JitterFromJson(*o);
  if (auto o = r.OptionalObject("supply"))
    s.supply = SignalFromJson(*o, Dimension::kPressure, base_dir);
  if (auto o = r.OptionalObject("command_dither")) {
    s.dither = SignalFromJson(*o, Dimension::kLength, base_dir);
    p.dither_from_file = false;
  }
  if (auto o = r.OptionalObject("initial")) {
    InitialSpec& i = p.initial;
    i = {};
    i.extension = o->OptionalNumber("extension", Dimension::kLength);
    i.v = o->OptionalNumber("v", Dimension::kVelocity);
    i.pc = o->OptionalNumber("pc", Dimension::kPressure);
    i.pa = o->OptionalNumber("pa", Dimension::kPressure);  // a four-way plant's chambers
    i.pb = o->OptionalNumber("pb", Dimension::kPressure);
    i.xv = o->OptionalNumber("xv", Dimension::kLength);
    i.xv_dot = o->OptionalNumber("xv_dot", Dimension::kVelocity);
    o->Finish();
  }
  if (auto o = r.OptionalObject("reference"))
    ReadReference(*o, r.Has("command_dither"), base_dir, p);
  if (const Json* w = r.OptionalRaw("metrics_window")) {
    if (!w->is_array() || w->size() != 2)
      r.Fail("metrics_window", "expected [start, end] in seconds");
    double v[2];
    for (int k = 0; k < 2; ++k) {
      const Json& e = (*w)[k];
      if (e.is_number()) {
        v[k] = e.get<double>();
      } else if (e.is_string()) {
        try {
          v[k] = ParseQuantity(e.get<std::string>(), Dimension::kTime);
        } catch (const std::invalid_argument& ex) {
          r.Fail("metrics_window", ex.what());
        }
      } else {
        r.Fail("metrics_window", "expected [start, end] in seconds");
      }
    }
    if (!(std::isfinite(v[0]) && std::isfinite(v[1]) && v[0] >= 0.0 && v[1] > v[0]))
      r.Fail("metrics_window", "expected 0 <= start < end");
    s.metrics_window = std::make_pair(v[0], v[1]);
  }
}

RunSettings Resolve(const PendingSettings& p, const PlantParams<double>& plant, ObjectReader& r,
                    std::optional<StepSpec>& step) {
  RunSettings s = p.s;
  const double L = plant.retracted_length;
  if (!s.supply) s.supply = MakeConstant(plant.supply_pressure);
  std::optional<double> ext = p.initial.extension;
  if (!ext && p.reference_ext) ext = p.reference_ext->Value(0.0);
  if (!ext) r.Fail("initial", "missing: give initial.extension or a reference");
  if (!(*ext > 0.0 && *ext < plant.stroke))
    r.Fail("initial", "initial extension " + std::to_string(*ext) +
                          " m is outside the stroke (0, " + std::to_string(plant.stroke) + ") m");
  const double ps0 = s.supply->Value(0.0);
  if (!(ps0 > 0.0)) r.Fail("supply", "supply pressure at t = 0 must be positive");
  if (plant.configuration == Configuration::kFourWay) {
    if (p.initial.pc)
      r.Fail("initial", "\"pc\" is no state of a four_way plant; did you mean \"pa\" and "
                        "\"pb\" (the chamber pressures)?");
    FourWayState<double> y = FourWayEquilibrium(plant, L + *ext, ps0);
    if (p.initial.v) y[kFwV] = *p.initial.v;
    if (p.initial.pa) y[kPa] = *p.initial.pa;
    if (p.initial.pb) y[kPb] = *p.initial.pb;
    if (p.initial.xv) y[kFwXv] = *p.initial.xv;
    if (p.initial.xv_dot) y[kFwXvDot] = *p.initial.xv_dot;
    s.initial_four_way = y;
  } else {
    if (p.initial.pa || p.initial.pb)
      r.Fail("initial", "\"pa\" and \"pb\" are states of a four_way plant; did you mean "
                        "\"pc\" (the control pressure)?");
    State<double> y = Equilibrium(plant, L + *ext, ps0);
    if (p.initial.v) y[kV] = *p.initial.v;
    if (p.initial.pc) y[kPc] = *p.initial.pc;
    if (p.initial.xv) y[kXv] = *p.initial.xv;
    if (p.initial.xv_dot) y[kXvDot] = *p.initial.xv_dot;
    s.initial = y;
  }
  std::vector<std::unique_ptr<Signal>> terms;
  terms.push_back(p.reference_ext ? p.reference_ext->Clone() : MakeConstant(*ext));
  terms.push_back(MakeConstant(L));
  s.reference = MakeSum(std::move(terms));
  if (p.step_ext)
    step = StepSpec{p.step_ext->time, L + p.step_ext->initial, L + p.step_ext->final_value,
                    p.step_ext->bandwidth, p.step_ext->order};
  if (s.metrics_window && s.metrics_window->second > s.duration + 1e-12)
    r.Fail("metrics_window", "window ends after the run's duration");
  if (!(s.jitter.amplitude < 0.5 / s.sample_rate))
    r.Fail("jitter", "amplitude " + ShortNumber(6, s.jitter.amplitude) +
                         " s: expected less than half the sample period (" +
                         ShortNumber(6, 0.5 / s.sample_rate) + " s), so that samples keep their order");
  if (plant.configuration != Configuration::kFourWay && (s.sensors.pa || s.sensors.pb))
    r.Fail("sensors", "\"pa\" and \"pb\" are the chamber channels of a four_way plant; this "
                      "three_way plant's control pressure is \"pc\"");
  if (s.duration * s.sample_rate < 2.0) r.Fail("duration", "a run needs at least two samples");
  if (s.duration * s.sample_rate > 1e8) r.Fail("duration", "more than 1e8 samples: refused");
  return s;
}

}  // namespace

std::string DirName(const std::string& path) {
  const auto pos = path.find_last_of('/');
  if (pos == std::string::npos) return ".";
  if (pos == 0) return "/";
  return path.substr(0, pos);
}

std::string AbsolutePath(const std::string& path, const std::string& what) {
  char* abs = realpath(path.c_str(), nullptr);
  if (!abs) throw InputError(path + ": cannot open the " + what + " (" + std::strerror(errno) + ")");
  const std::string out = abs;
  std::free(abs);
  return out;
}

void EnsureDirectory(const std::string& dir) {
  if (dir.empty()) return;
  struct stat st {};
  if (stat(dir.c_str(), &st) == 0) {
    if (!S_ISDIR(st.st_mode)) throw InputError(dir + ": exists and is not a directory");
    return;
  }
  EnsureDirectory(DirName(dir));
  if (mkdir(dir.c_str(), 0777) != 0 && errno != EEXIST)
    throw InputError(dir + ": cannot create directory (" + std::strerror(errno) + ")");
}

ResolvedRunSettings ReadRunSettings(const RunSettings& base, ObjectReader* shared,
                                    ObjectReader& run, const PlantConfig& plant,
                                    const std::string& base_dir) {
  PendingSettings p;
  p.s = base;
  if (shared) ReadSettings(*shared, base_dir, p);
  ReadSettings(run, base_dir, p);
  ResolvedRunSettings out;
  out.settings = Resolve(p, plant.params, run, out.step);
  return out;
}

ExperimentConfig ExperimentFromJson(const Json& j, const std::string& file) {
  // ObjectReader refuses a non-object top level, naming the file.
  ObjectReader r(j, file, "");
  ExperimentConfig e;
  e.source = file;
  r.RequireSchema("hydtune.experiment/1");
  e.name = r.String("name");
  e.description = r.String("description", "");
  const std::string base = DirName(file);
  const Json& pj = r.Raw("plant");
  e.plant = PlantFromReference(pj, base, file, "plant", PlantAuthor::kUser);
  PendingSettings root;
  ReadSettings(r, base, root);
  if (const Json* c = r.OptionalRaw("claims")) e.claims = ClaimsFromJson(*c, file);
  const Json& runs = r.Raw("runs");
  if (!runs.is_array() || runs.empty()) r.Fail("runs", "expected a non-empty array of runs");
  for (std::size_t i = 0; i < runs.size(); ++i) {
    ObjectReader rr = r.Element("runs", i);
    RunConfig rc;
    rc.name = rr.String("name");
    if (rc.name.empty() || rc.name.find_first_of("/\\") != std::string::npos ||
        rc.name[0] == '.')
      rr.Fail("name", "expected a plain file-name-safe run name");
    for (const auto& prev : e.runs)
      if (prev.name == rc.name) rr.Fail("name", "duplicate run name '" + rc.name + "'");
    PendingSettings ps = root;
    ReadSettings(rr, base, ps);
    rc.settings = Resolve(ps, e.plant.params, rr, rc.step);
    rc.controller = ControllerFromJson(rr.Object("controller"), e.plant.params, base);
    rr.Finish();
    e.runs.push_back(std::move(rc));
  }
  r.Finish();
  return e;
}

ExperimentConfig LoadExperiment(const std::string& path, const std::string& controller_file) {
  Json j = LoadJsonFile(path);
  if (!controller_file.empty()) {
    // Absolute, since a run's controller file is otherwise read relative to the experiment.
    const std::string file = AbsolutePath(controller_file, "controller file");
    int n = 0;
    if (j.is_object() && j.contains("runs") && j["runs"].is_array())
      for (Json& run : j["runs"])
        if (run.is_object() && run.contains("controller") && run["controller"].is_object() &&
            run["controller"].contains("file")) {
          run["controller"]["file"] = file;
          ++n;
        }
    if (n == 0)
      throw InputError(path + ": --controller given, but no run's controller is a "
                       "{\"file\": ...} reference to replace");
  }
  return ExperimentFromJson(j, path);
}

namespace {

// Rows of `tr`'s trace or measured block through any writer with Row(const double*, n).
template <class Writer>
void TraceRows(const RunTrace& tr, Writer& w) {
  const std::size_t n = tr.columns.size();
  for (std::size_t i = 0; i < tr.rows(); ++i) w.Row(&tr.data[i * n], n);
}
template <class Writer>
void MeasuredRows(const RunTrace& tr, Writer& w) {
  const std::size_t n = tr.measured_columns.size();
  for (std::size_t i = 0; i * n < tr.measured.size(); ++i) w.Row(&tr.measured[i * n], n);
}

}  // namespace

void WriteTraceCsv(const std::string& path, const RunTrace& tr) {
  CsvFileWriter w(path, tr.columns);
  TraceRows(tr, w);
  w.Commit();
}

std::string TraceCsv(const RunTrace& tr) {
  CsvWriter w(tr.columns);
  TraceRows(tr, w);
  return w.text();
}

std::string MeasuredCsv(const RunTrace& tr) {
  CsvWriter w(tr.measured_columns);
  MeasuredRows(tr, w);
  return w.text();
}

void RefuseOverwrite(const std::vector<std::string>& outputs,
                     const std::vector<std::string>& inputs) {
  for (const auto& in : inputs) {
    struct stat si {};
    if (in.empty() || stat(in.c_str(), &si) != 0) continue;
    for (const auto& out : outputs) {
      struct stat so {};
      if (stat(out.c_str(), &so) == 0 && so.st_dev == si.st_dev && so.st_ino == si.st_ino)
        throw InputError(out + ": refusing to overwrite an input file (" + in +
                         "); choose another --out");
    }
  }
}

ExperimentOutcome SimulateExperiment(const ExperimentConfig& e, const std::string& out_dir,
                                     const SimulateOptions& options) {
  EnsureDirectory(out_dir);
  {
    std::vector<std::string> outs = {out_dir + "/metrics.json", out_dir + "/report.html"};
    for (const RunConfig& rc : e.runs)
      for (const char* suffix : {".csv", "_measured.csv", ".svg"})
        outs.push_back(out_dir + "/" + rc.name + suffix);
    RefuseOverwrite(outs, {e.source, e.plant.source});
  }
  ExperimentOutcome out;
  out.name = e.name;
  Json runs = Json::array();
  for (const RunConfig& rc : e.runs) {
    RunOutcome ro;
    auto controller = rc.controller->Clone();
    const std::string csv = out_dir + "/" + rc.name + ".csv";
    // The CSVs are written while the run goes on and put in place once it has returned.
    TraceCsvStream stream(csv, out_dir + "/" + rc.name + "_measured.csv");
    const auto t0 = std::chrono::steady_clock::now();
    ro.trace = SimulateRun(e.plant.params, *controller, rc.settings, &stream);
    stream.Finish(ro.trace);
    ro.wall_seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    ro.metrics = ComputeMetrics(rc.name, ro.trace, e.plant.params, rc.settings, rc.step);
    ro.metrics.controller = controller->type();
    for (std::string& w : stream.Commit()) out.written.push_back(std::move(w));
    if (options.plots) {
      const std::string svg = out_dir + "/" + rc.name + ".svg";
      if (auto warn = PlotRun(ro.trace, e.plant.params, csv, svg, rc.name, ro.metrics.window))
        out.warnings.push_back(*warn);
      else
        out.written.push_back(svg);
    }
    runs.push_back(MetricsToJson(ro.metrics));
    out.runs.push_back(std::move(ro));
  }
  Json m;
  m["schema"] = "hydtune.metrics/1";
  m["experiment"] = e.name;
  m["runs"] = runs;
  if (!e.claims.empty()) {
    out.claims = EvaluateClaims(e.claims, runs, e.source);
    m["claims"] = ClaimResultsToJson(out.claims);
  }
  const std::string mpath = out_dir + "/metrics.json";
  WriteFileAtomic(mpath, DumpJson(m));
  out.written.push_back(mpath);
  if (options.report) out.written.push_back(WriteSimulateReport(out_dir, e, out, options.plots));
  return out;
}

bool IsDirectory(const std::string& path) {
  struct stat st {};
  return stat(path.c_str(), &st) == 0 && S_ISDIR(st.st_mode);
}

FolderOutcome SimulateFolder(const std::string& dir, const std::string& out_dir,
                             const SimulateOptions& options) {
  DIR* d = opendir(dir.c_str());
  if (!d) throw InputError(dir + ": cannot open folder (" + std::strerror(errno) + ")");
  std::vector<std::string> files;
  while (const dirent* ent = readdir(d)) {
    const std::string n = ent->d_name;
    if (n.size() > 5 && n.substr(n.size() - 5) == ".json") files.push_back(n);
  }
  closedir(d);
  std::sort(files.begin(), files.end());
  FolderOutcome out;
  for (const auto& f : files) {
    const std::string path = dir + "/" + f;
    const Json j = LoadJsonFile(path);
    if (!j.is_object() || j.value("schema", "") != "hydtune.experiment/1") {
      out.skipped.push_back(path);
      continue;
    }
    const ExperimentConfig e = ExperimentFromJson(j, path);
    out.experiments.emplace_back(
        path, SimulateExperiment(e, out_dir + "/" + f.substr(0, f.size() - 5), options));
  }
  if (out.experiments.empty()) throw InputError(dir + ": no hydtune.experiment/1 files in it");
  return out;
}

}  // namespace hydtune
