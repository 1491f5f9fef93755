#include "tune/excite.h"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <set>

#include "core/errors.h"
#include "core/simulate.h"
#include "hydtune/configuration.h"
#include "hydtune/plant_fields.h"

namespace hydtune::tune {
namespace {

// The finite-difference step, relative to the parameter's scale. The backstepping law on its
// observer is not smooth in the plant's parameters everywhere (measured on the tuned worked
// example: steps of 1e-3 and 1e-2 gave sensitivities 2-15x off, jumps of 34 um in x for a 0.1 %
// mass change); at 1e-4, 1e-5 and 1e-6 forward and central differences agree within 0.2 %.
constexpr double kStep = 1e-5;

std::string Short(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.4g", v);
  return b;
}

RunSettings Settings(const ExciteSetup& s, const ExcitationDesign& d, double duration,
                     bool played) {
  RunSettings r;
  r.duration = duration;
  r.sample_rate = s.sample_rate;
  r.integrator = s.integrator;
  r.sensors = s.sensors;
  r.seed = s.seed;
  const double L = s.plant.retracted_length;
  if (played) {
    const PlayedExcitation p = PlayExcitation(SampleDesign(d, s.sample_rate, duration));
    std::vector<std::unique_ptr<Signal>> terms;
    terms.push_back(p.reference_ext->Clone());
    terms.push_back(MakeConstant(L));
    r.reference = MakeSum(std::move(terms));
    r.dither = p.dither;
  } else {
    r.reference = MakeFadedMultisine(d.reference, L + d.offset, d.ramp_s);
    r.dither = MakeFadedMultisine(d.dither, 0.0, d.ramp_s);
  }
  const double x0 = L + d.offset, ps = s.plant.supply_pressure;
  if (s.plant.configuration == Configuration::kFourWay)
    r.initial_four_way = FourWayEquilibrium(s.plant, x0, ps);
  else
    r.initial = Equilibrium(s.plant, x0, ps);
  return r;
}

RunTrace Simulate(const ExciteSetup& s, const PlantParams<double>& plant, const RunSettings& r) {
  const std::unique_ptr<Controller> k = MakeController(s.controller);
  return SimulateRun(plant, *k, r);
}

std::vector<std::size_t> PressureColumns(const RunTrace& tr, Configuration c) {
  if (c == Configuration::kFourWay) return {tr.Column("pa"), tr.Column("pb")};
  return {tr.Column("pc")};
}

double Rms(const std::vector<double>& e, std::size_t from, std::size_t to) {
  double acc = 0.0;
  for (std::size_t i = from; i < to; ++i) acc += e[i] * e[i];
  return to > from ? std::sqrt(acc / static_cast<double>(to - from)) : 0.0;
}

// The extremes of a run against the limits, one text per limit broken.
ExcitationCheck CheckTrace(const ExciteSetup& s, const RunTrace& tr) {
  const ExcitationLimits& l = s.limits;
  const double L = s.plant.retracted_length;
  const std::size_t cx = tr.Column("x"), cr = tr.Column("ref"), cxv = tr.Column("xv");
  const std::vector<std::size_t> cp = PressureColumns(tr, s.plant.configuration);
  ExcitationCheck c;
  c.min_extension = c.min_pressure = std::numeric_limits<double>::infinity();
  c.max_extension = c.max_pressure = -std::numeric_limits<double>::infinity();
  std::vector<double> err(tr.rows());
  for (std::size_t i = 0; i < tr.rows(); ++i) {
    const double ext = tr.at(i, cx) - L;
    c.min_extension = std::min(c.min_extension, ext);
    c.max_extension = std::max(c.max_extension, ext);
    c.max_spool = std::max({c.max_spool, std::abs(tr.u_raw[i]), std::abs(tr.at(i, cxv))});
    for (std::size_t j : cp) {
      c.min_pressure = std::min(c.min_pressure, tr.at(i, j));
      c.max_pressure = std::max(c.max_pressure, tr.at(i, j));
    }
    err[i] = tr.at(i, cx) - tr.at(i, cr);
    c.max_error = std::max(c.max_error, std::abs(err[i]));
  }
  // A run shorter than 8 rows has no quarters to compare: no growth.
  const std::size_t n = tr.rows();
  c.error_growth = n < 8 ? 0.0 : Rms(err, 3 * n / 4, n) / std::max(Rms(err, n / 4, n / 2), 1e-6);
  auto broke = [&](bool bad, const std::string& what) {
    if (bad) c.violations.push_back(what);
  };
  broke(c.min_extension < l.min_extension, "extension " + Short(c.min_extension) +
                                               " m below the limit " + Short(l.min_extension) + " m");
  broke(c.max_extension > l.max_extension, "extension " + Short(c.max_extension) +
                                               " m above the limit " + Short(l.max_extension) + " m");
  broke(c.max_spool > l.max_spool,
        "spool or command " + Short(c.max_spool) + " m beyond the limit " + Short(l.max_spool) + " m");
  broke(c.min_pressure < l.min_pressure, "pressure " + Short(c.min_pressure) +
                                             " Pa below the limit " + Short(l.min_pressure) + " Pa");
  broke(c.max_pressure > l.max_pressure, "pressure " + Short(c.max_pressure) +
                                             " Pa above the limit " + Short(l.max_pressure) + " Pa");
  broke(c.max_error > l.max_error, "tracking error " + Short(c.max_error) + " m beyond " +
                                       Short(l.max_error) + " m");
  broke(c.error_growth > l.max_error_growth,
        "tracking error growing (late/early RMS " + Short(c.error_growth) + ")");
  return c;
}

// The outputs of a run divided by their noise sigma, flattened.
std::vector<double> WeightedOutputs(const RunTrace& tr, const ExciteOutputs& o) {
  std::vector<std::size_t> cols;
  for (const std::string& n : o.names) cols.push_back(tr.Column(n));
  std::vector<double> y;
  y.reserve(tr.rows() * cols.size());
  for (std::size_t i = 0; i < tr.rows(); ++i)
    for (std::size_t k = 0; k < cols.size(); ++k) y.push_back(tr.at(i, cols[k]) / o.sigma[k]);
  return y;
}

// d y / d ln(scale_i) by finite differences: one column per free parameter.
Eigen::MatrixXd Sensitivities(const ExciteSetup& s, const RunSettings& r,
                              const std::vector<double>& y0, Differences diff) {
  const ExciteOutputs o = ExciteOutputChannels(s, "sensors");
  const std::vector<double> scale = FreeScales(s);
  Eigen::MatrixXd J(static_cast<Eigen::Index>(y0.size()), static_cast<Eigen::Index>(s.free.size()));
  for (std::size_t i = 0; i < s.free.size(); ++i) {
    const double h = kStep * scale[i];
    auto run = [&](double delta) {
      PlantParams<double> p = s.plant;
      *ScalarField(p, s.free[i]) += delta;
      return WeightedOutputs(Simulate(s, p, r), o);
    };
    const std::vector<double> up = run(h);
    const std::vector<double> down = diff == Differences::kCentral ? run(-h) : y0;
    const double width = diff == Differences::kCentral ? 2.0 * kStep : kStep;
    for (std::size_t k = 0; k < y0.size(); ++k)
      J(static_cast<Eigen::Index>(k), static_cast<Eigen::Index>(i)) = (up[k] - down[k]) / width;
  }
  return J;
}

// The sensors without their noise and quantisation (biases and velocity sources kept): the
// runs the sensitivities come from, so that they are the designed signals' and not one noise
// draw's (the backstepping law on rig noise moves the spool by millimetres on its own, and a
// closed loop's response to that draw is not smooth in the parameters).
SensorsConfig Quiet(SensorsConfig c) {
  for (ChannelConfig* ch : {&c.x, &c.pc, &c.ps, &c.xv, &c.v.channel, &c.xv_dot.channel}) {
    ch->noise = 0.0;
    ch->quantization = 0.0;
  }
  for (std::optional<ChannelConfig>* ch : {&c.pa, &c.pb})
    if (*ch) (*ch)->noise = (*ch)->quantization = 0.0;
  return c;
}

}  // namespace

std::vector<std::string> DefaultExciteFree() {
  return {"bulk_modulus", "flow_coefficient", "friction.viscous", "friction.coulomb", "mass"};
}

void CheckExciteFree(const std::vector<std::string>& free, const PlantParams<double>& plant,
                     const std::string& flag) {
  if (free.empty()) throw InputError(flag + ": expected at least one plant field key");
  std::set<std::string> seen;
  const unsigned config = static_cast<unsigned>(plant.configuration);
  for (const std::string& name : free) {
    const std::optional<FieldInfo> f = FindField(name);
    if (!f || !f->variable || !ScalarField(plant, name))
      throw InputError(flag + ": '" + name + "' is no variable plant field; expected keys such as "
                       "bulk_modulus, flow_coefficient, friction.viscous, friction.coulomb, mass, "
                       "valve.natural_frequency");
    if (!(f->configurations & config))
      throw InputError(flag + ": '" + name + "' is no field of a " +
                       (config == 2 ? "four_way" : "three_way") + " plant");
    if (!seen.insert(name).second) throw InputError(flag + ": '" + name + "' is given twice");
  }
}

ExcitationLimits DefaultExciteLimits(const PlantParams<double>& p) {
  ExcitationLimits l;
  l.min_extension = 0.1 * p.stroke;
  l.max_extension = 0.9 * p.stroke;
  l.max_spool = 0.8 * p.valve.spool_limit;
  const double span = p.supply_pressure - p.tank_pressure;
  l.min_pressure = p.tank_pressure + 0.05 * span;
  l.max_pressure = p.supply_pressure - 0.05 * span;
  l.max_error = 0.05 * p.stroke;
  l.max_reference_amplitude = 0.5 * (l.max_extension - l.min_extension);
  l.max_dither_amplitude = 0.5 * p.valve.spool_limit;
  return l;
}

ExciteOutputs ExciteOutputChannels(const ExciteSetup& s, const std::string& what) {
  ExciteOutputs o;
  auto add = [&](const std::string& name, const std::string& key, double sigma) {
    if (!(sigma > 0.0))
      throw InputError(what + ": key '" + key + ".noise': 0: the information weights each output "
                       "by 1/sigma^2 of its sensor, so give x and the chamber pressures a noise");
    o.names.push_back(name);
    o.sigma.push_back(sigma);
  };
  add("x", "x", s.sensors.x.noise);
  if (s.plant.configuration == Configuration::kFourWay) {
    add("pa", "pa", s.sensors.PaChannel().noise);
    add("pb", "pb", s.sensors.PbChannel().noise);
  } else {
    add("pc", "pc", s.sensors.pc.noise);
  }
  return o;
}

std::vector<double> FreeScales(const ExciteSetup& s) {
  std::vector<double> out;
  for (const std::string& name : s.free) {
    const double v = *ScalarField(s.plant, name);
    out.push_back(v != 0.0 ? std::abs(v) : FindField(name)->plausible->typical);
  }
  return out;
}

ExcitationDesign HandMadeDesign(const ExciteSetup& s, double scale) {
  ExcitationDesign d;
  d.offset = 0.5 * (s.limits.min_extension + s.limits.max_extension);
  const double deg = std::numbers::pi / 180.0, a = scale * s.limits.max_reference_amplitude / 10.0;
  d.reference = {{5 * a, 0.7, 0.0}, {3 * a, 1.9, 45 * deg}, {2 * a, 4.3, 90 * deg}};
  const double b = scale * s.limits.max_dither_amplitude / 22.0;
  d.dither = {{10 * b, 23.0, 0.0}, {7 * b, 41.0, 60 * deg}, {5 * b, 67.0, 120 * deg}};
  d.dither_peak = 22.0 * b;
  return d;
}

ExcitationSamples SampleDesign(const ExcitationDesign& d, double sample_rate, double duration_s) {
  const long n = std::lround(duration_s * sample_rate);
  const auto ref = MakeFadedMultisine(d.reference, d.offset, d.ramp_s);
  const auto dith = MakeFadedMultisine(d.dither, 0.0, d.ramp_s);
  ExcitationSamples out;
  for (long i = 0; i < n; ++i) {
    const double t = static_cast<double>(i) / sample_rate;
    out.t.push_back(t);
    out.reference.push_back(ref->Value(t));
    out.dither.push_back(dith->Value(t));
  }
  return out;
}

ExciteEvaluation EvaluateDesign(const ExciteSetup& s, const ExcitationDesign& d,
                                double duration_s, Differences diff, bool played) {
  RunSettings r = Settings(s, d, duration_s, played);
  ExciteEvaluation e;
  e.check = CheckTrace(s, Simulate(s, s.plant, r));
  if (diff == Differences::kNone) return e;
  r.sensors = Quiet(r.sensors);
  const std::vector<double> y0 =
      WeightedOutputs(Simulate(s, s.plant, r), ExciteOutputChannels(s, "sensors"));
  const Eigen::MatrixXd J = Sensitivities(s, r, y0, diff);
  const Eigen::MatrixXd F = J.transpose() * J;
  const std::size_t n = s.free.size();
  e.fisher.assign(n, std::vector<double>(n));
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = 0; j < n; ++j) e.fisher[i][j] = F(i, j);
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(F);
  const Eigen::VectorXd D = ldlt.vectorD();
  const bool singular = ldlt.info() != Eigen::Success || (D.array() <= 1e-12 * F.trace()).any();
  e.log_det = singular ? -std::numeric_limits<double>::infinity() : D.array().log().sum();
  const std::vector<double> scale = FreeScales(s);
  const Eigen::MatrixXd Finv =
      singular ? Eigen::MatrixXd() : ldlt.solve(Eigen::MatrixXd::Identity(F.rows(), F.cols()));
  for (std::size_t i = 0; i < n; ++i)
    e.sigma.push_back(singular ? std::numeric_limits<double>::infinity()
                               : scale[i] * std::sqrt(Finv(i, i)));
  return e;
}

}  // namespace hydtune::tune
