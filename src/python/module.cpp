// The Python package's native part (hydtune._hydtune, pybind11): the deploy runtime, and
// simulate, analyze, check, optimize and identify over the libraries. All call the same C++ code
// as the C ABI and the CLI: Runtime.step gives deploy::Runtime's commands bit for bit; simulate
// returns the columns of the run CSVs `hydtune simulate` writes; analyze, check, optimize and
// identify the files the CLI pages write (analysis.json, CHECK.json, the controller file, the
// identified plant), as dicts with numpy arrays for their lists of numbers (a list of number
// records a dict of columns). InputError ->
// ValueError, NumericalError -> RuntimeError.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <limits>
#include <optional>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "core/errors.h"
#include "deploy/runtime.h"
#include "io/experiment.h"
#include "io/plant_config.h"
#include "identify/identify.h"
#include "io/analysis_file.h"
#include "io/identified_plant.h"
#include "io/log.h"
#include "tune/controller_inputs.h"
#include "tune/optimize.h"

namespace py = pybind11;
using hydtune::deploy::Command;
using hydtune::deploy::RigMeasurement;
using hydtune::deploy::Runtime;
using hydtune::deploy::RuntimeOptions;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// A Python-side handle: the C++ runtime, loaded once.
class PyRuntime {
 public:
  PyRuntime(const std::string& file, const std::string& use, const RuntimeOptions& o)
      : rt_(Runtime::Load(file, use, o)) {}
  void Start(double x, double pc, double ps, double xv, double pa, double pb) {
    rt_.Start(RigMeasurement{x, pc, ps, xv, pa, pb});
  }
  void Reset() { rt_.Reset(); }
  std::pair<double, unsigned> Step(double t, const std::array<double, 6>& reference, double x,
                                   double pc, double ps, double xv, double pa, double pb) {
    hydtune::SignalSample ref;
    for (int k = 0; k < hydtune::kSignalOrder; ++k) ref[k] = reference[k];
    const Command c = rt_.Step(t, RigMeasurement{x, pc, ps, xv, pa, pb}, ref);
    return {c.u, c.faults};
  }
  std::pair<double, unsigned> StepSetpoint(double t, double setpoint, double x, double pc,
                                           double ps, double xv, double pa, double pb) {
    const Command c = rt_.StepSetpoint(t, RigMeasurement{x, pc, ps, xv, pa, pb}, setpoint);
    return {c.u, c.faults};
  }
  const Runtime& rt() const { return rt_; }

 private:
  Runtime rt_;
};

py::array_t<double> Column(const std::vector<double>& data, std::size_t rows, std::size_t cols,
                           std::size_t c) {
  py::array_t<double> a(rows);
  auto v = a.mutable_unchecked<1>();
  for (std::size_t r = 0; r < rows; ++r) v(r) = data[r * cols + c];
  return a;
}

// {run: {column: array}} as the run CSVs; the sensors' view as "<run>_measured".
py::dict Simulate(const std::string& experiment, const std::string& controller,
                  const std::optional<std::string>& out) {
  const hydtune::ExperimentConfig e = hydtune::LoadExperiment(experiment, controller);
  namespace fs = std::filesystem;
  fs::path dir;
  if (out) {
    dir = *out;
  } else {
    dir = fs::temp_directory_path() / ("hydtune_py_" + std::to_string(::getpid()));
  }
  hydtune::ExperimentOutcome o;
  {
    py::gil_scoped_release release;
    o = hydtune::SimulateExperiment(e, dir.string(), {false, false});
  }
  if (!out) fs::remove_all(dir);
  py::dict runs;
  for (const auto& r : o.runs) {
    const auto& tr = r.trace;
    py::dict cols;
    const std::vector<double> data(tr.data.begin(), tr.data.end());
    for (std::size_t c = 0; c < tr.columns.size(); ++c)
      cols[py::str(tr.columns[c])] = Column(data, tr.rows(), tr.columns.size(), c);
    runs[py::str(r.metrics.name)] = cols;
    if (!tr.measured.empty()) {
      py::dict m;
      const std::size_t n = tr.measured_columns.size(), rows = tr.measured.size() / n;
      for (std::size_t c = 0; c < n; ++c)
        m[py::str(tr.measured_columns[c])] = Column(tr.measured, rows, n, c);
      runs[py::str(r.metrics.name + "_measured")] = m;
    }
  }
  return runs;
}

