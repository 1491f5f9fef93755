// Run plots as SVG, rendered by gnuplot from the run's CSV.
#pragma once

#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "core/simulate.h"

namespace hydtune {

// Renders `svg` from `csv`: position vs reference (the metrics window marked), the error over
// the metrics window `window` [s] (so that a start-up transient does not hide the steady
// error), and pressure and spool. Plain text (no enhanced mode: run names keep their
// underscores). Returns a warning (and writes nothing) when gnuplot is missing or fails; plots
// never fail a run.
std::optional<std::string> PlotRun(const RunTrace& tr, const PlantParams<double>& plant,
                                   const std::string& csv, const std::string& svg,
                                   const std::string& title, std::pair<double, double> window);

// Renders `svg` from a Pareto sweep's CSV (min_delay_margin_s,feasible,cost,delay_margin_s,...):
// the best feasible cost against the delay-margin floor (log x, in ms, ticks at `floors_s`) and
// the achieved delay margin on the right axis; the floors in `infeasible_s` (no feasible gains)
// are marked by a dotted line. Plain text (no enhanced mode: underscores stay underscores). A
// warning instead, as PlotRun.
std::optional<std::string> PlotPareto(const std::string& csv, const std::string& svg,
                                      const std::string& title,
                                      const std::vector<double>& floors_s,
                                      const std::vector<double>& infeasible_s);

// Runs gnuplot on `script_text` (written next to `svg`), which must write `tmp_svg`; renamed to
// `svg` on success. A warning (nothing written) otherwise: gnuplot missing or failing.
std::optional<std::string> RunGnuplot(const std::string& script_text, const std::string& tmp_svg,
                                      const std::string& svg);
// A gnuplot single-quoted string.
std::string GnuplotQuote(const std::string& s);

// Runs a program with arguments, no shell; returns its exit status (-1 if it cannot start).
// Its stderr goes to `stderr_file` (created or truncated), or nowhere when that is empty.
int RunProgram(const std::vector<std::string>& argv, const std::string& stderr_file = "");
// gnuplot's error text summarised to one line: its own message without the echoed script line
// ("no finite points to draw (...)" when every point was undefined).
std::string SummarizeGnuplotError(const std::string& err);

// Stacked panels sharing a layout (one figure), for analyze's Bode, margin and pole plots.
// Data go inline (gnuplot datablocks); `extra` holds raw gnuplot `set` lines for one panel
// (reset after it). Plain text. A warning instead, as PlotRun.
struct PlotLine {
  std::string title;
  std::vector<double> x, y;
  std::string style = "lines";  // gnuplot "with" style: lines, linespoints, points
};
struct PlotPanel {
  std::string xlabel, ylabel;
  bool logx = false;
  std::vector<PlotLine> lines;
  std::vector<std::string> extra;
};
std::optional<std::string> PlotPanels(const std::string& svg, const std::string& title,
                                      const std::vector<PlotPanel>& panels, int width = 900,
                                      int height = 0);

}  // namespace hydtune
