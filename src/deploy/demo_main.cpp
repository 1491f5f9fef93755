// hydtune_deploy_demo: the deploy runtime in a closed loop, as a rig would run it. Loads
// CONTROLLER.json through deploy::Runtime, starts bumplessly from the rig at rest, and feeds a
// set-point stream (steps) through StepSetpoint; the "rig" is a plant file simulated with RK4
// under the held command (either configuration: a four_way rig measures p_a and p_b in place
// of p_c), by default with a rig's sensor noise (x 1 um, each pressure 10 kPa, x_v 0.1 um;
// --noise scales it, 0 = none) and a 0.5 ms valve delay the law does not know
// (--delay). Prints per-step settling and overshoot, faults, and the median Step time.
// InputError -> exit 2, a rig leaving its domain -> exit 3 with the time.
#include <CLI/CLI.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <vector>

#include "core/errors.h"
#include "core/valve_delay.h"
#include "io/plant_config.h"
#include "deploy/runtime.h"
#include "hydtune/configuration.h"
#include "hydtune/rk.h"

namespace {

// The simulated rig of a configuration: its state, rest, vector field, domain and sensors.
template <class Y>
struct Rig;
template <>
struct Rig<hydtune::State<double>> : hydtune::ThreeWayPlant {
  // Noise draws in the order x, p_c, p_s, x_v.
  template <class N>
  static hydtune::deploy::RigMeasurement Measure(const hydtune::State<double>& y, double ps,
                                                 double k, N&& n) {
    const double x = y[kPosition] + k * 1e-6 * n(), pc = y[hydtune::kPc] + k * 1e4 * n();
    const double s = ps + k * 1e4 * n();
    return {x, pc, s, y[kSpool] + k * 1e-7 * n()};
  }
};
template <>
struct Rig<hydtune::FourWayState<double>> : hydtune::FourWayPlant {
  template <class N>
  static hydtune::deploy::RigMeasurement Measure(const hydtune::FourWayState<double>& y,
                                                 double ps, double k, N&& n) {
    hydtune::deploy::RigMeasurement m;
    m.x = y[kPosition] + k * 1e-6 * n();
    m.pc = std::numeric_limits<double>::quiet_NaN();
    m.pa = y[hydtune::kPa] + k * 1e4 * n();
    m.pb = y[hydtune::kPb] + k * 1e4 * n();
    m.ps = ps + k * 1e4 * n();
    m.xv = y[kSpool] + k * 1e-7 * n();
    return m;
  }
};

struct Args {
  std::string controller, plant, use = "controller";
  double rate_limit = 0.0, start = 0.10;
  double noise = 1.0;     // scale of the rig's sensor noise (0: exact sensors)
  double delay = 5e-4;    // valve delay [s] the law does not model
  unsigned long long seed = 1;
  std::vector<double> steps = {0.15, 0.12};  // set-points [m extension], 1.5 s each
};

template <class Y>
int RunOn(const Args& a, hydtune::deploy::Runtime& rt, const hydtune::PlantParams<double>& p) {
  using namespace hydtune;
  using R = Rig<Y>;
  const double L = p.retracted_length, dt = rt.sample_period(), ps = p.supply_pressure;
  if (!(a.start > 0.0 && a.start < p.stroke))
    throw InputError("--start: " + std::to_string(a.start) + " m lies outside the stroke (0, " +
                     std::to_string(p.stroke) + ") of " + a.plant);
  for (double e : a.steps)
    if (!(e > 0.0 && e < p.stroke))
      throw InputError("--steps: " + std::to_string(e) + " m lies outside the stroke (0, " +
                       std::to_string(p.stroke) + ") of " + a.plant);
  if (!(std::isfinite(a.noise) && a.noise >= 0.0 && a.noise <= 1e3))
    throw InputError("--noise: expected a scale from 0 to 1000, got " + std::to_string(a.noise));
  if (!(std::isfinite(a.delay) && a.delay >= 0.0 && a.delay <= 0.1))
    throw InputError("--delay: expected 0 to 0.1 s, got " + std::to_string(a.delay));
  Y y = R::Rest(p, L + a.start, ps);
  // What a rig measures: no velocities (the law's observer estimates them), with noise.
  std::mt19937_64 rng(a.seed);
  std::normal_distribution<double> n01;
  auto measure = [&] { return R::Measure(y, ps, a.noise, [&] { return n01(rng); }); };
  // The valve sees each command `delay` later, as in SimulateRun; until then, the spool's.
  ValveDelay valve(a.delay, y[R::kSpool]);
  rt.Start(measure());
  std::printf("%s (%s) on %s: %.0f Hz, start at rest at %.3f m, safe null %.4g m, sensor noise "
              "x%g, valve delay %.3g ms\n",
              a.controller.c_str(), a.use.c_str(), a.plant.c_str(), 1.0 / dt, a.start,
              rt.safe_command(), a.noise, 1e3 * a.delay);
  std::printf("%10s %10s %14s %14s %12s\n", "set-point", "from [s]", "settle 0.1mm [s]",
              "overshoot [mm]", "final [um]");
  const long per = std::lround(1.5 / dt);
  std::vector<double> step_ns;
  long faults = 0;
  double max_du = 0.0, last_u = y[R::kSpool];
  double from = a.start;
  for (std::size_t s = 0; s < a.steps.size(); ++s) {
    const double sp = a.steps[s], t0 = s * per * dt;
    double settle = -1.0, over = 0.0;
    for (long k = 0; k < per; ++k) {
      const double t = t0 + k * dt;
      const deploy::RigMeasurement m = measure();
      const auto c0 = std::chrono::steady_clock::now();
      const deploy::Command c = rt.StepSetpoint(t, m, L + sp);
      step_ns.push_back(std::chrono::duration<double, std::nano>(std::chrono::steady_clock::now() - c0).count());
      if (c.faults) ++faults;
      max_du = std::max(max_du, std::abs(c.u - last_u));
      last_u = c.u;
      valve.Sample(t, t + dt, dt, SaturateCommand(p, c.u), [&](double ta, double tb, double u) {
        auto f = [&](double, const Y& x) { return R::Rate(p, x, u, ps); };
        y = Rk4Integrate(f, ta, tb, y, 10);
      });
      if (R::Domain(p, y) != DomainStatus::kOk)
        throw NumericalError(
            std::string("rig left its domain: ") + DomainStatusName(R::Domain(p, y)), t + dt);
      const double e = y[R::kPosition] - (L + sp);
      over = std::max(over, (sp > from ? e : -e));
      if (std::abs(e) > 1e-4) settle = -1.0;
      else if (settle < 0.0) settle = t + dt - t0;
    }
    std::printf("%10.3f %10.2f %14s %14.3f %12.3f\n", sp, t0,
                settle < 0.0 ? "never" : std::to_string(settle).substr(0, 6).c_str(),
                1e3 * std::max(over, 0.0), 1e6 * (y[R::kPosition] - (L + sp)));
    from = sp;
  }
  std::nth_element(step_ns.begin(), step_ns.begin() + step_ns.size() / 2, step_ns.end());
  std::printf("faults %ld, largest command change per sample %.3g mm, median StepSetpoint %.0f ns\n",
              faults, 1e3 * max_du, step_ns[step_ns.size() / 2]);
  return 0;
}

int Run(const Args& a) {
  using namespace hydtune;
  deploy::RuntimeOptions o;
  o.rate_limit = a.rate_limit;
  deploy::Runtime rt = deploy::Runtime::Load(a.controller, a.use, o);
  const PlantParams<double> p = LoadPlantFile(a.plant).params;
  if (p.configuration != rt.configuration())
    throw InputError(a.plant + ": key 'configuration': \"" + ConfigurationName(p.configuration) +
                     "\", but " + a.controller + " runs a \"" +
                     ConfigurationName(rt.configuration()) + "\" rig");
  if (p.configuration == Configuration::kFourWay) return RunOn<FourWayState<double>>(a, rt, p);
  return RunOn<State<double>>(a, rt, p);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"hydtune_deploy_demo: the deploy runtime in a closed loop on a simulated rig"};
  Args a;
  app.add_option("controller", a.controller, "CONTROLLER.json (hydtune.controller/1)")->required();
  app.add_option("plant", a.plant, "the rig: a plant file (hydtune.plant/1)")->required();
  app.add_option("--use", a.use, "controller | baseline | pd_baseline")
      ->check(CLI::IsMember({"controller", "baseline", "pd_baseline"}));
  app.add_option("--rate-limit", a.rate_limit, "command rate limit [m/s] (0: none)")->check(CLI::NonNegativeNumber);
  app.add_option("--start", a.start, "start at rest at this extension [m]");
  app.add_option("--steps", a.steps, "set-points [m extension], 1.5 s each");
  app.add_option("--noise", a.noise, "sensor noise scale: 1 = x 1 um, p 10 kPa, x_v 0.1 um (default); 0 = none");
  app.add_option("--delay", a.delay, "valve delay the law does not model [s] (default 0.5e-3)");
  app.add_option("--seed", a.seed, "seed of the sensor noise");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : hydtune::kExitInputError;
  }
  try {
    return Run(a);
  } catch (const hydtune::InputError& e) {
    std::fprintf(stderr, "hydtune_deploy_demo: error: %s\n", e.what());
    return hydtune::kExitInputError;
  } catch (const hydtune::NumericalError& e) {
    std::fprintf(stderr, "hydtune_deploy_demo: numerical failure: %s\n", e.what());
    return hydtune::kExitNumericalError;
  }
}
