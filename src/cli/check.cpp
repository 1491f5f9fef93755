// hydtune check CONTROLLER.json [--use controller|baseline|pd_baseline] [--tune TUNE.json]
//                [--plant P] [--samples N] [--seed S] [--threads T] [--out CHECK.json] [--quiet]
// The file's gains with no search: the stability check and the scenarios, and with --samples a
// Monte Carlo run over drawn plants. Exit 0 whether or not it passes ("pass" in CHECK.json and a
// "FAIL: ..." line say which); 2 for bad input, 3 for a numerical failure outside a scenario.
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>
#include <thread>

#include "cli/commands.h"
#include "cli/controller_inputs.h"
#include "core/errors.h"
#include "core/run_variation.h"
#include "hydtune/plant_fields.h"
#include "io/controller_reader.h"
#include "io/experiment.h"
#include "io/tune_file.h"
#include "tune/check_file.h"
#include "tune/robustness.h"

namespace hydtune::cli {
namespace {

struct CheckArgs {
  std::string controller, use = "controller", tune, plant, out;
  int samples = 0;
  long long seed = 1;
  int threads = 0;
  bool quiet = false;
  bool as_deployed = false;  // --as-deployed: the output-feedback options a rig needs
};

// What a point's margins are, for the table: "floquet, 3 periods from 0.5 s", "frozen-time,
// 500 samples, worst at 0.83 s", "rest".
std::string MarginsText(const tune::PointReport& p) {
  char b[96];
  if (p.kind == tune::MarginKind::kFloquet) {
    std::snprintf(b, sizeof b, "floquet, %.0f period%s from %.3g s",
                  p.period_s > 0.0 ? p.window_s / p.period_s : 0.0,
                  std::lround(p.window_s / p.period_s) == 1 ? "" : "s", p.window_start_s);
    return b;
  }
  if (p.kind == tune::MarginKind::kFrozenTime) {
    std::snprintf(b, sizeof b, "frozen-time, %ld samples, worst at %.3g s", p.frozen_samples,
                  p.worst_time_s);
    return b;
  }
  return tune::MarginKindName(p.kind);
}

void PrintNominal(const tune::CheckRun& run, const ControllerConfig& k) {
  const tune::Evaluation& e = run.nominal.evaluation;
  std::printf("%s (%s) on %s at %g Hz, %s\n", run.controller_file.c_str(), run.use.c_str(),
              run.config->plant.name.c_str(), run.config->sample_rate,
              run.setup == "defaults" ? "default scenarios" : run.setup.c_str());
  std::printf("  %s:", k.type.c_str());
  for (const std::string& g : GainNames(k)) std::printf(" %s %.6g", g.c_str(), GainValue(k, g));
  std::printf("\n  %-26s %12s %8s %12s %6s\n", "scenario", "rms err [m]", "sat [%]",
              "residual [m]", "pass");
  for (const auto& s : e.scenarios) {
    if (!s.simulated) {
      std::printf("  %-26s not simulated: %s\n", s.name.c_str(), s.error.c_str());
      continue;
    }
    std::printf("  %-26s %12.4g %8.2f %12.4g %6s\n", s.name.c_str(), s.metrics.rms_error_m,
                100.0 * s.metrics.saturation_fraction, s.metrics.residual_motion_m,
                s.violation <= 0.0 ? "yes" : "NO");
  }
  const tune::StabilityOptions& o = run.stability;
  std::printf("  stability (%s): decay rate >= %.3g 1/s", tune::CriterionName(o.criterion),
              o.min_decay_rate);
  if (o.criterion != tune::Criterion::kMargins) std::printf(", zeta >= %.3g", o.min_damping);
  if (o.criterion != tune::Criterion::kDamping)
    std::printf(", GM >= %.3g, DM >= %.3g ms", o.min_gain_margin,
                1e3 * (o.min_delay_margin > 0.0 ? o.min_delay_margin
                                                 : 1.0 / run.config->sample_rate));
  std::printf("\n  margins: rest = the LTI loop at rest; floquet = the periodic loop over whole periods "
              "of the reference\n  (monodromy, command scaled / delayed); frozen-time = the worst "
              "frozen loop over the samples (a heuristic)\n");
  std::printf("  %-40s %9s %10s %7s %9s %6s  %s\n", "point", "radius", "decay 1/s", "GM", "DM [ms]",
              "pass", "margins");
  for (const auto& p : e.stability) {
    if (!p.error.empty()) {
      std::printf("  %-40s %9s %10s %7s %9s %6s  (%s)\n", p.name.c_str(), "-", "-", "-", "-", "NO",
                  p.error.c_str());
      continue;
    }
    const bool stable = p.spectral_radius < 1.0;
    std::printf("  %-40s %9.5f %10.4g %7s %9s %6s  %s\n", p.name.c_str(), p.spectral_radius,
                p.decay_rate, stable ? Num(p.gain_margin, "%.3g").c_str() : "unst.",
                stable ? Num(1e3 * p.delay_margin_s, "%.3g").c_str() : "-",
                p.pass ? "yes" : "NO", MarginsText(p).c_str());
  }
  if (!e.stability.empty())
    std::printf("  limited by: %s\n",
                tune::LimitingMargin(e.stability, o, run.config->sample_rate).c_str());
}

void PrintSamples(const tune::CheckRun& run) {
  const tune::MonteCarloRun& mc = *run.samples;
  const tune::MonteCarloSummary& m = mc.summary;
  std::printf("\nMonte Carlo: %zu plants from the %s (seed %llu): %.1f %% pass (stability %.1f %%, "
              "scenarios %.1f %%)\n", m.count, mc.source.c_str(),
              static_cast<unsigned long long>(mc.seed), 100.0 * m.pass_fraction,
              100.0 * m.stability_pass_fraction, 100.0 * m.scenarios_pass_fraction);
  for (const tune::ParameterRange& r : mc.ranges) {
    std::printf("  %-26s %.4g .. %.4g %s\n", r.name.c_str(),
                tune::RangeValue(r, r.low, run.config->plant.params),
                tune::RangeValue(r, r.high, run.config->plant.params),
                tune::VariationUnit(r.name).c_str());
  }
  std::printf("  %-18s %-28s %-24s %-28s %6s\n", "scenario", "rms err [m] med/p95/max",
              "sat [%] med/p95/max", "residual [m] med/p95/max", "pass");
  for (const auto& s : m.scenarios) {
    if (s.rms_error_m.count == 0) {
      std::printf("  %-18s none of the plants simulated\n", s.name.c_str());
      continue;
    }
    char a[40], b[40], c[40];
    std::snprintf(a, sizeof a, "%.3g/%.3g/%.3g", s.rms_error_m.median, s.rms_error_m.p95,
                  s.rms_error_m.max);
    std::snprintf(b, sizeof b, "%.2f/%.2f/%.2f", 100 * s.saturation_fraction.median,
                  100 * s.saturation_fraction.p95, 100 * s.saturation_fraction.max);
    std::snprintf(c, sizeof c, "%.3g/%.3g/%.3g", s.residual_motion_m.median,
                  s.residual_motion_m.p95, s.residual_motion_m.max);
    std::printf("  %-18s %-28s %-24s %-28s %5.1f%%%s\n", s.name.c_str(), a, b, c,
                100.0 * s.pass_fraction,
                s.failed ? (" (" + std::to_string(s.failed) + " failed: a numerical error stopped the run)")
                                   .c_str()
                             : "");
  }
  std::printf("  %-18s %-28s %-24s %-28s %6s\n", "point", "decay 1/s med/p5/min",
              "GM med/p5/min", "DM [ms] med/p5/min", "pass");
  for (const auto& p : m.points) {
    char a[40], b[40], c[40];
    std::snprintf(a, sizeof a, "%.4g/%.4g/%.4g", p.decay_rate_per_s.median, p.decay_rate_per_s.p5,
                  p.decay_rate_per_s.min);
    std::snprintf(b, sizeof b, "%s/%s/%s", Num(p.gain_margin.median, "%.3g").c_str(),
                  Num(p.gain_margin.p5, "%.3g").c_str(), Num(p.gain_margin.min, "%.3g").c_str());
    std::snprintf(c, sizeof c, "%s/%s/%s", Num(1e3 * p.delay_margin_s.median, "%.3g").c_str(),
                  Num(1e3 * p.delay_margin_s.p5, "%.3g").c_str(),
                  Num(1e3 * p.delay_margin_s.min, "%.3g").c_str());
    std::printf("  %-18s %-28s %-24s %-28s %5.1f%%\n", p.name.c_str(), a, b, c,
                100.0 * p.pass_fraction);
  }
  const std::size_t k = mc.result.worst;
  const tune::Evaluation& w = mc.result.samples[k];
  std::printf("  worst plant: #%zu (%s, violation %.4g):", k, w.feasible ? "passes" : "FAILS",
              w.violation);
  for (const tune::FieldValue& v : mc.plants[k].values) {
    std::printf(" %s %.5g %s;", v.name.c_str(), v.value, tune::VariationUnit(v.name).c_str());
  }
  std::printf("\n");
}

// The Monte Carlo run over the drawn plants, with its progress on stderr (throttled: a line per
// second on a terminal, rewritten in place, every 10 s in a log) unless --quiet; its wall time
// in *seconds.
tune::MonteCarloRun RunSamples(const CheckArgs& a, const ControllerInputs& in,
                               const tune::CheckRun& run, int threads, double* seconds) {
  const bool tty = isatty(fileno(stderr));
  double last = -1.0;
  const auto t1 = std::chrono::steady_clock::now();
  auto progress = [&](std::size_t done, std::size_t total) {
    if (a.quiet) return;
    const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
    if (el - last < (tty ? 0.5 : 10.0) && done < total) return;
    last = el;
    std::fprintf(stderr, "%splants %zu/%zu  elapsed %6.1f s%s", tty ? "\r" : "", done, total, el,
                 tty ? "" : "\n");
    std::fflush(stderr);
  };
  tune::MonteCarloRun mc = tune::CheckSamples(in, run, a.tune, a.samples,
                                              static_cast<std::uint64_t>(a.seed), threads, progress);
  *seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
  if (!a.quiet && tty) std::fprintf(stderr, "\n");
  return mc;
}

// The verdict lines: why the nominal check or the drawn plants fail, PASS, the file written.
void PrintVerdict(const CheckArgs& a, const tune::CheckRun& run) {
  if (!run.nominal.pass) std::printf("FAIL: %s\n", run.nominal.why.c_str());
  if (run.samples && run.samples->summary.pass_fraction < 1.0) {
    const tune::MonteCarloRun& mc = *run.samples;
    const tune::Evaluation& w = mc.result.samples[mc.result.worst];
    std::size_t failing = 0;
    for (const tune::Evaluation& e : mc.result.samples) failing += !e.feasible;
    std::printf("FAIL: %zu of %zu drawn plants fail; worst plant #%zu: %s\n", failing,
                mc.plants.size(), mc.result.worst,
                tune::DescribeViolation(w, run.stability, run.config->sample_rate).c_str());
  }
  if (run.pass()) std::printf("PASS\n");
  if (!a.out.empty()) std::printf("written: %s\n", a.out.c_str());
}

int Run(const CheckArgs& a) {
  const ControllerInputs in = ReadControllerInputs(a.controller, a.use, a.tune, a.plant, a.as_deployed);
  std::vector<std::string> inputs = {a.controller};
  if (!a.tune.empty()) inputs.push_back(a.tune);
  if (!a.plant.empty()) inputs.push_back(a.plant);
  if (!in.plant.source.empty()) inputs.push_back(in.plant.source);
  if (!a.out.empty()) RefuseOverwrite({a.out}, inputs);
  const int threads =
      a.threads > 0 ? a.threads : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));

