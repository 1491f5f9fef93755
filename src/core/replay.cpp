#include "core/replay.h"

#include <cmath>
#include <iterator>
#include <stdexcept>

#include "core/errors.h"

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

ReplayResult ReplayFourWay(const LogData& log, const PlantParams<double>& plant,
                           const IntegratorConfig& integrator) {
  if (log.pa.size() != log.rows() || log.pb.size() != log.rows())
    throw std::invalid_argument("Replay: a four-way plant needs a log with pa and pb");
  std::unique_ptr<Signal> supply = log.ps.empty() ? MakeConstant(plant.supply_pressure)
                                                  : MakeHeld(log.t, log.ps);
  auto integ = MakeIntegrator(integrator, plant, *supply);
  FourWayState<double> y{log.x[0], log.v.empty() ? 0.0 : log.v[0], log.pa[0], log.pb[0],
                         log.xv[0], log.xv_dot.empty() ? 0.0 : log.xv_dot[0]};
  ReplayResult r;
  RunTrace& tr = r.trace;
  tr.columns = {"t",      "x_measured", "x",  "v",           "pa",          "pb",         "ps",
                "xv",     "u",          "force", "xv_dot",   "pa_measured", "pb_measured",
                "xv_measured"};
  std::vector<double> xs, pas, pbs;
  for (std::size_t k = 0; k < log.rows(); ++k) {
    const double ps = supply->Value(log.t[k]);
    const double u = SaturateCommand(plant, log.u[k]);
    const double row[] = {log.t[k], log.x[k], y[kFwX], y[kFwV], y[kPa], y[kPb], ps, y[kFwXv], u,
                          FourWayForce(plant, y[kPa], y[kPb]), y[kFwXvDot], log.pa[k], log.pb[k],
                          log.xv[k]};
    tr.data.insert(tr.data.end(), row, row + std::size(row));
    tr.u_raw.push_back(log.u[k]);
    xs.push_back(y[kFwX]);
    pas.push_back(y[kPa]);
    pbs.push_back(y[kPb]);
    if (k + 1 < log.rows()) integ->Advance(log.t[k], log.t[k + 1], u, y);
  }
  const auto [xr, xn] = Fit(xs, log.x);
  const auto [ar, an] = Fit(pas, log.pa);
  const auto [br, bn] = Fit(pbs, log.pb);
  r.fit = {xr, xn, NAN, NAN, ar, an, br, bn};
  return r;
}

}  // namespace

ReplayResult Replay(const LogData& log, const PlantParams<double>& plant,
                    const IntegratorConfig& integrator) {
  if (plant.configuration == Configuration::kFourWay) return ReplayFourWay(log, plant, integrator);
  std::unique_ptr<Signal> supply = log.ps.empty() ? MakeConstant(plant.supply_pressure)
                                                  : MakeHeld(log.t, log.ps);
  auto integ = MakeIntegrator(integrator, plant, *supply);
  State<double> y{log.x[0], log.v.empty() ? 0.0 : log.v[0], log.pc[0], log.xv[0],
                  log.xv_dot.empty() ? 0.0 : log.xv_dot[0]};
  ReplayResult r;
  RunTrace& tr = r.trace;
  tr.columns = {"t",  "x_measured", "x",     "v",      "pc",          "ps",
                "xv", "u",          "force", "xv_dot", "pc_measured", "xv_measured"};
  std::vector<double> xs, pcs;
  for (std::size_t k = 0; k < log.rows(); ++k) {
    const double ps = supply->Value(log.t[k]);
    const double u = SaturateCommand(plant, log.u[k]);
    const double row[] = {log.t[k], log.x[k], y[kX],  y[kV], y[kPc], ps, y[kXv], u,
                          HydraulicForce(plant, y[kPc], ps), y[kXvDot], log.pc[k], log.xv[k]};
    tr.data.insert(tr.data.end(), row, row + std::size(row));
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

}  // namespace hydtune
