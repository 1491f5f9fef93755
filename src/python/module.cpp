// The Python package's native part (hydtune._hydtune, pybind11): the deploy runtime, and
// simulate over the experiment library. Both call the same C++ code as the C ABI and the CLI:
// Runtime.step gives deploy::Runtime's commands bit for bit; simulate returns the columns of the
// run CSVs `hydtune simulate` writes. InputError -> ValueError, NumericalError -> RuntimeError.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <array>
#include <cmath>
#include <filesystem>
#include <limits>
#include <optional>
#include <string>
#include <utility>

#include "core/errors.h"
#include "deploy/runtime.h"
#include "io/experiment.h"
#include "io/plant_config.h"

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

}  // namespace

PYBIND11_MODULE(_hydtune, m) {
  m.doc() = "hydtune's deploy runtime and simulator (native part of the hydtune package)";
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
  const auto nan = py::arg_v("", kNaN, "nan");
  (void)nan;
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
  m.def("fault_names", &hydtune::deploy::FaultNames, py::arg("faults"));
  m.def("simulate", &Simulate, py::arg("experiment_file"), py::arg("controller") = "",
        py::arg("out") = std::nullopt);
}
