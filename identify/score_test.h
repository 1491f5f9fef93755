// Score (Lagrange-multiplier) tests of the fixed parameters at a multiple-shooting solution:
// how much freeing one parameter would lower the cost, against its own sigma, without refitting.
// Internal to identify/ (it reads a solved shooting::Fit).
//
// At the restricted optimum r(theta_hat), with J = [J_N | J_c] (J_N: the shooting states and the
// free parameters, J_c: one candidate), the candidate's column projected off J_N is
//   j = J_c - J_N (J_N^T J_N)^-1 J_N^T J_c,
// its score g = j^T r, and the one Gauss-Newton step that freeing it would take is
// -g / (j^T j) (in the candidate's own units after `scale`), lowering the cost by
// g^2 / (2 j^T j). The score's variance is cluster-robust, V = C/(C-1) sum_c (j_c^T r_c)^2, so
// z = -g / sqrt(V) is the step against its own sigma (Wooldridge's robust LM test). The clusters
// are the shooting segments: a right model's residuals decorrelate within one (tens of ms), and
// the sandwich covariance's longer clusters would cap |z| at sqrt(C - 1) (3.7 for a 10 s log).
#pragma once

#include <cstddef>
#include <vector>

#include <ceres/ceres.h>

#include "identify/diagnostics.h"
#include "identify/multiple_shooting.h"

namespace hydtune::shooting {

// The tests from the problem's Jacobian: `order` is every parameter block, the candidates last
// (n_candidates of them, each one scalar with its scale). False if J_N^T J_N is singular.
bool ScoreCore(ceres::Problem& problem, const std::vector<double*>& order,
               const std::vector<ceres::ResidualBlockId>& ids, const std::vector<int>& cluster,
               std::size_t n_candidates, const std::vector<double>& candidate_scale,
               std::vector<ScoreTest>* out);

// Each segment's cluster: consecutive segments of one record spanning about cluster_s.
std::vector<int> SegmentClusters(const std::vector<FitRecord>& records,
                                 const std::vector<Segment>& segs, double cluster_s);

// Every candidate (a fixed parameter of this model's channels) tested at `fit`'s solution.
// Segments that leave the model's domain at the candidates' current values are left out.
template <class Model>
std::vector<ScoreTest> ScoreTests(const std::vector<FitRecord>& records, const Fit<Model>& fit,
                                  const std::vector<ParamId>& candidates,
                                  const std::vector<int>& cluster) {
  if (candidates.empty()) return {};
  // An extended copy of the fit: the same shooting states, weights and free parameters at their
  // solution, plus each candidate at its fixed value.
  Fit<Model> ext;
  ext.shared = fit.shared;
  ext.segs = fit.segs;
  for (ParamId c : candidates) {
    const ParamInfo& info = AllParams()[static_cast<int>(c)];
    const double v = ParamRef(ext.shared.base, c);
    ext.shared.free.push_back(c);
    ext.shared.scale.push_back(v > 0.0 ? v : info.typical);
  }
  std::vector<double> theta;
  for (double* th : fit.theta) theta.push_back(*th);
  for (ParamId c : candidates) theta.push_back(ParamRef(ext.shared.base, c) > 0.0 ? 1.0 : 0.0);
  States<Model> states;
  for (const double* s : fit.states) {
    std::array<double, Model::kStates> st;
    std::copy(s, s + Model::kStates, st.begin());
    states.push_back(st);
  }
  PlaceParameters(theta, states, &ext);
  std::vector<ceres::ResidualBlockId> ids;
  std::vector<int> kept_cluster;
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
    kept_cluster.push_back(cluster[i]);
  }
  std::vector<double*> order;  // the blocks in use: a left-out segment's state may not be
  for (double* st : ext.states)
    if (ext.problem.HasParameterBlock(st)) order.push_back(st);
  for (double* th : ext.theta) order.push_back(th);
  std::vector<double> cscale(ext.shared.scale.end() - candidates.size(), ext.shared.scale.end());
  std::vector<ScoreTest> out;
  if (ids.empty() ||
      !ScoreCore(ext.problem, order, ids, kept_cluster, candidates.size(), cscale, &out))
    return {};
  for (std::size_t i = 0; i < out.size(); ++i) {
    out[i].key = AllParams()[static_cast<int>(candidates[i])].key;
    out[i].value = ParamRef(ext.shared.base, candidates[i]);
  }
  return out;
}

}  // namespace hydtune::shooting