// A list of numbers (null: NaN) as a numpy array, a list of such lists of one length as a 2-D
// one; nullopt for any other list.
std::optional<py::array_t<double>> NumberArray(const hydtune::Json& j) {
  const auto number = [](const hydtune::Json& v) { return v.is_number() || v.is_null(); };
  const auto value = [](const hydtune::Json& v) { return v.is_null() ? kNaN : v.get<double>(); };
  if (!j.empty() && std::all_of(j.begin(), j.end(), number)) {
    py::array_t<double> a(j.size());
    auto v = a.mutable_unchecked<1>();
    for (std::size_t i = 0; i < j.size(); ++i) v(i) = value(j[i]);
    return a;
  }
  const auto row = [&](const hydtune::Json& r) {
    return r.is_array() && !r.empty() && r.size() == j[0].size() &&
           std::all_of(r.begin(), r.end(), number);
  };
  if (j.empty() || !std::all_of(j.begin(), j.end(), row)) return std::nullopt;
  py::array_t<double> a({j.size(), j[0].size()});
  auto v = a.mutable_unchecked<2>();
  for (std::size_t i = 0; i < j.size(); ++i)
    for (std::size_t k = 0; k < j[i].size(); ++k) v(i, k) = value(j[i][k]);
  return a;
}

// A list of records with the same number fields ([{"frequency_hz": 0.1, "magnitude_db": ..},
// ..]) as a table, a dict of one numpy array per field; nullopt for any other list.
std::optional<py::dict> RecordColumns(const hydtune::Json& j) {
  const auto record = [&](const hydtune::Json& r) {
    if (!r.is_object() || r.size() != j[0].size()) return false;
    for (const auto& [k, v] : r.items())
      if (!j[0].contains(k) || !(v.is_number() || v.is_null())) return false;
    return true;
  };
  if (j.empty() || j[0].empty() || !std::all_of(j.begin(), j.end(), record)) return std::nullopt;
  py::dict columns;
  for (const auto& [k, ignored] : j[0].items()) {
    hydtune::Json column = hydtune::Json::array();
    for (const auto& r : j) column.push_back(r[k]);
    columns[py::str(k)] = *NumberArray(column);
  }
  return columns;
}

// A file's JSON as Python: objects are dicts, lists of numbers numpy arrays (NumberArray), lists
// of number records dicts of numpy arrays (RecordColumns).
py::object ToPython(const hydtune::Json& j) {
  if (j.is_object()) {
    py::dict d;
    for (const auto& [k, v] : j.items()) d[py::str(k)] = ToPython(v);
    return d;
  }
  if (j.is_array()) {
    if (auto a = NumberArray(j)) return std::move(*a);
    if (auto t = RecordColumns(j)) return std::move(*t);
    py::list l;
    for (const auto& v : j) l.append(ToPython(v));
    return l;
  }
  if (j.is_string()) return py::str(j.get<std::string>());
  if (j.is_boolean()) return py::bool_(j.get<bool>());
  if (j.is_number_integer()) return py::int_(j.get<long long>());
  if (j.is_number()) return py::float_(j.get<double>());
  return py::none();
}

int Threads(int threads) {
  return threads > 0 ? threads : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
}

// analyze: analysis.json's content, and "statespace" {point label: its .mat.json}.
py::object Analyze(const std::string& controller, const std::string& use, std::string tune,
                   const std::string& plant, const std::vector<double>& extensions,
                   const std::vector<double>& frequencies, bool corners, bool as_deployed) {
  namespace t = hydtune::tune;
  hydtune::Json j;
  {
    py::gil_scoped_release release;
    if (corners && tune.empty()) tune = t::ProvenanceTune(controller);
    const t::ControllerInputs in = t::ReadControllerInputs(controller, use, tune, plant, as_deployed);
    const std::vector<t::AnalysisPoint> pts = t::AnalyzeControllerInputs(
        in, use, t::AnalysisRestPoints(in, extensions), frequencies, corners);
    j = t::AnalysisJson(use, in.sample_rate, pts);
    j["statespace"] = hydtune::Json::object();
    for (const auto& p : pts)
      if (p.error().empty()) j["statespace"][t::PointLabel(p)] = t::StateSpaceJson(p);
  }
  return ToPython(j);
}

