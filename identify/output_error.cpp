#include "identify/output_error.h"

#include <algorithm>
#include <array>
#include <cmath>

#include "hydtune/four_way.h"
#include "hydtune/rk.h"
#include "identify/multiple_shooting.h"
#include "identify/score_test.h"

namespace hydtune {
namespace {

// Lagrange interpolation on [t_k, t_k+1] through the samples k-1..k+2 at their actual times
// (irregular sampling), falling back to fewer points at the ends of a record.
class Cubic {
 public:
  Cubic(const std::vector<double>& t, std::size_t k) : t_(t) {
    lo_ = k > 0 ? k - 1 : k;
    hi_ = std::min(k + 2, t.size() - 1);
  }
  double operator()(const std::vector<double>& y, double t) const {
    double sum = 0.0;
    for (std::size_t i = lo_; i <= hi_; ++i) {
      double w = 1.0;
      for (std::size_t j = lo_; j <= hi_; ++j)
        if (j != i) w *= (t - t_[j]) / (t_[i] - t_[j]);
      sum += w * y[i];
    }
    return sum;
  }

 private:
  const std::vector<double>& t_;
  std::size_t lo_, hi_;
};

// What the piston's configuration sets: its states and channels (multiple_shooting.h).
// Three-way: states (x, x', p_c), channels x and p_c.
template <Configuration C>
struct PistonLayout {
  static constexpr int kStates = 3, kChannels = 2;
  static constexpr std::array<int, 3> kChannelOf = {0, 0, 1};
  static constexpr std::array<bool, 3> kDerivative = {false, true, false};
  static constexpr std::array<int, 2> kMeasuredState = {0, 2};
  static constexpr std::array<double, 2> kSigmaFloor = {1e-9, 1.0}, kRmsFloor = {1e-12, 1e-6};
  static constexpr const char* kChannelNames = "x, pc";
  static constexpr int kPcChannel = 1;
};
// Four-way: states (x, x', p_a, p_b), channels x, p_a and p_b.
template <>
struct PistonLayout<Configuration::kFourWay> {
  static constexpr int kStates = 4, kChannels = 3;
  static constexpr std::array<int, 4> kChannelOf = {0, 0, 1, 2};
  static constexpr std::array<bool, 4> kDerivative = {false, true, false, false};
  static constexpr std::array<int, 3> kMeasuredState = {0, 2, 3};
  static constexpr std::array<double, 3> kSigmaFloor = {1e-9, 1.0, 1.0},
                                         kRmsFloor = {1e-12, 1e-6, 1e-6};
  static constexpr const char* kChannelNames = "x, pa, pb";
  static constexpr int kPcChannel = -1;  // p_a, p_b: no sensor bias in the fit
};

// The piston of either configuration, driven by the measured x_v and p_s.
template <Configuration C>
struct PistonModel : PistonLayout<C> {
  static constexpr bool kFourWay = C == Configuration::kFourWay;
  using Layout = PistonLayout<C>;
  static constexpr int kStride = 10;
  static constexpr double kSgWindow = 0.015;
  static constexpr bool kParametersFirst = true;
  static constexpr const char* kStage = "output error";
  static constexpr const char* kTooShort =
      "identify: the logs are too short for the output-error fit";
  static constexpr const char* kFailed = "identify: the output-error fit failed: ";

