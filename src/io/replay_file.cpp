#include "io/replay_file.h"

#include "io/experiment.h"
#include "io/plant_config.h"
#include "io/plot.h"

namespace hydtune {

ReplayFit ReplayFiles(const std::string& log_path, const std::string& plant_path,
                      const IntegratorConfig& integrator, const std::string& out_dir,
                      bool plots, std::vector<std::string>* warnings, const LogLimits& limits) {
  const PlantConfig plant = LoadPlantFile(plant_path);
  const LogData log = ReadLog(log_path, {}, &plant.params, limits);
  const ReplayResult r = Replay(log, plant.params, integrator);
  EnsureDirectory(out_dir);
  const std::string csv = out_dir + "/replay.csv";
  RefuseOverwrite({csv, out_dir + "/replay_metrics.json", out_dir + "/replay.svg"},
                  {log_path, plant_path});
  WriteTraceCsv(csv, r.trace);
  Json m;
  m["schema"] = "hydtune.replay/1";
  m["log"] = log_path;
  m["plant"] = plant_path;
  m["rows"] = log.rows();
  m["x"] = {{"rms_m", r.fit.x_rms_m}, {"nrmse_percent", r.fit.x_nrmse_percent}};
  m["pc"] = {{"rms_Pa", r.fit.pc_rms_Pa}, {"nrmse_percent", r.fit.pc_nrmse_percent}};
  WriteFileAtomic(out_dir + "/replay_metrics.json", DumpJson(m));
  if (plots) {
    if (auto w = PlotRun(r.trace, plant.params, csv, out_dir + "/replay.svg", "replay");
        w && warnings)
      warnings->push_back(*w);
  }
  return r.fit;
}

}  // namespace hydtune
