// Time signals with analytic derivatives: references (position), open-loop commands (spool) and
// supply pressure. The backstepping law needs the reference and its first five derivatives, so a
// step passes through a prefilter of order >= 6 (C^5).
#pragma once

#include <array>
#include <memory>
#include <optional>
#include <string>
#include <vector>


namespace hydtune {

inline constexpr int kSignalOrder = 6;
inline constexpr int kMaxPeriodRatio = 1000;  // Signal::Period: the longest P / (a term's period)                // value and derivatives 1..5
using SignalSample = std::array<double, kSignalOrder>;  // [s(t), s'(t), ..., s^(5)(t)]

class Signal {
 public:
  virtual ~Signal() = default;
  virtual SignalSample Eval(double t) const = 0;
  virtual double Value(double t) const { return Eval(t)[0]; }
  virtual std::unique_ptr<Signal> Clone() const = 0;
  // Frequency [Hz] if the signal is a single sinusoid (used for the phase-lag metric).
  virtual std::optional<double> SineFrequency() const { return std::nullopt; }
  // The smallest period P [s] with s(t + P) = s(t) for every t >= 0, if the signal is periodic:
  // a sine's 1/f; a sum's least common multiple of its terms' periods when they are
  // commensurate (multisine components whose ratios are rationals with denominators up to
  // kMaxPeriodRatio); nullopt for a constant, which has every period (IsConstant), and for
  // everything else.
  virtual std::optional<double> Period() const { return std::nullopt; }
  virtual bool IsConstant() const { return false; }
};

std::unique_ptr<Signal> MakeConstant(double value);
// offset + amplitude sin(2 pi f t + phase)
std::unique_ptr<Signal> MakeSine(double amplitude, double frequency_hz, double phase_rad,
                                 double offset);
// A step of `amplitude` at t0 through the prefilter (w/(s+w))^order: C^(order-1) at t0.
// A "step" signal's defaults and accepted orders (>= 6: C^5, as the backstepping law needs);
// the deploy runtime's set-point prefilter is the same filter.
inline constexpr double kSmoothStepBandwidth = 50.0;  // w [rad/s]
inline constexpr int kSmoothStepOrder = 7, kSmoothStepMinOrder = 6, kSmoothStepMaxOrder = 12;
std::unique_ptr<Signal> MakeSmoothStep(double t0, double amplitude, double bandwidth_rad_s,
                                       int order);
// The prefilter's step response 1 - exp(-w t) sum_{k<order} (w t)^k / k! (an Erlang
// distribution): the time from its 10 % to its 90 % [s] (order 7 at 50 rad/s: 0.133 s).
double SmoothStepRiseTime(double bandwidth_rad_s, int order);
// Values held from each t[i] to t[i+1] (zero-order hold, as a logged p_s); derivatives are 0.
std::unique_ptr<Signal> MakeHeld(std::vector<double> t, std::vector<double> values);
std::unique_ptr<Signal> MakeSum(std::vector<std::unique_ptr<Signal>> terms);
// offset + amplitude sin(phi(t)), the frequency swept linearly from f0 to f1 [Hz] over
// duration [s], then held at f1.
std::unique_ptr<Signal> MakeChirp(double amplitude, double f0_hz, double f1_hz, double duration,
                                  double offset);
// Samples (t[i], v[i]), t strictly increasing [s], through a natural spline of degree 7 with
// knots at the samples: C^6 inside [t.front(), t.back()], so derivatives 1..5 (and 6) are
// analytic and continuous; the 7th is piecewise constant. smoothing_time tau [s]:
//   0: interpolating (through every sample; end conditions f'''' = f^(5) = f^(6) = 0);
//   > 0: the smoothing spline minimising sum (v_i - f(t_i))^2 + (tau^8 / h) integral (f'''')^2
//        dt (h the mean spacing): on uniform samples a zero-phase low-pass 1 / (1 + (w tau)^8),
//        -3 dB at w = 1/tau. An interpolating spline passes the samples' noise to its
//        derivatives amplified by about (1/h)^k: give noisy (measured) columns a tau.
// Outside [t.front(), t.back()] the end values are held, with zero derivatives: derivatives
// jump there unless the samples start and end at rest. Fewer than 4 samples: the polynomial
// of degree n - 1 through them. Throws InputError unless t is strictly increasing.
std::unique_ptr<Signal> MakeSpline(std::vector<double> t, std::vector<double> values,
                                   double smoothing_time);
// The interpolating spline (MakeSpline with smoothing_time 0): the "csv" signal.
std::unique_ptr<Signal> MakeInterpolated(std::vector<double> t, std::vector<double> values);

}  // namespace hydtune