  static const std::vector<double>& Measured(const FitRecord& r, int channel) {
    if constexpr (kFourWay) return channel == 0 ? r.x : channel == 1 ? r.pa : r.pb;
    else return channel == 0 ? r.x : r.pc;
  }
  static double Rate(const PlantParams<double>& start, double mean_x) {
    if constexpr (kFourWay) return FourWayHydraulicNaturalFrequency(start, mean_x);
    else return HydraulicNaturalFrequency(start, mean_x);
  }
  // Eq. (6) needs x > L; the four-way rod-side volume (F3) also x < L + stroke + V_b0 / a.
  template <class T>
  static bool InDomain(const std::array<T, Layout::kStates>& y, const PlantParams<double>& base) {
    using std::isfinite;
    bool ok = y[0] > T(base.retracted_length);
    if constexpr (kFourWay)
      ok = ok && y[0] < T(base.retracted_length + base.stroke +
                          base.dead_volume_b / base.annulus_area);
    for (const T& v : y) ok = ok && isfinite(v);
    return ok;
  }
  template <class T>
  static std::array<T, Layout::kStates> Step(const PlantParams<T>& P,
                                             const shooting::Drive<T>& drive,
                                             const PlantParams<double>& base, int substeps,
                                             const FitRecord& rec, std::size_t k,
                                             const std::array<T, Layout::kStates>& y) {
    const double t0 = rec.t[k], t1 = rec.t[k + 1];
    // The measured spool and supply drive eqs. (1)-(3) and (6) (four-way: (F1)-(F6)).
    // Interpolated by a cubic through samples k-1..k+2: linear interpolation of a 40-70 Hz
    // dither leaves a systematic ~1 um spool error at mid-interval, which biased beta by 0.4 %
    // on noise-free data. The supply that drives is the measured one less its sensor's bias.
    const Cubic cu(rec.t, k);
    auto f = [&](double t, const std::array<T, Layout::kStates>& s) {
      const T xv = T(cu(rec.xv, t));
      const T ps = T(cu(rec.ps, t)) - drive.bias.ps;
      if constexpr (kFourWay)
        return std::array<T, 4>{
            s[1], LoadAcceleration(P, s[0], s[1], FourWayForce(P, s[2], s[3])),
            PressureRateA(P, s[0], s[1], s[2], s[3], xv, ps),
            PressureRateB(P, s[0], s[1], s[2], s[3], xv, ps)};
      else
        return std::array<T, 3>{s[1], Acceleration(P, s[0], s[1], s[2], ps),
                                PressureRate(P, s[0], s[1], s[2], xv, ps)};
    };
    return Rk4Integrate(f, t0, t1, y, substeps);
  }
};

template <Configuration C>
OutputErrorResult PistonFit(const std::vector<FitRecord>& records,
                            const PlantParams<double>& start, const SensorBias<double>& bias,
                            const std::vector<ParamId>& free, const OutputErrorOptions& options) {
  using Model = PistonModel<C>;
  shooting::Fit<Model> fit;
  OutputErrorResult out = shooting::ShootingFit(records, start, bias, free, options, &fit);
  out.scores = shooting::ScoreTests(
      records, fit, options.score_candidates, options.score_bandwidth_s);
  for (ScoreTest& s : out.scores) s.channel = Model::kChannelNames;
  DifferenceNoise ps_noise;
  for (const FitRecord& r : records) ps_noise.Add(r.ps);
  shooting::SupplyNoiseResponse(records, fit, ps_noise.Sigma(), options.supply_noise_seed, &out);
  const auto& ss = fit.shared.state_scale;
  for (std::size_t i = 0; i < fit.segs.size(); ++i) {
    if (i == 0 || fit.segs[i].record != fit.segs[i - 1].record) {
      const double* st = fit.states[fit.segs[i].state];
      std::array<double, 4> first{NAN, NAN, NAN, NAN};
      for (int j = 0; j < Model::kStates; ++j) first[j] = st[j] * ss[j];
      out.first_states.push_back(first);
    }
  }
  return out;
}

}  // namespace

OutputErrorResult OutputErrorFit(const std::vector<FitRecord>& records,
                                 const PlantParams<double>& start,
                                 const std::vector<ParamId>& free,
                                 const OutputErrorOptions& options,
                                 const SensorBias<double>& start_bias) {
  if (start.configuration == Configuration::kFourWay)
    return PistonFit<Configuration::kFourWay>(records, start, start_bias, free, options);
  return PistonFit<Configuration::kThreeWay>(records, start, start_bias, free, options);
}

}  // namespace hydtune
