// The controllers' one field list, as the plant's (hydtune/plant_fields.h): every gain and
// observer setting a ControllerConfig carries, with its file key, dimension, SI unit, bound and
// default. The controller file's reader and writer (io/controller_reader.cpp), optimize's free
// gains (tune/tune_config.cpp), GainNames/GainByName (controller_config.h) and the reports all
// walk this list, so a gain is added here (and in its config struct) and nowhere else.
//
//   VisitGains(config, v)   calls v(info, field) for every gain `config` has, in file order:
//                           the type's own, then those its options add (a PD's filter time
//                           constant with "velocity": "filter"; an observer's process
//                           intensities). `field` is a double& (const double& for a const
//                           config).
//
// A key with a dot ("observer.v_process") is "v_process" inside the "observer" object.
#pragma once

#include <string_view>
#include <type_traits>

#include "core/controller_config.h"
#include "hydtune/dimension.h"

namespace hydtune {

// What a gain must be, on its own: the reader refuses anything else, naming the key.
enum class GainBound {
  kPositive,     // finite and > 0
  kNonNegative,  // finite and >= 0
};

struct GainInfo {
  std::string_view key;   // file key: "kp", "observer.v_process"
  Dimension dimension;    // which units a file may give it in
  std::string_view unit;  // SI unit as reports print it ("" for a pure number)
  GainBound bound;
  double default_value;  // what a file that omits it gets (three-way defaults)

  // "observer" for "observer.v_process", "" for a top-level key.
  constexpr std::string_view group() const {
    const auto dot = key.find('.');
    return dot == std::string_view::npos ? std::string_view() : key.substr(0, dot);
  }
  // The key inside its group: "v_process" for "observer.v_process".
  constexpr std::string_view leaf() const {
    const auto dot = key.find('.');
    return dot == std::string_view::npos ? key : key.substr(dot + 1);
  }
};

namespace controller_fields_internal {

inline bool IsBacksteppingType(std::string_view type) {
  return type == "backstepping" || type == "adaptive_backstepping";
}

template <class C, class V>
void VisitPdGains(C& c, V& v) {
  static const PdGains d{};
  using D = Dimension;
  v(GainInfo{"kp", D::kDimensionless, "m/m", GainBound::kNonNegative, d.kp}, c.pd.kp);
  v(GainInfo{"kd", D::kTime, "s", GainBound::kNonNegative, d.kd}, c.pd.kd);
  if (c.pd.velocity == PdVelocity::kFilter)
    v(GainInfo{"velocity_filter", D::kTime, "s", GainBound::kPositive, d.velocity_filter},
      c.pd.velocity_filter);
}

template <class C, class V>
void VisitPdFfGains(C& c, V& v) {
  static const PdFfGains d{};
  using D = Dimension;
  auto& g = c.pd_ff.gains;
  constexpr auto P = GainBound::kPositive, N = GainBound::kNonNegative;
  v(GainInfo{"kp", D::kDimensionless, "1/s", N, d.kp}, g.kp);
  v(GainInfo{"kd", D::kDimensionless, "", N, d.kd}, g.kd);
  v(GainInfo{"ki", D::kDimensionless, "1/s^2", N, d.ki}, g.ki);
  v(GainInfo{"ff_velocity", D::kDimensionless, "", N, d.ff_velocity}, g.ff_velocity);
  v(GainInfo{"ff_acceleration", D::kTime, "s", N, d.ff_acceleration}, g.ff_acceleration);
  v(GainInfo{"ff_jerk", D::kDimensionless, "s^2", N, d.ff_jerk}, g.ff_jerk);
  v(GainInfo{"velocity_filter", D::kTime, "s", P, d.velocity_filter}, g.velocity_filter);
  v(GainInfo{"integral_limit", D::kVelocity, "m/s", P, d.integral_limit}, g.integral_limit);
  if (g.pressure_feedback) v(GainInfo{"kf", D::kDimensionless, "m/(s N)", N, d.kf}, g.kf);
}

template <class C, class V>
void VisitBacksteppingGains(C& c, V& v) {
  static const BacksteppingGains d{};
  static const AdaptiveConfig da{};
  using D = Dimension;
  constexpr auto P = GainBound::kPositive;
  auto& g = c.backstepping.gains;
  v(GainInfo{"k1", D::kDimensionless, "N/m", P, d.k1}, g.k1);
  v(GainInfo{"k2", D::kDimensionless, "N s/m", P, d.k2}, g.k2);
  v(GainInfo{"k3", D::kDimensionless, "1/s", P, d.k3}, g.k3);
  v(GainInfo{"k4", D::kDimensionless, "1/s", P, d.k4}, g.k4);
  v(GainInfo{"k5", D::kDimensionless, "1/s", P, d.k5}, g.k5);
  v(GainInfo{"gamma3", D::kDimensionless, "", P, d.gamma3}, g.gamma3);
  v(GainInfo{"gamma4", D::kDimensionless, "", P, d.gamma4}, g.gamma4);
  v(GainInfo{"gamma5", D::kDimensionless, "", P, d.gamma5}, g.gamma5);
  if (c.type == "adaptive_backstepping") {
    v(GainInfo{"gamma_theta1", D::kDimensionless, "", P, da.gamma_theta1}, c.adaptive.gamma_theta1);
    v(GainInfo{"gamma_theta2", D::kDimensionless, "", P, da.gamma_theta2}, c.adaptive.gamma_theta2);
  }
}

// An observer's process intensities: square roots of spectral densities (core/observer.h),
// plain SI numbers in a file.
template <class O, class V>
void VisitObserverGains(O& o, V& v) {
  static const ObserverConfig d{};
  using D = Dimension;
  constexpr auto N = GainBound::kNonNegative;
  v(GainInfo{"observer.x_process", D::kDimensionless, "m/sqrt(s)", N, d.x_process}, o.x_process);
  v(GainInfo{"observer.v_process", D::kDimensionless, "m/s/sqrt(s)", N, d.v_process}, o.v_process);
  v(GainInfo{"observer.pc_process", D::kDimensionless, "Pa/sqrt(s)", N, d.pc_process},
    o.pc_process);
  v(GainInfo{"observer.xv_process", D::kDimensionless, "m/sqrt(s)", N, d.xv_process}, o.xv_process);
  v(GainInfo{"observer.xv_dot_process", D::kDimensionless, "m/s/sqrt(s)", N, d.xv_dot_process},
    o.xv_dot_process);
  v(GainInfo{"observer.disturbance_process", D::kDimensionless, "N/sqrt(s)", N,
             d.disturbance_process},
    o.disturbance_process);
  v(GainInfo{"observer.flow_offset_process", D::kDimensionless, "m/sqrt(s)", N,
             d.flow_offset_process},
    o.flow_offset_process);
  v(GainInfo{"observer.command_offset_process", D::kDimensionless, "m/sqrt(s)", N,
             d.command_offset_process},
    o.command_offset_process);
}

}  // namespace controller_fields_internal

// C is ControllerConfig or const ControllerConfig; v(const GainInfo&, double& or const double&).
template <class C, class V>
void VisitGains(C& c, V&& v) {
  static_assert(std::is_same_v<std::remove_const_t<C>, ControllerConfig>);
  namespace in = controller_fields_internal;
  if (c.type == "pd") return in::VisitPdGains(c, v);
  if (c.type == "pd_ff") return in::VisitPdFfGains(c, v);
  if (!in::IsBacksteppingType(c.type)) return;
  in::VisitBacksteppingGains(c, v);
  if (c.backstepping.observer) in::VisitObserverGains(*c.backstepping.observer, v);
}

}  // namespace hydtune
