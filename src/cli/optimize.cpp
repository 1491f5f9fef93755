// hydtune optimize TUNE.json --out CONTROLLER.json [--threads N] [--quiet] [--no-plots]
//                  [--no-report]
// Also <out stem>_convergence.csv and .svg (the best feasible cost against evaluation) and
// <out stem>_report.html (the stem is --out without ".json"); with "pareto" in the tune,
// <out stem>_pareto.csv and <out stem>_pareto.svg.
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "cli/commands.h"
#include "cli/interrupt.h"
#include "cli/reports.h"
#include "core/controller_fields.h"
#include "core/errors.h"
#include "io/experiment.h"
#include "io/plot.h"
#include "io/tune_csv.h"
#include "tune/optimize.h"

namespace hydtune::cli {
namespace {

struct OptimizeArgs {
  std::string tune, out, plant;
  int threads = 0;
  bool quiet = false, no_plots = false, no_report = false;
};

// The gains a block was written with, typed: its best feasible gains, else the least violating,
// else the start (as the controller file's writer picks them).
ControllerConfig BlockConfig(const tune::TunedController& t) {
  const tune::Evaluation& e = t.best ? *t.best : t.least_violating;
  return tune::CandidateConfig(t.spec, e.gains.empty() ? tune::StartGains(t.spec) : e.gains);
}

// The block's limiting stability requirement (its best, else least-violating, gains).
std::string Limit(const tune::TuneConfig& c, const tune::TunedController& t) {
  const tune::Evaluation& e = t.best ? *t.best : t.least_violating;
  if (e.stability.empty()) return "";
  return tune::LimitingMargin(e.stability, t.spec.stability, c.sample_rate);
}

void PrintBlock(const char* title, const Json& b, const ControllerConfig& k,
                const std::string& limit) {
  std::printf("\n%s: %s\n", title, b["controller"]["type"].get<std::string>().c_str());
  std::printf("  feasible %s, cost %.6g, evaluations %ld (%ld infeasible)%s\n",
              b["feasible"].get<bool>() ? "yes" : "NO", b["cost"]["total"].get<double>(),
              b["optimizer"]["evaluations"].get<long>(), b["optimizer"]["infeasible"].get<long>(),
              b["optimizer"]["stopped_by_maxtime"].get<bool>() ? ", STOPPED BY maxtime" : "");
  VisitGains(k, [](const GainInfo& info, const double& v) {
    std::printf("  %-28.*s %.6g %.*s\n", static_cast<int>(info.key.size()), info.key.data(), v,
                static_cast<int>(info.unit.size()), info.unit.data());
  });
  std::printf("  %-26s %10s %12s %8s %12s\n", "scenario", "cost", "rms err [m]", "sat [%]",
              "residual [m]");
  for (const auto& s : b["cost"]["scenarios"])
    std::printf("  %-26s %10.4g %12.4g %8.2f %12.4g\n", s["name"].get<std::string>().c_str(),
                s["cost"].get<double>(), s["rms_error_m"].get<double>(),
                100.0 * s["saturation_fraction"].get<double>(), s["residual_motion_m"].get<double>());
  const Json& mg = b["margin"];
  std::printf("  stability (%s): radius <= %.4g", mg["criterion"].get<std::string>().c_str(),
              mg["radius_limit"].get<double>());
  if (mg.contains("damping_floor")) std::printf(", zeta >= %.3g", mg["damping_floor"].get<double>());
  if (mg.contains("gain_margin_floor"))
    std::printf(", gain margin >= %.3g, delay margin >= %.3g s",
                mg["gain_margin_floor"].get<double>(), mg["delay_margin_floor_s"].get<double>());
  std::printf("\n  %-38s %10s %9s %8s %10s %6s\n", "point", "radius", "min zeta", "GM",
              "DM [s]", "pass");
  auto num = [](const Json& p, const char* k, const char* fmt, char* buf, std::size_t n) {
    if (!p.contains(k)) std::snprintf(buf, n, "-");
    else if (p[k].is_null()) std::snprintf(buf, n, "inf");
    else std::snprintf(buf, n, fmt, p[k].get<double>());
    return buf;
  };
  for (const auto& p : mg["points"]) {
    char gm[32], dm[32];
    const bool stable = !p.contains("stable") || p["stable"].get<bool>();
    std::printf("  %-38s %10.6f %9.4f %8s %10s %6s\n", p["name"].get<std::string>().c_str(),
                p["spectral_radius"].get<double>(), p["min_damping"].get<double>(),
                stable ? num(p, "gain_margin", "%.3g", gm, sizeof gm) : "unstable",
                stable ? num(p, "delay_margin_s", "%.3g", dm, sizeof dm) : "-",
                p["pass"].get<bool>() ? "yes" : "NO");
  }
  if (!limit.empty()) std::printf("  limited by: %s\n", limit.c_str());
}

// A block's Monte Carlo stage: skipped (why), or the chosen gains' pass fraction on the search
// draw and on the fresh one, the candidates and the plants added, and the check that
// reproduces the fresh figure.
void PrintMonteCarlo(const Json& b, const std::string& use, const OptimizeArgs& a,
                     const tune::TunedController& t) {
  if (!b.contains("monte_carlo")) return;
  const Json& m = b["monte_carlo"];
  if (!m["ran"].get<bool>()) {
    std::printf("  Monte Carlo stage: not run (%s)\n", m["skipped"].get<std::string>().c_str());
    return;
  }
  const Json& s = m["search"];
  std::printf("  Monte Carlo stage (%.4g %% of the plants must pass): %zu of %zu drawn plants "
              "pass (seed %llu)",
              100.0 * m["required_pass_fraction"].get<double>(), s["passed"].get<std::size_t>(),
              s["samples"].get<std::size_t>(), s["seed"].get<unsigned long long>());
  if (m["verify"].is_object()) {
    const Json& v = m["verify"];
    std::printf("; %zu of %zu fresh plants (seed %llu): %.2f %% pass, 95 %% lower bound %.2f %%",
                v["passed"].get<std::size_t>(), v["samples"].get<std::size_t>(),
                v["seed"].get<unsigned long long>(), 100.0 * v["pass_fraction"].get<double>(),
                100.0 * v["pass_fraction_lower_95"].get<double>());
  }
  std::printf(" -> %s (%.1f s)\n", m["pass"].get<bool>() ? "met" : "NOT MET",
              t.monte_carlo ? t.monte_carlo->seconds : 0.0);
  for (const auto& k : m["candidates"])
    std::printf("    candidate (round %d) cost %.6g: %zu of %zu pass%s\n", k["round"].get<int>(),
                k["cost"].get<double>(), k["passed"].get<std::size_t>(),
                k["samples"].get<std::size_t>(), k["meets"].get<bool>() ? "  <- meets" : "");
  for (const auto& k : m["cuts"])
    std::printf("    plant #%zu of seed %llu added to re-search %d: %s\n",
                k["sample"].get<std::size_t>(), k["seed"].get<unsigned long long>(),
                k["round"].get<int>(), k["why"].get<std::string>().c_str());
  for (const auto& k : m["earlier_verifications"])
    std::printf("    earlier gains on fresh plants (seed %llu): %zu of %zu pass; its failing "
                "plants were added\n", k["seed"].get<unsigned long long>(),
                k["passed"].get<std::size_t>(), k["samples"].get<std::size_t>());
  if (m["verify"].is_object())
    std::printf("    the fresh figure again: hydtune check %s --use %s --tune %s --samples %zu "
                "--seed %llu%s\n", a.out.c_str(), use.c_str(), a.tune.c_str(),
                m["verify"]["samples"].get<std::size_t>(),
                m["verify"]["seed"].get<unsigned long long>(),
                a.plant.empty() ? "" : (" --plant " + a.plant).c_str());
}

// The Pareto sweep as a table: per floor, feasibility, best cost, the best gains' smallest
// delay and gain margins, and the evaluations.
void PrintPareto(const tune::TuneResult& r, const std::string& type) {
  std::printf("\npareto sweep of %s over the delay-margin floor (strictest searched first):\n",
              type.c_str());
  std::printf("  %10s %8s %12s %12s %8s %11s\n", "floor [ms]", "feasible", "best cost",
              "DM [ms]", "GM", "evaluations");
  const std::vector<tune::ParetoRow> rows = tune::ParetoRows(r);
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const tune::ParetoRow& p = rows[i];
    char cost[32] = "-", dm[32] = "-", gm[32] = "-";
    if (p.feasible) std::snprintf(cost, sizeof cost, "%.6g", p.cost);
    if (!std::isnan(p.delay_margin_s)) std::snprintf(dm, sizeof dm, "%.4g", 1e3 * p.delay_margin_s);
    if (!std::isnan(p.gain_margin)) std::snprintf(gm, sizeof gm, "%.4g", p.gain_margin);
    const double at = r.pareto[i].found_at;
    const std::string from =
        p.feasible && at != p.min_delay_margin ? "  (found by the " + tune::DelayFloorLabel(at) + " search)" : "";
    std::printf("  %10g %8s %12s %12s %8s %11ld%s%s\n", 1e3 * p.min_delay_margin,
                p.feasible ? "yes" : "NO", cost, dm, gm, p.evaluations, from.c_str(),
                i == r.chosen ? "  <- chosen" : "");
  }
  std::printf("  chosen: %s (%s)\n",
              tune::DelayFloorLabel(r.pareto[r.chosen].min_delay_margin).c_str(),
              r.chosen_by.c_str());
}

// `--out` without ".json": the stem of the sweep's CSV and SVG.
std::string OutStem(const std::string& out) {
  const std::string ext = ".json";
  if (out.size() > ext.size() && out.compare(out.size() - ext.size(), ext.size(), ext) == 0)
    return out.substr(0, out.size() - ext.size());
  return out;
}

// The files a run writes, from --out's stem.
struct OutputPaths {
  std::string controller, pareto_csv, pareto_svg, conv_csv, conv_svg, report;
};

OutputPaths Outputs(const std::string& out) {
  const std::string stem = OutStem(out);
  return {out,
          stem + "_pareto.csv",
          stem + "_pareto.svg",
          stem + "_convergence.csv",
          stem + "_convergence.svg",
          stem + "_report.html"};
}

// The progress line on stderr: throttled to a line per second on a terminal (rewritten in
// place), every 10 s in a log.
std::function<void(const tune::Progress&)> ProgressPrinter(bool tty) {
  auto last = std::make_shared<double>(-1.0);
  return [tty, last](const tune::Progress& p) {
    if (p.elapsed_s - *last < (tty ? 0.5 : 10.0) && p.evaluations < p.budget) return;
    *last = p.elapsed_s;
    char best[32] = "-";
    if (p.best_feasible_cost) std::snprintf(best, sizeof best, "%.5g", *p.best_feasible_cost);
    std::fprintf(stderr,
                 "%s%-28s eval %5ld/%ld  best feasible %-10s infeasible %5ld  "
                 "elapsed %6.1f s  eta %6.1f s%s",
                 tty ? "\r" : "", p.stage.c_str(), p.evaluations, p.budget, best, p.infeasible,
                 p.elapsed_s, p.eta_s, tty ? "" : "\n");
    std::fflush(stderr);
  };
}

// What a run wrote, in order, and its plots for the report.
struct Written {
  std::vector<std::string> files;
  ReportPlot pareto, convergence;
};

// A plot's outcome: a warning on stderr, or the SVG among the written files.
ReportPlot Plotted(const OptimizeArgs& a, const std::string& svg,
                   const std::optional<std::string>& warn, Written& w) {
  if (warn)
    std::fprintf(stderr, "hydtune: optimize: %s\n", warn->c_str());
  else if (!a.no_plots)
    w.files.push_back(svg);
  return MakeReportPlot(svg, !a.no_plots, warn);
}

// `<stem>_pareto.csv` and its plot (floors with no feasible gains marked).
void WriteSweep(const OptimizeArgs& a, const OutputPaths& out, const tune::TuneConfig& c,
                const tune::TuneResult& r, Written& w) {
  WriteFileAtomic(out.pareto_csv, tune::ParetoCsv(tune::ParetoRows(r)));
  w.files.push_back(out.pareto_csv);
  std::vector<double> infeasible;
  for (const auto& p : r.pareto)
    if (!p.tuned.best) infeasible.push_back(p.min_delay_margin);
  std::optional<std::string> warn;
  if (!a.no_plots)
    warn = PlotPareto(out.pareto_csv, out.pareto_svg,
                      c.name + ": " + c.controller.base.type +
                          ", best feasible cost against the delay-margin floor",
                      c.pareto->floors, infeasible);
  w.pareto = Plotted(a, out.pareto_svg, warn, w);
}

// `<stem>_convergence.csv` and its plot, drawn from the CSV read back (as the report reads
// every number).
void WriteConvergence(const OptimizeArgs& a, const OutputPaths& out, const tune::TuneConfig& c,
                      const tune::TuneResult& r, Written& w) {
  WriteFileAtomic(out.conv_csv, tune::ConvergenceCsv(tune::ConvergenceSearches(r)));
  w.files.push_back(out.conv_csv);
  std::optional<std::string> warn;
  if (!a.no_plots)
    warn = PlotConvergence(out.conv_csv, out.conv_svg,
                           c.name + ": best feasible cost against evaluation");
  w.convergence = Plotted(a, out.conv_svg, warn, w);
}

// The controller file, the CSVs, their plots and the report; what was written.
Written WriteOutputs(const OptimizeArgs& a, const OutputPaths& out, const tune::TuneConfig& c,
                     const tune::TuneResult& r, const Json& j) {
  EnsureDirectory(DirName(a.out));
  WriteFileAtomic(a.out, DumpJson(j));
  Written w;
  w.files = {a.out};
  if (c.pareto) WriteSweep(a, out, c, r, w);
  WriteConvergence(a, out, c, r, w);
  if (!a.no_report) {
    // The main controller's slowest mode at rest, for its decay rates in the report.
    const tune::TunedController& t = r.controller;
    const tune::Evaluation& e = t.best ? *t.best : t.least_violating;
    WriteOptimizeReport(out.report, a.out, out.conv_csv, w.convergence,
                        c.pareto ? out.pareto_csv : "", w.pareto, {a.tune, c.plant_file},
                        e.gains.empty() ? std::nullopt : tune::SlowestRestMode(c, t.spec, e.gains));
    w.files.push_back(out.report);
  }
  return w;
}

// The closing lines: candidates and their rate, and the files written.
void PrintTotals(const tune::TuneConfig& c, const tune::TuneResult& r, double wall, int threads,
                 const std::vector<std::string>& written, bool interrupted) {
  const long n = tune::TotalEvaluations(r);
  long infeasible = r.pd.infeasible + (r.baseline ? r.baseline->infeasible : 0);
  if (c.pareto)
    for (const auto& p : r.pareto) infeasible += p.tuned.infeasible;
  else
    infeasible += r.controller.infeasible;
  std::printf(
      "\n%ld candidates (%ld infeasible, not simulated) in %.1f s wall, %.1f per second, "
      "%d threads\n",
      n, infeasible, wall, wall > 0.0 ? n / wall : 0.0, threads);
  long re_search = 0;
  double mc_seconds = 0.0;
  for (const tune::TunedController* t : {&r.controller, r.baseline ? &*r.baseline : nullptr})
    if (t && t->monte_carlo && t->monte_carlo->ran) {
      re_search += t->monte_carlo->evaluations;
      mc_seconds += t->monte_carlo->seconds;
    }
  if (mc_seconds > 0.0)
    std::printf("of which the Monte Carlo stages %.1f s (with %ld more candidates in their "
                "re-searches)\n", mc_seconds, re_search);
  std::string names;
  for (const auto& w : written) names += (names.empty() ? "" : ", ") + w;
  std::printf("written: %s%s\n", names.c_str(),
              interrupted ? " (incomplete: interrupted by SIGINT)" : "");
}

int Run(const OptimizeArgs& a) {
  const tune::TuneConfig c = tune::LoadTune(a.tune, a.plant);
  const OutputPaths out = Outputs(a.out);
  std::vector<std::string> outs = {out.controller, out.conv_csv, out.conv_svg, out.report};
  if (c.pareto) {
    outs.push_back(out.pareto_csv);
    outs.push_back(out.pareto_svg);
  }
  RefuseOverwrite(outs, {a.tune, c.plant_file});
  tune::TuneOptions o;
  o.threads = a.threads > 0 ? a.threads : std::max(1u, std::thread::hardware_concurrency());
  const bool tty = isatty(fileno(stderr));
  if (!a.quiet) o.progress = ProgressPrinter(tty);
  // SIGINT stops the search at the next evaluation; the best feasible gains so far are written
  // with "complete": false and the exit status is 130. A second SIGINT kills (SA_RESETHAND).
  o.interrupt = InstallSigintFlag();
  const auto t0 = std::chrono::steady_clock::now();
  const tune::TuneResult r = tune::RunTune(c, o);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  RestoreSigint();
  if (!a.quiet && tty) std::fprintf(stderr, "\n");
  const bool interrupted = SigintReceived();
  const Json j = tune::ControllerFileJson(c, r);
  const Written w = WriteOutputs(a, out, c, r, j);
  PrintBlock(c.pareto ? "tuned (the chosen floor)" : "tuned", j, BlockConfig(r.controller),
             Limit(c, r.controller));
  PrintMonteCarlo(j, "controller", a, r.controller);
  if (r.baseline) {
    PrintBlock("baseline", j["baseline"], BlockConfig(*r.baseline), Limit(c, *r.baseline));
    PrintMonteCarlo(j["baseline"], "baseline", a, *r.baseline);
  }
  PrintBlock("pd baseline", j["pd_baseline"], BlockConfig(r.pd), Limit(c, r.pd));
  if (c.pareto) PrintPareto(r, c.controller.base.type);
  PrintTotals(c, r, wall, o.threads, w.files, interrupted);
  // A baseline that misses the Monte Carlo fraction is reported as an infeasible baseline is:
  // in its block, and here; the exit status is the main controller's.
  if (r.baseline && r.baseline->monte_carlo && r.baseline->monte_carlo->ran &&
      !r.baseline->monte_carlo->pass)
    std::fprintf(stderr, "hydtune: optimize: baseline: %s\n",
                 j["baseline"]["monte_carlo"]["diagnosis"].get<std::string>().c_str());
  if (!r.controller.best) {
    // The file keeps the PD baseline and the least-violating gains ("feasible": false, which
    // the deploy runtime refuses); the search itself failed, or was interrupted before it
    // found a feasible point.
    std::fprintf(stderr, "hydtune: optimize: %s\n",
                 j.value("diagnosis", std::string("no feasible gains")).c_str());
    return interrupted ? 130 : 3;
  }
  return interrupted ? 130 : 0;
}

}  // namespace

Action AddOptimize(CLI::App& app) {
  auto args = std::make_shared<OptimizeArgs>();
  CLI::App* s = app.add_subcommand("optimize", kOptimizeDescription);
  s->add_option("tune", args->tune, "tune file (hydtune.tune/1)")->required();
  s->add_option("--out", args->out, "controller file to write (hydtune.controller/1)")->required();
  s->add_option("--threads", args->threads, "scenario threads (default: all cores)")
      ->check(CLI::Range(1, 256));
  s->add_option("--plant", args->plant, "plant file replacing the tune's \"plant\" (e.g. identified)");
  s->add_flag("--quiet", args->quiet, "no progress on the terminal");
  s->add_flag("--no-plots", args->no_plots, "do not render the convergence and Pareto SVGs");
  s->add_flag("--no-report", args->no_report,
              "do not write <out stem>_report.html (one self-contained HTML page of the "
              "convergence, the cost per scenario, the margins and the Pareto sweep)");
  return [args] { return Run(*args); };
}

}  // namespace hydtune::cli
