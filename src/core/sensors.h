// Sensors: each channel adds a bias and seeded Gaussian noise and rounds to a quantisation step. Velocities
// are either sensed (true value + noise), estimated from the sensed position by an alpha-beta
// filter or a backward difference at the sample rate, or not provided ("none": NaN, as on a
// rig that measures only x, p_c, p_s and x_v).
#pragma once

#include <cstdint>
#include <optional>
#include <random>
#include <string>

#include "core/controller.h"
#include "core/rate_estimator.h"
#include "hydtune/four_way.h"
#include "hydtune/plant.h"

namespace hydtune {

struct ChannelConfig {
  double noise = 0.0;         // standard deviation, channel units (SI)
  double quantization = 0.0;  // step, channel units (SI); 0 = none
  double bias = 0.0;          // constant offset, channel units (SI): measured = true + bias + noise
};

struct VelocityConfig {
  std::string source = "true";  // "true" | "alpha_beta" | "difference" | "none"
  ChannelConfig channel;         // for "true"
  double alpha = 0.5;            // alpha-beta filter gains (0 < alpha < 1, 0 < beta < 4 - 2 alpha)
  double beta = 0.1;
};

struct SensorsConfig {
  ChannelConfig x, pc, ps, xv;
  // A four-way plant's chamber channels; each unset one is the pc channel's config.
  std::optional<ChannelConfig> pa, pb;
  VelocityConfig v, xv_dot;
  const ChannelConfig& PaChannel() const { return pa ? *pa : pc; }
  const ChannelConfig& PbChannel() const { return pb ? *pb : pc; }
  bool any() const;  // any noise, quantisation or estimation: write <run>_measured.csv
};

// The optional channels (Channel bits, controller.h) these sensors provide: those whose source
// is not "none".
unsigned ProvidedChannels(const SensorsConfig& c);

// What a rig measures, as the output-feedback requirements state it: noise (one-sample standard
// deviations) x 1 um, p_c 10 kPa, x_v 0.1 um; no velocity channels (v, x_v' "none").
SensorsConfig RigSensors();
// Refuses, before a run, a controller that reads a channel these sensors do not provide:
// NumericalError at t = 0 naming the channel, the sensors key and the remedy.
void RequireSensorChannels(const Controller& controller, const SensorsConfig& c);

class Sensors {
 public:
  Sensors(const SensorsConfig& c, std::uint64_t seed);
  // Samples the true state at a sample instant; dt is the sample period.
  Measurement Measure(const State<double>& s, double ps, double dt);
  // A four-way plant's state: p_a and p_b through their own channels (PaChannel, PbChannel: the
  // pc channel's unless set; the pc of the result is NaN).
  Measurement Measure(const FourWayState<double>& s, double ps, double dt);

 private:
  double Channel(const ChannelConfig& c, double v);
  double Velocity(const VelocityConfig& c, double true_value, double measured_pos, double dt,
                  RateEstimator& est);
  SensorsConfig c_;
  // !c_.any(): each channel returns its true value (v + 0 * noise), so Measure skips the draws
  // and only counts them, and makes them up before the first measurement that needs one.
  bool exact_;
  std::uint64_t skipped_draws_ = 0;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  RateEstimator v_est_, xvd_est_;  // start from the first measurement, at rest
};

}  // namespace hydtune
