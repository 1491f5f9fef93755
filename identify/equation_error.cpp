#include "identify/equation_error.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Dense>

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
  const bool f_beta = IsFree(free, ParamId::kBulkModulus);
  const bool f_c = IsFree(free, ParamId::kFlowCoefficient);
  const bool f_cl = IsFree(free, ParamId::kLeakage);
  const bool f_m = IsFree(free, ParamId::kMass);
  const bool f_b = IsFree(free, ParamId::kViscous);
  const bool f_fc = IsFree(free, ParamId::kCoulomb);
  const bool f_fs = IsFree(free, ParamId::kStribeck);

  // Unit-coefficient copies of the plant: the plant's own functions then give the regressors,
  // since eq. (3) is linear in c and the friction (eq. 5) in b, F_c, F_s.
  PlantParams<double> unit_flow = guess;
  unit_flow.flow_coefficient = 1.0;
  PlantParams<double> unit_beta = guess;
  unit_beta.bulk_modulus = 1.0;
  auto friction_unit = [&](ParamId id) {
    PlantParams<double> p = guess;
    p.friction.viscous = p.friction.coulomb = p.friction.stribeck = 0.0;
    ParamRef(p, id) = 1.0;
    return p;
  };
  const PlantParams<double> unit_b = friction_unit(ParamId::kViscous);
  const PlantParams<double> unit_fc = friction_unit(ParamId::kCoulomb);
  const PlantParams<double> unit_fs = friction_unit(ParamId::kStribeck);
  PlantParams<double> known_friction = guess;  // the fixed friction terms
  if (f_b) known_friction.friction.viscous = 0.0;
  if (f_fc) known_friction.friction.coulomb = 0.0;
  if (f_fs) known_friction.friction.stribeck = 0.0;

  std::vector<std::vector<double>> prow, lrow;  // regressor rows
  std::vector<double> py, ly;
  for (const FitRecord& r : records) {
    const int hw = SgHalfWidth(r.t, options.window_s, options.order);
    if (static_cast<int>(r.rows()) < 4 * hw + 1) continue;
    const SgResult sx = SavitzkyGolay(r.t, r.x, hw, options.order);
    const SgResult sp = SavitzkyGolay(r.t, r.pc, hw, options.order);
    for (std::size_t k = hw; k + hw < r.rows(); ++k) {
      const double x = sx.value[k], v = sx.d1[k], acc = sx.d2[k];
      const double pc = sp.value[k], pcdot = sp.d1[k];
      const double xv = r.xv[k], ps = r.ps[k];
      if (!(ControlVolume(guess, x) > 0.0)) continue;
      // Eqs. (1)-(3): p_c' V / beta_unit(p_c) = beta (-A v) + beta c Q1 + beta c_l (p_s - p_c),
      // with Q1 = eq. (3) at c = 1 and beta_unit the cavitation factor.
      const double lhs = pcdot * ControlVolume(guess, x) / EffectiveBulkModulus(unit_beta, pc);
      const double q1 = Flow(unit_flow, pc, xv, ps);
      const double av = -guess.piston_area * v;
      const double leak = ps - pc;
      std::vector<double> row;
      double y = lhs;
      if (f_beta) {
        double known = av;
        if (!f_c) known += guess.flow_coefficient * q1;
        if (!f_cl) known += guess.leakage * leak;
        row.push_back(known);
        if (f_c) row.push_back(q1);
        if (f_cl) row.push_back(leak);
      } else {
        y = lhs / guess.bulk_modulus - av;
        if (f_c) row.push_back(q1); else y -= guess.flow_coefficient * q1;
        if (f_cl) row.push_back(leak); else y -= guess.leakage * leak;
      }
      if (!row.empty()) {
        prow.push_back(row);
        py.push_back(y);
      }
      // Eq. (6): A p_c - a p_s + F_stop - f_known(v) = m (x'' - g) + b v + F_c phi_c + F_s phi_s.
      const double force = HydraulicForce(guess, pc, ps) + EndStopForce(guess, x, v) -
                           FrictionForce(known_friction, v);
      std::vector<double> lr;
      double yl = force;
      if (f_m) lr.push_back(acc - guess.gravity); else yl -= guess.mass * (acc - guess.gravity);
      if (f_b) lr.push_back(FrictionForce(unit_b, v));
      if (f_fc) lr.push_back(FrictionForce(unit_fc, v));
      if (f_fs) lr.push_back(FrictionForce(unit_fs, v));
      if (!lr.empty()) {
        lrow.push_back(lr);
        ly.push_back(yl);
      }
    }
  }
  // Least squares over the regressor rows (SolveScaled), with the residual RMS.
  auto fit = [](const std::vector<std::vector<double>>& rows, const std::vector<double>& y,
                double* rms) {
    Eigen::MatrixXd a(rows.size(), rows.empty() ? 0 : rows[0].size());
    Eigen::VectorXd b(y.size());
    for (std::size_t i = 0; i < rows.size(); ++i) {
      for (std::size_t j = 0; j < rows[i].size(); ++j) a(i, j) = rows[i][j];
      b(i) = y[i];
    }
    return SolveScaled(a, b, rms);
  };
  auto accept = [&](ParamId id, double value) {
    if (std::isfinite(value) && value > 0.0) {
      ParamRef(out.plant, id) = value;
    } else {
      const auto* info = &AllParams()[static_cast<int>(id)];
      out.notes.push_back(std::string(info->key) + ": equation-error estimate " +
                          std::to_string(value) + " is not positive; kept the guess");
    }
  };
  if (!py.empty()) {
    const Eigen::VectorXd th = fit(prow, py, &out.pressure_residual_rms);
    int j = 0;
    if (f_beta) {
      const double beta = th(j++);
      accept(ParamId::kBulkModulus, beta);
      const double bb = out.plant.bulk_modulus;
      if (f_c) accept(ParamId::kFlowCoefficient, th(j++) / bb);
      if (f_cl) accept(ParamId::kLeakage, th(j++) / bb);
    } else {
      if (f_c) accept(ParamId::kFlowCoefficient, th(j++));
      if (f_cl) accept(ParamId::kLeakage, th(j++));
    }
  }
  if (!ly.empty()) {
    const Eigen::VectorXd th = fit(lrow, ly, &out.load_residual_rms);
    int j = 0;
    if (f_m) accept(ParamId::kMass, th(j++));
    if (f_b) accept(ParamId::kViscous, th(j++));
    if (f_fc) accept(ParamId::kCoulomb, th(j++));
    if (f_fs) accept(ParamId::kStribeck, th(j++));
  }
  return out;
}

}  // namespace hydtune
