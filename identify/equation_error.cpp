#include "identify/equation_error.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Dense>

#include "hydtune/four_way.h"
#include "identify/savitzky_golay.h"

namespace hydtune {
namespace {

bool IsFree(const std::vector<ParamId>& free, ParamId id) {
  return std::find(free.begin(), free.end(), id) != free.end();
}

// Least squares y ~ Phi theta with columns scaled to unit norm (the regressors differ by ~15
// orders of magnitude). Returns theta and the residual RMS.
Eigen::VectorXd SolveScaled(const Eigen::MatrixXd& phi, const Eigen::VectorXd& y, double* rms) {
  Eigen::VectorXd norms = phi.colwise().norm().transpose();
  for (Eigen::Index j = 0; j < norms.size(); ++j)
    if (!(norms(j) > 0.0)) norms(j) = 1.0;
  const Eigen::MatrixXd scaled = phi * norms.cwiseInverse().asDiagonal();
  Eigen::VectorXd theta = scaled.colPivHouseholderQr().solve(y);
  theta = theta.cwiseQuotient(norms);
  *rms = std::sqrt((y - phi * theta).squaredNorm() / std::max<Eigen::Index>(y.size(), 1));
  return theta;
}

// Which unknowns of the two linear fits are free.
struct FreeSet {
  bool beta, c, cl, m, b, fc, fs;
};

// Unit-coefficient copies of the guess: the plant's own functions then give the regressors,
// since eq. (3) is linear in c and the friction (eq. 5) in b, F_c, F_s.
struct UnitPlants {
  PlantParams<double> flow, beta, b, fc, fs;
  PlantParams<double> known_friction;  // the guess with only its fixed friction terms
};

UnitPlants MakeUnitPlants(const PlantParams<double>& guess, const FreeSet& f) {
  UnitPlants u;
  u.flow = guess;
  u.flow.flow_coefficient = 1.0;
  u.beta = guess;
  u.beta.bulk_modulus = 1.0;
  auto friction_unit = [&](ParamId id) {
    PlantParams<double> p = guess;
    p.friction.viscous = p.friction.coulomb = p.friction.stribeck = 0.0;
    ParamRef(p, id) = 1.0;
    return p;
  };
  u.b = friction_unit(ParamId::kViscous);
  u.fc = friction_unit(ParamId::kCoulomb);
  u.fs = friction_unit(ParamId::kStribeck);
  u.known_friction = guess;
  if (f.b) u.known_friction.friction.viscous = 0.0;
  if (f.fc) u.known_friction.friction.coulomb = 0.0;
  if (f.fs) u.known_friction.friction.stribeck = 0.0;
  return u;
}

// The regressor rows and targets of one linear fit.
struct Rows {
  std::vector<std::vector<double>> phi;
  std::vector<double> y;
  void Add(std::vector<double> row, double target) {
    if (row.empty()) return;
    phi.push_back(std::move(row));
    y.push_back(target);
  }
};

// The smoothed signals at one sample; a four-way plant's chambers are pc = p_a and pb = p_b.
struct Sample {
  double x, v, acc, pc, pcdot, xv, ps;
  double pb = 0.0, pbdot = 0.0;
};

// One chamber's pressure equation, LHS = p' V / beta_unit(p) with beta_unit the cavitation
// factor, against beta (av) + beta c q1 + beta c_l leak; `leak_coefficient` is the guess's c_l.
// Three-way, eqs. (1)-(3): av = -A v, q1 = eq. (3) at c = 1, leak = p_s - p_c. Four-way, (F4) and
// (F5): av = -A v or +a v, q1 = (F1) or (F2) at c = 1, leak = -(p_a - p_b) or +(p_a - p_b).
void AddPressureRow(const PlantParams<double>& guess, double leak_coefficient, const FreeSet& f,
                    double lhs, double q1, double av, double leak, Rows* rows) {
  std::vector<double> row;
  double y = lhs;
  if (f.beta) {
    double known = av;
    if (!f.c) known += guess.flow_coefficient * q1;
    if (!f.cl) known += leak_coefficient * leak;
    row.push_back(known);
    if (f.c) row.push_back(q1);
    if (f.cl) row.push_back(leak);
  } else {
    y = lhs / guess.bulk_modulus - av;
    if (f.c) row.push_back(q1); else y -= guess.flow_coefficient * q1;
    if (f.cl) row.push_back(leak); else y -= leak_coefficient * leak;
  }
  rows->Add(std::move(row), y);
}

// Eq. (6): F_hyd + F_stop - f_known(v) = m (x'' - g) + b v + F_c phi_c + F_s phi_s, with the
// hydraulic force F_hyd = A p_c - a p_s (three-way) or A p_a - a p_b (four-way, (F6)).
void AddLoadRow(const PlantParams<double>& guess, const UnitPlants& u, const FreeSet& f,
                const Sample& s, double hydraulic_force, Rows* rows) {
  const double force = hydraulic_force + EndStopForce(guess, s.x, s.v) -
                       FrictionForce(u.known_friction, s.v);
  std::vector<double> row;
  double y = force;
  if (f.m) row.push_back(s.acc - guess.gravity); else y -= guess.mass * (s.acc - guess.gravity);
  if (f.b) row.push_back(FrictionForce(u.b, s.v));
  if (f.fc) row.push_back(FrictionForce(u.fc, s.v));
  if (f.fs) row.push_back(FrictionForce(u.fs, s.v));
  rows->Add(std::move(row), y);
}

// Both fits' rows over every record's interior samples (SG derivatives need the window); a
// four-way plant gives two pressure rows per sample, one per chamber, in the same unknowns.
void BuildRows(const std::vector<FitRecord>& records, const PlantParams<double>& guess,
               const FreeSet& f, const EquationErrorOptions& options, Rows* pressure,
               Rows* load) {
  const UnitPlants u = MakeUnitPlants(guess, f);
  const bool four_way = guess.configuration == Configuration::kFourWay;
  for (const FitRecord& r : records) {
    const int hw = SgHalfWidth(r.t, options.window_s, options.order);
    if (static_cast<int>(r.rows()) < 4 * hw + 1) continue;
    const SgResult sx = SavitzkyGolay(r.t, r.x, hw, options.order);
    const SgResult sp = SavitzkyGolay(r.t, four_way ? r.pa : r.pc, hw, options.order);
    const SgResult sb = four_way ? SavitzkyGolay(r.t, r.pb, hw, options.order) : SgResult{};
    for (std::size_t k = hw; k + hw < r.rows(); ++k) {
      Sample s = {sx.value[k], sx.d1[k], sx.d2[k], sp.value[k], sp.d1[k], r.xv[k], r.ps[k]};
      if (four_way) {
        s.pb = sb.value[k];
        s.pbdot = sb.d1[k];
        const double va = VolumeA(guess, s.x), vb = VolumeB(guess, s.x);
        if (!(va > 0.0 && vb > 0.0)) continue;
        const double dp = s.pc - s.pb;
        AddPressureRow(guess, guess.leakage_internal, f,
                       s.pcdot * va / EffectiveBulkModulus(u.beta, s.pc),
                       FlowA(u.flow, s.pc, s.xv, s.ps), -guess.piston_area * s.v, -dp, pressure);
        AddPressureRow(guess, guess.leakage_internal, f,
                       s.pbdot * vb / EffectiveBulkModulus(u.beta, s.pb),
                       FlowB(u.flow, s.pb, s.xv, s.ps), guess.annulus_area * s.v, dp, pressure);
        AddLoadRow(guess, u, f, s, FourWayForce(guess, s.pc, s.pb), load);
        continue;
      }
      if (!(ControlVolume(guess, s.x) > 0.0)) continue;
      AddPressureRow(guess, guess.leakage, f,
                     s.pcdot * ControlVolume(guess, s.x) / EffectiveBulkModulus(u.beta, s.pc),
                     Flow(u.flow, s.pc, s.xv, s.ps), -guess.piston_area * s.v, s.ps - s.pc,
                     pressure);
      AddLoadRow(guess, u, f, s, HydraulicForce(guess, s.pc, s.ps), load);
    }
  }
}

// Least squares over the rows (SolveScaled), with the residual RMS.
Eigen::VectorXd FitRows(const Rows& rows, double* rms) {
  Eigen::MatrixXd a(rows.phi.size(), rows.phi.empty() ? 0 : rows.phi[0].size());
  Eigen::VectorXd b(rows.y.size());
  for (std::size_t i = 0; i < rows.phi.size(); ++i) {
    for (std::size_t j = 0; j < rows.phi[i].size(); ++j) a(i, j) = rows.phi[i][j];
    b(i) = rows.y[i];
  }
  return SolveScaled(a, b, rms);
}

// A positive estimate replaces the guess; anything else keeps it, with a note.
void Accept(ParamId id, double value, EquationErrorResult* out) {
  if (std::isfinite(value) && value > 0.0) {
    ParamRef(out->plant, id) = value;
  } else {
    const auto* info = &AllParams()[static_cast<int>(id)];
    out->notes.push_back(std::string(info->key) + ": equation-error estimate " +
                         std::to_string(value) + " is not positive; kept the guess");
  }
}

}  // namespace

int SgHalfWidth(const std::vector<double>& t, double window_s, int order) {
  std::vector<double> dt;
  for (std::size_t i = 1; i < t.size(); ++i) dt.push_back(t[i] - t[i - 1]);
  std::nth_element(dt.begin(), dt.begin() + dt.size() / 2, dt.end());
  const double med = dt[dt.size() / 2];
  return std::max(order / 2 + 2, static_cast<int>(std::lround(0.5 * window_s / med)));
}

EquationErrorResult EquationErrorFit(const std::vector<FitRecord>& records,
                                     const PlantParams<double>& guess,
                                     const std::vector<ParamId>& free,
                                     const EquationErrorOptions& options) {
  EquationErrorResult out;
  out.plant = guess;
  // The leakage of the pressure equation: c_l to supply (three-way) or c_i across the piston.
  const ParamId leakage = guess.configuration == Configuration::kFourWay
                              ? ParamId::kLeakageInternal
                              : ParamId::kLeakage;
  const FreeSet f = {IsFree(free, ParamId::kBulkModulus), IsFree(free, ParamId::kFlowCoefficient),
                     IsFree(free, leakage),               IsFree(free, ParamId::kMass),
                     IsFree(free, ParamId::kViscous),     IsFree(free, ParamId::kCoulomb),
                     IsFree(free, ParamId::kStribeck)};
  Rows pressure, load;
  BuildRows(records, guess, f, options, &pressure, &load);
  if (!pressure.y.empty()) {
    const Eigen::VectorXd th = FitRows(pressure, &out.pressure_residual_rms);
    int j = 0;
    if (f.beta) {
      Accept(ParamId::kBulkModulus, th(j++), &out);
      const double bb = out.plant.bulk_modulus;
      if (f.c) Accept(ParamId::kFlowCoefficient, th(j++) / bb, &out);
      if (f.cl) Accept(leakage, th(j++) / bb, &out);
    } else {
      if (f.c) Accept(ParamId::kFlowCoefficient, th(j++), &out);
      if (f.cl) Accept(leakage, th(j++), &out);
    }
  }
  if (!load.y.empty()) {
    const Eigen::VectorXd th = FitRows(load, &out.load_residual_rms);
    int j = 0;
    if (f.m) Accept(ParamId::kMass, th(j++), &out);
    if (f.b) Accept(ParamId::kViscous, th(j++), &out);
    if (f.fc) Accept(ParamId::kCoulomb, th(j++), &out);
    if (f.fs) Accept(ParamId::kStribeck, th(j++), &out);
  }
  return out;
}

}  // namespace hydtune
