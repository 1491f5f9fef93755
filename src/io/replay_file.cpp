#include "io/replay_file.h"

#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <sstream>

#include "io/experiment.h"
#include "io/plant_config.h"
#include "io/plot.h"

namespace hydtune {

std::optional<std::string> PlotReplay(const RunTrace& tr, const PlantParams<double>& plant,
                                      const std::string& csv, const std::string& svg,
                                      const std::string& title) {
  auto col = [&](const char* n) { return std::to_string(tr.Column(n) + 1); };
  const std::string L = std::to_string(plant.retracted_length);
  const std::string tmp_svg = svg + ".tmp." + std::to_string(getpid()) + ".svg";
  const std::string data = GnuplotQuote(csv) + " every ::1 using 1:";
  // p_c measured and simulated, or a four-way plant's p_a and p_b.
  std::string pressure_panel;
  if (plant.configuration == Configuration::kFourWay) {
    pressure_panel = "set ylabel 'p_a, p_b [MPa]'\nplot " + data + "($" + col("pa_measured") +
                     "*1e-6) with lines lw 2 title 'p_a measured', '' every ::1 using 1:($" +
                     col("pa") + "*1e-6) with lines title 'p_a simulated', '' every ::1 using 1:($" +
                     col("pb_measured") + "*1e-6) with lines lw 2 title 'p_b measured', '' every "
                     "::1 using 1:($" + col("pb") + "*1e-6) with lines title 'p_b simulated'\n";
  } else {
    pressure_panel = "set ylabel 'p_c [MPa]'\nplot " + data + "($" + col("pc_measured") +
                     "*1e-6) with lines lw 2 title 'measured', '' every ::1 using 1:($" +
                     col("pc") + "*1e-6) with lines title 'simulated'\n";
  }
  std::ostringstream g;
  g << "set terminal svg size 900,1100 dynamic enhanced font 'sans,11'\n"
    << "set output " << GnuplotQuote(tmp_svg) << "\n"
    << "set datafile separator ','\n"
    << "set multiplot layout 4,1 title " << GnuplotQuote(title) << " noenhanced\n"
    << "set grid\nset key top right\n"
    << "set ylabel 'extension x - L [mm]'\n"
    << "plot " << data << "(($" << col("x_measured") << "-" << L
    << ")*1e3) with lines lw 2 title 'measured', '' every ::1 using 1:(($" << col("x") << "-"
    << L << ")*1e3) with lines title 'simulated'\n"
    << "set ylabel 'x simulated - measured [mm]'\n"
    << "plot " << data << "(($" << col("x") << "-$" << col("x_measured")
    << ")*1e3) with lines title 'error'\n"
    << pressure_panel
    << "set ylabel 'spool [mm]'\nset xlabel 't [s]'\n"
    << "plot " << data << "($" << col("xv_measured")
    << "*1e3) with lines lw 2 title 'measured', '' every ::1 using 1:($" << col("xv")
    << "*1e3) with lines title 'simulated', '' every ::1 using 1:($" << col("u")
    << "*1e3) with lines dt 2 title 'u (saturated)'\n"
    << "unset multiplot\nset output\n";
  return RunGnuplot(g.str(), tmp_svg, svg);
}

ReplayFit ReplayFiles(const std::string& log_path, const std::string& plant_path,
                      const IntegratorConfig& integrator, const std::string& out_dir,
                      bool plots, std::vector<std::string>* warnings, const LogLimits& limits,
                      const std::string& columns_path) {
  const PlantConfig plant = LoadPlantFile(plant_path);
  const ColumnMap columns = columns_path.empty() ? ColumnMap{} : LoadColumnMap(columns_path);
  const LogData log = ReadLog(log_path, columns, &plant.params, limits);
  const ReplayResult r = Replay(log, plant.params, integrator);
  EnsureDirectory(out_dir);
  const std::string csv = out_dir + "/replay.csv";
  std::vector<std::string> inputs = {log_path, plant_path};
  if (!columns_path.empty()) inputs.push_back(columns_path);
  RefuseOverwrite({csv, out_dir + "/replay_metrics.json", out_dir + "/replay.svg"}, inputs);
  WriteTraceCsv(csv, r.trace);
  Json m;
  m["schema"] = "hydtune.replay/1";
  m["log"] = log_path;
  m["plant"] = plant_path;
  if (!columns_path.empty()) m["columns"] = columns_path;
  m["rows"] = log.rows();
  m["x"] = {{"rms_m", r.fit.x_rms_m}, {"nrmse_percent", r.fit.x_nrmse_percent}};
  if (plant.params.configuration == Configuration::kFourWay) {
    m["pa"] = {{"rms_Pa", r.fit.pa_rms_Pa}, {"nrmse_percent", r.fit.pa_nrmse_percent}};
    m["pb"] = {{"rms_Pa", r.fit.pb_rms_Pa}, {"nrmse_percent", r.fit.pb_nrmse_percent}};
  } else {
    m["pc"] = {{"rms_Pa", r.fit.pc_rms_Pa}, {"nrmse_percent", r.fit.pc_nrmse_percent}};
  }
  WriteFileAtomic(out_dir + "/replay_metrics.json", DumpJson(m));
  if (plots) {
    if (auto w = PlotReplay(r.trace, plant.params, csv, out_dir + "/replay.svg", "replay");
        w && warnings)
      warnings->push_back(*w);
  }
  return r.fit;
}

}  // namespace hydtune
