#include "core/metrics.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace hydtune {
namespace {

// Least-squares fit of a sin(wt) + b cos(wt) + c over the window; returns phase atan2(b, a).
std::pair<double, double> FitSine(const RunTrace& tr, std::size_t col, double w, double t0,
                                  double t1) {
  double S[3][3] = {}, r[3] = {};
  for (std::size_t i = 0; i < tr.rows(); ++i) {
    const double t = tr.at(i, 0);
    if (t < t0 || t > t1) continue;
    const double f[3] = {std::sin(w * t), std::cos(w * t), 1.0};
    for (int a = 0; a < 3; ++a) {
      r[a] += f[a] * tr.at(i, col);
      for (int b = 0; b < 3; ++b) S[a][b] += f[a] * f[b];
    }
  }
  // 3x3 solve by Cramer's rule (well conditioned over whole cycles).
  auto det = [](double M[3][3]) {
    return M[0][0] * (M[1][1] * M[2][2] - M[1][2] * M[2][1]) -
           M[0][1] * (M[1][0] * M[2][2] - M[1][2] * M[2][0]) +
           M[0][2] * (M[1][0] * M[2][1] - M[1][1] * M[2][0]);
  };
  const double D = det(S);
  double coef[2];
  for (int k = 0; k < 2; ++k) {
    double M[3][3];
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) M[a][b] = b == k ? r[a] : S[a][b];
    coef[k] = det(M) / D;
  }
  return {std::atan2(coef[1], coef[0]), std::hypot(coef[0], coef[1])};
}

// The errors over the metrics window: RMS and largest tracking error, saturation, force error
// (when the controller logs force_desired) and residual motion. Returns the window's samples.
std::size_t WindowErrors(const RunTrace& tr, double spool_limit, RunMetrics* metrics) {
  RunMetrics& m = *metrics;
  const std::size_t cx = tr.Column("x"), cr = tr.Column("ref");
  double se = 0.0, sf = 0.0, xmin = INFINITY, xmax = -INFINITY;
  std::size_t count = 0, sat = 0;
  std::optional<std::size_t> cf;
  for (std::size_t c = 0; c < tr.columns.size(); ++c)
    if (tr.columns[c] == "force_desired") cf = c;
  const std::size_t cforce = tr.Column("force");
  for (std::size_t i = 0; i < tr.rows(); ++i) {
    const double t = tr.at(i, 0);
    if (t < m.window.first || t > m.window.second) continue;
    const double e = tr.at(i, cx) - tr.at(i, cr);
    se += e * e;
    m.max_error_m = std::max(m.max_error_m, std::abs(e));
    if (std::abs(tr.u_raw[i]) >= spool_limit) ++sat;
    if (cf) {
      const double ef = tr.at(i, cforce) - tr.at(i, *cf);
      sf += ef * ef;
    }
    xmin = std::min(xmin, tr.at(i, cx));
    xmax = std::max(xmax, tr.at(i, cx));
    ++count;
  }
  if (count > 0) {
    m.rms_error_m = std::sqrt(se / count);
    m.saturation_fraction = static_cast<double>(sat) / count;
    if (cf) m.force_rms_error_N = std::sqrt(sf / count);
    m.residual_motion_m = 0.5 * (xmax - xmin);
  }
  return count;
}

// The RMS tracking error over the first quarter of the run.
void EarlyError(const RunTrace& tr, double duration, RunMetrics* m) {
  const std::size_t cx = tr.Column("x"), cr = tr.Column("ref");
  double se0 = 0.0;
  std::size_t n0 = 0;
  for (std::size_t i = 0; i < tr.rows() && tr.at(i, 0) <= 0.25 * duration; ++i, ++n0)
    se0 += std::pow(tr.at(i, cx) - tr.at(i, cr), 2);
  if (n0) m->early_rms_error_m = std::sqrt(se0 / n0);
}

// An adaptive run's final estimates and their errors against the true plant.
void AdaptiveEstimates(const RunTrace& tr, const PlantParams<double>& plant, RunMetrics* metrics) {
  RunMetrics& m = *metrics;
  for (std::size_t c = 0; c < tr.columns.size(); ++c) {
    const double last = tr.at(tr.rows() - 1, c);
    if (tr.columns[c] == "theta1_hat") {
      m.theta1_final = last;
      m.theta1_error_percent = 100.0 * (last / plant.bulk_modulus - 1.0);
    } else if (tr.columns[c] == "theta2_hat") {
      m.theta2_final = last;
      m.theta2_error_percent =
          100.0 * (last / (plant.bulk_modulus * plant.flow_coefficient) - 1.0);
    }
  }
  if (m.theta1_final && m.theta2_final)
    m.c_error_percent = 100.0 * (*m.theta2_final / *m.theta1_final / plant.flow_coefficient - 1.0);
}