// check: CHECK.json's content (the nominal check, and with samples > 0 the Monte Carlo run).
py::object Check(const std::string& controller, const std::string& use, const std::string& tune,
                 const std::string& plant, int samples, long long seed, int threads,
                 bool as_deployed) {
  namespace t = hydtune::tune;
  if (samples < 0) throw hydtune::InputError("samples: expected a count >= 0");
  hydtune::Json j;
  {
    py::gil_scoped_release release;
    const t::ControllerInputs in = t::ReadControllerInputs(controller, use, tune, plant, as_deployed);
    const t::TuneConfig config = t::CheckSetup(in, static_cast<std::uint64_t>(seed));
    t::CheckRun run = t::CheckNominal(in, config, controller, use, tune, Threads(threads));
    if (samples > 0)
      run.samples = t::CheckSamples(in, run, tune, samples, static_cast<std::uint64_t>(seed),
                                    Threads(threads));
    j = t::CheckFileJson(run);
  }
  return ToPython(j);
}

// optimize: the controller file's content; `out` also writes it there.
py::object Optimize(const std::string& tune, const std::string& plant, int threads,
                    const std::optional<std::string>& out) {
  namespace t = hydtune::tune;
  hydtune::Json j;
  {
    py::gil_scoped_release release;
    const t::TuneConfig c = t::LoadTune(tune, plant);
    if (out) hydtune::RefuseOverwrite({*out}, {tune, c.plant_file});
    t::TuneOptions o;
    o.threads = Threads(threads);
    j = t::ControllerFileJson(c, t::RunTune(c, o));
    if (out) {
      hydtune::EnsureDirectory(hydtune::DirName(*out));
      hydtune::WriteFileAtomic(*out, hydtune::DumpJson(j));
    }
  }
  return ToPython(j);
}

// identify: the identified plant file's content (PlantFileJson); `out` also writes it there.
// free: plant keys, ["auto"] for --free auto, [] for the default set.
py::object IdentifyPlant(const std::string& model, const std::vector<std::string>& logs,
                         const std::vector<std::string>& free, const std::string& validate,
                         const std::string& columns, std::uint64_t seed, const std::string& name,
                         const std::optional<std::string>& out) {
  hydtune::Json j;
  {
    py::gil_scoped_release release;
    const hydtune::PlantConfig guess = hydtune::LoadPlantFile(model);
    if (out) hydtune::RefuseOverwrite({*out}, [&] {
      std::vector<std::string> in = logs;
      in.push_back(model);
      return in;
    }());
    const bool free_auto = free.size() == 1 && free[0] == "auto";
    hydtune::IdentifyOptions o;
    o.free = hydtune::ParseFreeParams(free_auto ? std::vector<std::string>{} : free,
                                      guess.params.configuration, model);
    o.seed = seed;
    hydtune::Json priors = hydtune::GuessPriors(
        guess, hydtune::FittedKeys(o, guess.params.configuration, model), nullptr);
    const hydtune::ColumnMap map = columns.empty() ? hydtune::ColumnMap{} : hydtune::LoadColumnMap(columns);
    std::vector<hydtune::LogData> data;
    for (const std::string& path : logs) data.push_back(hydtune::ReadLog(path, map, &guess.params, {}));
    std::optional<hydtune::LogData> validation;
    if (!validate.empty()) validation = hydtune::ReadLog(validate, map, &guess.params, {});
    const hydtune::Identification r = free_auto
                                          ? hydtune::IdentifyAuto(guess.params, data, validation, o)
                                          : hydtune::Identify(guess.params, data, validation, o);
    for (const std::string& k : r.free_keys) priors.erase(k);  // --free auto may have freed one
    hydtune::RequirePlausibleFit(r.plant, model);
    const hydtune::IdentificationRecord record = hydtune::Record(r, o, columns);
    const std::string n = name.empty() ? hydtune::IdentifiedName(guess.name) : name;
    j = hydtune::PlantFileJson(hydtune::IdentifiedPlant(guess, record, n, priors));
    if (out) {
      hydtune::EnsureDirectory(hydtune::DirName(*out));
      hydtune::WriteIdentifiedPlant(*out, guess, record, n, priors);
    }
  }
  return ToPython(j);
}

