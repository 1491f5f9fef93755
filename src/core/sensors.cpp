#include "core/sensors.h"

#include <cmath>

namespace hydtune {
namespace {

ChannelConfig ChannelFromJson(ObjectReader r, Dimension dim) {
  ChannelConfig c;
  c.noise = r.NonNegative("noise", dim, 0.0);
  c.quantization = r.NonNegative("quantization", dim, 0.0);
  r.Finish();
  return c;
}

VelocityConfig VelocityFromJson(ObjectReader r) {
  VelocityConfig c;
  c.source = r.Choice("source", {"true", "alpha_beta", "difference"}, "true");
  c.channel.noise = r.NonNegative("noise", Dimension::kVelocity, 0.0);
  c.channel.quantization = r.NonNegative("quantization", Dimension::kVelocity, 0.0);
  c.alpha = r.Number("alpha", Dimension::kDimensionless, c.alpha);
  c.beta = r.Number("beta", Dimension::kDimensionless, c.beta);
  if (!(c.alpha > 0.0 && c.alpha < 1.0)) r.Fail("alpha", "expected 0 < alpha < 1");
  if (!(c.beta > 0.0 && c.beta < 4.0 - 2.0 * c.alpha))
    r.Fail("beta", "expected 0 < beta < 4 - 2 alpha (stable alpha-beta filter)");
  r.Finish();
  return c;
}

bool AnyChannel(const ChannelConfig& c) { return c.noise > 0.0 || c.quantization > 0.0; }

}  // namespace

bool SensorsConfig::any() const {
  return AnyChannel(x) || AnyChannel(pc) || AnyChannel(ps) || AnyChannel(xv) ||
         v.source != "true" || AnyChannel(v.channel) || xv_dot.source != "true" ||
         AnyChannel(xv_dot.channel);
}

SensorsConfig SensorsFromJson(ObjectReader r) {
  SensorsConfig c;
  if (auto o = r.OptionalObject("x")) c.x = ChannelFromJson(*o, Dimension::kLength);
  if (auto o = r.OptionalObject("pc")) c.pc = ChannelFromJson(*o, Dimension::kPressure);
  if (auto o = r.OptionalObject("ps")) c.ps = ChannelFromJson(*o, Dimension::kPressure);
  if (auto o = r.OptionalObject("xv")) c.xv = ChannelFromJson(*o, Dimension::kLength);
  if (auto o = r.OptionalObject("v")) c.v = VelocityFromJson(*o);
  if (auto o = r.OptionalObject("xv_dot")) c.xv_dot = VelocityFromJson(*o);
  r.Finish();
  return c;
}

Sensors::Sensors(const SensorsConfig& c, std::uint64_t seed) : c_(c), rng_(seed) {}

double Sensors::Channel(const ChannelConfig& c, double v) {
  // Draw even when noise is 0 so that enabling one channel does not shift the others' noise.
  const double n = normal_(rng_);
  double out = v + c.noise * n;
  if (c.quantization > 0.0) out = c.quantization * std::round(out / c.quantization);
  return out;
}

double Sensors::Velocity(VelocityConfig& c, double true_value, double z, double dt,
                         double& est_pos, double& est_vel, double& last_pos) {
  if (c.source == "true") return Channel(c.channel, true_value);
  if (c.source == "difference") {
    const double v = (z - last_pos) / dt;
    last_pos = z;
    return v;
  }
  // alpha-beta: predict, then correct with the residual.
  est_pos += est_vel * dt;
  const double r = z - est_pos;
  est_pos += c.alpha * r;
  est_vel += c.beta / dt * r;
  return est_vel;
}

Measurement Sensors::Measure(const State<double>& s, double ps, double dt) {
  Measurement m;
  m.x = Channel(c_.x, s[kX]);
  m.pc = Channel(c_.pc, s[kPc]);
  m.ps = Channel(c_.ps, ps);
  m.xv = Channel(c_.xv, s[kXv]);
  if (first_) {  // estimators start from the first measurement, at rest
    x_hat_ = x_last_ = m.x;
    xv_hat_ = xv_last_ = m.xv;
    v_hat_ = xvd_hat_ = 0.0;
    first_ = false;
  }
  m.v = Velocity(c_.v, s[kV], m.x, dt, x_hat_, v_hat_, x_last_);
  m.xv_dot = Velocity(c_.xv_dot, s[kXvDot], m.xv, dt, xv_hat_, xvd_hat_, xv_last_);
  return m;
}

}  // namespace hydtune
