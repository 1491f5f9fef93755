// excite's <stem>_report.html: the predicted sigma designed against hand-made, the design, the
// limits and what each run saw, and the signals' plot, read back from EXCITE.json and EXCITE.csv.
#include <string>
#include <vector>

#include "cli/reports.h"
#include "io/plot.h"
#include "io/report.h"

namespace hydtune::cli {
namespace {

using report::Escape;
using report::Value;

report::Table SigmaTable(const Json& j) {
  report::Table t;
  t.caption = "Predicted standard deviation of each free parameter, sqrt of the diagonal of the "
              "inverse Fisher information of the simulated outputs (white sensor noise: a lower "
              "bound; identify's cluster-robust sigma is larger)";
  t.header = {"parameter", "unit", "guess", "sigma designed", "%", "sigma hand-made", "%",
              "designed / hand-made"};
  const Json sigma = j.value("sigma", Json::object());
  for (const auto& [name, p] : sigma.items())
    t.rows.push_back({Escape(name), Escape(p.value("unit", "")), Value(p.value("guess", Json())),
                      Value(p.value("sigma_designed", Json())),
                      Value(p.value("sigma_designed_percent", Json()), "%.3g"),
                      Value(p.value("sigma_handmade", Json())),
                      Value(p.value("sigma_handmade_percent", Json()), "%.3g"),
                      Value(p.value("ratio_designed_to_handmade", Json()), "%.3f")});
  return t;
}

report::Table LimitsTable(const Json& j) {
  const Json l = j.value("limits", Json::object());
  const Json d = j["designed"].value("simulated", Json::object());
  const Json h = j["handmade"].value("simulated", Json::object());
  report::Table t;
  t.caption = "The limits and what each experiment's simulated run reached (the guess, the "
              "controller, the sensors' noise)";
  t.header = {"quantity", "limit", "designed", "hand-made"};
  auto row = [&](const std::string& what, const char* lkey, const char* key) {
    t.rows.push_back({Escape(what), Value(l.value(lkey, Json())), Value(d.value(key, Json())),
                      Value(h.value(key, Json()))});
  };
  row("min extension x - L [m]", "min_extension_m", "min_extension_m");
  row("max extension x - L [m]", "max_extension_m", "max_extension_m");
  row("max |command|, |spool| [m]", "max_spool_m", "max_spool_m");
  row("min chamber pressure [Pa]", "min_pressure_Pa", "min_pressure_Pa");
  row("max chamber pressure [Pa]", "max_pressure_Pa", "max_pressure_Pa");
  row("max tracking error [m]", "max_tracking_error_m", "max_tracking_error_m");
  row("tracking error growth (late / early RMS)", "max_error_growth", "error_growth");
  t.rows.push_back({"within the limits", "", Value(d.value("within_limits", Json())),
                    Value(h.value("within_limits", Json()))});
  return t;
}

report::Table ComponentsTable(const Json& j, const std::string& which, const std::string& title) {
  report::Table t;
  t.caption = Escape(title);
  t.header = {"signal", "amplitude [m]", "frequency [Hz]", "phase [deg]"};
  const Json d = j[which]["design"];
  for (const char* sig : {"reference", "dither"})
    for (const auto& c : d[sig].value("components", Json::array()))
      t.rows.push_back({sig, Value(c.value("amplitude_m", Json())),
                        Value(c.value("frequency_hz", Json())), Value(c.value("phase_deg", Json()), "%.1f")});
  return t;
}

}  // namespace

std::optional<std::string> PlotExcitation(const std::string& csv, const std::string& svg) {
  const report::Csv c = report::ReadCsv(csv);
  PlotPanel ref{"t [s]", "reference x - L [m]", false, {{"reference", c.Values("t"), c.Values("reference")}}, {}};
  PlotPanel dit{"t [s]", "dither [m]", false, {{"dither", c.Values("t"), c.Values("dither")}}, {}};
  return PlotPanels(svg, "excitation: " + report::BaseName(csv), {ref, dit}, 1000, 0);
}

void WriteExciteReport(const std::string& path, const std::string& json, const std::string& csv,
                       const ReportPlot& plot, const std::vector<std::string>& inputs) {
  const Json j = LoadJsonFile(json);
  report::Page page("hydtune excite");
  page.Paragraph("A closed-loop identification experiment for " +
                 Escape(j.value("plant", "")) + " under " +
                 Escape(j["controller"].value("file", "")) + " (" +
                 Escape(j["controller"].value("use", "")) + ", " +
                 Escape(j["controller"].value("type", "")) + "), " +
                 report::Num(j.value("duration_s", 0.0)) + " s at " +
                 report::Num(j.value("sample_rate_hz", 0.0)) + " Hz. Play it with an experiment "
                 "whose reference is {\"type\": \"file\", \"path\": \"" +
                 Escape(report::BaseName(csv)) + "\"}.");
  page.Heading("Predicted sigma");
  page.Add(SigmaTable(j));
  page.Paragraph("Hand-made comparison: the README's multisine shape at " +
                 Value(j["handmade"].value("amplitude_scale", Json())) +
                 " of the amplitude limits (the largest of 1, 0.5, 0.25, ... that keeps them).");
  page.Heading("Limits");
  page.Add(LimitsTable(j));
  page.Heading("Signals");
  page.Plot(plot.svg, plot.written, "the reference (extension) and the spool dither of " +
                                        report::BaseName(csv), plot.missing_reason);
  page.Add(ComponentsTable(j, "designed", "The design's components"));
  page.Add(ComponentsTable(j, "handmade", "The hand-made multisine's components"));
  page.Heading("Method");
  page.Paragraph(Escape(j["search"].value("method", "")));
  std::vector<std::string> sources = {report::BaseName(json), report::BaseName(csv)};
  if (plot.written) sources.push_back(report::BaseName(plot.svg));
  page.Sources(sources);
  report::WriteReport(path, page.Html(), inputs);
}

}  // namespace hydtune::cli
