// The simulator's rig effects between the controller's computer and the plant
// (docs/model.md#rig-effects): the actual sample instants under sampling jitter, the valve's
// command deadband and backlash on the held command, and the supply's sag. Each is inactive at
// its default (no jitter, no deadband or backlash, no droop), and then SimulateRun's values are
// those it computed before the effect existed, bit for bit.
#pragma once

#include <cstdint>
#include <memory>
#include <random>

#include "core/signals.h"
#include "hydtune/four_way.h"
#include "hydtune/plant.h"

namespace hydtune {

// Sampling jitter: sample i > 0 is taken at i dt + delta_i, delta_i uniform in
// [-amplitude, amplitude]; sample 0 is taken at 0 and the run ends at n dt.
struct JitterConfig {
  double amplitude = 0.0;            // [s], below dt / 2 (the samples keep their order); 0: none
  bool measured_timestamps = false;  // the controller is told the actual t and interval
  bool active() const { return amplitude > 0.0; }
};

// One sample's instants: when it is taken and when the next is, and what the controller is
// told (the nominal t and dt, or with measured timestamps the actual ones).
struct SampleTimes {
  double actual, next, controller_t, controller_dt;
};

// The sample instants of a run of n samples of period dt. The offsets come from their own
// generator, seeded from the run's seed only (SplitMix64 of it and a constant of its own), so
// jitter leaves the sensor noise's stream, and a run without jitter, as they were.
class SampleClock {
 public:
  SampleClock(const JitterConfig& j, double dt, long n, std::uint64_t seed)
      : j_(j), dt_(dt), n_(n), rng_(Mix(seed ^ 0x6a69747465722121ULL)) {
    next_ = Instant(1);
  }
  // Sample i's instants; called once per sample, in order.
  SampleTimes At(long i) {
    const double nominal = static_cast<double>(i) * dt_;
    if (!j_.active()) return {nominal, static_cast<double>(i + 1) * dt_, nominal, dt_};
    const double actual = i == 0 ? 0.0 : next_;
    if (i > 0) next_ = Instant(i + 1);
    const double interval = i == 0 ? dt_ : actual - previous_;
    previous_ = actual;
    if (j_.measured_timestamps) return {actual, next_, actual, interval};
    return {actual, next_, nominal, dt_};
  }

 private:
  static std::uint64_t Mix(std::uint64_t z) {  // SplitMix64
    z += 0x9e3779b97f4a7c15ULL;
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
  }
  // Sample k's actual instant (k = n: the run's end, n dt).
  double Instant(long k) {
    const double nominal = static_cast<double>(k) * dt_;
    if (!j_.active() || k >= n_) return nominal;
    const double u = static_cast<double>(rng_() >> 11) * 0x1.0p-53;  // [0, 1), portable
    return nominal + j_.amplitude * (2.0 * u - 1.0);
  }
  JitterConfig j_;
  double dt_;
  long n_;
  std::mt19937_64 rng_;
  double next_ = 0.0, previous_ = 0.0;
};

// The valve's input from the held command: deadband (eq. V1), then backlash (eq. V2), whose
// output starts at 0 (the spool's input centred). Applied piece by piece to the
// piecewise-constant command, which makes both maps exact.
class ValveInput {
 public:
  explicit ValveInput(const ValveParams<double>& v)
      : v_(v),
        active_(v.deadband_positive != 0.0 || v.deadband_negative != 0.0 || v.backlash != 0.0) {}
  double operator()(double u) {
    if (!active_) return u;
    const double d = ValveDeadband(v_, u);
    out_ = v_.backlash != 0.0 ? ValveBacklash(v_, d, out_) : d;
    return out_;
  }

 private:
  ValveParams<double> v_;
  bool active_;
  double out_ = 0.0;
};

// The supply pressure the plant sees: the set p_s(t) less the sag s, held over each sample
// (eq. S2). Without droop the set signal itself.
class SuppliedPressure final : public Signal {
 public:
  SuppliedPressure(const PlantParams<double>& p, std::shared_ptr<const Signal> set)
      : p_(p), set_(std::move(set)) {}
  bool active() const { return p_.supply_droop != 0.0; }
  // The signal an integrator reads: this one with droop, else the set one (the same calls).
  const Signal& supply() const { return active() ? *this : *set_; }
  SignalSample Eval(double t) const override {
    SignalSample s = set_->Eval(t);
    s[0] -= sag_;
    return s;
  }
  double Value(double t) const override { return set_->Value(t) - sag_; }
  std::unique_ptr<Signal> Clone() const override {
    return std::make_unique<SuppliedPressure>(*this);
  }
  // After a sample of length h whose supply delivered q_s [m^3/s] at its start.
  void Advance(double q_s, double h) {
    if (active()) sag_ = SupplySagStep(p_, sag_, q_s, h);
  }
  double sag() const { return sag_; }

 private:
  PlantParams<double> p_;
  std::shared_ptr<const Signal> set_;
  double sag_ = 0.0;  // [Pa]; the supply starts at its set pressure
};

inline double DeliveredFlow(const PlantParams<double>& p, const State<double>& y, double ps) {
  return SupplyFlow(p, y, ps);
}
inline double DeliveredFlow(const PlantParams<double>& p, const FourWayState<double>& y,
                            double ps) {
  return FourWaySupplyFlow(p, y, ps);
}

}  // namespace hydtune
