// hydtune simulate EXPERIMENT.json|DIR [--out DIR]
// hydtune simulate --replay LOG.csv --model PLANT.json [--columns MAP.json] [--out DIR]
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>

#include "cli/commands.h"
#include "core/errors.h"
#include "io/experiment.h"
#include "io/replay_file.h"

namespace hydtune::cli {
namespace {

struct SimulateArgs {
  std::string experiment, out = "hydtune_out", replay, model, integrator = "cvode", controller,
      columns;
  bool no_plots = false, no_report = false;
  double max_log_mb = 1024.0;
};

void PrintSummary(const ExperimentOutcome& o) {
  std::printf("\n%-22s %-22s %12s %12s %8s %10s %10s\n", "run", "controller", "rms err [m]",
              "max err [m]", "sat [%]", "lag [deg]", "wall [s]");
  for (const auto& r : o.runs) {
    const auto& m = r.metrics;
    std::printf("%-22s %-22s %12.4g %12.4g %8.1f %10s %10.3f\n", m.name.c_str(),
                m.controller.c_str(), m.rms_error_m, m.max_error_m,
                100.0 * m.saturation_fraction,
                m.phase_lag_deg ? std::to_string(*m.phase_lag_deg).substr(0, 8).c_str() : "-",
                r.wall_seconds);
  }
}

void PrintClaims(const std::vector<std::pair<std::string, const ExperimentOutcome*>>& all) {
  int n = 0, ok = 0;
  for (const auto& [file, o] : all) {
    for (const auto& c : o->claims) {
      if (n++ == 0)
        std::printf("\n%-8s %-52s %-8s %-24s %-5s %s\n", "figure", "claim", "expected",
                    "measured (op threshold)", "holds", "as expected");
      const bool as_exp = c.holds == c.claim.expected_holds;
      ok += as_exp;
      char m[64];
      std::snprintf(m, sizeof m, "%.4g (%s %.4g)", c.measured, c.claim.op.c_str(),
                    c.claim.threshold);
      std::printf("%-8s %-52.52s %-8s %-24s %-5s %s%s\n", c.claim.figure.c_str(),
                  c.claim.text.c_str(), c.claim.expected_holds ? "holds" : "fails", m,
                  c.holds ? "yes" : "no", as_exp ? "yes" : "NO", c.robust ? "" : " (within margin)");
    }
  }
  if (n) std::printf("\n%d of %d claims have their expected status\n", ok, n);
}

int Run(const SimulateArgs& a) {
  std::vector<std::string> warnings;
  if (!a.replay.empty()) {
    if (a.model.empty()) throw InputError("simulate --replay needs --model PLANT.json");
    IntegratorConfig ic;
    ic.type = a.integrator;
    LogLimits limits;
    limits.max_file_bytes = static_cast<std::size_t>(a.max_log_mb * 1048576.0);
    const ReplayFit f =
        ReplayFiles(a.replay, a.model, ic, a.out, !a.no_plots, &warnings, limits, a.columns);
    for (const auto& w : warnings) std::fprintf(stderr, "hydtune: warning: %s\n", w.c_str());
    if (std::isnan(f.pc_rms_Pa)) {  // a four-way plant
      std::printf("replay of %s through %s\n  x : rms %.4g m, NRMSE %.3g %%\n"
                  "  pa: rms %.4g Pa, NRMSE %.3g %%\n  pb: rms %.4g Pa, NRMSE %.3g %%\n"
                  "written: %s/replay.csv, %s/replay_metrics.json\n",
                  a.replay.c_str(), a.model.c_str(), f.x_rms_m, f.x_nrmse_percent, f.pa_rms_Pa,
                  f.pa_nrmse_percent, f.pb_rms_Pa, f.pb_nrmse_percent, a.out.c_str(),
                  a.out.c_str());
      return 0;
    }
    std::printf("replay of %s through %s\n  x : rms %.4g m, NRMSE %.3g %%\n"
                "  pc: rms %.4g Pa, NRMSE %.3g %%\nwritten: %s/replay.csv, %s/replay_metrics.json\n",
                a.replay.c_str(), a.model.c_str(), f.x_rms_m, f.x_nrmse_percent, f.pc_rms_Pa,
                f.pc_nrmse_percent, a.out.c_str(), a.out.c_str());
    return 0;
  }
  if (!a.columns.empty()) throw InputError("--columns maps the log of --replay; there is none");
  if (a.experiment.empty()) throw InputError("simulate needs EXPERIMENT.json (or --replay LOG)");
  std::vector<std::pair<std::string, const ExperimentOutcome*>> all;
  if (IsDirectory(a.experiment)) {
    if (!a.controller.empty()) throw InputError("--controller takes one experiment file, not a folder");
    const FolderOutcome f = SimulateFolder(a.experiment, a.out, {!a.no_plots, !a.no_report});
    for (const auto& s : f.skipped) std::printf("skipped (not an experiment): %s\n", s.c_str());
    for (const auto& [file, o] : f.experiments) {
      for (const auto& w : o.warnings) std::fprintf(stderr, "hydtune: warning: %s\n", w.c_str());
      std::printf("\n== %s", file.c_str());
      PrintSummary(o);
      all.emplace_back(file, &o);
    }
    PrintClaims(all);
    std::printf("\nwritten to %s\n", a.out.c_str());
    return 0;
  }
  const ExperimentConfig e = LoadExperiment(a.experiment, a.controller);
  const ExperimentOutcome o = SimulateExperiment(e, a.out, {!a.no_plots, !a.no_report});
  for (const auto& w : o.warnings) std::fprintf(stderr, "hydtune: warning: %s\n", w.c_str());
  PrintSummary(o);
  all.emplace_back(a.experiment, &o);
  PrintClaims(all);
  std::printf("\nwritten to %s: %zu files\n", a.out.c_str(), o.written.size());
  return 0;
}

}  // namespace

Action AddSimulate(CLI::App& app) {
  auto args = std::make_shared<SimulateArgs>();
  CLI::App* s = app.add_subcommand("simulate", "Simulate an experiment, or replay a log");
  s->add_option("experiment", args->experiment, "experiment file (hydtune.experiment/1)");
  s->add_option("--out", args->out, "output folder")->capture_default_str();
  s->add_option("--replay", args->replay, "replay this log (CSV) through --model");
  s->add_option("--model", args->model, "plant file for --replay");
  AddColumnsOption(s, &args->columns);
  s->add_option("--controller", args->controller,
                "controller file (hydtune.controller/1) for every run that takes one");
  s->add_option("--integrator", args->integrator, "integrator for --replay")
      ->check(CLI::IsMember({"cvode", "arkode", "rk"}))
      ->capture_default_str();
  s->add_flag("--no-plots", args->no_plots, "do not render SVG plots");
  s->add_flag("--no-report", args->no_report,
              "do not write DIR/report.html (one self-contained HTML page of the run table, "
              "the plots and the claims)");
  s->add_option("--max-log-mb", args->max_log_mb, "refuse logs larger than this [MiB]")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  return [args] { return Run(*args); };
}

}  // namespace hydtune::cli
