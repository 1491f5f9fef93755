#include "deploy/runtime.h"

#include <algorithm>
#include <iterator>

#include <cmath>
#include <limits>
#include <optional>
#include <string>

#include <Eigen/Dense>
#include <unsupported/Eigen/MatrixFunctions>

#include "core/errors.h"
#include "core/valve_compensation.h"
#include "hydtune/four_way.h"
#include "io/controller_reader.h"
#include "io/plant_config.h"
#include "io/units.h"

namespace hydtune::deploy {

void Runtime::CheckOptions(const RuntimeOptions& o) {
  const double w = o.prefilter_bandwidth;
  const int n = o.prefilter_order;
  if (!(std::isfinite(w) && w > 0.0))
    throw InputError("RuntimeOptions.prefilter_bandwidth: expected a finite value > 0 rad/s, got " +
                     std::to_string(w));
  if (n < kSmoothStepMinOrder || n > kSmoothStepMaxOrder)
    throw InputError("RuntimeOptions.prefilter_order: expected " +
                     std::to_string(kSmoothStepMinOrder) + ".." +
                     std::to_string(kSmoothStepMaxOrder) + " (a C^5 reference), got " +
                     std::to_string(n));
  if (!(o.min_supply_fraction >= 0.0 && o.min_supply_fraction < 1.0))
    throw InputError("RuntimeOptions.min_supply_fraction: expected 0 <= fraction < 1, got " +
                     std::to_string(o.min_supply_fraction));
  if (o.frozen_samples < 0)
    throw InputError("RuntimeOptions.frozen_samples: expected >= 0 (0: off), got " +
                     std::to_string(o.frozen_samples));
}

void Runtime::BuildPrefilter(double w, int n) {
  // Prefilter in the gap coordinates (runtime.h), the set-point held over the sample, so
  // d_1' = -w d_1, d_i' = w (d_{i-1} - d_i), y' = w d_n; exp(A dt) is its exact ZOH step.
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(n + 1, n + 1);
  for (int i = 0; i < n; ++i) {
    a(i, i) = -w;
    a(i + 1, i) = w;
  }
  const Eigen::MatrixXd phi = (a * dt_).exp();
  if (!phi.allFinite())
    throw InputError("RuntimeOptions.prefilter_bandwidth: " + std::to_string(w) +
                     " rad/s is too high for the sample period");
  n_ = n;
  for (int i = 0; i <= n; ++i)
    for (int j = 0; j <= n; ++j) phi_[i * (kMaxOrder + 1) + j] = phi(i, j);
  // y^(k) = w^k (d/dt gaps)^(k-1) d_n = w^k sum_j C(k-1, j) (-1)^j d_{n-k+1+j}: gaps 2..n only
  // (order >= 6), so the derivatives at a sample do not depend on that sample's set-point.
  for (int k = 1; k < kSignalOrder; ++k) {
    double c = std::pow(w, k);
    for (int j = 0; j < k; ++j) {
      out_[k][n - k + j] = c;
      c *= -static_cast<double>(k - 1 - j) / (j + 1);
    }
  }
}

namespace {

// The law's own model, if the type has one (model-based laws carry it inline).
const PlantParams<double>* LawModel(const ControllerConfig& k) {
  if (k.type == "backstepping" || k.type == "adaptive_backstepping") return &k.backstepping.model;
  if (k.type == "pd_ff") return &k.pd_ff.model;
  return nullptr;
}

}  // namespace

void Runtime::LoadLaw(const std::string& file, ObjectReader& root, const std::string& use) {
  if (use != "controller" && use != "baseline" && use != "pd_baseline")
    throw InputError(file + ": use '" + use +
                     "': expected \"controller\", \"baseline\" or \"pd_baseline\"");
  // A failed search's least-violating gains are there for diagnosis, not for a rig. Missing
  // or non-object blocks are InputErrors naming the key (ObjectReader::Object).
  ObjectReader block = use == "controller" ? root : root.Object(use);
  const std::string prefix = use == "controller" ? "" : use + ".";
  if (block.json().contains("feasible") && block.json()["feasible"] == false)
    throw InputError(file + ": key '" + prefix +
                     "feasible': false: the search found no gains that pass its checks (see "
                     "\"diagnosis\"); refusing to run them on a rig");
  const auto slash = file.find_last_of('/');
  const std::string dir = slash == std::string::npos || slash == 0 ? "." : file.substr(0, slash);
  // The law's model: the block's own "model" (model-based laws), else the file's tuned plant
  // (a four_way tune writes it: a law without a model of its own, pd, runs on its
  // configuration, stroke and pressures), else the default plant; the spool limit from
  // "saturation". Each block is parsed once, into a typed config.
  PlantParams<double> model;
  const bool has_plant = root.json().contains("plant");
  if (has_plant) model = PlantFromReference(root.Raw("plant"), dir, file, "plant").params;
  model.valve.spool_limit = root.Object("saturation").Positive("spool_limit", Dimension::kLength);
  const ControllerConfig k = ControllerConfigFromJson(block.Object("controller"), model, dir);
  compensated_positive_ = k.valve_compensation.deadband_positive;
  compensated_negative_ = k.valve_compensation.deadband_negative;
  if (const PlantParams<double>* law = LawModel(k)) {
    const double limit = model.valve.spool_limit;
    if (has_plant && law->configuration != model.configuration)
      throw InputError(file + ": key '" + prefix + "controller.model.configuration': \"" +
                       ConfigurationName(law->configuration) + "\", but the file's plant is \"" +
                       ConfigurationName(model.configuration) +
                       "\": a law runs on the rig it was tuned for");
    model = *law;
    model.valve.spool_limit = limit;
  }
  model_ = model;
  law_ = MakeController(k);
  // A rig measures x, p_c, p_s and x_v only.
  if (const unsigned reads = law_->ReadsChannels()) {
    const std::string type = law_->type();
    const std::string key = type == "pd" ? "velocity" : "observer";
    throw InputError(file + ": key '" + prefix + "controller." + key + "': the " + type + " " +
                     (type == "pd" ? "controller" : "law") + " reads " + ChannelNames(reads) +
                     ", which a rig does not measure: " + ChannelRemedy(type));
  }
}

void Runtime::SetFaultThresholds(const RuntimeOptions& o) {
  const PlantParams<double>& m = model_;
  const double ps = m.supply_pressure;
  null_ = m.configuration == Configuration::kFourWay
              ? FourWayNullSpool(m, FourWayStaticPressures(m, ps)[0], ps)
              : NullSpool(m, StaticPressure(m, ps), ps);
  // (Without a deadband compensation eq. C1 is the identity.)
  null_command_ = CompensateDeadband({compensated_positive_, compensated_negative_, 0.0}, null_);
  const double v_max = m.flow_coefficient * m.valve.spool_limit *
                       std::sqrt(std::max(m.supply_pressure - m.tank_pressure, 0.0)) /
                       std::min(m.piston_area, m.annulus_area);
  max_step_ = o.max_position_step < 0.0 ? 1.25 * v_max * dt_ : o.max_position_step;
  spool_open_ = o.frozen_spool_open < 0.0 ? 0.02 * m.valve.spool_limit : o.frozen_spool_open;
}

Runtime Runtime::Load(const std::string& file, const std::string& use,
                      const RuntimeOptions& options) {
  const Json j = LoadJsonFile(file);
  if (!j.is_object() || j.value("schema", "") != "hydtune.controller/1")
    throw InputError(file + ": key 'schema': expected \"hydtune.controller/1\"");
  ObjectReader root(j, file, "");
  CheckOptions(options);
  Runtime r;
  r.o_ = options;
  r.dt_ = 1.0 / root.Positive("sample_rate", Dimension::kCyclicFrequency);
  r.BuildPrefilter(options.prefilter_bandwidth, options.prefilter_order);
  r.LoadLaw(file, root, use);
  r.SetFaultThresholds(options);
  r.safe_u_ = ReadSafeState(root, r.model_, r.null_command_, &r.safe_null_);
  r.ReadValveSignal(root);
  r.Reset();
  return r;
}

void Runtime::ReadValveSignal(ObjectReader& root) {
  std::optional<ObjectReader> o = root.OptionalObject("valve_signal");
  if (!o) return;
  const ValveSignal v = hydtune::ReadValveSignal(*o);
  o->Finish();
  if (v.unit == SignalUnit::kNone)
    o->Fail("rated_signal", "missing: expected the valve's rated signal (a current or a voltage, "
                            "e.g. \"10 mA\" or \"10 V\") and rated_opening, or no "
                            "\"valve_signal\" at all");
  rated_signal_ = v.rated_signal;
  rated_opening_ = v.rated_opening;
  signal_unit_ = v.unit;
  // The spool limit's signal: exactly rated_signal when the limit is the rated opening.
  signal_limit_ = model_.valve.spool_limit / v.rated_opening * v.rated_signal;
}

double Runtime::CommandSignal(double u) const noexcept {
  if (signal_unit_ == SignalUnit::kNone) return std::numeric_limits<double>::quiet_NaN();
  return std::clamp(u / rated_opening_ * rated_signal_, -signal_limit_, signal_limit_);
}

void Runtime::Reset() noexcept {
  law_->Reset();
  last_u_ = null_command_;
  primed_ = false;
  have_x_ = frozen_ = have_t_ = false;
  same_x_ = 0;
}

std::string FaultNames(unsigned faults) {
  static const char* const kNames[] = {"nonfinite",      "out_of_range",    "bad_command",
                                       "position_jump",  "frozen_position", "supply_loss",
                                       "missing_channel"};
  std::string out;
  for (unsigned i = 0; i < std::size(kNames); ++i)
    if (faults & (1u << i)) {
      if (!out.empty()) out += ',';
      out += kNames[i];
    }
  return out;
}

double Runtime::Interval(double t0, double t, double max_periods) const noexcept {
  if (!std::isfinite(t)) return dt_;
  const double e = t - t0;
  if (!(e > 0.0) || std::fabs(e - dt_) <= 1e-6 * dt_) return dt_;
  return std::fmin(e, max_periods * dt_);
}

unsigned Runtime::SensorFaults(const RigMeasurement& m, double t) noexcept {
  unsigned f = kFaultNone;
  if (o_.min_supply_fraction > 0.0 && m.ps < o_.min_supply_fraction * model_.supply_pressure)
    f |= kFaultSupplyLoss;
  const double since = have_x_ ? Interval(last_x_t_, t, HUGE_VAL) : dt_;
  if (have_x_ && max_step_ > 0.0 && std::fabs(m.x - last_x_) > max_step_ * (since / dt_)) {
    f |= kFaultPositionJump;  // not accepted: the next sample is compared with the last good x
  } else {
    const bool open = std::fabs(m.xv - null_) > spool_open_;
    same_x_ = (have_x_ && m.x == last_x_ && open) ? same_x_ + 1 : 0;
    if (o_.frozen_samples > 0 && same_x_ >= o_.frozen_samples) frozen_ = true;
    last_x_ = m.x;
    last_x_t_ = t;
    have_x_ = true;
  }
  if (frozen_) f |= kFaultFrozenPosition;
  return f;
}

void Runtime::Start(const RigMeasurement& m) noexcept {
  Reset();
  if (Check(m, SignalSample{}) != kFaultNone) return;  // nothing trustworthy to start from
  RestPrefilter(m.x);
  last_u_ = SaturateCommand(model_, m.xv);
}

void Runtime::RestPrefilter(double x) noexcept {
  s_.fill(0.0);
  s_[n_] = x;
  held_ = x;
  primed_ = true;
}

unsigned Runtime::Check(const RigMeasurement& m, const SignalSample& ref) const noexcept {
  unsigned faults = kFaultNone;
  const bool four_way = model_.configuration == Configuration::kFourWay;
  // The pressures this rig's law reads: p_c, or p_a and p_b.
  const double p1 = four_way ? m.pa : m.pc, p2 = four_way ? m.pb : m.pc;
  const double vals[] = {m.x, p1, p2, m.ps, m.xv};
  for (double v : vals)
    if (!std::isfinite(v)) faults |= kFaultNonFinite;
  for (double v : ref)
    if (!std::isfinite(v)) faults |= kFaultNonFinite;
  const bool other_given =
      four_way ? std::isfinite(m.pc) : std::isfinite(m.pa) || std::isfinite(m.pb);
  if ((std::isnan(p1) || std::isnan(p2)) && other_given) faults |= kFaultMissingChannel;
  auto pressure_ok = [&](double p) {
    return p > model_.cavitation_pressure && p < 2.0 * model_.supply_pressure;
  };
  const double ext = m.x - model_.retracted_length;
  if (!faults && (!(ext > 0.0 && ext < model_.stroke) ||
                  !(m.ps > 0.0 && m.ps < 2.0 * model_.supply_pressure) || !pressure_ok(p1) ||
                  !pressure_ok(p2)))
    faults |= kFaultOutOfRange;
  return faults;
}

Command Runtime::Step(double t, const RigMeasurement& m, const SignalSample& ref) noexcept {
  Command c;
  const double elapsed = have_t_ ? Interval(last_t_, t, kMaxElapsedPeriods) : dt_;
  if (std::isfinite(t)) last_t_ = t, have_t_ = true;
  c.faults = Check(m, ref);
  if (!c.faults) c.faults |= SensorFaults(m, t);
  double u = safe_u_;
  bool stepped = false, replaced = false;
  if (!c.faults) {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    const bool four_way = model_.configuration == Configuration::kFourWay;
    u = law_->Step(t,
                   four_way ? Measurement{m.x, nan, nan, m.ps, m.xv, nan, m.pa, m.pb}
                            : Measurement{m.x, nan, m.pc, m.ps, m.xv, nan},
                   ref, elapsed);
    stepped = true;
    if (!std::isfinite(u)) {
      c.faults |= kFaultBadCommand;
      u = safe_u_;
      replaced = true;
    }
  }
  u = SaturateCommand(model_, u);
  const double law_u = u;
  // Rate-limited from the last command: after Reset the safe null, after Start the measured
  // spool (bumpless either way).
  if (o_.rate_limit > 0.0) {
    const double du = o_.rate_limit * elapsed;
    u = std::fmin(std::fmax(u, last_u_ - du), last_u_ + du);
  }
  if (stepped && (replaced || u != law_u)) law_->CommandApplied(u);
  last_u_ = u;
  c.u = u;
  return c;
}

Command Runtime::StepSetpoint(double t, const RigMeasurement& m, double setpoint) noexcept {
  SignalSample& ref = ref_;
  ref.fill(0.0);
  if (std::isfinite(setpoint)) {
    if (!primed_) RestPrefilter(setpoint);
    ref[0] = s_[n_];
    for (int k = 1; k < kSignalOrder; ++k)
      for (int i = n_ - k; i < n_; ++i) ref[k] += out_[k][i] * s_[i];
  } else {
    ref[0] = setpoint;  // a bad set-point is a bad reference: Step's safe null and fault flag
  }
  const Command c = Step(t, m, ref);
  if (c.faults != kFaultNone) return c;
  // The new set-point enters through the first gap, then one exact sample of the filter.
  s_[0] += setpoint - held_;
  held_ = setpoint;
  std::array<double, kMaxOrder + 1> next{};
  for (int i = 0; i <= n_; ++i)
    for (int j = 0; j <= i; ++j) next[i] += phi_[i * (kMaxOrder + 1) + j] * s_[j];
  s_ = next;
  return c;
}

double Runtime::ReadSafeState(ObjectReader& root, const PlantParams<double>& model,
                              double null, bool* is_null) {
  *is_null = true;
  std::optional<ObjectReader> s = root.OptionalObject("safe_state");
  if (!s) return null;
  const std::string mode = s->Choice("mode", {"null", "spool"}, "null");
  double u = null;
  if (mode == "spool") {
    u = s->Number("spool", Dimension::kLength);
    const double limit = model.valve.spool_limit;
    if (!(std::fabs(u) <= limit))
      throw InputError(root.file() + ": key '" + s->KeyPath("spool") + "': " + ShortNumber(4, u) +
                       " m is outside the spool limit +-" + ShortNumber(4, limit) + " m");
    *is_null = false;
  } else if (s->Has("spool")) {
    throw InputError(root.file() + ": key '" + s->KeyPath("spool") +
                     "': a fail-safe spool command needs \"mode\": \"spool\"");
  }
  s->Finish();
  return u;
}

}  // namespace hydtune::deploy
