// analyze's DIR/report.html: the margins table and the four plots, read back from
// DIR/analysis.json and the SVGs written in the same run.
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "cli/reports.h"
#include "io/json_reader.h"
#include "io/report.h"

namespace hydtune::cli {
namespace {

using report::Escape;
using report::Value;

// The peak of |S| over the frequency grid of analysis.json, and where.
std::string SensitivityPeak(const Json& p) {
  double best = -INFINITY, at = NAN;
  for (const auto& q : p.value("sensitivity", Json::array())) {
    const Json m = q.value("magnitude_db", Json());
    if (m.is_number() && m.get<double>() > best) {
      best = m.get<double>();
      at = q.value("frequency_hz", NAN);
    }
  }
  if (!std::isfinite(best)) return "-";
  return report::Num(best, "%.2f") + " at " + report::Num(at, "%.3g") + " Hz";
}

report::Table MarginsTable(const Json& a) {
  report::Table t;
  t.caption = "Loop margins at the valve command and the closed loop, per rest point "
              "(analysis.json; an unstable point has no margins)";
  t.header = {"point", "plant", "extension x - L [m]", "stable", "spectral radius",
              "decay rate [1/s]", "gain margin", "phase margin [deg]", "delay margin [s]",
              "crossover [rad/s]", "modulus margin", "|S| peak [dB] (on the grid)",
              "bandwidth (-3 dB) [Hz]"};
  for (const auto& p : a.value("points", Json::array())) {
    if (p.contains("error")) {
      t.rows.push_back({Escape(p.value("label", "")), Escape(p.value("plant", "")),
                        Value(p.value("extension_m", Json())),
                        report::Styled("bad", "failed: " + Value(p["error"])), "", "", "", "",
                        "", "", "", "", ""});
      continue;
    }
    const Json& l = p.value("loop", Json::object());
    const bool stable = p.value("stable", false);
    t.rows.push_back({Escape(p.value("label", "")), Escape(p.value("plant", "")),
                      Value(p.value("extension_m", Json()), "%.4g"),
                      report::Styled(stable ? "ok" : "bad", stable ? "yes" : "NO"),
                      Value(p.value("spectral_radius", Json()), "%.5f"),
                      Value(p.value("decay_rate_per_s", Json())),
                      Value(l.value("gain_margin", Json())),
                      Value(l.value("phase_margin_deg", Json())),
                      Value(l.value("delay_margin_s", Json())),
                      Value(l.value("crossover_rad_s", Json())),
                      Value(l.value("modulus_margin", Json())),
                      stable ? SensitivityPeak(p) : "-",
                      Value(p.value("bandwidth_hz", Json()))});
  }
  return t;
}

}  // namespace

void WriteAnalyzeReport(const std::string& dir, const std::string& what,
                        const std::vector<ReportPlot>& plots,
                        const std::vector<std::string>& inputs, const std::string& peak_note) {
  const std::string json = dir + "/analysis.json";
  const Json a = LoadJsonFile(json, 256u << 20);
  report::Page page("hydtune analyze");
  page.Paragraph(Escape(what) + ": the one-sample closed loop of the stability check, "
                 "linearised at rest at each extension (block <code>" +
                 Escape(a.value("controller", "")) + "</code>, " +
                 Value(a.value("sample_rate_hz", Json()), "%g") + " Hz).");
  page.Heading("Margins");
  page.Add(MarginsTable(a));
  static const char* kCaptions[] = {
      "Loop at the valve command: Bode magnitude and phase",
      "Closed loop x / x_ref (dotted: each point's -3 dB bandwidth)",
      ("Gain margin (a factor, as in the table), phase and delay margins against the "
       "extension (red: the floors GM 2 and one sample)"),
      ("Closed-loop poles in the z-plane (dashed: the unit circle), and each pole's decay rate "
       "against its frequency (the slowest labelled)")};
  page.Heading("Plots");
  std::vector<std::string> sources = {json};
  for (std::size_t i = 0; i < plots.size(); ++i) {
    page.Plot(plots[i].svg, plots[i].written, i < 4 ? kCaptions[i] : "",
              plots[i].missing_reason);
    if (i == 1 && !peak_note.empty()) page.Note(Escape(peak_note));
    if (plots[i].written) sources.push_back(plots[i].svg);
  }
  for (const auto& p : a.value("points", Json::array()))
    if (!p.contains("error"))
      sources.push_back(dir + "/" + p.value("label", std::string()) + ".mat.json");
  page.Sources(sources);
  report::WriteReport(dir + "/report.html", page.Html(), inputs);
}

}  // namespace hydtune::cli
