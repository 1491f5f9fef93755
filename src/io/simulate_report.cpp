#include "io/simulate_report.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>

#include "io/report.h"

namespace hydtune {
namespace {

using report::Escape;
using report::Value;

bool AnyHas(const Json& runs, const char* key) {
  for (const auto& r : runs)
    if (r.contains(key) && !r[key].is_null()) return true;
  return false;
}

// Saturation as a percentage of the metrics window (the file holds the fraction).
std::string Percent(const Json& v) {
  return v.is_number() ? report::Num(100.0 * v.get<double>(), "%.2f") : Value(v);
}

const RunConfig* FindRun(const ExperimentConfig& e, const std::string& name) {
  for (const RunConfig& r : e.runs)
    if (r.name == name) return &r;
  return nullptr;
}

// Residual motion (half the peak-to-peak of x over the window) means something only while the
// reference holds still: for a moving reference it is the reference's own motion.
std::string ResidualMotion(const Json& run, const RunConfig* rc) {
  const bool holding = rc && rc->settings.reference && rc->settings.reference->IsConstant();
  if (holding) return Value(run.value("residual_motion_m", Json()));
  return report::Styled("n", "&ndash; <small>(moving reference)</small>");
}

// A step reference as the plant sees it: the raw step through its prefilter, with the
// prefilter's own 10-90 % rise, computed from the step's parameters.
std::string StepReference(const StepSpec& st) {
  char buf[200];
  std::snprintf(buf, sizeof buf,
                "step %.4g mm at %.4g s through (%g/(s+%g))^%d: 10&ndash;90 %% rise %.3g s",
                1e3 * (st.final_value - st.initial), st.time, st.bandwidth, st.bandwidth,
                st.order, SmoothStepRiseTime(st.bandwidth, st.order));
  return buf;
}

std::vector<report::Table> RunTables(const Json& runs, const ExperimentConfig& e) {
  report::Table t;
  t.caption = "Runs (metrics over each run's metrics window; SI units as in metrics.json; "
              "residual motion only where the reference holds still)";
  t.header = {"run", "controller", "window [s]", "RMS error [m]", "max error [m]",
              "saturation [%]", "residual motion [m]", "early RMS error [m]"};
  const bool lag = AnyHas(runs, "phase_lag_deg"), amp = AnyHas(runs, "amplitude_ratio");
  const bool force = AnyHas(runs, "force_rms_error_N"), step = AnyHas(runs, "step");
  const bool adaptive = AnyHas(runs, "theta1_error_percent");
  if (lag) t.header.push_back("phase lag [deg]");
  if (amp) t.header.push_back("amplitude ratio");
  if (force) t.header.push_back("force RMS error [N]");
  if (step) t.header.push_back("reference (as the plant sees it)");
  report::Table st, at;
  st.caption = "Step response (against the raw step's final value)";
  st.header = {"run", "rise time [s]", "overshoot [%]", "settling time [s]", "settled",
               "saturated in the first rise"};
  at.caption = "Parameter adaptation (final estimates against the true values)";
  at.header = {"run", "theta1 final", "theta2 final", "theta1 error [%]", "theta2 error [%]",
               "c error [%]"};
  for (const auto& r : runs) {
    const Json& w = r.value("metrics_window_s", Json::array());
    const std::string name = Escape(r.value("name", ""));
    const RunConfig* rc = FindRun(e, r.value("name", ""));
    std::vector<std::string> row = {
        name, Escape(r.value("controller", "")),
        w.size() == 2 ? Value(w[0], "%g") + " &ndash; " + Value(w[1], "%g") : "-",
        Value(r.value("rms_error_m", Json())), Value(r.value("max_error_m", Json())),
        Percent(r.value("saturation_fraction", Json())),
        ResidualMotion(r, rc), Value(r.value("early_rms_error_m", Json()))};
    if (lag) row.push_back(Value(r.value("phase_lag_deg", Json())));
    if (amp) row.push_back(Value(r.value("amplitude_ratio", Json())));
    if (force) row.push_back(Value(r.value("force_rms_error_N", Json())));
    if (step) row.push_back(rc && rc->step ? StepReference(*rc->step) : "-");
    t.rows.push_back(std::move(row));
    if (r.contains("step")) {
      const Json& sj = r["step"];
      std::vector<std::string> sr = {name};
      for (const char* k : {"rise_time_s", "overshoot_percent", "settling_time_s", "settled",
                            "first_rise_saturated"})
        sr.push_back(sj.contains(k) ? Value(sj[k]) : "");
      st.rows.push_back(std::move(sr));
    }
    if (r.contains("theta1_error_percent")) {
      std::vector<std::string> ar = {name};
      for (const char* k : {"theta1_final", "theta2_final", "theta1_error_percent",
                            "theta2_error_percent", "c_error_percent"})
        ar.push_back(Value(r.value(k, Json())));
      at.rows.push_back(std::move(ar));
    }
  }
  std::vector<report::Table> out = {t};
  if (step) out.push_back(st);
  if (adaptive) out.push_back(at);
  return out;
}

report::Table ClaimsTable(const Json& claims, int* as_expected) {
  report::Table t;
  t.caption = "Claims (each a metric of metrics.json against a threshold, and the status "
              "expected under the experiment's conditions)";
  t.header = {"figure", "claim", "metric", "test", "measured", "expected", "holds",
              "as expected"};
  *as_expected = 0;
  for (const auto& c : claims) {
    const bool ok = c.value("as_expected", false);
    *as_expected += ok;
    std::string as = ok ? "yes" : "NO";
    if (!c.value("robust", true)) as += " (within the margin)";
    t.rows.push_back({Escape(c.value("figure", "")), Escape(c.value("claim", "")),
                      "<code>" + Escape(c.value("metric", "")) + "</code>",
                      report::Styled("n", Escape(c.value("op", "")) + " " +
                                              Value(c.value("threshold", Json()), "%g")),
                      Value(c.value("measured", Json())), Escape(c.value("expected", "")),
                      c.value("holds", false) ? "yes" : "no",
                      report::Styled(ok ? "ok" : "bad", as)});
  }
  return t;
}

}  // namespace

std::string WriteSimulateReport(const std::string& out_dir, const ExperimentConfig& e,
                                const ExperimentOutcome& o, bool plots) {
  const std::string metrics_path = out_dir + "/metrics.json";
  const Json m = LoadJsonFile(metrics_path);
  const Json& runs = m.value("runs", Json::array());
  report::Page page("hydtune simulate: " + m.value("experiment", std::string()));
  auto tidy = [](const std::string& p) {  // "experiments/../models/x.json" -> "models/x.json"
    return std::filesystem::path(p).lexically_normal().string();
  };
  page.Paragraph("Experiment <code>" + Escape(tidy(e.source)) + "</code> on the plant <code>" +
                 Escape(e.plant.name) + "</code>" +
                 (e.plant.source.empty() ? ""
                                         : " (<code>" + Escape(tidy(e.plant.source)) + "</code>)") +
                 ".");
  if (!e.description.empty()) page.Paragraph(Escape(e.description));
  std::vector<std::string> sources = {metrics_path};
  page.Heading("Runs");
  for (const report::Table& t : RunTables(runs, e)) page.Add(t);
  if (m.contains("claims")) {
    int ok = 0;
    const report::Table t = ClaimsTable(m["claims"], &ok);
    page.Heading("Claims");
    page.Paragraph(std::to_string(ok) + " of " + std::to_string(m["claims"].size()) +
                   " claims have their expected status.");
    page.Add(t);
  }
  page.Heading("Plots");
  page.Paragraph("Each run: the extension against the reference (red dashed lines: the start "
                 "and end of the metrics window), the error over the metrics window, and the "
                 "chamber pressure with the spool and the saturated command (legends below "
                 "each panel).");
  for (const auto& r : runs) {
    const std::string name = r.value("name", "");
    const std::string svg = out_dir + "/" + name + ".svg";
    const bool written = std::find(o.written.begin(), o.written.end(), svg) != o.written.end();
    std::string why = "--no-plots was given";
    if (plots) {
      why = "gnuplot did not draw it";
      for (const auto& w : o.warnings)
        if (w.rfind("plot skipped", 0) == 0) why = w;
    }
    page.Heading(name, 3);
    page.Plot(svg, written, "Run <code>" + Escape(name) + "</code>, drawn from <code>" +
                                Escape(name) + ".csv</code>", why);
    if (written) sources.push_back(svg);
    sources.push_back(out_dir + "/" + name + ".csv");
  }
  page.Sources(sources);
  const std::string path = out_dir + "/report.html";
  report::WriteReport(path, page.Html(), {e.source, e.plant.source});
  return path;
}

}  // namespace hydtune
