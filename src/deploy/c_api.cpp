// The C ABI (hydtune_runtime.h) over deploy::Runtime: each function forwards to the C++ one, so
// the commands are the same bit for bit. Load catches every exception and writes its message
// into the caller's buffer; the per-sample functions are noexcept already.
#include <cmath>
#include <cstring>
#include <exception>
#include <limits>
#include <new>
#include <stdexcept>
#include <string>
#include <utility>

#include "deploy/hydtune_runtime.h"
#include "deploy/runtime.h"
#include "io/plant_config.h"

struct hydtune_runtime {
  explicit hydtune_runtime(hydtune::deploy::Runtime r) : rt(std::move(r)) {}
  hydtune::deploy::Runtime rt;
};

namespace {

using hydtune::deploy::RigMeasurement;
using hydtune::deploy::RuntimeOptions;

static_assert(HYDTUNE_FAULT_NONFINITE == hydtune::deploy::kFaultNonFinite);
static_assert(HYDTUNE_FAULT_OUT_OF_RANGE == hydtune::deploy::kFaultOutOfRange);
static_assert(HYDTUNE_FAULT_BAD_COMMAND == hydtune::deploy::kFaultBadCommand);
static_assert(HYDTUNE_FAULT_POSITION_JUMP == hydtune::deploy::kFaultPositionJump);
static_assert(HYDTUNE_FAULT_FROZEN_POSITION == hydtune::deploy::kFaultFrozenPosition);
static_assert(HYDTUNE_FAULT_SUPPLY_LOSS == hydtune::deploy::kFaultSupplyLoss);
static_assert(HYDTUNE_FAULT_MISSING_CHANNEL == hydtune::deploy::kFaultMissingChannel);

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Copies msg into a caller's buffer, NUL-terminated and truncated; returns msg's length.
size_t CopyOut(const std::string& msg, char* out, size_t size) noexcept {
  if (out && size > 0) {
    const size_t n = msg.size() < size - 1 ? msg.size() : size - 1;
    std::memcpy(out, msg.data(), n);
    out[n] = '\0';
  }
  return msg.size();
}

RigMeasurement ToRig(const hydtune_measurement* m) noexcept {
  if (!m) return {kNaN, kNaN, kNaN, kNaN, kNaN, kNaN};
  return {m->x, m->pc, m->ps, m->xv, m->pa, m->pb};
}

RuntimeOptions ToOptions(const hydtune_runtime_options& o) noexcept {
  RuntimeOptions r;
  r.rate_limit = o.rate_limit;
  r.prefilter_bandwidth = o.prefilter_bandwidth;
  r.prefilter_order = o.prefilter_order;
  r.max_position_step = o.max_position_step;
  r.frozen_samples = o.frozen_samples;
  r.frozen_spool_open = o.frozen_spool_open;
  r.min_supply_fraction = o.min_supply_fraction;
  return r;
}

hydtune_command ToC(const hydtune::deploy::Command& c) noexcept { return {c.u, c.faults}; }

constexpr hydtune_command kNoRuntime = {kNaN, HYDTUNE_FAULT_NO_RUNTIME};

}  // namespace

extern "C" {

hydtune_runtime_options hydtune_runtime_options_default(void) {
  const RuntimeOptions d;
  return {d.rate_limit,     d.prefilter_bandwidth, d.prefilter_order,    d.max_position_step,
          d.frozen_samples, d.frozen_spool_open,   d.min_supply_fraction};
}

hydtune_runtime* hydtune_runtime_load_with_options(const char* file, const char* use,
                                                   const hydtune_runtime_options* options,
                                                   char* error, size_t error_size) {
  try {
    if (!file) throw std::invalid_argument("hydtune_runtime_load: controller_file is NULL");
    const RuntimeOptions o =
        options ? ToOptions(*options) : ToOptions(hydtune_runtime_options_default());
    auto* r =
        new hydtune_runtime(hydtune::deploy::Runtime::Load(file, use ? use : "controller", o));
    CopyOut("", error, error_size);
    return r;
  } catch (const std::exception& e) {
    CopyOut(e.what(), error, error_size);
  } catch (...) {
    CopyOut("hydtune_runtime_load: unknown error", error, error_size);
  }
  return nullptr;
}

hydtune_runtime* hydtune_runtime_load(const char* file, const char* use, char* error,
                                      size_t error_size) {
  return hydtune_runtime_load_with_options(file, use, nullptr, error, error_size);
}

void hydtune_runtime_free(hydtune_runtime* runtime) { delete runtime; }

void hydtune_runtime_start(hydtune_runtime* runtime, const hydtune_measurement* m) {
  if (runtime) runtime->rt.Start(ToRig(m));
}

void hydtune_runtime_reset(hydtune_runtime* runtime) {
  if (runtime) runtime->rt.Reset();
}

hydtune_command hydtune_runtime_step(hydtune_runtime* runtime, double t,
                                     const hydtune_measurement* m, const double reference[6]) {
  if (!runtime) return kNoRuntime;
  hydtune::SignalSample ref;
  for (int k = 0; k < hydtune::kSignalOrder; ++k) ref[k] = reference ? reference[k] : kNaN;
  return ToC(runtime->rt.Step(t, ToRig(m), ref));
}

hydtune_command hydtune_runtime_step_setpoint(hydtune_runtime* runtime, double t,
                                              const hydtune_measurement* m, double setpoint) {
  if (!runtime) return kNoRuntime;
  return ToC(runtime->rt.StepSetpoint(t, ToRig(m), setpoint));
}

double hydtune_runtime_sample_period(const hydtune_runtime* runtime) {
  return runtime ? runtime->rt.sample_period() : kNaN;
}

double hydtune_runtime_safe_command(const hydtune_runtime* runtime) {
  return runtime ? runtime->rt.safe_command() : kNaN;
}

double hydtune_runtime_null_command(const hydtune_runtime* runtime) {
  return runtime ? runtime->rt.null_command() : kNaN;
}

int hydtune_runtime_configuration(const hydtune_runtime* runtime) {
  if (!runtime) return 0;
  return runtime->rt.configuration() == hydtune::Configuration::kFourWay ? 4 : 3;
}

void hydtune_runtime_last_reference(const hydtune_runtime* runtime, double out[6]) {
  if (!out) return;
  for (int k = 0; k < hydtune::kSignalOrder; ++k)
    out[k] = runtime ? runtime->rt.last_reference()[k] : kNaN;
}

double hydtune_runtime_command_signal(const hydtune_runtime* runtime, double u) {
  return runtime ? runtime->rt.CommandSignal(u) : kNaN;
}

const char* hydtune_runtime_signal_unit(const hydtune_runtime* runtime) {
  return runtime ? hydtune::SignalUnitSymbol(runtime->rt.signal_unit()) : "";
}

double hydtune_runtime_rated_signal(const hydtune_runtime* runtime) {
  return runtime ? runtime->rt.rated_signal() : kNaN;
}

double hydtune_runtime_rated_opening(const hydtune_runtime* runtime) {
  return runtime ? runtime->rt.rated_opening() : kNaN;
}

size_t hydtune_fault_names(unsigned faults, char* buffer, size_t size) {
  try {
    std::string s = hydtune::deploy::FaultNames(faults);
    if (faults & HYDTUNE_FAULT_NO_RUNTIME) s += s.empty() ? "no_runtime" : ",no_runtime";
    return CopyOut(s, buffer, size);
  } catch (...) {
    return CopyOut("", buffer, size);
  }
}

const char* hydtune_version(void) { return HYDTUNE_VERSION; }

}  // extern "C"
