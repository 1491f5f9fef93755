// hydtune analyze CONTROLLER.json [--use controller|baseline|pd_baseline] [--plant P] [--tune T]
//                  [--extensions 0.05,0.15,0.25] [--corners] [--as-deployed] [--out DIR]
//                  [--no-plots] [--no-report]
// Linearises the one-sample closed loop the stability check uses (plant, valve delay line,
// observer and law) at rest at each extension, on the nominal plant and with --corners at the
// tune's stability corners, and gives the loop margins at the valve command, the closed-loop
// response x / x^d, the sensitivity and the poles: a table, DIR/analysis.json
// ("hydtune.analysis/1"), one DIR/<point>.mat.json state-space export per point, SVG plots and
// DIR/report.html (the plots and the margins table, read back from those files).
// Exit 0 (an unstable point is reported, not an error); 2 for bad input.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <memory>
#include <numbers>
#include <optional>
#include <string>
#include <vector>

#include "cli/commands.h"
#include "cli/controller_inputs.h"
#include "cli/reports.h"
#include "core/errors.h"
#include "io/analysis_file.h"
#include "io/experiment.h"
#include "io/json_reader.h"
#include "io/plot.h"
#include "tune/analysis.h"

namespace hydtune::cli {
namespace {

struct AnalyzeArgs {
  std::string controller, use = "controller", tune, plant, out;
  std::vector<double> extensions;   // [m]
  std::vector<double> frequencies;  // [Hz], added to the log grid
  bool corners = false, as_deployed = false, no_plots = false, no_report = false;
};

std::vector<PlotLine> Lines(const std::vector<tune::AnalysisPoint>& pts, bool phase,
                            const std::vector<tune::ResponsePoint> tune::AnalysisPoint::*member) {
  std::vector<PlotLine> out;
  for (const auto& p : pts) {
    if (!p.error().empty()) continue;
    PlotLine l{p.lin.report.name, {}, {}, "lines"};
    for (const auto& r : p.*member) {
      l.x.push_back(r.frequency_hz);
      l.y.push_back(phase ? r.phase_deg : r.magnitude_db);
    }
    out.push_back(std::move(l));
  }
  return out;
}

using WarnFn = std::function<void(const std::string&, const std::optional<std::string>&)>;

// Bode of the loop at the valve command.
void PlotLoopBode(const std::string& dir, const std::vector<tune::AnalysisPoint>& pts,
                  const std::string& nyq, const std::string& hz, const std::string& what,
                  const WarnFn& warn) {
  PlotPanel mag{hz,
                "|L| [dB]",
                true,
                Lines(pts, false, &tune::AnalysisPoint::loop),
                {nyq, "set yrange [*<-6:6<*]",
                 "set arrow from graph 0, first 0 to graph 1, first 0 nohead dt 2"}};
  PlotPanel ph{hz, "phase of L [deg]", true, Lines(pts, true, &tune::AnalysisPoint::loop), {nyq}};
  const std::string svg = dir + "/loop_bode.svg";
  warn(svg, PlotPanels(svg, what + ": loop at the valve command", {mag, ph}));
}

// Closed loop x / x^d, with the -3 dB line and each point's bandwidth.
void PlotClosedLoop(const std::string& dir, const std::vector<tune::AnalysisPoint>& pts,
                    const std::string& nyq, const std::string& hz, const std::string& what,
                    const WarnFn& warn) {
  PlotPanel mag{hz,
                "|x / x_ref| [dB]",
                true,
                Lines(pts, false, &tune::AnalysisPoint::closed_loop),
                {nyq, "set yrange [*<-6:*]",
                 "set arrow from graph 0, first -3 to graph 1, first -3 nohead dt 2"}};
  for (const auto& p : pts)
    if (p.error().empty() && std::isfinite(p.bandwidth_hz))
      mag.extra.push_back("set arrow from " + std::to_string(p.bandwidth_hz) + ", graph 0 to " +
                          std::to_string(p.bandwidth_hz) + ", graph 1 nohead dt 3 lc rgb 'gray'");
  PlotPanel ph{hz,
               "phase [deg] (negative: lag)",
               true,
               Lines(pts, true, &tune::AnalysisPoint::closed_loop),
               {nyq}};
  const std::string svg = dir + "/closed_loop.svg";
  warn(svg, PlotPanels(svg, what + ": closed loop x / x_ref (dotted: -3 dB bandwidth)", {mag, ph}));
}

// Margins against extension, one line per plant.
void PlotMargins(const std::string& dir, const std::vector<tune::AnalysisPoint>& pts,
                 double sample_rate, const std::string& what, const WarnFn& warn) {
  std::vector<std::string> plants;
  for (const auto& p : pts)
    if (std::find(plants.begin(), plants.end(), p.plant) == plants.end()) plants.push_back(p.plant);
  PlotPanel gm{"extension x - L [m]", "gain margin (factor, log scale)", false, {}, {}},
      pm{"extension x - L [m]", "phase margin [deg]", false, {}, {}},
      dm{"extension x - L [m]", "delay margin [ms]", false, {}, {}};
  for (const std::string& name : plants) {
    PlotLine g{name, {}, {}, "linespoints"}, ph = g, d = g;
    for (const auto& p : pts) {
      if (p.plant != name || !p.error().empty()) continue;
      const auto& r = p.lin.report;
      if (!(r.spectral_radius < 1.0)) continue;  // no margins
      g.x.push_back(p.extension_m);
      g.y.push_back(r.gain_margin);
      ph.x.push_back(p.extension_m);
      ph.y.push_back(r.phase_margin_deg);
      d.x.push_back(p.extension_m);
      d.y.push_back(1e3 * r.delay_margin_s);
    }
    gm.lines.push_back(g);
    pm.lines.push_back(ph);
    dm.lines.push_back(d);
  }
  // Threshold lines must lie inside the range: gnuplot does not clip arrows.
  dm.extra.push_back("set yrange [0:" + std::to_string(1.5e3 / sample_rate) + "<*]");
  // The gain margin as the factor the tables give, on a log axis from 1 (no margin); the
  // phase margin from 0, so that a few degrees' spread does not fill the panel.
  gm.extra.push_back("set logscale y");
  gm.extra.push_back("set yrange [1:3<*]");
  gm.extra.push_back("set ytics (1, 1.5, 2, 3, 5, 10, 20, 50, 100, 200, 500, 1000)");
  pm.extra.push_back("set yrange [0:60<*]");
  dm.extra.push_back("set arrow from graph 0, first " + std::to_string(1e3 / sample_rate) +
                     " to graph 1, first " + std::to_string(1e3 / sample_rate) +
                     " nohead dt 2 lc rgb 'red'");
  gm.extra.push_back(
      "set arrow from graph 0, first 2 to graph 1, first 2 nohead dt 2 lc rgb 'red'");
  const std::string svg = dir + "/margins.svg";
  warn(svg, PlotPanels(svg,
                       what + ": margins at rest (unstable points omitted; red: GM 2, one "
                              "sample)",
                       {gm, pm, dm}));
}

// Each pole's decay rate -ln|z| / T against its frequency |arg z| / (2 pi T), log scale: the
// poles near z = 1 that the z-plane draws on top of each other (|z| 0.9978 is 2.2 1/s at
// 1 kHz), with the slowest labelled.
PlotPanel DecayPanel(const std::vector<tune::AnalysisPoint>& pts) {
  PlotPanel d{"pole frequency |arg z| / (2 pi T) [Hz]", "decay rate -ln|z| / T [1/s] (log scale)",
              false, {}, {"set logscale y", "set key outside right top"}};
  double slowest = INFINITY, at_hz = 0.0, at_abs = 0.0;
  for (const auto& p : pts) {
    if (!p.error().empty()) continue;
    PlotLine l{p.lin.report.name, {}, {}, "points"};
    for (const auto& q : p.poles) {
      const double r = std::abs(q), rate = -std::log(r) / p.lin.dt;
      if (!std::isfinite(rate) || rate <= 0.0) continue;
      l.x.push_back(std::fabs(std::arg(q)) / (2.0 * std::numbers::pi * p.lin.dt));
      l.y.push_back(rate);
      if (rate < slowest) slowest = rate, at_hz = l.x.back(), at_abs = r;
    }
    d.lines.push_back(l);
  }
  if (std::isfinite(slowest))
    d.extra.push_back("set label 1 " +
                      GnuplotQuote("slowest: |z| " + Num(at_abs, "%.5f") + ", " +
                                   Num(slowest, "%.3g") + " 1/s") +
                      " at " + std::to_string(at_hz) + ", " + std::to_string(slowest) +
                      " point pt 6 ps 2 lc rgb 'red' offset 1.5,-1");
  return d;
}

// Poles in the z-plane with the unit circle.
void PlotPoles(const std::string& dir, const std::vector<tune::AnalysisPoint>& pts,
               const std::string& what, const WarnFn& warn) {
  PlotPanel z{"Re z",
              "Im z",
              false,
              {},
              {"set size ratio -1",
               "set object 1 circle at 0,0 size 1 fs empty border lc rgb 'black' dt 2 front"}};
  // Ranges that hold the unit circle and every pole (autoscaled to the poles alone, the
  // circle was cut away and the plane squashed to a strip).
  double x0 = -1.1, x1 = 1.1, y1 = 1.1;
  for (const auto& p : pts) {
    if (!p.error().empty()) continue;
    PlotLine l{p.lin.report.name, {}, {}, "points"};
    for (const auto& q : p.poles) {
      l.x.push_back(q.real());
      l.y.push_back(q.imag());
      if (std::isfinite(q.real()) && std::isfinite(q.imag())) {
        x0 = std::min(x0, q.real() - 0.1);
        x1 = std::max(x1, q.real() + 0.1);
        y1 = std::max(y1, std::fabs(q.imag()) + 0.1);
      }
    }
    z.lines.push_back(l);
  }
  z.extra.push_back("set xrange [" + std::to_string(x0) + ":" + std::to_string(x1) + "]");
  z.extra.push_back("set yrange [" + std::to_string(-y1) + ":" + std::to_string(y1) + "]");
  const std::string svg = dir + "/poles.svg";
  warn(svg, PlotPanels(svg, what + ": closed-loop poles (dashed: unit circle); below, each "
                                   "pole's decay rate, where poles near z = 1 separate",
                       {z, DecayPanel(pts)}, 800, 1400));
}

// What the closed loop's highest peak is, from the computed numbers: where it lies against the
// Nyquist frequency and the valve's natural frequency, how much of it the reference's
// derivative feedforward makes (the same loop driven by the sampled position alone), and the
// nearest closed-loop pole. "" when no stable point peaks above +3 dB.
std::string ClosedLoopPeakNote(const std::vector<tune::AnalysisPoint>& pts, double sample_rate,
                               double valve_rad_s) {
  const tune::AnalysisPoint* at = nullptr;
  const tune::ResponsePoint* peak = nullptr;
  for (const auto& p : pts) {
    if (!p.error().empty() || !(p.lin.report.spectral_radius < 1.0)) continue;
    for (const auto& r : p.closed_loop)
      if (!peak || r.magnitude_db > peak->magnitude_db) peak = &r, at = &p;
  }
  if (!peak || !(peak->magnitude_db > 3.0)) return "";
  const double f = peak->frequency_hz, nyq = 0.5 * sample_rate;
  const double valve_hz = valve_rad_s / (2.0 * std::numbers::pi);
  const double pos_db = 20.0 * std::log10(std::abs(tune::ClosedLoopAt(at->lin, f, 1)));
  double pole_hz = NAN, pole_zeta = NAN;
  for (const auto& q : at->poles) {
    const std::complex<double> s = std::log(q) / at->lin.dt;
    const double hz = std::fabs(s.imag()) / (2.0 * std::numbers::pi);
    if (std::isfinite(hz) && (std::isnan(pole_hz) || std::fabs(hz - f) < std::fabs(pole_hz - f)))
      pole_hz = hz, pole_zeta = -s.real() / std::abs(s);
  }
  char buf[900];
  std::snprintf(buf, sizeof buf,
                "The highest closed-loop peak: %+.1f dB at %.4g Hz (point '%s'), %.2f of the "
                "Nyquist frequency %.4g Hz and %.3g times the valve's natural frequency %.3g Hz; "
                "the nearest closed-loop pole lies at %.4g Hz (damping %.2f). Driven by the "
                "sampled position alone (no feedforward of the reference's derivatives) the loop "
                "gives %+.1f dB there",
                peak->magnitude_db, f, at->lin.report.name.c_str(), f / nyq, nyq, f / valve_hz,
                valve_hz, pole_hz, pole_zeta, pos_db);
  std::string out = buf;
  if (peak->magnitude_db - pos_db >= 6.0)
    out += ": the peak is made by the law's feedforward of the reference's derivatives, taken "
           "as (j omega)^k up to the 5th, which grows towards the Nyquist frequency. A reference "
           "smooth enough for the law (C^5) carries next to nothing there, so a real reference "
           "hardly excites it";
  else
    out += ": the feedback loop itself peaks there (the mode of the nearest pole)";
  if (f > 2.0 * valve_hz || f < 0.5 * valve_hz)
    out += "; it is not the valve's resonance (" + Num(valve_hz, "%.3g") + " Hz)";
  return out + ".";
}

// The four plots, each with whether it was drawn (for the report).
std::vector<ReportPlot> Plot(const std::string& dir, const std::vector<tune::AnalysisPoint>& pts,
                             double sample_rate, const std::string& what) {
  std::vector<ReportPlot> drawn;
  const WarnFn warn = [&](const std::string& svg, const std::optional<std::string>& w) {
    if (w) std::fprintf(stderr, "hydtune: %s\n", w->c_str());
    drawn.push_back(MakeReportPlot(svg, true, w));
  };
  const std::string nyq = "set xrange [0.1:" + std::to_string(0.5 * sample_rate) + "]";
  const std::string hz = "frequency [Hz] (rad/s = 2 pi Hz)";
  PlotLoopBode(dir, pts, nyq, hz, what, warn);
  PlotClosedLoop(dir, pts, nyq, hz, what, warn);
  PlotMargins(dir, pts, sample_rate, what, warn);
  PlotPoles(dir, pts, what, warn);
  return drawn;
}

void PrintTable(const std::vector<tune::AnalysisPoint>& pts) {
  // Frequencies in Hz with rad/s beside them.
  auto hz_rad = [](double hz) {
    return std::isfinite(hz) ? Num(hz, "%.4g") + " (" + Num(2.0 * std::numbers::pi * hz, "%.4g") + ")"
                             : std::string("-");
  };
  std::printf("  %-44s %9s %7s %8s %8s %17s %9s %17s\n", "point", "radius", "GM", "PM [deg]",
              "DM [ms]", "wc Hz (rad/s)", "|S|max dB", "BW Hz (rad/s)");
  for (const auto& p : pts) {
    const auto& r = p.lin.report;
    if (!r.error.empty()) {
      std::printf("  %-44s (%s)\n", r.name.c_str(), r.error.c_str());
      continue;
    }
    const bool stable = r.spectral_radius < 1.0;
    std::printf("  %-44s %9.5f %7s %8s %8s %17s %9s %17s\n", r.name.c_str(), r.spectral_radius,
                stable ? Num(r.gain_margin, "%.3g").c_str() : "unst.",
                stable ? Num(r.phase_margin_deg, "%.1f").c_str() : "-",
                stable ? Num(1e3 * r.delay_margin_s, "%.3g").c_str() : "-",
                stable ? hz_rad(r.crossover_rad_s / (2.0 * std::numbers::pi)).c_str() : "-",
                stable ? Num(-20.0 * std::log10(r.modulus_margin), "%.2f").c_str() : "-",
                hz_rad(p.bandwidth_hz).c_str());
  }
}

// DIR/analysis.json, the state-space exports, the plots and the report.
void WriteOutputs(const AnalyzeArgs& a, const ControllerInputs& in,
                  const std::vector<tune::AnalysisPoint>& pts, const std::string& what,
                  const std::vector<std::string>& inputs) {
  EnsureDirectory(a.out);
  WriteFileAtomic(a.out + "/analysis.json",
                  DumpJson(tune::AnalysisJson(a.use, in.sample_rate, pts)));
  for (const auto& p : pts)
    if (p.error().empty())
      WriteFileAtomic(a.out + "/" + tune::PointLabel(p) + ".mat.json",
                      DumpJson(tune::StateSpaceJson(p)));
  std::vector<ReportPlot> plots;
  if (!a.no_plots) {
    plots = Plot(a.out, pts, in.sample_rate, what);
  } else {
    for (const char* f : {"loop_bode", "closed_loop", "margins", "poles"})
      plots.push_back(MakeReportPlot(a.out + "/" + f + ".svg", false, std::nullopt));
  }
  std::printf("written: %s/analysis.json, %zu state-space files%s%s\n", a.out.c_str(), pts.size(),
              a.no_plots ? ""
                         : ", loop_bode.svg, closed_loop.svg, margins.svg, "
                           "poles.svg",
              a.no_report ? "" : ", report.html");
  if (!a.no_report) {
    WriteAnalyzeReport(a.out, what + " at " + Num(in.sample_rate, "%g") + " Hz on " + in.plant.name,
                       plots, inputs,
                       ClosedLoopPeakNote(pts, in.sample_rate,
                                          in.plant.params.valve.natural_frequency));
  }
}

int Run(const AnalyzeArgs& args) {
  AnalyzeArgs a = args;
  // --corners without --tune: the controller file's own corners, from the tune it records.
  if (a.corners && a.tune.empty()) {
    a.tune = ProvenanceTune(a.controller);
    std::printf("corners from %s (the controller file's provenance.tune)\n", a.tune.c_str());
  }
  const ControllerInputs in =
      ReadControllerInputs(a.controller, a.use, a.tune, a.plant, a.as_deployed);
  std::vector<std::string> inputs = {a.controller};
  if (!a.tune.empty()) inputs.push_back(a.tune);
  if (!a.plant.empty()) inputs.push_back(a.plant);
  if (!a.out.empty()) RefuseOverwrite({a.out + "/analysis.json", a.out + "/report.html"}, inputs);
  const std::vector<double> ext = tune::AnalysisRestPoints(in, a.extensions);
  const std::vector<tune::AnalysisPoint> pts =
      tune::AnalyzeControllerInputs(in, a.use, ext, a.frequencies, a.corners);
  const std::string what = a.controller + " (" + a.use + ", " + in.controller.type + ")";
  std::printf("%s at %g Hz on %s\n", what.c_str(), in.sample_rate, in.plant.name.c_str());
  PrintTable(pts);
  if (!a.out.empty()) WriteOutputs(a, in, pts, what, inputs);
  return 0;
}

}  // namespace

Action AddAnalyze(CLI::App& app) {
  auto args = std::make_shared<AnalyzeArgs>();
  CLI::App* s = app.add_subcommand(
      "analyze", "Frequency response and margins of a controller file's loop at rest across "
                 "the stroke: Bode, closed loop, sensitivity, poles, state-space export");
  AddControllerFileOptions(s, &args->controller, &args->use, &args->plant, &args->tune,
                           &args->as_deployed,
                           "its plant, stroke points, corners, stability options", "analyze");
  s->add_option("--extensions", args->extensions,
                "rest points x - L [m], comma-separated (default: the tune's, else both stroke "
                "ends 1 % inside the cushions and mid-stroke)")
      ->delimiter(',');
  s->add_option("--frequencies", args->frequencies,
                "frequencies [Hz] added to the response grid (0.1 Hz to Nyquist), comma-separated")
      ->delimiter(',');
  s->add_flag("--corners", args->corners,
              "at the tune's stability corners: --tune's, or the tune the controller file "
              "records (provenance.tune, found beside it or one folder up, checked by SHA-256)");
  s->add_option("--out", args->out,
                "directory for analysis.json, *.mat.json, the SVG plots and report.html");
  s->add_flag("--no-plots", args->no_plots, "do not render the SVG plots");
  s->add_flag("--no-report", args->no_report,
              "do not write DIR/report.html (one self-contained HTML page of the plots and "
              "the margins table)");
  return [args] { return Run(*args); };
}

}  // namespace hydtune::cli
