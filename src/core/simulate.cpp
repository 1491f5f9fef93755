#include "core/simulate.h"

#include <algorithm>
#include <chrono>
#include <iterator>
#include <cmath>
#include <stdexcept>
#include <type_traits>

#include "core/errors.h"
#include "core/valve_delay.h"

namespace hydtune {

std::size_t RunTrace::Column(const std::string& name) const {
  for (std::size_t i = 0; i < columns.size(); ++i)
    if (columns[i] == name) return i;
  throw std::out_of_range("no column " + name);
}

namespace {

// The run CSV's fixed columns and values per configuration; force is the hydraulic load force.
std::vector<std::string> FixedColumns(const State<double>&) {
  return {"t", "ref", "x", "v", "pc", "ps", "xv", "u", "force", "xv_dot"};
}
std::vector<std::string> FixedColumns(const FourWayState<double>&) {
  return {"t", "ref", "x", "v", "pa", "pb", "ps", "xv", "u", "force", "xv_dot"};
}
std::size_t FixedRow(const PlantParams<double>& plant, double t, double ref,
                     const State<double>& y, double ps, double u, double* row) {
  const double fixed[] = {t, ref, y[kX], y[kV], y[kPc], ps, y[kXv], u,
                          HydraulicForce(plant, y[kPc], ps), y[kXvDot]};
  static_assert(std::size(fixed) == 10);
  std::copy(fixed, fixed + std::size(fixed), row);
  return std::size(fixed);
}
std::size_t FixedRow(const PlantParams<double>& plant, double t, double ref,
                     const FourWayState<double>& y, double ps, double u, double* row) {
  const double fixed[] = {t,         ref, y[kFwX], y[kFwV], y[kPa], y[kPb], ps, y[kFwXv], u,
                          FourWayForce(plant, y[kPa], y[kPb]), y[kFwXvDot]};
  std::copy(fixed, fixed + std::size(fixed), row);
  return std::size(fixed);
}
void MeasuredRow(const State<double>&, double t, const Measurement& m, double u,
                 std::vector<double>* out) {
  const double mrow[] = {t, m.x, m.xv, m.pc, m.ps, u};
  out->insert(out->end(), mrow, mrow + 6);
}
void MeasuredRow(const FourWayState<double>&, double t, const Measurement& m, double u,
                 std::vector<double>* out) {
  const double mrow[] = {t, m.x, m.xv, m.pa, m.pb, m.ps, u};
  out->insert(out->end(), mrow, mrow + 7);
}

// The trace's columns for `y`'s configuration and `controller`, "t_actual" last under jitter,
// with the buffers reserved for n rows.
template <class Y>
RunTrace BeginTrace(const Controller& controller, const Y& y, const RunSettings& s, long n) {
  RunTrace tr;
  tr.columns = FixedColumns(y);
  if constexpr (std::is_same_v<Y, FourWayState<double>>) tr.measured_columns = kFourWayMeasuredColumns;
  for (const auto& c : controller.LogColumns()) tr.columns.push_back(c);
  if (s.jitter.active()) tr.columns.push_back("t_actual");
  // Rows are appended whole (no zero-fill of n * ncol doubles first: it was 5 % of a 10 s run).
  tr.data.reserve(static_cast<std::size_t>(n) * tr.columns.size());
  tr.u_raw.reserve(n);
  if (s.sensors.any())
    tr.measured.reserve(static_cast<std::size_t>(n) * tr.measured_columns.size());
  return tr;
}

void CheckWallBudget(const RunSettings& s, long i, double t,
                     std::chrono::steady_clock::time_point start) {
  if (s.wall_budget_s > 0.0 && i % 256 == 0 &&
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() >
          s.wall_budget_s)
    throw NumericalError(
        "run exceeded its wall-time budget of " + std::to_string(s.wall_budget_s) + " s", t);
}

// The set supply pressure: the run's signal, or without one the plant's nominal pressure.
std::shared_ptr<const Signal> SetSupply(const PlantParams<double>& plant, const RunSettings& s) {
  return s.supply ? s.supply : std::shared_ptr<const Signal>(MakeConstant(plant.supply_pressure));
}

// What the readers guarantee (a bug otherwise).
void RequireSettings(const RunSettings& s, double dt) {
  if (!s.reference) throw std::invalid_argument("SimulateRun: no reference signal");
  if (!(s.jitter.amplitude >= 0.0 && s.jitter.amplitude < 0.5 * dt))
    throw std::invalid_argument("SimulateRun: jitter amplitude outside [0, dt / 2)");
}

// Tells `rows` that `count` rows are whole, once sure the trace's buffers have not moved.
void ReadyRows(RowObserver& rows, const RunTrace& tr, const double* data_at,
               const double* measured_at, std::size_t count) {
  if (tr.data.data() != data_at || (measured_at && tr.measured.data() != measured_at))
    throw std::logic_error("SimulateRun: the trace moved");
  rows.Ready(count);
}

template <class Y>
RunTrace Run(const PlantParams<double>& plant, Controller& controller, const RunSettings& s,
             Y y, RowObserver* rows) {
  const double dt = 1.0 / s.sample_rate;
  const long n = std::lround(s.duration * s.sample_rate);
  RequireSettings(s, dt);
  SuppliedPressure supply(plant, SetSupply(plant, s));  // less the sag with a supply droop
  auto integrator = MakeIntegrator(s.integrator, plant, supply.supply());
  RequireSensorChannels(controller, s.sensors);  // a law reading a missing channel: refused
  Sensors sensors(s.sensors, s.seed);
  SampleClock clock(s.jitter, dt, n, s.seed);
  ValveInput valve_input(plant.valve);  // deadband and backlash
  controller.Reset();

  RunTrace tr = BeginTrace(controller, y, s, n);
  const std::size_t base = FixedColumns(y).size(), ncol = tr.columns.size();
  std::vector<double> row(ncol);
  const bool measured = s.sensors.any();
  // The valve sees the held command valve.delay later; before the first one arrives, 0.
  ValveDelay valve(plant.valve.delay, 0.0);
  std::vector<double> extra(controller.LogColumns().size(), 0.0);
  // The reserves hold for the whole run: checked at each Ready.
  const double* const data_at = tr.data.data();
  const double* const measured_at = measured ? tr.measured.data() : nullptr;
  if (rows) rows->Begin(tr.columns, tr.measured_columns, data_at, measured_at);
  const auto wall_start = std::chrono::steady_clock::now();
  try {
    for (long i = 0; i < n; ++i) {
      const double t = i * dt;
      CheckWallBudget(s, i, t, wall_start);
      const SampleTimes at = clock.At(i);
      const double ps = supply.supply().Value(at.actual);
      const Measurement m = sensors.Measure(y, ps, at.controller_dt);
      const SignalSample ref = s.reference->Eval(at.controller_t);
      double u_raw = controller.Step(at.controller_t, m, ref, at.controller_dt);
      if (s.dither) u_raw += s.dither->Value(at.controller_t);
      if (!std::isfinite(u_raw))
        throw NumericalError("controller '" + controller.type() + "' returned a non-finite command",
                             t);
      const double u = SaturateCommand(plant, u_raw);
      controller.LogValues(extra.data());

      FixedRow(plant, t, ref[0], y, ps, u, row.data());
      std::copy(extra.begin(), extra.end(), row.begin() + base);
      if (s.jitter.active()) row.back() = at.actual;
      tr.data.insert(tr.data.end(), row.begin(), row.end());
      tr.u_raw.push_back(u_raw);
      if (measured) MeasuredRow(y, t, m, u, &tr.measured);
      if (rows && ((i + 1) % RowObserver::kRowsPerReady == 0 || i + 1 == n))
        ReadyRows(*rows, tr, data_at, measured_at, static_cast<std::size_t>(i + 1));

      const double q_s = supply.active() ? DeliveredFlow(plant, y, ps) : 0.0;
      valve.Sample(at.actual, at.next, dt, u, [&](double ta, double tb, double uv) {
        integrator->Advance(ta, tb, valve_input(uv), y);
      });
      supply.Advance(q_s, at.next - at.actual);
    }
  } catch (...) {
    if (rows) rows->Abandon();  // the observer stops reading before tr's rows are freed
    throw;
  }
  return tr;
}

}  // namespace

RunTrace SimulateRun(const PlantParams<double>& plant, Controller& controller,
                     const RunSettings& s, RowObserver* rows) {
  if (plant.configuration == Configuration::kFourWay)
    return Run(plant, controller, s, s.initial_four_way, rows);
  return Run(plant, controller, s, s.initial, rows);
}

}  // namespace hydtune
