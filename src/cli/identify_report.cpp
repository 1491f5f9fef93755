// identify's report files: `<stem>_fit.csv` (the fit at its solution, sample by sample),
// `<stem>_residual_acf.csv`, their plots, and `<stem>_report.html`, built from the identified
// plant file and those files read back, and its diagnostics from the typed record.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <set>
#include <string>
#include <vector>

#include "cli/reports.h"
#include "hydtune/plant_fields.h"
#include "identify/identify.h"
#include "io/json_reader.h"
#include "io/plot.h"
#include "io/report.h"

namespace hydtune::cli {

using report::Escape;
using report::Value;

namespace {

std::string Field(double v) {
  if (!std::isfinite(v)) return "";
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.12g", v);
  return buf;
}

std::string Code(const std::string& s) { return "<code>" + Escape(s) + "</code>"; }

// A CSV's rows grouped by its "log" column: (log number, row indices).
std::vector<std::pair<int, std::vector<std::size_t>>> ByLog(const report::Csv& c) {
  std::vector<std::pair<int, std::vector<std::size_t>>> out;
  const int lc = c.Column("log");
  for (std::size_t i = 0; i < c.rows.size(); ++i) {
    const int log = lc < 0 ? 1 : static_cast<int>(c.rows[i][lc]);
    if (out.empty() || out.back().first != log) out.push_back({log, {}});
    out.back().second.push_back(i);
  }
  return out;
}

}  // namespace

namespace {

// The fit's pressure channels: p_c, or a four-way plant's p_a and p_b.
struct PressureChannel {
  const char* name;   // CSV column stem and JSON key: "pc", "pa", "pb"
  const char* label;  // in plots: "p_c"
};
std::vector<PressureChannel> PressureChannels(bool four_way) {
  if (four_way) return {{"pa", "p_a"}, {"pb", "p_b"}};
  return {{"pc", "p_c"}};
}
// As a fit CSV has them.
std::vector<PressureChannel> PressureChannels(const report::Csv& c) {
  return PressureChannels(c.Column("pc_measured") < 0 && c.Column("pa_measured") >= 0);
}

}  // namespace

std::string FitCsv(const Identification& r) {
  // Records are the logs' pieces in order: the 1-based log of each record.
  std::vector<int> log_of;
  for (std::size_t i = 0; i < r.logs.size(); ++i)
    log_of.insert(log_of.end(), std::max<std::size_t>(r.logs[i].pieces, 1),
                  static_cast<int>(i) + 1);
  const auto pressures = PressureChannels(r.plant.configuration == Configuration::kFourWay);
  std::string out = "log,record,t,x_measured,x_simulated";
  for (const PressureChannel& p : pressures)
    out += std::string(",") + p.name + "_measured," + p.name + "_simulated";
  out += "\n";
  for (const FitSample& f : r.fit.fit_samples) {
    const int log = f.record < log_of.size() ? log_of[f.record] : static_cast<int>(r.logs.size());
    // Appended field by field, not as "," + Field(...): GCC 12 warns falsely on that
    // (-Wrestrict, PR 105329).
    const auto field = [&out](const std::string& text) {
      out += ',';
      out += text;
    };
    out += std::to_string(log);
    field(std::to_string(f.record + 1));
    field(Field(f.t));
    field(Field(f.measured[0]));
    field(Field(f.simulated[0]));
    for (std::size_t c = 1; c <= pressures.size(); ++c) {
      field(Field(f.measured[c]));
      field(Field(f.simulated[c]));
    }
    out += "\n";
  }
  return out;
}

std::string ResidualAcfCsv(const Identification& r) {
  const bool four_way = r.plant.configuration == Configuration::kFourWay;
  const std::vector<const std::vector<double>*> acfs =
      four_way ? std::vector<const std::vector<double>*>{&r.fit.x.acf, &r.fit.pa.acf,
                                                         &r.fit.pb.acf}
               : std::vector<const std::vector<double>*>{&r.fit.x.acf, &r.fit.pc.acf};
  std::string out = "lag,x";
  for (const PressureChannel& p : PressureChannels(four_way)) out += std::string(",") + p.name;
  out += "\n";
  std::size_t n = 0;
  for (const auto* a : acfs) n = std::max(n, a->size());
  for (std::size_t k = 0; k < n; ++k) {
    out += std::to_string(k);
    for (const auto* a : acfs) {
      out += ',';  // as in FitCsv
      out += Field(k < a->size() ? (*a)[k] : NAN);
    }
    out += "\n";
  }
  return out;
}

namespace {

// A 0.4 s window [w0, w1] in the middle of the first log, where the traces can be told apart.
std::pair<double, double> ZoomWindow(
    const report::Csv& c, const std::vector<std::pair<int, std::vector<std::size_t>>>& logs) {
  if (logs.empty() || logs[0].second.empty()) return {0.0, 0.0};
  const int t = c.Column("t");
  const double a = c.rows[logs[0].second.front()][t], b = c.rows[logs[0].second.back()][t];
  return {std::max(a, 0.5 * (a + b) - 0.2), std::min(b, 0.5 * (a + b) + 0.2)};
}

}  // namespace

std::optional<std::string> PlotFit(const std::string& fit_csv, const std::string& svg,
                                   double retracted_length, const std::string& title) {
  const report::Csv c = report::ReadCsv(fit_csv);
  const int t = c.Column("t"), xm = c.Column("x_measured"), xs = c.Column("x_simulated");
  const auto pressures = PressureChannels(c);
  std::vector<int> pm, ps;
  for (const PressureChannel& p : pressures) {
    pm.push_back(c.Column(std::string(p.name) + "_measured"));
    ps.push_back(c.Column(std::string(p.name) + "_simulated"));
  }
  const auto logs = ByLog(c);
  const auto [w0, w1] = ZoomWindow(c, logs);
  const std::string win = report::Num(w0, "%.3f") + " - " + report::Num(w1, "%.3f") + " s";
  PlotPanel x{"t [s]", "extension x - L [mm]", false, {}, {"set key top right"}};
  PlotPanel xz{"t [s] (" + win + (logs.size() > 1 ? " of log 1" : "") + ")",
               "extension x - L [mm]", false, {}, {"set key top right"}};
  std::vector<PlotPanel> pz;
  for (const PressureChannel& p : pressures)
    pz.push_back({xz.xlabel, std::string(p.label) + " [MPa]", false, {}, {"set key top right"}});
  for (const auto& [log, rows] : logs) {
    const std::string of = logs.size() > 1 ? " (log " + std::to_string(log) + ")" : "";
    PlotLine a{"measured x" + of, {}, {}, "lines lw 2"}, b{"simulated x" + of, {}, {}, "lines"};
    PlotLine az{"measured x", {}, {}, "lines lw 3"}, bz{"simulated x", {}, {}, "lines lw 1.5"};
    std::vector<PlotLine> dz, ez;
    for (const PressureChannel& p : pressures) {
      dz.push_back({std::string("measured ") + p.label, {}, {}, "lines lw 3"});
      ez.push_back({std::string("simulated ") + p.label, {}, {}, "lines lw 1.5"});
    }
    for (std::size_t i : rows) {
      const auto& r = c.rows[i];
      a.x.push_back(r[t]);
      a.y.push_back(1e3 * (r[xm] - retracted_length));
      b.x.push_back(r[t]);
      b.y.push_back(1e3 * (r[xs] - retracted_length));
      if (log != logs[0].first || r[t] < w0 || r[t] > w1) continue;
      for (PlotLine* l : {&az, &bz}) l->x.push_back(r[t]);
      az.y.push_back(1e3 * (r[xm] - retracted_length));
      bz.y.push_back(1e3 * (r[xs] - retracted_length));
      for (std::size_t j = 0; j < pressures.size(); ++j) {
        dz[j].x.push_back(r[t]);
        ez[j].x.push_back(r[t]);
        dz[j].y.push_back(1e-6 * r[pm[j]]);
        ez[j].y.push_back(1e-6 * r[ps[j]]);
      }
    }
    x.lines.push_back(a);
    x.lines.push_back(b);
    if (log == logs[0].first) {
      xz.lines = {az, bz};
      for (std::size_t j = 0; j < pressures.size(); ++j) pz[j].lines = {dz[j], ez[j]};
    }
  }
  for (const double w : {w0, w1})
    x.extra.push_back("set arrow from " + report::Num(w, "%.6g") + ", graph 0 to " +
                      report::Num(w, "%.6g") + ", graph 1 nohead dt 2 lc rgb 'gray'");
  std::vector<PlotPanel> panels = {x, xz};
  panels.insert(panels.end(), pz.begin(), pz.end());
  return PlotPanels(svg, title + " (dashed: the window below)", panels, 1000, 0);
}

std::optional<std::string> PlotResiduals(const std::string& fit_csv, const std::string& acf_csv,
                                         const std::string& svg, const std::string& title) {
  const report::Csv c = report::ReadCsv(fit_csv), a = report::ReadCsv(acf_csv);
  const int t = c.Column("t"), xm = c.Column("x_measured"), xs = c.Column("x_simulated");
  const auto pressures = PressureChannels(c);
  std::vector<int> pm, ps;
  PlotPanel x{"t [s]", "x residual, simulated - measured [um]", false, {}, {}};
  std::vector<PlotPanel> p;
  for (const PressureChannel& ch : pressures) {
    pm.push_back(c.Column(std::string(ch.name) + "_measured"));
    ps.push_back(c.Column(std::string(ch.name) + "_simulated"));
    p.push_back({"t [s]", std::string(ch.label) + " residual, simulated - measured [kPa]", false,
                 {}, {}});
  }
  const auto logs = ByLog(c);
  for (const auto& [log, rows] : logs) {
    const std::string of = logs.size() > 1 ? " (log " + std::to_string(log) + ")" : "";
    PlotLine rx{"x residual" + of, {}, {}, "lines"};
    std::vector<PlotLine> rp;
    for (const PressureChannel& ch : pressures)
      rp.push_back({std::string(ch.label) + " residual" + of, {}, {}, "lines"});
    for (std::size_t i : rows) {
      const auto& r = c.rows[i];
      rx.x.push_back(r[t]);
      rx.y.push_back(1e6 * (r[xs] - r[xm]));
      for (std::size_t j = 0; j < pressures.size(); ++j) {
        rp[j].x.push_back(r[t]);
        rp[j].y.push_back(1e-3 * (r[ps[j]] - r[pm[j]]));
      }
    }
    x.lines.push_back(rx);
    for (std::size_t j = 0; j < pressures.size(); ++j) p[j].lines.push_back(rp[j]);
  }
  PlotPanel acf{"lag [samples]", "residual autocorrelation", false,
                {{"x", a.Values("lag"), a.Values("x"), "linespoints pt 7 ps 0.5"}},
                {"set yrange [*<-0.2:1.05]",
                 "set arrow from graph 0, first 0 to graph 1, first 0 nohead dt 2"}};
  for (const PressureChannel& ch : pressures)
    acf.lines.push_back({ch.label, a.Values("lag"), a.Values(ch.name), "linespoints pt 7 ps 0.5"});
  std::vector<PlotPanel> panels = {x};
  panels.insert(panels.end(), p.begin(), p.end());
  panels.push_back(acf);
  return PlotPanels(svg, title, panels, 1000, 0);
}

namespace {

report::Table ParameterTable(const Json& id) {
  report::Table t;
  t.caption = "Parameters (SI units; z = (identified &minus; guess) / &sigma;, how far the fit "
              "moved from the guess in its own sigmas)";
  t.header = {"parameter", "unit", "guess", "equation error", "identified", "&sigma;",
              "&sigma; [%]", "&sigma; (white residuals)", "z against the guess"};
  const Json& priors = id.value("priors", Json::object());
  const Json& params = id.value("parameters", Json::object());
  for (const bool free : {true, false}) {
    for (const auto& [key, p] : params.items()) {
      if (p.value("free", false) != free) continue;
      const auto f = FindField(key);
      const std::string unit = f ? Escape(std::string(f->unit)) : "";
      if (!free) {
        std::string sigma = "fixed";
        if (priors.contains(key)) sigma = "prior " + Value(priors[key]);
        t.rows.push_back({Code(key), unit, Value(p.value("guess", Json()), "%.6g"), "",
                          Value(p.value("value", Json()), "%.6g"), sigma, "", "", ""});
        continue;
      }
      const Json sd = p.value("std", Json()), v = p.value("value", Json());
      const Json g = p.value("guess", Json());
      std::string pct = "-", z = "-";
      if (sd.is_number() && v.is_number() && v.get<double>() != 0.0)
        pct = report::Num(100.0 * sd.get<double>() / std::fabs(v.get<double>()), "%.3f");
      if (sd.is_number() && v.is_number() && g.is_number() && sd.get<double>() > 0.0)
        z = report::Num((v.get<double>() - g.get<double>()) / sd.get<double>(), "%.1f");
      t.rows.push_back({"<b>" + Code(key) + "</b>", unit, Value(g, "%.6g"),
                        Value(p.value("equation_error", Json()), "%.6g"), Value(v, "%.6g"),
                        Value(sd), pct, Value(p.value("std_white_residuals", Json())), z});
    }
  }
  return t;
}

report::Table FitTable(const Json& id) {
  report::Table t;
  t.caption = "The output-error fit";
  t.header = {"quantity", "value"};
  auto row = [&](const std::string& name, const Json& v, const char* fmt = "%.6g") {
    t.rows.push_back({name, Value(v, fmt)});
  };
  row("converged", id.value("converged", Json()));
  row("iterations", id.value("iterations", Json()));
  row("cost at the start", id.value("initial_cost", Json()));
  row("cost at the solution", id.value("final_cost", Json()));
  const Json rms = id.value("residual_rms", Json::object());
  row("residual RMS, x [m]", rms.value("x_m", Json()), "%.4g");
  const bool four_way = rms.contains("pa_Pa");
  for (const PressureChannel& p : PressureChannels(four_way))
    row(std::string("residual RMS, ") + p.label + " [Pa]",
        rms.value(std::string(p.name) + "_Pa", Json()), "%.4g");
  row("residual variance (noise units; 1 = as the noise)", id.value("residual_variance", Json()),
      "%.4g");
  const Json ac = id.value("residual_autocorrelation", Json::object());
  std::vector<const char*> channels = {"x"};
  for (const PressureChannel& p : PressureChannels(four_way)) channels.push_back(p.name);
  for (const char* ch : channels) {
    const Json c = ac.value(ch, Json::object());
    row(std::string("residual autocorrelation at lag 1, ") + ch, c.value("lag1", Json()), "%.4g");
    row(std::string("sum over its first positive run, ") + ch, c.value("positive_sum", Json()),
        "%.4g");
  }
  row("autocorrelation factor (N / N_eff)", id.value("correlation_factor", Json()), "%.4g");
  row("sigma clusters", id.value("sigma_clusters", Json()));
  return t;
}

// Any JSON as HTML: an object as a key/value table, an array of strings as a list.
std::string Generic(const Json& v) {
  if (v.is_object()) {
    std::string s = "<div class=\"wrap\"><table><tbody>";
    for (const auto& [k, x] : v.items())
      s += "<tr><th>" + Escape(k) + "</th><td>" +
           (x.is_structured() ? Generic(x) : Value(x, "%.6g")) + "</td></tr>";
    return s + "</tbody></table></div>";
  }
  if (v.is_array()) {
    if (v.empty()) return "(none)";
    std::string s = "<ul>";
    for (const auto& x : v) s += "<li>" + (x.is_structured() ? Generic(x) : Value(x, "%.6g")) + "</li>";
    return s + "</ul>";
  }
  return Value(v, "%.6g");
}

// A figure for a table: Num, or "-" where it is not finite (as the file writes it, null).
std::string Finite(double v, const char* fmt = "%.4g") {
  return std::isfinite(v) ? report::Num(v, fmt) : "-";
}

std::string Verdict(bool pass) {
  return pass ? report::Styled("ok", "pass") : report::Styled("bad", "fail");
}

// The checks of `consistent` against their limits: each channel's residual RMS against its
// noise, the autocorrelation factor, the validation against its noise floor and the
// whiteness tests (only x_v's decides).
report::Table ChecksTable(const Diagnostics& d, const ConsistencyLimits& lim) {
  report::Table t;
  t.caption = "Checks (identification.diagnostics)";
  t.header = {"check", "value", "limit", "verdict"};
  for (const NoiseRatio& n : d.noise)
    t.rows.push_back(
        {std::string("residual RMS / noise, ") + Code(n.channel),
         Finite(n.ratio) + " (" + Finite(n.residual_rms) + " / " + Finite(n.noise_sigma) + ")",
         "&le; " + report::Num(lim.max_noise_ratio), Verdict(n.ratio <= lim.max_noise_ratio)});
  t.rows.push_back({"autocorrelation factor (N / N_eff)", report::Num(d.autocorrelation_factor),
                    "&le; " + report::Num(d.autocorrelation_limit) + " (right model " +
                        report::Num(d.expected_autocorrelation_factor) + ")",
                    Verdict(d.autocorrelation_factor <= d.autocorrelation_limit)});
  if (std::isfinite(d.validation_nrmse) && std::isfinite(d.validation_noise_floor)) {
    const double mv = lim.max_validation_ratio;
    t.rows.push_back({"validation x NRMSE [%] / noise floor [%]",
                      Finite(d.validation_nrmse) + " / " + Finite(d.validation_noise_floor),
                      "&le; " + report::Num(mv) + " &times; floor",
                      Verdict(d.validation_nrmse <= mv * d.validation_noise_floor)});
  }
  for (const WhitenessTest& w : d.whiteness) {
    const bool decides = w.channel == "xv";
    t.rows.push_back({std::string("Ljung-Box whiteness, ") + Code(w.channel) + ", Q(" +
                          std::to_string(w.lags) + ")",
                      Finite(w.statistic) + ", p = " + Finite(w.p_value),
                      decides ? "p &ge; " + report::Num(lim.whiteness_level) : "reported only",
                      decides ? Verdict(w.p_value >= lim.whiteness_level)
                              : "(the measured x_v and p_s drive the model, which colours a "
                                "right model's residuals)"});
  }
  return t;
}

report::Table ScoreTable(const std::vector<ScoreTest>& scores) {
  report::Table st;
  st.caption = "Score tests of the fixed parameters: what one Gauss-Newton step of freeing each "
               "would do, against its own sigma";
  st.header = {"parameter", "channel", "value", "step", "step sigma", "z", "p", "cost drop",
               "significant"};
  for (const ScoreTest& s : scores)
    st.rows.push_back({Code(s.key), Escape(s.channel), Finite(s.value), Finite(s.step),
                       Finite(s.step_sigma), Finite(s.z, "%.2f"), Finite(s.p_value, "%.3g"),
                       Finite(s.cost_drop), s.significant ? report::Styled("bad", "yes") : "no"});
  return st;
}

report::Table AutoTable(const std::vector<AutoStep>& steps, const std::string& stop) {
  report::Table at;
  at.caption = "--free auto: " + Escape(stop);
  at.header = {"step", "added", "z", "free set", "consistent", "refitted", "refused"};
  auto list = [](const std::vector<std::string>& a) {
    std::string s;
    for (const std::string& x : a) s += (s.empty() ? "" : "<br>") + Escape(x);
    return s;
  };
  int i = 0;
  for (const AutoStep& s : steps)
    at.rows.push_back({std::to_string(i++), Code(s.added),
                       s.added.empty() ? "-" : Finite(s.z, "%.2f"), list(s.free),
                       s.consistent ? "yes" : "no", list(s.tried), list(s.rejected)});
  return at;
}

// The diagnostics and --free auto's steps, from the identification's record: the verdict, the
// checks against their limits, the score tests and the steps.
void DiagnosticsSection(const IdentificationRecord& id, report::Page* page) {
  const Diagnostics& d = id.diagnostics;
  page->Heading("Is the model right?");
  if (d.consistent)
    page->Paragraph(
        "<b style=\"color:#176f2c\">Consistent with the noise</b>"
        ": the residuals and the validation are what the measurement noise explains, "
        "and no fixed parameter tests significant.");
  else
    page->Note(
        "<b>Not consistent with the noise.</b> The reported sigma covers the measurement "
        "noise only, not the model error; the estimates may be biased by more than it "
        "says.");
  page->Add(ChecksTable(d, id.limits));
  if (!d.scores.empty()) page->Add(ScoreTable(d.scores));
  std::string suggested;
  for (const std::string& k : d.suggested_free)
    suggested += (suggested.empty() ? "" : ", ") + Code(k);
  page->Paragraph("Suggested free parameters: " + (suggested.empty() ? "none" : suggested) + ".");
  if (!id.auto_steps.empty()) page->Add(AutoTable(id.auto_steps, id.auto_stop));
}

}  // namespace

namespace {

// The free parameters' correlation as a heat map (identification.correlation).
void CorrelationSection(const Json& id, report::Page* page) {
  const Json& corr = id.value("correlation", Json::object());
  if (!corr.contains("parameters") || corr["parameters"].size() <= 1) return;
  page->Heading("Correlation of the estimates");
  std::vector<std::string> labels;
  for (const auto& p : corr["parameters"]) labels.push_back(p.get<std::string>());
  std::vector<std::vector<double>> m;
  for (const auto& r : corr.value("matrix", Json::array())) {
    m.emplace_back();
    for (const auto& v : r) m.back().push_back(v.is_number() ? v.get<double>() : NAN);
  }
  page->AddHtml(
      "<figure><figcaption>Correlation of the free parameters' estimates "
      "(identification.correlation)</figcaption>\n" +
      report::HeatMap(labels, m) + "</figure>\n");
}

const char* const kPlotCaptions[] = {
    "The fit: measured x against the model's over the fitted rows, then x and p_c over a "
    "0.4 s window; the model is simulated from each shooting segment's state, so it restarts "
    "at every segment. Drawn from ",
    "Residuals (simulated &minus; measured) over the fitted rows, and their autocorrelation "
    "(the statistics above come from these), drawn from ",
    "Validation: measured against simulated, open loop through the identified plant on data "
    "the fit did not see, drawn from "};

// The validation replay's figures (identification.validation) and its plot.
void ValidationSection(const Json& id, const std::string& validation_csv,
                       const std::vector<ReportPlot>& plots, report::Page* page) {
  page->Heading("Validation");
  const Json& v = id.value("validation", Json::object());
  report::Table vt;
  const auto vp = PressureChannels(v.contains("pa_nrmse_percent") ||
                                   id.value("residual_rms", Json::object()).contains("pa_Pa"));
  vt.header = {"source", "replayed", "x NRMSE [%]"};
  for (const PressureChannel& p : vp) vt.header.push_back(std::string(p.label) + " NRMSE [%]");
  vt.header.push_back("x RMS [m]");
  for (const PressureChannel& p : vp) vt.header.push_back(std::string(p.label) + " RMS [Pa]");
  std::vector<std::string> vrow = {
      Escape(v.value("source", "")),
      v.value("ok", false) ? report::Styled("ok", "yes")
                           : report::Styled("bad", "failed: " + Value(v.value("error", Json()))),
      Value(v.value("x_nrmse_percent", Json()))};
  for (const PressureChannel& p : vp)
    vrow.push_back(Value(v.value(std::string(p.name) + "_nrmse_percent", Json())));
  vrow.push_back(Value(v.value("x_rms_m", Json())));
  for (const PressureChannel& p : vp)
    vrow.push_back(Value(v.value(std::string(p.name) + "_rms_Pa", Json())));
  vt.rows.push_back(vrow);
  page->Add(vt);
  if (plots.size() > 2) {
    const ReportPlot& vplot = plots[2];
    page->Plot(vplot.svg, vplot.written, kPlotCaptions[2] + Code(report::BaseName(validation_csv)),
               vplot.missing_reason);
  }
}

// The notes, the warnings and whatever else the identification records beyond the fit's own
// figures (the valve fit, priors, ...), as it is written.
void NotesSection(const Json& id, report::Page* page) {
  page->Heading("Diagnostics and warnings");
  const Json& notes = id.value("notes", Json::array());
  if (notes.empty())
    page->Paragraph("Notes: none.");
  else
    page->AddHtml("<div class=\"note\"><b>Notes</b>" + Generic(notes) + "</div>\n");
  static const std::set<std::string> kShown = {
      "converged", "correlation", "correlation_factor", "final_cost", "hydtune_version",
      "initial_cost", "iterations", "logs", "method", "notes", "parameters",
      "residual_autocorrelation", "residual_rms", "residual_variance", "sigma_clusters",
      "sigma_method", "validation"};
  if (id.contains("warnings")) {
    const Json& w = id["warnings"];
    page->Heading("warnings", 3);
    page->AddHtml(w.is_array() && !w.empty() ? "<div class=\"note\">" + Generic(w) + "</div>\n"
                                             : Generic(w) + "\n");
  }
  for (const auto& [k, x] : id.items()) {
    if (kShown.count(k) || k == "warnings" || k == "diagnostics" || k == "free_auto") continue;
    page->Heading(k, 3);
    page->AddHtml(Generic(x) + "\n");
  }
}

// The logs with their hashes, and the method.
void LogsAndMethodSection(const Json& id, report::Page* page) {
  page->Heading("Logs", 3);
  report::Table lt;
  lt.header = {"log", "path", "rows", "rows fitted", "pieces", "skipped rows", "SHA-256"};
  int n = 0;
  for (const auto& l : id.value("logs", Json::array()))
    lt.rows.push_back({std::to_string(++n), Code(l.value("path", "")),
                       Value(l.value("rows", Json())), Value(l.value("rows_fitted", Json())),
                       Value(l.value("pieces", Json())), Value(l.value("skipped_rows", Json())),
                       "<code>" + Escape(l.value("sha256", "")) + "</code>"});
  page->Add(lt);
  page->Heading("Method", 3);
  page->AddHtml(Generic(id.value("method", Json::object())));
  page->Paragraph("<small>" + Escape(id.value("sigma_method", "")) + "</small>");
}

}  // namespace

void WriteIdentifyReport(const std::string& path, const std::string& identified,
                         const IdentificationRecord& record, const std::string& fit_csv,
                         const std::string& acf_csv, const std::string& validation_csv,
                         const std::vector<ReportPlot>& plots,
                         const std::vector<std::string>& inputs) {
  const Json plant = LoadJsonFile(identified, 256u << 20);
  const Json& id = plant.value("identification", Json::object());
  report::Page page("hydtune identify: " + plant.value("name", std::string()));
  std::string logs;
  for (const auto& l : id.value("logs", Json::array()))
    logs += (logs.empty() ? "" : ", ") + Code(l.value("path", ""));
  page.Paragraph("The plant " + Code(report::BaseName(identified)) + " fitted to " + logs +
                 ". Every number is read back from that file and the CSVs beside it; the "
                 "diagnostics come from the identification that wrote it.");
  if (!id.value("converged", true))
    page.Note("The output-error fit did not converge (see the notes below).");

  DiagnosticsSection(record, &page);
  page.Heading("Parameters");
  page.Add(ParameterTable(id));
  page.Add(FitTable(id));
  CorrelationSection(id, &page);

  const std::string data[] = {
      Code(report::BaseName(fit_csv)),
      Code(report::BaseName(fit_csv)) + " and " + Code(report::BaseName(acf_csv))};
  page.Heading("Fit");
  for (std::size_t i = 0; i < 2 && i < plots.size(); ++i)
    page.Plot(plots[i].svg, plots[i].written, kPlotCaptions[i] + data[i], plots[i].missing_reason);
  ValidationSection(id, validation_csv, plots, &page);
  NotesSection(id, &page);
  LogsAndMethodSection(id, &page);

  std::vector<std::string> sources = {identified, fit_csv, acf_csv};
  if (id.value("validation", Json::object()).value("ok", false)) sources.push_back(validation_csv);
  for (const auto& p : plots)
    if (p.written) sources.push_back(p.svg);
  page.Sources(sources);
  report::WriteReport(path, page.Html(), inputs);
}

}  // namespace hydtune::cli
