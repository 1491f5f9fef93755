// hydtune excite --model GUESS.json --controller CONTROLLER.json [--use controller|baseline|
//                pd_baseline] [--duration "20 s"] [--free LIST] [--seed N] [--sensors S.json]
//                --out EXCITE.csv [--no-plots] [--no-report]
// Designs a closed-loop identification experiment (tune/excite.h) and writes EXCITE.csv
// (t,reference,dither), EXCITE.json (the design, its limits, the predicted sigma beside a
// hand-made multisine's) and EXCITE_report.html. Exit 2 on bad input, 3 when no design keeps
// the limits or a run fails.
#include <cmath>
#include <cstdio>
#include <memory>
#include <sstream>
#include <string>

#include "cli/commands.h"
#include "cli/controller_inputs.h"
#include "cli/reports.h"
#include "core/controller_config.h"
#include "core/errors.h"
#include "hydtune/plant_fields.h"
#include "io/controller_reader.h"
#include "io/excite_file.h"
#include "io/experiment.h"
#include "io/report.h"
#include "io/units.h"
#include "tune/excite.h"

namespace hydtune::cli {
namespace {

struct ExciteArgs {
  std::string model, controller, use = "controller", duration = "20 s", free, sensors, out;
  long long seed = 1;
  bool no_plots = false, no_report = false, quiet = false;
};

double ReadDuration(const std::string& text) {
  double d = 0.0;
  try {
    d = ParseQuantity(text, Dimension::kTime);
  } catch (const std::invalid_argument& e) {
    throw InputError(std::string("--duration: ") + e.what() + " (expected a time such as \"20 s\")");
  }
  if (!(d >= 3.0 && d <= 600.0))
    throw InputError("--duration: " + text + ": expected 3 s to 600 s (a design period is 2 s "
                     "after a 0.5 s fade-in)");
  return d;
}

std::vector<std::string> ReadFree(const std::string& list) {
  if (list.empty()) return tune::DefaultExciteFree();
  std::vector<std::string> out;
  std::stringstream ss(list);
  for (std::string item; std::getline(ss, item, ',');) out.push_back(item);
  return out;
}

tune::ExciteSetup ReadSetup(const ExciteArgs& a) {
  if (a.model.empty()) throw InputError("excite needs --model GUESS.json (the plant file)");
  if (a.controller.empty()) throw InputError("excite needs --controller CONTROLLER.json");
  const ControllerInputs in = ReadControllerInputs(a.controller, a.use, "", a.model, false);
  tune::ExciteSetup s;
  s.plant = in.plant.params;
  s.controller = in.controller;
  s.sample_rate = in.sample_rate;
  s.duration_s = ReadDuration(a.duration);
  if (a.seed < 0) throw InputError("--seed: " + std::to_string(a.seed) + ": expected 0 or more");
  s.seed = static_cast<std::uint64_t>(a.seed);
  s.free = ReadFree(a.free);
  tune::CheckExciteFree(s.free, s.plant, "--free");
  s.sensors = RigSensors();
  if (!a.sensors.empty()) {
    const Json j = LoadJsonFile(a.sensors);
    if (!j.is_object() || !j.contains("sensors") || !j["sensors"].is_object())
      throw InputError(a.sensors + ": key 'sensors': missing: --sensors reads the \"sensors\" "
                       "object of an experiment (or any JSON object that has one)");
    s.sensors = SensorsFromJson(ObjectReader(j["sensors"], a.sensors, "sensors"));
  }
  try {  // a law reading a channel the sensors lack: the user's choice of files, so exit 2
    RequireSensorChannels(*MakeController(s.controller), s.sensors);
  } catch (const NumericalError& e) {
    const std::string what = e.what();
    throw InputError(a.controller + " (" + a.use + ") under " +
                     (a.sensors.empty() ? std::string("the default rig sensors") : a.sensors) +
                     ": " + what.substr(0, what.find(" (at simulated t")) +
                     "; or give --sensors with that channel");
  }
  s.integrator.type = "rk";
  s.integrator.substeps = 4;
  s.limits = tune::DefaultExciteLimits(s.plant);
  tune::ExciteOutputChannels(s, a.sensors.empty() ? "the default rig sensors" : a.sensors);
  if (!a.quiet) s.progress = [](const std::string& line) { std::printf("excite: %s\n", line.c_str()); };
  return s;
}

void FillRecord(const ExciteArgs& a, const tune::ExciteSetup& s, ExcitationRecord* r) {
  r->plant_file = a.model;
  r->controller_file = a.controller;
  r->use = a.use;
  r->controller_type = s.controller.type;
  r->sample_rate = s.sample_rate;
  r->duration_s = s.duration_s;
  r->seed = s.seed;
  for (const std::string& name : s.free) {
    r->values.push_back(*ScalarField(s.plant, name));
    r->units.push_back(std::string(FindField(name)->unit));
  }
  const tune::ExciteOutputs o = tune::ExciteOutputChannels(s, "sensors");
  r->outputs = o.names;
  r->output_noise = o.sigma;
}

void PrintSigma(const ExcitationRecord& r) {
  std::printf("\n%-26s %13s %13s %13s %8s\n", "parameter", "guess", "sigma design",
              "sigma hand", "ratio");
  for (std::size_t i = 0; i < r.free.size(); ++i)
    std::printf("%-26s %13.6g %13.4g %13.4g %8.3f\n", r.free[i].c_str(), r.values[i],
                r.designed.sigma[i], r.handmade.sigma[i], r.designed.sigma[i] / r.handmade.sigma[i]);
  std::printf("hand-made multisine at %.3g of the amplitude limits%s\n", r.handmade.scale,
              r.handmade.check.feasible() ? "" : " (breaks the limits even there)");
}

// "<stem>.csv" -> stem; InputError otherwise.
std::string Stem(const std::string& out) {
  if (out.size() < 5 || out.substr(out.size() - 4) != ".csv")
    throw InputError("--out: " + (out.empty() ? std::string("missing") : out) +
                     ": expected the excitation CSV to write, a name ending in .csv");
  return out.substr(0, out.size() - 4);
}

int Run(const ExciteArgs& a) {
  const std::string stem = Stem(a.out);
  const std::string json = stem + ".json", report = stem + "_report.html",
                    svg = stem + "_signals.svg";
  std::vector<std::string> inputs = {a.model, a.controller};
  if (!a.sensors.empty()) inputs.push_back(a.sensors);
  RefuseOverwrite({a.out, json, report, svg}, inputs);
  const tune::ExciteSetup s = ReadSetup(a);
  ExcitationRecord r = tune::DesignExcitation(s);
  EnsureDirectory(DirName(a.out));
  FillRecord(a, s, &r);
  if (!r.designed.check.feasible()) {
    std::string why;
    for (const std::string& v : r.designed.check.violations) why += "; " + v;
    std::fprintf(stderr, "hydtune: numerical failure: excite: no design kept the limits over the "
                 "%g s run (the least-violating, scaled down to %.3g, broke them%s); nothing "
                 "written\n", s.duration_s, r.designed.scale, why.c_str());
    return kExitNumericalError;
  }
  WriteExcitationCsv(a.out, tune::SampleDesign(r.designed.design, s.sample_rate, s.duration_s));
  WriteFileAtomic(json, DumpJson(ExcitationJson(r, report::BaseName(a.out))));
  std::vector<std::string> written = {a.out, json};
  if (!a.no_report) {
    const ReportPlot plot = MakeReportPlot(svg, !a.no_plots,
                                           a.no_plots ? std::nullopt : PlotExcitation(a.out, svg));
    if (plot.written) written.push_back(svg);
    WriteExciteReport(report, json, a.out, plot, inputs);
    written.push_back(report);
  }
  PrintSigma(r);
  std::printf("%d designs evaluated\nwritten:", r.evaluations);
  for (const std::string& w : written) std::printf(" %s", w.c_str());
  std::printf("\n");
  return 0;
}

}  // namespace

Action AddExcite(CLI::App& app) {
  auto args = std::make_shared<ExciteArgs>();
  CLI::App* s = app.add_subcommand("excite", kExciteDescription);
  s->add_option("--model", args->model, "the plant guess (hydtune.plant/1)");
  s->add_option("--controller", args->controller, "the controller file (hydtune.controller/1)");
  s->add_option("--use", args->use, "the controller file's block")
      ->check(CLI::IsMember({"controller", "baseline", "pd_baseline"}))
      ->capture_default_str();
  s->add_option("--duration", args->duration, "the experiment's length")->capture_default_str();
  s->add_option("--free", args->free,
                "plant field keys to identify, comma-separated (default bulk_modulus,"
                "flow_coefficient,friction.viscous,friction.coulomb,mass)");
  s->add_option("--seed", args->seed, "the sensors' noise seed")->capture_default_str();
  s->add_option("--sensors", args->sensors,
                "a file whose \"sensors\" object (an experiment's) gives the sensors' noise; "
                "default the rig's: x 1 um, p_c 10 kPa, x_v 0.1 um, no velocity channels");
  s->add_option("--out", args->out, "the excitation CSV to write (t,reference,dither)");
  s->add_flag("--no-plots", args->no_plots, "do not render the signals' SVG");
  s->add_flag("--no-report", args->no_report, "do not write <stem>_report.html");
  s->add_flag("--quiet", args->quiet, "no progress lines");
  return [args] { return Run(*args); };
}

}  // namespace hydtune::cli
