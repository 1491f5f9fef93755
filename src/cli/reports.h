// The HTML reports of identify, optimize and analyze (simulate's is io/simulate_report.h), each
// built with io/report.h from the files its command has just written, read back.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "tune/slow_mode.h"

namespace hydtune {
struct Identification;
struct IdentificationRecord;
}

namespace hydtune::cli {

// A plot the report inlines: its SVG, whether this run wrote it, and why not if it did not.
struct ReportPlot {
  std::string svg;
  bool written = false;
  std::string missing_reason;  // "--no-plots was given", gnuplot's warning
};
// `warning` is what the plot function returned (empty: written); `plots` is false for
// --no-plots.
inline ReportPlot MakeReportPlot(const std::string& svg, bool plots,
                                 const std::optional<std::string>& warning) {
  ReportPlot p;
  p.svg = svg;
  p.written = plots && !warning;
  p.missing_reason = !plots ? "--no-plots was given" : warning ? *warning : "";
  return p;
}

// The convergence CSV (tune::ConvergenceCsv) read back and drawn: one step line per search.
std::optional<std::string> PlotConvergence(const std::string& csv, const std::string& svg,
                                           const std::string& title);

// optimize: `<out stem>_report.html` from CONTROLLER.json (`controller_file`),
// `<stem>_convergence.csv`, and the Pareto CSV (empty path: no sweep) with their plots.
void WriteOptimizeReport(const std::string& report, const std::string& controller_file,
                         const std::string& convergence_csv, const ReportPlot& convergence,
                         const std::string& pareto_csv, const ReportPlot& pareto,
                         const std::vector<std::string>& inputs,
                         const std::optional<tune::SlowMode>& slow_mode = std::nullopt);

// identify: `<stem>_fit.csv` (log,record,t,x_measured,x_simulated,pc_measured,pc_simulated: the
// output-error fit at its solution, every sample of the segments, the model simulated from each
// segment's shooting state; log and record count from 1), `<stem>_residual_acf.csv` (lag,x,pc:
// the residual autocorrelation of each channel at lags 0..50 samples, as the fit's statistics
// compute it), their plots from the CSVs read back, and `<stem>_report.html` from the identified
// plant file and those files. `retracted_length` is the identified plant's.
std::string FitCsv(const Identification& r);
// A four-way plant's: pa_measured, pa_simulated, pb_measured, pb_simulated in place of pc's,
// and lag,x,pa,pb.
std::string ResidualAcfCsv(const Identification& r);
std::optional<std::string> PlotFit(const std::string& fit_csv, const std::string& svg,
                                   double retracted_length, const std::string& title);
std::optional<std::string> PlotResiduals(const std::string& fit_csv, const std::string& acf_csv,
                                         const std::string& svg, const std::string& title);
// `plots`: the fit, the residuals and the validation; `record`, what `identified` was written
// from, gives the diagnostics section.
void WriteIdentifyReport(const std::string& path, const std::string& identified,
                         const IdentificationRecord& record, const std::string& fit_csv,
                         const std::string& acf_csv, const std::string& validation_csv,
                         const std::vector<ReportPlot>& plots,
                         const std::vector<std::string>& inputs);

// analyze: DIR/report.html from DIR/analysis.json and the four plots. `what` names the
// controller file and block.
// `peak_note`: what the closed loop's highest peak is (plain text; "" for none).
void WriteAnalyzeReport(const std::string& dir, const std::string& what,
                        const std::vector<ReportPlot>& plots,
                        const std::vector<std::string>& inputs, const std::string& peak_note);

// excite: the reference and the dither of EXCITE.csv (read back) against time, two panels.
std::optional<std::string> PlotExcitation(const std::string& csv, const std::string& svg);
// excite: `<stem>_report.html` from EXCITE.json and EXCITE.csv (read back) and the signals'
// plot: the predicted sigma designed against hand-made, the design, and the limits.
void WriteExciteReport(const std::string& report, const std::string& json, const std::string& csv,
                       const ReportPlot& plot, const std::vector<std::string>& inputs);

}  // namespace hydtune::cli