// A single sine's phase lag of x behind the reference and amplitude ratio over the window.
void SineResponse(const RunTrace& tr, double frequency_hz, RunMetrics* m) {
  const std::size_t cx = tr.Column("x"), cr = tr.Column("ref");
  const double w = 2.0 * std::numbers::pi * frequency_hz;
  const auto [phr, ar] = FitSine(tr, cr, w, m->window.first, m->window.second);
  const auto [phx, ax] = FitSine(tr, cx, w, m->window.first, m->window.second);
  double lag = (phr - phx) * 180.0 / std::numbers::pi;
  while (lag > 180.0) lag -= 360.0;
  while (lag <= -180.0) lag += 360.0;
  m->phase_lag_deg = lag;
  m->amplitude_ratio = ax / ar;
}

// Rise time (10 to 90 %), overshoot and settling into a 2 % band of a step.
StepMetrics StepResponse(const RunTrace& tr, double spool_limit, double sample_rate,
                         const StepSpec& step) {
  const std::size_t cx = tr.Column("x");
  StepMetrics sm{NAN, 0.0, NAN, false, false};
  const double size = step.final_value - step.initial;
  const double band = 0.02 * std::abs(size);
  double t10 = NAN, t90 = NAN, peak = 0.0, last_out = step.time;
  bool any_out = false;
  for (std::size_t i = 0; i < tr.rows(); ++i) {
    const double t = tr.at(i, 0);
    if (t < step.time) continue;
    const double prog = (tr.at(i, cx) - step.initial) / size;  // 0 -> 1
    if (std::isnan(t10) && prog >= 0.1) t10 = t;
    if (std::isnan(t90) && prog >= 0.9) t90 = t;
    if (std::isnan(t90) && std::abs(tr.u_raw[i]) >= spool_limit) sm.first_rise_saturated = true;
    peak = std::max(peak, prog - 1.0);
    if (std::abs(tr.at(i, cx) - step.final_value) > band) {
      last_out = t;
      any_out = true;
    }
  }
  const double t_end = tr.at(tr.rows() - 1, 0);
  sm.rise_time_s = t90 - t10;
  sm.overshoot_percent = 100.0 * peak;
  sm.settled = !any_out || last_out < t_end - 1e-9;
  sm.settling_time_s =
      sm.settled ? (any_out ? last_out + 1.0 / sample_rate : step.time) - step.time : NAN;
  return sm;
}

// Modelled end stops: how long the piston is past either stop (EndStopForce's contact zone).
double EndStopContact(const RunTrace& tr, const PlantParams<double>& plant, double sample_rate) {
  const std::size_t cx = tr.Column("x");
  std::size_t contact = 0;
  for (std::size_t i = 0; i < tr.rows(); ++i) {
    const double ext = tr.at(i, cx) - plant.retracted_length;
    contact += ext < plant.end_stops.cushion || ext > plant.stroke;
  }
  return static_cast<double>(contact) / sample_rate;
}

}  // namespace

RunMetrics ComputeMetrics(const std::string& name, const RunTrace& tr,
                          const PlantParams<double>& plant, const RunSettings& s,
                          std::optional<StepSpec> step) {
  const double spool_limit = plant.valve.spool_limit;
  RunMetrics m;
  m.name = name;
  m.window = s.metrics_window.value_or(std::make_pair(0.5 * s.duration, s.duration));
  const std::size_t count = WindowErrors(tr, spool_limit, &m);
  EarlyError(tr, s.duration, &m);
  AdaptiveEstimates(tr, plant, &m);
  if (auto f = s.reference->SineFrequency(); f && count > 10) SineResponse(tr, *f, &m);
  if (step) m.step = StepResponse(tr, spool_limit, s.sample_rate, *step);
  if (plant.end_stops.modelled) m.end_stop_contact_s = EndStopContact(tr, plant, s.sample_rate);
  return m;
}

}  // namespace hydtune
