#include "core/replay.h"

#include <cmath>

#include "core/errors.h"
#include "core/experiment.h"
#include "core/plot.h"

namespace hydtune {
namespace {

std::pair<double, double> Fit(const std::vector<double>& sim, const std::vector<double>& meas) {
  double mean = 0.0;
  for (double v : meas) mean += v;
  mean /= meas.size();
  double se = 0.0, sv = 0.0;
  for (std::size_t i = 0; i < meas.size(); ++i) {
    se += (sim[i] - meas[i]) * (sim[i] - meas[i]);
    sv += (meas[i] - mean) * (meas[i] - mean);
  }
  const double rms = std::sqrt(se / meas.size());
  return {rms, sv > 0.0 ? 100.0 * std::sqrt(se / sv) : (se > 0.0 ? INFINITY : 0.0)};
}

}  // namespace

ReplayResult Replay(const LogData& log, const PlantParams<double>& plant,
                    const IntegratorConfig& integrator) {
  std::unique_ptr<Signal> supply = log.ps.empty() ? MakeConstant(plant.supply_pressure)
                                                  : MakeHeld(log.t, log.ps);
  auto integ = MakeIntegrator(integrator, plant, *supply);
  State<double> y{log.x[0], log.v.empty() ? 0.0 : log.v[0], log.pc[0], log.xv[0],
                  log.xv_dot.empty() ? 0.0 : log.xv_dot[0]};
  ReplayResult r;
  RunTrace& tr = r.trace;
  tr.columns = {"t", "ref", "x", "v", "pc", "ps", "xv", "u", "force", "xv_dot"};
  std::vector<double> xs, pcs;
  for (std::size_t k = 0; k < log.rows(); ++k) {
    const double ps = supply->Value(log.t[k]);
    const double u = SaturateCommand(plant, log.u[k]);
    const double row[] = {log.t[k], log.x[k], y[kX], y[kV], y[kPc], ps, y[kXv], u,
                          HydraulicForce(plant, y[kPc], ps), y[kXvDot]};
    tr.data.insert(tr.data.end(), row, row + 10);
    tr.u_raw.push_back(log.u[k]);
    xs.push_back(y[kX]);
    pcs.push_back(y[kPc]);
    if (k + 1 < log.rows()) integ->Advance(log.t[k], log.t[k + 1], u, y);
  }
  const auto [xr, xn] = Fit(xs, log.x);
  const auto [pr, pn] = Fit(pcs, log.pc);
  r.fit = {xr, xn, pr, pn};
  return r;
}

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
  WriteFileAtomic(csv, TraceCsv(r.trace));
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
