// Score (Lagrange-multiplier) tests of the fixed parameters at a multiple-shooting solution:
// how much freeing one parameter would lower the cost, against its own sigma, without refitting.
// Internal to identify/ (it reads a solved shooting::Fit).
//
// At the restricted optimum r(theta_hat), with J = [J_N | J_c] (J_N: the shooting states and the
// free parameters, J_c: one candidate), the candidate's column projected off J_N is
//   j = J_c - J_N (J_N^T J_N)^-1 J_N^T J_c,
// its score g = j^T r, and the one Gauss-Newton step that freeing it would take is
// -g / (j^T j) (in the candidate's own units after `scale`), lowering the cost by
// g^2 / (2 j^T j). The score's variance V is Newey-West's over the per-sample contributions
// j_i r_i in time order (Bartlett weights, a bandwidth of `bandwidth_s`), robust to the
// residuals' autocorrelation, so z = -g / sqrt(V) is the step against its own sigma (a robust
// LM test). The sandwich covariance's 0.5 s clusters would cap |z| at sqrt(C - 1) (3.7 for a
// 10 s log); single segments as clusters put |z| up to 6 on right models (5 seeds), 0.1 s of
// Newey-West up to 4.4, 0.3 s up to 3.4 while a 10 % payload error still gives z 7-10.
#pragma once

#include <cmath>
#include <cstddef>
#include <vector>

#include <ceres/ceres.h>

#include "identify/diagnostics.h"
#include "identify/multiple_shooting.h"

namespace hydtune::shooting {

// The tests from the problem's Jacobian: `order` is every parameter block, the candidates last
// (n_candidates of them, each one scalar with its scale); `lags` is the Newey-West bandwidth in
// samples. False if J_N^T J_N is singular.
bool ScoreCore(ceres::Problem& problem, const std::vector<double*>& order,
               const std::vector<ceres::ResidualBlockId>& ids, std::size_t n_candidates, const std::vector<double>& candidate_scale, int lags,
               std::vector<ScoreTest>* out);

// Every candidate (a fixed parameter of this model's channels) tested at `fit`'s solution.
// Segments that leave the model's domain at the candidates' current values are left out.
template <class Model>
std::vector<ScoreTest> ScoreTests(const std::vector<FitRecord>& records, const Fit<Model>& fit,
                                  const std::vector<ParamId>& candidates, double bandwidth_s) {
  if (candidates.empty()) return {};
  // An extended copy of the fit: the same shooting states, weights and free parameters at their
  // solution, plus each candidate at its fixed value.
  Fit<Model> ext;
  ext.shared = fit.shared;
  ext.segs = fit.segs;
  std::vector<double> theta;
  for (double* th : fit.theta) theta.push_back(*th);
  for (ParamId c : candidates) {
    const double v = ParamRef(ext.shared.base, ext.shared.bias, c);
    ext.shared.free.push_back(c);
    ext.shared.scale.push_back(ParamScale(c, v));
    theta.push_back(v / ext.shared.scale.back());
    if (c == ParamId::kValveDelay) ext.shared.delay_free = true;
  }
  States<Model> states;
  for (const double* s : fit.states) {
    std::array<double, Model::kStates> st;
    std::copy(s, s + Model::kStates, st.begin());
    states.push_back(st);
  }
  PlaceParameters(theta, states, &ext);
  std::vector<ceres::ResidualBlockId> ids;
  for (std::size_t i = 0; i < ext.segs.size(); ++i) {
    const Segment& sg = ext.segs[i];
    std::vector<double*> pb = {ext.states[sg.state]};
    if (sg.has_next) pb.push_back(ext.states[sg.state + 1]);
    for (double* th : ext.theta) pb.push_back(th);
    const ShootingResidual<Model> f(&records[sg.record], sg, &ext.shared);
    std::vector<double> r(f.num_residuals());
    std::vector<const double*> pp(pb.begin(), pb.end());
    if (!f.Eval(pp.data(), r.data(), true)) continue;
    ids.push_back(ext.problem.AddResidualBlock(
        ShootingResidual<Model>::Create(&records[sg.record], sg, &ext.shared), nullptr, pb));
  }
  const FitRecord& r0 = records[ext.segs.front().record];
  const double dt = r0.rows() > 1 ? (r0.t.back() - r0.t.front()) / (r0.rows() - 1) : 1.0;
  const int lags = std::max(1, static_cast<int>(std::lround(bandwidth_s / dt)));
  std::vector<double*> order;  // the blocks in use: a left-out segment's state may not be
  for (double* st : ext.states)
    if (ext.problem.HasParameterBlock(st)) order.push_back(st);
  for (double* th : ext.theta) order.push_back(th);
  std::vector<double> cscale(ext.shared.scale.end() - candidates.size(), ext.shared.scale.end());
  std::vector<ScoreTest> out;
  if (ids.empty() ||
      !ScoreCore(ext.problem, order, ids, candidates.size(), cscale, lags, &out))
    return {};
  for (std::size_t i = 0; i < out.size(); ++i) {
    out[i].key = AllParams()[static_cast<int>(candidates[i])].key;
    out[i].value = ParamRef(ext.shared.base, ext.shared.bias, candidates[i]);
  }
  return out;
}

}  // namespace hydtune::shooting
