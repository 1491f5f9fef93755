#include "core/sensors.h"

#include <cmath>
#include <limits>

namespace hydtune {
namespace {

bool AnyChannel(const ChannelConfig& c) {
  return c.noise > 0.0 || c.quantization > 0.0 || c.bias != 0.0;
}

}  // namespace

bool SensorsConfig::any() const {
  return AnyChannel(x) || AnyChannel(pc) || AnyChannel(ps) || AnyChannel(xv) ||
         (pa && AnyChannel(*pa)) || (pb && AnyChannel(*pb)) ||
         v.source != "true" || AnyChannel(v.channel) || xv_dot.source != "true" ||
         AnyChannel(xv_dot.channel);
}

SensorsConfig RigSensors() {
  SensorsConfig s;
  s.x.noise = 1e-6;
  s.pc.noise = 1e4;
  s.xv.noise = 1e-7;
  s.v.source = "none";
  s.xv_dot.source = "none";
  return s;
}

unsigned ProvidedChannels(const SensorsConfig& c) {
  return (c.v.source == "none" ? 0u : unsigned{kChannelV}) |
         (c.xv_dot.source == "none" ? 0u : unsigned{kChannelXvDot});
}

void RequireSensorChannels(const Controller& controller, const SensorsConfig& c) {
  const unsigned missing = controller.ReadsChannels() & ~ProvidedChannels(c);
  std::string where;
  if (missing & kChannelV) where = "sensors.v.source \"none\"";
  if (missing & kChannelXvDot)
    where += std::string(where.empty() ? "" : " and ") + "sensors.xv_dot.source \"none\"";
  if (missing) RequireChannels(controller, ProvidedChannels(c), where);
}

Sensors::Sensors(const SensorsConfig& c, std::uint64_t seed)
    : c_(c), exact_(!c.any()), rng_(seed),
      v_est_(c.v.source == "alpha_beta", c.v.alpha, c.v.beta),
      xvd_est_(c.xv_dot.source == "alpha_beta", c.xv_dot.alpha, c.xv_dot.beta) {}

double Sensors::Channel(const ChannelConfig& c, double v) {
  // Draw even when noise is 0 so that enabling one channel does not shift the others' noise.
  const double n = normal_(rng_);
  // Without a bias, v + 0 would turn a -0 into +0: the sum is skipped (the same bits).
  double out = c.bias != 0.0 ? (v + c.bias) + c.noise * n : v + c.noise * n;
  if (c.quantization > 0.0) out = c.quantization * std::round(out / c.quantization);
  return out;
}

double Sensors::Velocity(const VelocityConfig& c, double true_value, double z, double dt,
                         RateEstimator& est) {
  // The estimators always see the position, so that they start from the first measurement.
  const double rate = est.Update(z, dt);
  // One draw whatever the source, so that choosing an estimate (or none) does not shift the
  // noise of every later sample under the same seed.
  const double sensed = Channel(c.channel, true_value);
  if (c.source == "none") return std::numeric_limits<double>::quiet_NaN();
  return c.source == "true" ? sensed : rate;
}

Measurement Sensors::Measure(const State<double>& s, double ps, double dt) {
  if (exact_) {
    // v + 0 * n is v bit for bit, except that -0 + 0 is +0 when n > 0: a -0 takes the long way,
    // with the noise stream where it would have been. The rate estimators' outputs are unused.
    bool negative_zero = std::signbit(ps) && ps == 0.0;
    for (const double v : s) negative_zero |= std::signbit(v) && v == 0.0;
    if (!negative_zero) {
      skipped_draws_ += 6;  // one per Channel call below
      return {s[kX], s[kV], s[kPc], ps, s[kXv], s[kXvDot]};
    }
    for (; skipped_draws_ > 0; --skipped_draws_) normal_(rng_);
  }
  Measurement m;
  m.x = Channel(c_.x, s[kX]);
  m.pc = Channel(c_.pc, s[kPc]);
  m.ps = Channel(c_.ps, ps);
  m.xv = Channel(c_.xv, s[kXv]);
  m.v = Velocity(c_.v, s[kV], m.x, dt, v_est_);
  m.xv_dot = Velocity(c_.xv_dot, s[kXvDot], m.xv, dt, xvd_est_);
  return m;
}

Measurement Sensors::Measure(const FourWayState<double>& s, double ps, double dt) {
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  Measurement m;
  m.pc = kNaN;
  if (exact_) {
    // As the three-way Measure: exact values unless a -0 needs the noise stream.
    bool negative_zero = std::signbit(ps) && ps == 0.0;
    for (const double v : s) negative_zero |= std::signbit(v) && v == 0.0;
    if (!negative_zero) {
      skipped_draws_ += 7;  // one per Channel call below
      m.x = s[kFwX];
      m.v = s[kFwV];
      m.pa = s[kPa];
      m.pb = s[kPb];
      m.ps = ps;
      m.xv = s[kFwXv];
      m.xv_dot = s[kFwXvDot];
      return m;
    }
    for (; skipped_draws_ > 0; --skipped_draws_) normal_(rng_);
  }
  m.x = Channel(c_.x, s[kFwX]);
  m.pa = Channel(c_.PaChannel(), s[kPa]);
  m.pb = Channel(c_.PbChannel(), s[kPb]);
  m.ps = Channel(c_.ps, ps);
  m.xv = Channel(c_.xv, s[kFwXv]);
  m.v = Velocity(c_.v, s[kFwV], m.x, dt, v_est_);
  m.xv_dot = Velocity(c_.xv_dot, s[kFwXvDot], m.xv, dt, xvd_est_);
  return m;
}

}  // namespace hydtune
