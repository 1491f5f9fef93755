// hydtune identify --model GUESS.json --log A.csv [--log B.csv ...] [--columns MAP.json]
//                  [--free a,b,...] [--validate C.csv] [--skip-bad-rows] --out IDENTIFIED.json
//                  [--no-plots] [--no-report] [--name NAME]
// Writes IDENTIFIED.json, <stem>_validation.csv/.svg, <stem>_fit.csv, <stem>_residual_acf.csv,
// <stem>_fit.svg, <stem>_residuals.svg and <stem>_report.html (stem: --out without ".json").
#include <algorithm>
#include <cmath>

#include <atomic>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "cli/commands.h"
#include "cli/interrupt.h"
#include "cli/reports.h"
#include "core/errors.h"
#include "io/experiment.h"
#include "io/log.h"
#include "io/plant_config.h"
#include "io/replay_file.h"
#include "identify/identify.h"
#include "io/identified_plant.h"

namespace hydtune::cli {
namespace {

struct IdentifyArgs {
  std::string model, columns, validate, out, name;
  std::vector<std::string> logs, free, priors;  // priors: "mass=5%"
  double segment_s = 0.1;
  int substeps = 2;
  int max_iterations = OutputErrorOptions{}.max_iterations;
  bool no_plots = false, skip_bad_rows = false, no_report = false;
  std::uint64_t seed = 1;
};

std::string StripJson(const std::string& path) {
  const std::string ext = ".json";
  if (path.size() > ext.size() && path.compare(path.size() - ext.size(), ext.size(), ext) == 0)
    return path.substr(0, path.size() - ext.size());
  return path;
}

// The diagnostics: consistency figures, the score tests, --free auto's steps, the warnings.
void PrintDiagnostics(const Identification& r) {
  const Diagnostics& d = r.diagnostics;
  std::printf("\ndiagnostics: %s\n", d.consistent ? "consistent with the noise"
                                                   : "NOT consistent with the noise");
  for (const NoiseRatio& n : d.noise)
    std::printf("  %-3s residual RMS %.4g, noise %.4g (sensor %.4g, supply noise response %.4g): "
                "ratio %.3f\n",
                n.channel.c_str(), n.residual_rms, n.noise_sigma, n.sensor_noise,
                n.supply_response, n.ratio);
  std::printf("  autocorrelation factor %.3f (right model %.3f, limit %.3g)\n",
              d.autocorrelation_factor, d.expected_autocorrelation_factor,
              d.autocorrelation_limit);
  for (const WhitenessTest& w : d.whiteness)
    std::printf("  %-3s Ljung-Box Q(%d) = %.4g, p = %.3g\n", w.channel.c_str(), w.lags,
                w.statistic, w.p_value);
  if (d.four_way)
    std::printf("  validation x NRMSE %.3g %% (noise floor %.3g %%), pa NRMSE %.3g %% (floor "
                "%.3g %%), pb NRMSE %.3g %% (floor %.3g %%)\n",
                d.validation_nrmse, d.validation_noise_floor, d.validation_pa_nrmse,
                d.validation_pa_noise_floor, d.validation_pb_nrmse, d.validation_pb_noise_floor);
  else
    std::printf("  validation x NRMSE %.3g %% (noise floor %.3g %%), pc NRMSE %.3g %% (floor "
                "%.3g %%)\n",
                d.validation_nrmse, d.validation_noise_floor, d.validation_pc_nrmse,
                d.validation_pc_noise_floor);
  if (!d.scores.empty()) {
    std::printf("\nscore tests of the fixed parameters (freeing one, one Gauss-Newton step)\n");
    std::printf("  %-23s %7s %12s %12s %12s %8s %10s %s\n", "parameter", "channel", "value",
                "step", "step sigma", "z", "p", "");
    for (const ScoreTest& s : d.scores)
      std::printf("  %-23s %7s %12.5g %12.4g %12.4g %8.2f %10.3g %s\n", s.key.c_str(),
                  s.channel.c_str(), s.value, s.step, s.step_sigma, s.z, s.p_value,
                  s.significant ? "significant" : "");
  }
  if (!r.auto_steps.empty()) {
    std::printf("\n--free auto:\n");
    for (std::size_t i = 0; i < r.auto_steps.size(); ++i) {
      const AutoStep& s = r.auto_steps[i];
      std::printf("  step %zu: %s%s (z %.2f), cost %.6g, %s\n", i,
                  s.added.empty() ? "start" : "added ", s.added.c_str(), s.z, s.final_cost,
                  s.consistent ? "consistent" : "not consistent");
      for (const std::string& t : s.tried) std::printf("    refitted %s\n", t.c_str());
      for (const std::string& why : s.rejected) std::printf("    not added: %s\n", why.c_str());
    }
    std::printf("  stopped: %s\n", r.auto_stop.c_str());
  }
  for (const std::string& w : d.warnings) std::printf("warning: %s\n", w.c_str());
}

void PrintTable(const Identification& r) {
  std::printf("\n%-23s %13s %13s %13s %11s %8s %11s\n", "parameter", "guess", "eq. error",
              "identified", "1 sigma", "sigma %", "white sigma");
  for (const ParamEstimate& p : r.params) {
    if (!p.free) continue;
    std::printf("%-23s %13.6g %13.6g %13.6g %11.4g %8.3f %11.4g\n", p.key.c_str(), p.guess,
                p.equation_error, p.value, p.std,
                p.value != 0.0 ? 100.0 * p.std / std::fabs(p.value) : NAN, p.std_white);
  }
  const std::size_t n = r.correlation.rows();
  if (n > 1) {
    std::printf("\ncorrelation\n");
    for (std::size_t i = 0; i < n; ++i) {
      std::printf("  %-23s", r.free_keys[i].c_str());
      for (std::size_t j = 0; j < n; ++j) std::printf(" %7.3f", r.correlation(i, j));
      std::printf("\n");
    }
  }
  if (r.valve_fitted)
    std::printf("\nvalve fit (u -> xv): %zu segments, %d iterations, xv residual RMS %.4g m (%s)\n",
                r.valve_fit.segments, r.valve_fit.iterations, r.valve_fit.x.rms,
                r.valve_fit.converged ? "converged" : "not converged");
  const auto& f = r.fit;
  std::printf("\noutput error: %zu segments, %d iterations, cost %.6g -> %.6g (%s)\n",
              f.segments, f.iterations, f.initial_cost, f.final_cost,
              f.converged ? "converged" : "not converged");
  const bool four_way = r.plant.configuration == Configuration::kFourWay;
  if (four_way)
    std::printf("residual RMS: x %.4g m, pa %.4g Pa, pb %.4g Pa; residual variance %.3f; "
                "autocorrelation factor %.3f\n",
                f.x.rms, f.pa.rms, f.pb.rms, f.residual_variance, f.correlation_factor);
  else
    std::printf("residual RMS: x %.4g m, pc %.4g Pa; residual variance %.3f; "
                "autocorrelation factor %.3f\n",
                f.x.rms, f.pc.rms, f.residual_variance, f.correlation_factor);
  const Validation& v = r.validation;
  if (v.ok && four_way)
    std::printf("validation (%s): x NRMSE %.3g %%, pa NRMSE %.3g %%, pb NRMSE %.3g %%\n",
                v.source.c_str(), v.replay.fit.x_nrmse_percent, v.replay.fit.pa_nrmse_percent,
                v.replay.fit.pb_nrmse_percent);
  else if (v.ok)
    std::printf("validation (%s): x NRMSE %.3g %%, pc NRMSE %.3g %%\n", v.source.c_str(),
                v.replay.fit.x_nrmse_percent, v.replay.fit.pc_nrmse_percent);
  else
    std::printf("validation (%s): failed: %s\n", v.source.c_str(), v.error.c_str());
  for (const auto& n2 : r.notes) std::printf("note: %s\n", n2.c_str());
  PrintDiagnostics(r);
}

// The fitted logs and the separate validation log, through the column map. With
// --skip-bad-rows a bad row is dropped instead of failing (LogLimits).
void ReadLogs(const IdentifyArgs& a, const PlantConfig& guess, std::vector<LogData>* logs,
              std::optional<LogData>* validation) {
  const ColumnMap columns = a.columns.empty() ? ColumnMap{} : LoadColumnMap(a.columns);
  LogLimits limits;
  limits.skip_bad_rows = a.skip_bad_rows;
  for (const std::string& path : a.logs)
    logs->push_back(ReadLog(path, columns, &guess.params, limits));
  if (!a.validate.empty()) *validation = ReadLog(a.validate, columns, &guess.params, limits);
}

// The identified plant's "priors": the guess's, then --prior NAME=SIGMA over them, for the
// parameters that were not fitted (a guess's prior on a parameter now fitted is dropped: the
// fit gives its sigma). InputError for a bad --prior, naming it.
Json Priors(const IdentifyArgs& a, const PlantConfig& guess, const IdentifyOptions& o) {
  const std::vector<std::string> fitted = FittedKeys(o, guess.params.configuration, a.model);
  auto is_fitted = [&](const std::string& n) {
    return std::find(fitted.begin(), fitted.end(), n) != fitted.end();
  };
  std::vector<std::string> dropped;
  Json out = GuessPriors(guess, fitted, &dropped);
  for (const std::string& name : dropped)
    std::printf("%s: prior on %s dropped: it is fitted now\n", a.model.c_str(), name.c_str());
  for (const std::string& p : a.priors) {
    const auto eq = p.find('=');
    if (eq == std::string::npos || eq == 0 || eq + 1 == p.size())
      throw InputError("--prior '" + p + "': expected NAME=SIGMA, e.g. mass=5% or mass=\"2 kg\"");
    const std::string name = p.substr(0, eq), value = p.substr(eq + 1);
    if (is_fitted(name))
      throw InputError("--prior '" + p + "': " + name + " is fitted (--free): its sigma comes "
                       "from the fit; a prior is for a parameter held fixed");
    const PriorSigma ps = ParsePrior(name, Json(value), guess.params);
    if (!ps.error.empty()) throw InputError("--prior '" + p + "': " + ps.error);
    out[name] = value;
  }
  return out;
}

// The files identify writes beside --out (stem: --out without ".json").
struct OutputFiles {
  std::string val_csv, val_svg, fit_csv, fit_svg, acf_csv, res_svg, report;
  explicit OutputFiles(const std::string& stem)
      : val_csv(stem + "_validation.csv"),
        val_svg(stem + "_validation.svg"),
        fit_csv(stem + "_fit.csv"),
        fit_svg(stem + "_fit.svg"),
        acf_csv(stem + "_residual_acf.csv"),
        res_svg(stem + "_residuals.svg"),
        report(stem + "_report.html") {}
};

// The options from the flags: --free (or auto, alone), the seed, the shooting settings, the
// progress line on stderr and SIGINT.
IdentifyOptions Options(const IdentifyArgs& a, const PlantConfig& guess, bool free_auto,
                        const std::atomic<bool>* sigint) {
  IdentifyOptions o;
  if (!free_auto && std::find(a.free.begin(), a.free.end(), "auto") != a.free.end())
    throw InputError("--free auto stands alone: it starts from the default free set (" +
                     [] {
                       std::string s;
                       for (const auto& k : DefaultFreeParams()) s += (s.empty() ? "" : ", ") + k;
                       return s;
                     }() + ") and adds what the score tests name");
  o.free = ParseFreeParams(free_auto ? std::vector<std::string>{} : a.free,
                           guess.params.configuration, a.model);
  o.seed = a.seed;
  o.output_error.segment_s = a.segment_s;
  o.output_error.substeps = a.substeps;
  o.output_error.max_iterations = a.max_iterations;
  o.progress = [](const FitProgress& p) {
    // A cost that is not finite is never printed as "nan": the stage then fails by name.
    char cost[32] = "not finite";
    if (std::isfinite(p.cost)) std::snprintf(cost, sizeof cost, "%.6g", p.cost);
    std::fprintf(stderr, "[%8.2f s] %-28s iter %3d  cost %s\n", p.elapsed_s, p.stage.c_str(),
                 p.iteration, cost);
  };
  o.output_error.interrupt = sigint;
  return o;
}

// The validation replay's CSV and plot, the fit's and its residuals' CSVs and plots, and the
// report, beside the identified plant file.
void WriteReportFiles(const IdentifyArgs& a, const OutputFiles& f, const Identification& r,
                      const IdentificationRecord& record, const std::vector<std::string>& inputs) {
  auto plotted = [&](const std::string& svg, const std::optional<std::string>& w) {
    if (w)
      std::fprintf(stderr, "hydtune: warning: %s\n", w->c_str());
    else if (!a.no_plots)
      std::printf("written: %s\n", svg.c_str());
    return MakeReportPlot(svg, !a.no_plots, w);
  };
  ReportPlot val_plot{f.val_svg, false, "the validation replay failed: " + r.validation.error};
  if (r.validation.ok) {
    WriteTraceCsv(f.val_csv, r.validation.replay.trace);
    std::printf("written: %s\n", f.val_csv.c_str());
    std::optional<std::string> w;
    if (!a.no_plots)
      w = PlotReplay(r.validation.replay.trace, r.plant, f.val_csv, f.val_svg,
                     "validation: " + r.validation.source);
    val_plot = plotted(f.val_svg, w);
  }
  // The fit at its solution and its residuals' autocorrelation, then their plots and the
  // report, each from the files just written.
  WriteFileAtomic(f.fit_csv, FitCsv(r));
  WriteFileAtomic(f.acf_csv, ResidualAcfCsv(r));
  std::printf("written: %s\nwritten: %s\n", f.fit_csv.c_str(), f.acf_csv.c_str());
  std::optional<std::string> fw, rw;
  if (!a.no_plots) {
    fw = PlotFit(f.fit_csv, f.fit_svg, r.plant.retracted_length,
                 "fit: measured and simulated over the fitted rows");
    rw = PlotResiduals(f.fit_csv, f.acf_csv, f.res_svg, "fit residuals and their autocorrelation");
  }
  const ReportPlot fit_plot = plotted(f.fit_svg, fw), res_plot = plotted(f.res_svg, rw);
  if (!a.no_report) {
    WriteIdentifyReport(f.report, a.out, record, f.fit_csv, f.acf_csv, f.val_csv,
                        {fit_plot, res_plot, val_plot}, inputs);
    std::printf("written: %s\n", f.report.c_str());
  }
}

int Run(const IdentifyArgs& a) {
  // SIGINT stops the fit at the solver's next iteration; nothing is written (exit 130).
  const std::atomic<bool>* sigint = InstallSigintFlag();
  const PlantConfig guess = LoadPlantFile(a.model);
  for (const auto& n : guess.notes) std::printf("%s: %s\n", a.model.c_str(), n.c_str());
  std::vector<std::string> inputs = a.logs;
  inputs.push_back(a.model);
  if (!a.columns.empty()) inputs.push_back(a.columns);
  if (!a.validate.empty()) inputs.push_back(a.validate);
  const OutputFiles f(StripJson(a.out));
  RefuseOverwrite(
      {a.out, f.val_csv, f.val_svg, f.fit_csv, f.fit_svg, f.acf_csv, f.res_svg, f.report}, inputs);

  const bool free_auto = a.free.size() == 1 && a.free[0] == "auto";
  const IdentifyOptions o = Options(a, guess, free_auto, sigint);
  Json priors = Priors(a, guess, o);  // before the fit: a bad --prior is refused at once
  std::vector<LogData> logs;
  std::optional<LogData> validation;
  ReadLogs(a, guess, &logs, &validation);
  const Identification r = free_auto ? IdentifyAuto(guess.params, logs, validation, o)
                                     : Identify(guess.params, logs, validation, o);
  RestoreSigint();
  if (SigintReceived()) throw Interrupted("identify interrupted (SIGINT); no output written");
  for (const std::string& k : r.free_keys) {  // --free auto may have freed a prior's parameter
    if (priors.contains(k)) {
      std::printf("prior on %s dropped: --free auto fitted it\n", k.c_str());
      priors.erase(k);
    }
  }
  PrintTable(r);
  RequirePlausibleFit(r.plant, a.model);
  const IdentificationRecord record = Record(r, o, a.columns);
  EnsureDirectory(DirName(a.out));
  WriteIdentifiedPlant(a.out, guess, record,
                       a.name.empty() ? IdentifiedName(guess.name) : a.name, priors);
  std::printf("written: %s\n", a.out.c_str());
  WriteReportFiles(a, f, r, record, inputs);
  return 0;
}

}  // namespace

Action AddIdentify(CLI::App& app) {
  auto args = std::make_shared<IdentifyArgs>();
  CLI::App* s = app.add_subcommand("identify", kIdentifyDescription);
  s->add_option("--model", args->model, "starting guess, a plant file (hydtune.plant/1)")
      ->required();
  s->add_option("--log", args->logs, "log CSV (repeat for several logs)")->required();
  AddColumnsOption(s, &args->columns);
  s->add_option("--free", args->free,
                "free parameters (comma separated), or auto: from the default set, add the "
                "fixed parameter with the largest significant score test and refit, until the "
                "fit is consistent with the noise")
      ->delimiter(',');
  s->add_option("--seed", args->seed,
                "seed of the synthetic noise behind the validation noise floor")
      ->capture_default_str();
  s->add_option("--prior", args->priors,
                "NAME=SIGMA: the uncertainty of a parameter held fixed (mass=5%, "
                "\"friction.coulomb=10 N\"); recorded in identification.priors, so that "
                "optimize's parameter_samples and check --samples vary it too (repeatable)");
  s->add_option("--validate", args->validate,
                "validation log (default: the last 25 % of the last log, held out)");
  s->add_option("--segment", args->segment_s, "shooting segment length [s]")
      ->check(CLI::Range(0.005, 10.0))
      ->capture_default_str();
  s->add_option("--substeps", args->substeps, "RK4 steps per sample interval in the fit")
      ->check(CLI::Range(1, 100))
      ->capture_default_str();
  s->add_option("--max-iterations", args->max_iterations,
                "iteration limit of each solver stage (Ceres max_num_iterations): the "
                "output-error and valve fits' passes and their refits")
      ->check(CLI::Range(1, 100000))
      ->capture_default_str();
  s->add_option("--out", args->out, "identified plant file (JSON)")->required();
  s->add_option("--name", args->name,
                "the identified plant's name (default: the guess's name and \"_identified\")");
  s->add_flag("--no-plots", args->no_plots, "do not render the fit, residual and validation SVGs");
  s->add_flag("--no-report", args->no_report,
              "do not write <stem>_report.html (one self-contained HTML page of the parameters, "
              "the fit, residuals, correlation, validation and diagnostics)");
  s->add_flag("--skip-bad-rows", args->skip_bad_rows,
              "drop rows with bad values (NaN/inf, non-increasing time, x <= L) and split the "
              "log there, instead of failing");
  return [args] { return Run(*args); };
}

}  // namespace hydtune::cli
