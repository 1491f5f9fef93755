// An identification as the plain record io writes (core/identification_record.h): each fit's
// figures without its Jacobian-sized parts, and the method in words.
#include <string>

#include "identify/identify.h"

namespace hydtune {
namespace {

FitFigures Figures(const OutputErrorResult& f) {
  FitFigures out;
  out.initial_cost = f.initial_cost;
  out.final_cost = f.final_cost;
  out.iterations = f.iterations;
  out.converged = f.converged;
  out.x = f.x;
  out.pc = f.pc;
  out.pa = f.pa;
  out.pb = f.pb;
  out.residual_variance = f.residual_variance;
  out.correlation_factor = f.correlation_factor;
  out.segments = f.segments;
  out.residuals = f.residuals;
  out.clusters = f.clusters;
  return out;
}

IdentificationMethod Method(const IdentifyOptions& options, bool four_way) {
  const OutputErrorOptions& oe = options.output_error;
  IdentificationMethod m;
  m.savitzky_golay_window_s = options.equation_error.window_s;
  m.savitzky_golay_order = options.equation_error.order;
  m.segment_s = oe.segment_s;
  m.integrator = "RK4 on ceres::Jet, " + std::to_string(oe.substeps) +
                 " step(s) per sample, x_v and p_s cubic (4-point Lagrange) between samples";
  m.shooting_states = four_way ? "x, v, pa, pb per segment" : "x, v, pc per segment";
  m.loss =
      "Huber per sample (square-root transform inside the residual), scale in noise "
      "sigmas of the channel";
  m.huber_scale = oe.huber_scale;
  m.cluster_s = oe.cluster_s;
  m.sigma_method =
      "std: cluster-robust (sandwich) covariance H^-1 (sum_c g_c g_c^T) H^-1 x C/(C-1), and "
      "sigma x t_{C-1,0.975}/z_{0.975} (few clusters), over "
      "clusters of consecutive shooting segments (cluster_s), H = J^T J including the shooting "
      "states: it accounts for any autocorrelation of the 1 kHz residuals within a cluster. "
      "std_white_residuals: ceres::Covariance (SPARSE_QR) x residual variance "
      "sum(r^2)/(N - n_params), which assumes white residuals. correlation_factor: "
      "1 + 2 sum rho_k over the initial positive run of the residual autocorrelation (Geyer, "
      "lags 1..50, worst channel), the effective-sample-size inflation, for reference";
  return m;
}

}  // namespace

IdentificationRecord Record(const Identification& id, const IdentifyOptions& options,
                            const std::string& columns_file) {
  IdentificationRecord r;
  r.plant = id.plant;
  r.params = id.params;
  r.free_keys = id.free_keys;
  r.correlation = id.correlation;
  r.fit = Figures(id.fit);
  r.valve_fitted = id.valve_fitted;
  if (id.valve_fitted) r.valve_fit = Figures(id.valve_fit);
  r.method = Method(options, id.plant.configuration == Configuration::kFourWay);
  r.validation = {id.validation.source, id.validation.log_path, id.validation.ok,
                  id.validation.error, id.validation.replay.fit};
  r.logs = id.logs;
  r.columns_file = columns_file;
  r.notes = id.notes;
  r.diagnostics = id.diagnostics;
  r.limits = options.limits;
  r.auto_steps = id.auto_steps;
  r.auto_stop = id.auto_stop;
  return r;
}

std::vector<std::string> FittedKeys(const IdentifyOptions& options, Configuration configuration,
                                    const std::string& model) {
  std::vector<std::string> keys;
  for (ParamId id : options.free.empty()
                        ? ParseFreeParams(DefaultFreeParams(), configuration, model)
                        : options.free)
    keys.push_back(AllParams()[static_cast<int>(id)].key);
  return keys;
}

}  // namespace hydtune