// hydtune.Runtime: deploy::Runtime, its per-sample calls and its properties.
void BindRuntime(py::module_& m) {
  py::class_<PyRuntime>(m, "Runtime")
      .def(py::init<const std::string&, const std::string&, const RuntimeOptions&>(),
           py::arg("controller_file"), py::arg("use") = "controller",
           py::arg("options") = RuntimeOptions{})
      .def("start", &PyRuntime::Start, py::arg("x"), py::arg("pc") = kNaN, py::arg("ps") = kNaN,
           py::arg("xv") = kNaN, py::arg("pa") = kNaN, py::arg("pb") = kNaN)
      .def("reset", &PyRuntime::Reset)
      .def("step", &PyRuntime::Step, py::arg("t"), py::arg("reference"), py::kw_only(),
           py::arg("x"), py::arg("pc") = kNaN, py::arg("ps") = kNaN, py::arg("xv") = kNaN,
           py::arg("pa") = kNaN, py::arg("pb") = kNaN)
      .def("step_setpoint", &PyRuntime::StepSetpoint, py::arg("t"), py::arg("setpoint"),
           py::kw_only(), py::arg("x"), py::arg("pc") = kNaN, py::arg("ps") = kNaN,
           py::arg("xv") = kNaN, py::arg("pa") = kNaN, py::arg("pb") = kNaN)
      .def_property_readonly("sample_period",
                             [](const PyRuntime& r) { return r.rt().sample_period(); })
      .def_property_readonly("safe_command",
                             [](const PyRuntime& r) { return r.rt().safe_command(); })
      .def_property_readonly("last_reference",
                             [](const PyRuntime& r) { return r.rt().last_reference(); })
      .def_property_readonly("configuration",
                             [](const PyRuntime& r) {
                               return r.rt().configuration() == hydtune::Configuration::kFourWay
                                          ? "four_way"
                                          : "three_way";
                             })
      .def("command_signal", [](const PyRuntime& r, double u) { return r.rt().CommandSignal(u); },
           py::arg("u"))
      .def_property_readonly("signal_unit",
                             [](const PyRuntime& r) -> std::optional<std::string> {
                               if (r.rt().signal_unit() == hydtune::SignalUnit::kNone)
                                 return std::nullopt;
                               return hydtune::SignalUnitSymbol(r.rt().signal_unit());
                             })
      .def_property_readonly("rated_signal",
                             [](const PyRuntime& r) { return r.rt().rated_signal(); })
      .def_property_readonly("rated_opening",
                             [](const PyRuntime& r) { return r.rt().rated_opening(); });
}

}  // namespace

PYBIND11_MODULE(_hydtune, m) {
  m.doc() = "hydtune's deploy runtime, simulator, analysis, check, tuner and identification (native "
            "part of the hydtune package)";
  py::register_exception<hydtune::InputError>(m, "InputError", PyExc_ValueError);
  py::register_exception<hydtune::NumericalError>(m, "NumericalError", PyExc_RuntimeError);
  m.attr("__version__") = HYDTUNE_VERSION;
  py::class_<RuntimeOptions>(m, "RuntimeOptions")
      .def(py::init<>())
      .def_readwrite("rate_limit", &RuntimeOptions::rate_limit)
      .def_readwrite("prefilter_bandwidth", &RuntimeOptions::prefilter_bandwidth)
      .def_readwrite("prefilter_order", &RuntimeOptions::prefilter_order)
      .def_readwrite("max_position_step", &RuntimeOptions::max_position_step)
      .def_readwrite("frozen_samples", &RuntimeOptions::frozen_samples)
      .def_readwrite("frozen_spool_open", &RuntimeOptions::frozen_spool_open)
      .def_readwrite("min_supply_fraction", &RuntimeOptions::min_supply_fraction);
  BindRuntime(m);
  m.def("fault_names", &hydtune::deploy::FaultNames, py::arg("faults"));
  m.def("simulate", &Simulate, py::arg("experiment_file"), py::arg("controller") = "",
        py::arg("out") = std::nullopt);
  m.def("analyze", &Analyze, py::arg("controller_file"), py::arg("use") = "controller",
        py::arg("tune") = "", py::arg("plant") = "", py::arg("extensions") = std::vector<double>{},
        py::arg("frequencies") = std::vector<double>{}, py::arg("corners") = false,
        py::arg("as_deployed") = false);
  m.def("check", &Check, py::arg("controller_file"), py::arg("use") = "controller",
        py::arg("tune") = "", py::arg("plant") = "", py::arg("samples") = 0, py::arg("seed") = 1,
        py::arg("threads") = 0, py::arg("as_deployed") = false);
  m.def("identify", &IdentifyPlant, py::arg("model"), py::arg("logs"),
        py::arg("free") = std::vector<std::string>{}, py::arg("validate") = "",
        py::arg("columns") = "", py::arg("seed") = 1, py::arg("name") = "",
        py::arg("out") = std::nullopt);
  m.def("optimize", &Optimize, py::arg("tune_file"), py::arg("plant") = "",
        py::arg("threads") = 0, py::arg("out") = std::nullopt);
}
