#include "core/replay.h"

#include <algorithm>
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

// y from t_k to t_k+1 under the plant's pure command delay (valve.delay): the command of row j
// acts from t_j + delay to t_j+1 + delay, held, as simulated; before the log's first command
// takes effect, that first command is assumed. Without a delay, one call with row k's command.
template <class State>
void AdvanceDelayed(const LogData& log, const PlantParams<double>& plant, PlantIntegrator& integ,
                    std::size_t k, State& y) {
  const std::vector<double>& t = log.t;
  const double delay = plant.valve.delay;
  if (!(delay > 0.0)) {
    integ.Advance(t[k], t[k + 1], SaturateCommand(plant, log.u[k]), y);
    return;
  }
  double ta = t[k];
  while (ta < t[k + 1]) {
    const auto it = std::upper_bound(t.begin(), t.end(), ta - delay + 1e-12);
    const std::size_t j = it == t.begin() ? 0 : static_cast<std::size_t>(it - t.begin()) - 1;
    const double next = j + 1 < t.size() ? t[j + 1] + delay : t[k + 1];
    const double tb = next > ta && next < t[k + 1] ? next : t[k + 1];
    integ.Advance(ta, tb, SaturateCommand(plant, log.u[j]), y);
    ta = tb;
  }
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
    if (k + 1 < log.rows()) AdvanceDelayed(log, plant, *integ, k, y);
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
    if (k + 1 < log.rows()) AdvanceDelayed(log, plant, *integ, k, y);
  }
  const auto [xr, xn] = Fit(xs, log.x);
  const auto [pr, pn] = Fit(pcs, log.pc);
  r.fit = {xr, xn, pr, pn};
  return r;
}

}  // namespace hydtune
