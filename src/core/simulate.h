// Closed-loop simulation: the controller at the sample rate, its command held (zero-order hold)
// through the valve's optional delay, the plant integrated between samples.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/controller.h"
#include "core/integrators.h"
#include "core/large_allocator.h"
#include "core/rig_effects.h"
#include "core/sensors.h"
#include "core/signals.h"
#include "hydtune/plant.h"

namespace hydtune {

inline const std::vector<std::string> kMeasuredColumns = {"t", "x", "xv", "pc", "ps", "u"};
inline const std::vector<std::string> kFourWayMeasuredColumns = {"t",  "x",  "xv", "pa",
                                                                 "pb", "ps", "u"};

struct RunSettings {
  double duration = 1.0;        // [s]
  double sample_rate = 1000.0;  // [Hz]
  IntegratorConfig integrator;
  SensorsConfig sensors;
  std::uint64_t seed = 1;
  State<double> initial{};                 // plant state at t = 0 (three-way plant)
  FourWayState<double> initial_four_way{}; // plant state at t = 0 (four-way plant)
  std::shared_ptr<const Signal> reference;  // absolute length x^d(t) [m] and derivatives
  std::shared_ptr<const Signal> supply;     // p_s(t) [Pa]; null: the plant's supply_pressure
  std::shared_ptr<const Signal> dither;     // optional spool signal [m] added to the command
                                            // (identification excitation); null = none
  std::optional<std::pair<double, double>> metrics_window;  // [s]; default: second half
  JitterConfig jitter;  // sampling jitter (rig_effects.h); default none
  // Wall-clock budget of the whole run [s]; 0 = none. Past it the run stops with a
  // NumericalError (optimize scores that candidate infeasible instead of waiting on it).
  double wall_budget_s = 0.0;
};

// A run's time series, one row per sample i at t_i = i / sample_rate: the true state at t_i and
// the saturated command held over [t_i, t_i+1]. With sampling jitter, t stays t_i, the state is
// the one at the actual instant, which a last column "t_actual" gives.
// A four-way plant's columns have pa, pb in place of pc (kFourWay*Columns).
struct RunTrace {
  std::vector<std::string> columns;  // t,ref,x,v,pc,ps,xv,u,force,xv_dot, then controller columns
  std::vector<double, LargeAllocator<double>> data;  // row-major
  std::vector<double> u_raw;         // the controller's unsaturated command per row
  std::vector<double> measured;      // measured_columns rows as the sensors saw them
  std::vector<std::string> measured_columns = kMeasuredColumns;
  std::size_t rows() const { return columns.empty() ? 0 : data.size() / columns.size(); }
  double at(std::size_t row, std::size_t col) const { return data[row * columns.size() + col]; }
  std::size_t Column(const std::string& name) const;  // throws std::out_of_range
};

// Sees a run's rows while SimulateRun appends them, called from the simulating thread, so that
// a writer can format them while the run goes on (io/trace_stream.h). Begin comes once, after
// the columns are set and both buffers are reserved for the whole run; Ready then gives the
// number of whole rows written so far, every kRowsPerReady rows and at the end. Rows below that
// count stay where they are and unchanged until SimulateRun returns; the trace itself may be
// read by no other thread until then. A run that throws calls Abandon before its buffers are
// freed: once Abandon returns, no row may be read.
class RowObserver {
 public:
  static constexpr std::size_t kRowsPerReady = 256;
  virtual ~RowObserver() = default;
  virtual void Begin(const std::vector<std::string>& columns,
                     const std::vector<std::string>& measured_columns, const double* data,
                     const double* measured) = 0;
  virtual void Ready(std::size_t rows) = 0;
  virtual void Abandon() noexcept = 0;
};

// Throws NumericalError with the simulated time if the plant leaves its domain, a solver fails,
// or the controller returns a non-finite command. `rows`, when given, sees the rows as they come.
RunTrace SimulateRun(const PlantParams<double>& plant, Controller& controller,
                     const RunSettings& settings, RowObserver* rows = nullptr);

}  // namespace hydtune
