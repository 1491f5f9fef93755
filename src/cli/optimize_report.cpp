// optimize's `<out stem>_report.html`: the convergence, the cost per scenario, the margins and
// which stability points were active, the Pareto sweep; read back from CONTROLLER.json,
// `<stem>_convergence.csv` and `<stem>_pareto.csv` and their SVGs.
#include <algorithm>
#include <cmath>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "cli/reports.h"
#include "io/json_reader.h"
#include "io/plot.h"
#include "io/report.h"

namespace hydtune::cli {

using report::Escape;
using report::Value;

// The convergence CSV's searches in file order, each as a step line of best feasible cost.
std::vector<PlotLine> ConvergenceLines(const report::Csv& c) {
  std::vector<PlotLine> lines;
  const int s = c.Column("search"), e = c.Column("evaluation"),
            k = c.Column("best_feasible_cost");
  if (s < 0 || e < 0 || k < 0) return lines;
  for (std::size_t i = 0; i < c.rows.size(); ++i) {
    const std::string& name = c.text[i][s];
    if (lines.empty() || lines.back().title != name) lines.push_back({name, {}, {}, "steps lw 2"});
    if (std::isnan(c.rows[i][k])) continue;
    lines.back().x.push_back(c.rows[i][e]);
    lines.back().y.push_back(c.rows[i][k]);
  }
  return lines;
}

namespace {

// Tick labels at 1, 2 and 5 times each power of ten from below `lo` to above `hi`, so that a
// log axis over less than two decades still reads (gnuplot's own: one label per decade).
std::string LogTics(double lo, double hi) {
  std::string t = "set ytics (";
  int n = 0;
  for (double d = std::pow(10.0, std::floor(std::log10(lo))); d <= hi * 10.0; d *= 10.0)
    for (double m : {1.0, 2.0, 5.0}) {
      const double v = m * d;
      if (v < lo / 2.5 || v > hi * 2.5) continue;
      t += (n++ ? ", " : "") + report::Num(v, "%g");
    }
  return t + ")";
}

}  // namespace

std::optional<std::string> PlotConvergence(const std::string& csv, const std::string& svg,
                                           const std::string& title) {
  PlotPanel p{"evaluation (of each search)", "best feasible cost (log scale)", false,
              ConvergenceLines(report::ReadCsv(csv)), {}};
  bool any = false, positive = true;
  double lo = INFINITY, hi = 0.0;
  for (const auto& l : p.lines)
    for (double y : l.y) {
      any = true;
      positive = positive && y > 0.0;
      lo = std::min(lo, y);
      hi = std::max(hi, y);
    }
  // A search with no feasible gains has no cost to draw: say so, rather than let gnuplot fail.
  if (!any)
    return "plot skipped: no search found feasible gains, so there is no best feasible cost "
           "to draw (" + svg + ")";
  if (positive) {
    p.extra.push_back("set logscale y");
    p.extra.push_back(LogTics(lo, hi));
  } else {
    p.ylabel = "best feasible cost";
  }
  p.extra.push_back("set key outside right top");
  return PlotPanels(svg, title, {p}, 900, 460);
}

namespace {

std::string Code(const std::string& s) { return "<code>" + Escape(s) + "</code>"; }

// The file's blocks: the tuned controller (the top level), the industrial baseline (if tuned)
// and the PD baseline.
std::vector<std::pair<std::string, const Json*>> Blocks(const Json& j) {
  std::vector<std::pair<std::string, const Json*>> b = {{"controller", &j}};
  for (const char* k : {"baseline", "pd_baseline"})
    if (j.contains(k) && j[k].is_object()) b.emplace_back(k, &j[k]);
  return b;
}

// Every numeric gain of each block.
report::Table GainsTable(const Json& j) {
  report::Table t;
  t.caption = "Gains and numeric settings of each controller block";
  t.header = {"block", "type", "gain", "value"};
  for (const auto& [block, b] : Blocks(j)) {
    if (!b->contains("controller")) continue;
    const Json& c = (*b)["controller"];
    for (const auto& [k, v] : c.items())
      if (v.is_number())
        t.rows.push_back({Escape(block), Escape(c.value("type", "")), Code(k), Value(v, "%.6g")});
  }
  return t;
}

report::Table SummaryTable(const Json& j) {
  report::Table t;
  t.caption = "The searches";
  t.header = {"block", "type", "feasible", "cost", "evaluations", "infeasible (not simulated)",
              "stages", "stopped by maxtime"};
  for (const auto& [block, bp] : Blocks(j)) {
    const Json& b = *bp;
    if (!b.contains("controller")) continue;
    const Json& o = b.value("optimizer", Json::object());
    std::string stages;
    for (const auto& s : o.value("stages", Json::array()))
      stages += (stages.empty() ? "" : "<br>") + Escape(s.value("algorithm", "")) + ": " +
                Escape(s.value("result", "")) + " (" + Value(s.value("evaluations", Json())) +
                ")";
    const bool feasible = b.value("feasible", false);
    t.rows.push_back({Escape(block), Escape(b["controller"].value("type", "")),
                      report::Styled(feasible ? "ok" : "bad", feasible ? "yes" : "NO"),
                      Value(b.value("cost", Json::object()).value("total", Json()), "%.6g"),
                      Value(o.value("evaluations", Json())), Value(o.value("infeasible", Json())),
                      stages, Value(o.value("stopped_by_maxtime", Json()))});
  }
  return t;
}

report::Table ScenarioTable(const Json& j) {
  report::Table t;
  t.caption = "Cost per scenario (the tune's cost; SI units as in the file; violation &le; 0 "
              "passes the scenario's checks)";
  t.header = {"block", "scenario", "cost", "RMS error [m]", "max error [m]", "saturation [%]",
              "residual motion [m]", "force RMS error [N]", "violation"};
  for (const auto& [block, bp] : Blocks(j)) {
    const Json& b = *bp;
    for (const auto& s : b.value("cost", Json::object()).value("scenarios", Json::array())) {
      const Json sat = s.value("saturation_fraction", Json());
      std::vector<std::string> row = {
          Escape(block), Escape(s.value("name", "")), Value(s.value("cost", Json())),
          Value(s.value("rms_error_m", Json())), Value(s.value("max_error_m", Json())),
          sat.is_number() ? report::Num(100.0 * sat.get<double>(), "%.2f") : Value(sat),
          Value(s.value("residual_motion_m", Json())),
          Value(s.value("force_rms_error_N", Json())), Value(s.value("violation", Json()))};
      if (s.contains("error")) row[1] += "<br><small>" + Value(s["error"]) + "</small>";
      t.rows.push_back(std::move(row));
    }
  }
  return t;
}

// Which of a point's requirements are within 2 % of their floor: the constraints that hold the
// gains where they are. Relative for the decay rate and the gain and delay margins, absolute for
// the damping (the optimizer's radius margin is absolute: at 1 kHz every radius above 0.98 was
// within 2 % of any floor, so the decay rate is judged against its own floor). A point whose
// slowest pole is the gain-independent mode of `slow` is marked as that, not as active.
constexpr double kActive = 0.02;
std::string ActiveTerms(const Json& mg, const Json& p, const std::optional<tune::SlowMode>& slow) {
  auto num = [](const Json& o, const char* k) {
    return o.contains(k) && o[k].is_number() ? o[k].get<double>() : NAN;
  };
  std::string mode;
  if (slow && slow->gain_independent)
    for (const auto& [name, rate] : slow->rest_rates)
      if (name == p.value("name", "") &&
          std::fabs(num(p, "decay_rate_per_s") - rate) <= 1e-6 * std::fabs(rate) + 1e-9)
        mode = report::Styled("n", "decay rate set by the gain-independent " +
                                       std::string(slow->pressure_sum_share >= 0.9
                                                       ? "pressure-sum mode"
                                                       : "slowest mode") +
                                       " (no gain moves it)");
  if (!p.value("pass", false))
    return report::Styled("bad", "violated") + (mode.empty() ? "" : "<br>" + mode);
  std::vector<std::string> terms;
  if (mode.empty() && num(p, "decay_rate_per_s") / num(mg, "min_decay_rate_per_s") - 1.0 <= kActive)
    terms.push_back("decay rate");
  const std::string crit = mg.value("criterion", "");
  if (crit != "margins" && num(p, "damping_margin") <= kActive) terms.push_back("damping");
  if (crit != "damping") {
    const double gm = num(p, "gain_margin"), gf = num(mg, "gain_margin_floor");
    const double dm = num(p, "delay_margin_s"), df = num(mg, "delay_margin_floor_s");
    if (gm / gf - 1.0 <= kActive) terms.push_back("gain margin");
    if (dm / df - 1.0 <= kActive) terms.push_back("delay margin");
  }
  if (terms.empty()) return mode.empty() ? "no" : mode;
  std::string s = "<b>yes</b>: ";
  for (std::size_t i = 0; i < terms.size(); ++i) s += (i ? ", " : "") + terms[i];
  return s;
}

void MarginSection(report::Page& page, const std::string& block, const Json& b,
                   const std::optional<tune::SlowMode>& slow = std::nullopt) {
  const Json& mg = b.value("margin", Json::object());
  if (mg.empty()) return;
  std::string floors = "criterion <code>" + Escape(mg.value("criterion", "")) +
                       "</code>; spectral radius &le; " + Value(mg.value("radius_limit", Json()), "%.6g");
  if (mg.contains("damping_floor")) floors += ", &zeta; &ge; " + Value(mg["damping_floor"]);
  if (mg.contains("gain_margin_floor"))
    floors += ", gain margin &ge; " + Value(mg["gain_margin_floor"]) + ", delay margin &ge; " +
              Value(mg.value("delay_margin_floor_s", Json())) + " s";
  floors += "; worst violation " + Value(mg.value("worst_violation", Json())) +
            " (&le; 0 passes); all points pass: " + Value(mg.value("pass", Json()));
  report::Table t;
  t.caption = Escape(block) + ": " + floors;
  t.header = {"point", "spectral radius", "radius margin", "decay rate [1/s]", "min &zeta;",
              "gain margin", "phase margin [deg]", "delay margin [s]", "crossover [rad/s]",
              "modulus margin", "pass", "active (within 2 % of a floor)"};
  for (const auto& p : mg.value("points", Json::array())) {
    std::string name = Escape(p.value("name", ""));
    if (p.contains("error")) name += "<br><small>" + Value(p["error"]) + "</small>";
    const bool pass = p.value("pass", false);
    t.rows.push_back({name, Value(p.value("spectral_radius", Json()), "%.6f"),
                      Value(p.value("radius_margin", Json())),
                      Value(p.value("decay_rate_per_s", Json())),
                      Value(p.value("min_damping", Json())), Value(p.value("gain_margin", Json())),
                      Value(p.value("phase_margin_deg", Json())),
                      Value(p.value("delay_margin_s", Json())),
                      Value(p.value("crossover_rad_s", Json())),
                      Value(p.value("modulus_margin", Json())),
                      report::Styled(pass ? "ok" : "bad", pass ? "yes" : "NO"),
                      ActiveTerms(mg, p, slow)});
  }
  page.Add(t);
}

// Each block's Monte Carlo stage: skipped (why), or the required fraction, the chosen gains'
// pass fraction on the search draw and on the fresh one, and what the stage did.
report::Table MonteCarloTable(const Json& j) {
  report::Table t;
  t.caption = "Monte Carlo stage: plants drawn within the tune's ranges, run as <code>hydtune "
              "check --samples</code> runs them (scenarios and the check at rest on each)";
  t.header = {"block", "required", "search draw: pass", "fresh draw: pass",
              "fresh: 95 % lower bound", "verdict", "candidates", "plants added", "re-search evaluations"};
  for (const auto& [block, bp] : Blocks(j)) {
    if (!bp->contains("monte_carlo")) continue;
    const Json& m = (*bp)["monte_carlo"];
    if (!m.value("ran", false)) {
      t.rows.push_back({Escape(block), "not run: " + Escape(m.value("skipped", "")), "", "", "", "",
                        "", "", ""});
      continue;
    }
    auto frac = [](const Json& d) {
      if (!d.is_object()) return std::string("-");
      return Value(d.value("passed", Json())) + " of " + Value(d.value("samples", Json())) +
             " (seed " + Value(d.value("seed", Json())) + ")";
    };
    const Json v = m.value("verify", Json());
    const bool pass = m.value("pass", false);
    std::string verdict = report::Styled(pass ? "ok" : "bad", pass ? "met" : "NOT MET");
    if (m.contains("diagnosis")) verdict += "<br><small>" + Value(m["diagnosis"]) + "</small>";
    t.rows.push_back(
        {Escape(block), report::Num(100.0 * m.value("required_pass_fraction", 1.0), "%.4g") + " %",
         frac(m.value("search", Json())), frac(v),
         v.is_object() ? report::Num(100.0 * v.value("pass_fraction_lower_95", 0.0), "%.2f") + " %"
                       : "-",
         verdict, Value(Json(m.value("candidates", Json::array()).size())),
         Value(Json(m.value("cuts", Json::array()).size())), Value(m.value("evaluations", Json()))});
  }
  return t;
}

void MonteCarloSection(report::Page& page, const Json& j) {
  page.Heading("Monte Carlo stage");
  page.Paragraph("After each search, its cheapest corner-feasible gains run over plants drawn "
                 "within the tune's <code>ranges</code>; the failing plants become constraints "
                 "of local re-searches; the gains written are re-checked on fresh draws, the "
                 "figure a user reproduces with <code>hydtune check --samples</code> "
                 "(docs/tuning.md).");
  page.Add(MonteCarloTable(j));
}

report::Table ParetoTable(const Json& pareto) {
  report::Table t;
  t.caption = "Pareto sweep over the delay-margin floor (chosen: " +
              Escape(pareto.value("chosen", "")) + ", " + Escape(pareto.value("chosen_by", "")) + ")";
  t.header = {"floor", "feasible", "best cost", "smallest delay margin [s]",
              "smallest gain margin", "evaluations", "found by the search of", "gains", "chosen"};
  for (const auto& p : pareto.value("points", Json::array())) {
    std::string gains;
    const Json g = p.value("gains", Json::object());
    for (const auto& [k, v] : g.items())
      gains += (gains.empty() ? "" : ", ") + Escape(k) + " " + Value(v, "%.5g");
    const bool feasible = p.value("feasible", false);
    const bool chosen = p.value("floor", "") == pareto.value("chosen", "");
    t.rows.push_back({Escape(p.value("floor", "")),
                      report::Styled(feasible ? "ok" : "bad", feasible ? "yes" : "NO"),
                      Value(p.value("cost", Json()), "%.6g"),
                      Value(p.value("delay_margin_s", Json())), Value(p.value("gain_margin", Json())),
                      Value(p.value("evaluations", Json())),
                      Escape(p.value("found_by_floor", "")), gains, chosen ? "<b>chosen</b>" : ""});
  }
  return t;
}

}  // namespace

void WriteOptimizeReport(const std::string& path, const std::string& controller_file,
                         const std::string& convergence_csv, const ReportPlot& convergence,
                         const std::string& pareto_csv, const ReportPlot& pareto,
                         const std::vector<std::string>& inputs,
                         const std::optional<tune::SlowMode>& slow_mode) {
  const Json j = LoadJsonFile(controller_file, 256u << 20);
  report::Page page("hydtune optimize: " + j.value("name", std::string()));
  const Json& prov = j.value("provenance", Json::object());
  page.Paragraph("Tune " + Code(prov.value("tune", Json::object()).value("file", "")) +
                 " on the plant " + Code(prov.value("plant", Json::object()).value("file", "")) +
                 ", seed " + Value(prov.value("seed", Json())) + ", at " +
                 Value(j.value("sample_rate", Json()), "%g") + " Hz; written to " +
                 Code(report::BaseName(controller_file)) + ".");
  if (!j.value("complete", true))
    page.Note("Incomplete: " + Escape(j.value("incomplete_reason", std::string("interrupted"))));
  if (j.contains("diagnosis")) page.Note("No feasible gains: " + Value(j["diagnosis"]));
  page.Add(SummaryTable(j));
  page.Add(GainsTable(j));

  page.Heading("Convergence");
  page.Paragraph("The best feasible cost each search had found against its evaluations (read "
                 "from " + Code(report::BaseName(convergence_csv)) +
                 "); a sweep's floor starts, at evaluation 0, from the gains the stricter floor "
                 "found.");
  page.Plot(convergence.svg, convergence.written, "Best feasible cost against evaluation",
            convergence.missing_reason);
  {
    // Searches with no feasible gains have no line: name them.
    const report::Csv c = report::ReadCsv(convergence_csv);
    std::string none;
    for (const PlotLine& l : ConvergenceLines(c))
      if (l.y.empty()) none += (none.empty() ? "" : ", ") + Code(l.title);
    if (!none.empty()) page.Paragraph("No feasible gains, so no line: " + none + ".");
  }

  page.Heading("Cost per scenario");
  page.Add(ScenarioTable(j));

  page.Heading("Stability margins");
  page.Paragraph("Every stability point of each block's gains at its floors. <i>Active</i>: a "
                 "requirement within 2 % of its floor (relative for the decay rate and the "
                 "gain and delay margins, absolute for the damping): the constraints that hold "
                 "the gains where they are. A decay rate set by a mode no gain moves is marked "
                 "as that, not as active.");
  if (slow_mode && slow_mode->gain_independent)
    page.Note("Decay rate: " +
              Escape(tune::DescribeSlowMode(
                  *slow_mode, j.value("margin", Json::object()).value("min_decay_rate_per_s", 0.0))) +
              ".");
  MarginSection(page, "controller", j, slow_mode);
  if (j.contains("baseline")) MarginSection(page, "baseline", j["baseline"]);
  if (j.contains("pd_baseline")) MarginSection(page, "pd_baseline", j["pd_baseline"]);

  MonteCarloSection(page, j);

  std::vector<std::string> sources = {controller_file, convergence_csv};
  if (convergence.written) sources.push_back(convergence.svg);
  if (j.contains("pareto")) {
    page.Heading("Pareto sweep");
    page.Add(ParetoTable(j["pareto"]));
    page.Plot(pareto.svg, pareto.written,
              "Best feasible cost and achieved delay margin against the floor, drawn from " +
                  Code(report::BaseName(pareto_csv)),
              pareto.missing_reason);
    sources.push_back(pareto_csv);
    if (pareto.written) sources.push_back(pareto.svg);
  }
  page.Sources(sources);
  report::WriteReport(path, page.Html(), inputs);
}

}  // namespace hydtune::cli