  const tune::TuneConfig config = tune::CheckSetup(in, static_cast<std::uint64_t>(a.seed));
  const auto t0 = std::chrono::steady_clock::now();
  tune::CheckRun run = tune::CheckNominal(in, config, a.controller, a.use, a.tune, threads);
  const double t_nominal =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  double t_mc = 0.0;
  if (a.samples > 0) run.samples = RunSamples(a, in, run, threads, &t_mc);
  if (!a.out.empty()) {
    EnsureDirectory(DirName(a.out));
    WriteFileAtomic(a.out, DumpJson(tune::CheckFileJson(run)));
  }
  if (!a.quiet) {
    PrintNominal(run, in.controller);
    if (run.samples) PrintSamples(run);
    std::printf("\nnominal check %.2f s", t_nominal);
    if (run.samples)
      std::printf(", Monte Carlo %.2f s (%zu plants, %d threads)", t_mc, run.samples->plants.size(),
                  threads);
    std::printf("\n");
  }
  PrintVerdict(a, run);
  return 0;
}

}  // namespace

Action AddCheck(CLI::App& app) {
  auto args = std::make_shared<CheckArgs>();
  CLI::App* s = app.add_subcommand(
      "check", "Check a controller file's gains with no search: stability and scenarios, "
               "optionally over Monte Carlo plants");
  AddControllerFileOptions(s, &args->controller, &args->use, &args->plant, &args->tune,
                           &args->as_deployed,
                           "its scenarios, stroke points, corners, stability options, ranges",
                           "check");
  s->add_option("--samples", args->samples, "Monte Carlo: this many drawn plants")
      ->check(CLI::Range(0, 1000000));
  s->add_option("--seed", args->seed, "seed of the draws (and of the default scenarios' noise)")
      ->check(CLI::Range(0LL, (1LL << 62)));
  s->add_option("--threads", args->threads, "threads (default: all cores)")
      ->check(CLI::Range(1, 256));
  s->add_option("--out", args->out, "CHECK.json to write (hydtune.check/1)");
  s->add_flag("--quiet", args->quiet, "no table or progress: only the verdict lines");
  return [args] { return Run(*args); };
}

}  // namespace hydtune::cli
