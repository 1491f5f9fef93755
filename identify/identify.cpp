#include "identify/identify.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "core/errors.h"
#include "io/log.h"
#include "hydtune/rk.h"
#include "identify/savitzky_golay.h"
#include "identify/valve_fit.h"
#include "io/sha256.h"

namespace hydtune {
namespace {

std::vector<ParamId> ParseFree(const std::vector<std::string>& keys) {
  std::vector<std::string> names;
  for (const auto& p : AllParams()) names.push_back(p.key);
  std::vector<ParamId> out;
  for (const std::string& k : keys.empty() ? DefaultFreeParams() : keys) {
    const auto info = FindParam(k);
    if (!info) {
      const std::string near = NearestName(k, names);
      throw InputError("--free: unknown parameter '" + k + "'" +
                       (near.empty() ? "" : " (did you mean '" + near + "'?)") +
                       "; expected some of bulk_modulus, flow_coefficient, friction.viscous, "
                       "friction.coulomb, friction.stribeck, underlap, leakage, mass, "
                       "valve.natural_frequency, valve.damping");
    }
    if (std::find(out.begin(), out.end(), info->id) != out.end())
      throw InputError("--free: '" + k + "' given twice");
    out.push_back(info->id);
  }
  return out;
}

// The validation slice as a log for Replay(), with its initial velocities from SG derivatives
// (Replay starts from the first row's state; only that row's v and x_v' are used).
LogData SliceForReplay(const LogData& log, std::size_t begin) {
  LogData s;
  s.path = log.path;
  auto cut = [&](const std::vector<double>& v) {
    return v.empty() ? v : std::vector<double>(v.begin() + begin, v.end());
  };
  s.t = cut(log.t);
  s.x = cut(log.x);
  s.xv = cut(log.xv);
  s.pc = cut(log.pc);
  s.u = cut(log.u);
  s.ps = cut(log.ps);
  s.line = std::vector<std::size_t>(log.line.begin() + begin, log.line.end());
  if (s.rows() >= 31) {
    const int hw = SgHalfWidth(s.t, 0.015, 3);
    if (log.v.empty()) s.v = SavitzkyGolay(s.t, s.x, hw, 3).d1;
    else s.v = cut(log.v);
    if (log.xv_dot.empty()) s.xv_dot = SavitzkyGolay(s.t, s.xv, hw, 3).d1;
    else s.xv_dot = cut(log.xv_dot);
  }
  return s;
}

// Initial spool state (x_v, x_v') of a log for the replay, by least squares over its first
// `n` samples: eq. (4) is linear, so the spool response is affine in its initial state and
// three RK4 runs (command held as Replay holds it) give the exact sensitivities. The dither
// makes x_v' large (0.06 m/s) and an SG derivative of noisy x_v cannot follow it; a wrong x_v'
// leaves a lasting x offset in the open-loop replay (5 % NRMSE instead of 0.3 %).
std::array<double, 2> SpoolInitialState(const LogData& log, const PlantParams<double>& p,
                                        std::size_t n) {
  auto run = [&](double xv0, double xvd0) {
    std::vector<double> out = {xv0};
    std::array<double, 2> y = {xv0, xvd0};
    for (std::size_t k = 0; k + 1 < n; ++k) {
      const double u = log.u[k];
      auto f = [&](double, const std::array<double, 2>& s) {
        return std::array<double, 2>{s[1], SpoolAcceleration(p, s[0], s[1], u)};
      };
      y = Rk4Integrate(f, log.t[k], log.t[k + 1], y, 10);
      out.push_back(y[0]);
    }
    return out;
  };
  const double dx = 1e-4, dv = 1e-1;  // superposition is exact; the sizes only set scaling
  const std::vector<double> base = run(0.0, 0.0), sx = run(dx, 0.0), sv = run(0.0, dv);
  Eigen::MatrixXd a(n, 2);
  Eigen::VectorXd b(n);
  for (std::size_t k = 0; k < n; ++k) {
    a(k, 0) = (sx[k] - base[k]) / dx;
    a(k, 1) = (sv[k] - base[k]) / dv;
    b(k) = log.xv[k] - base[k];
  }
  const Eigen::Vector2d s = a.colPivHouseholderQr().solve(b);
  return {s(0), s(1)};
}

}  // namespace

IdentifyReport Identify(const PlantConfig& guess, const IdentifyOptions& options) {
  if (options.logs.empty()) throw InputError("identify needs at least one --log");
  const std::vector<ParamId> free = ParseFree(options.free);
  const ColumnMap columns = options.columns.empty() ? ColumnMap{} : LoadColumnMap(options.columns);
  IdentifyReport rep;

  LogLimits limits;
  limits.skip_bad_rows = options.skip_bad_rows;
  std::vector<LogData> logs;
  for (const std::string& path : options.logs)
    logs.push_back(ReadLog(path, columns, &guess.params, limits));
  LogData validation;
  std::size_t val_begin = 0;
  std::vector<FitRecord> records;
  std::vector<std::size_t> rows_fitted(logs.size(), 0), pieces(logs.size(), 0);
  for (std::size_t i = 0; i < logs.size(); ++i) {
    const LogData& log = logs[i];
    std::size_t end = log.rows();
    if (options.validate.empty() && i + 1 == logs.size()) {
      end = static_cast<std::size_t>(std::floor((1.0 - options.holdout_fraction) * end));
      val_begin = end;
    }
    // Dropped rows split the log: each piece gets its own shooting states.
    constexpr std::size_t kMinPiece = 50;
    std::size_t begin = 0, skip = 0, short_pieces = 0;
    for (std::size_t k = 1; k <= end; ++k) {
      bool gap = k == end;
      while (!gap && skip < log.skipped_lines.size() && log.skipped_lines[skip] < log.line[k]) {
        gap = log.skipped_lines[skip] > log.line[k - 1];
        ++skip;
      }
      if (!gap) continue;
      if (k - begin >= kMinPiece) {
        records.push_back(MakeRecord(log, guess.params, begin, k));
        rows_fitted[i] += k - begin;
        ++pieces[i];
      } else {
        ++short_pieces;
      }
      begin = k;
    }
    if (!log.skipped_lines.empty()) {
      rep.notes.push_back(log.path + ": " + std::to_string(log.skipped_lines.size()) +
                          " bad rows skipped (first: " + log.first_skip_reason + "); fitted in " +
                          std::to_string(pieces[i]) + " pieces" +
                          (short_pieces ? ", " + std::to_string(short_pieces) +
                                              " pieces under 50 rows left out"
                                        : ""));
    }
    if (rows_fitted[i] < 100)
      throw InputError(log.path + ": " + std::to_string(rows_fitted[i]) +
                       " rows to fit; identification needs at least 100");
  }
  if (!options.validate.empty()) {
    validation = ReadLog(options.validate, columns, &guess.params, limits);
    rep.validation_source = options.validate;
  } else {
    validation = logs.back();
    rep.validation_source = logs.back().path + " (last " +
                            std::to_string(static_cast<int>(100 * options.holdout_fraction)) +
                            " %, held out of the fit)";
  }

  const auto t0 = std::chrono::steady_clock::now();
  auto report = [&](const std::string& stage, double cost) {
    if (options.progress)
      options.progress({stage, 0, cost,
                        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0)
                            .count()});
  };
  report("read logs", 0.0);
  const EquationErrorResult ee =
      EquationErrorFit(records, guess.params, free, options.equation_error);
  rep.notes.insert(rep.notes.end(), ee.notes.begin(), ee.notes.end());
  report("equation error", ee.pressure_residual_rms);

  OutputErrorOptions oeo = options.output_error;
  oeo.progress = options.progress;
  std::vector<ParamId> main_free, valve_free;
  for (ParamId id : free)
    (AllParams()[static_cast<int>(id)].valve ? valve_free : main_free).push_back(id);
  rep.fit = OutputErrorFit(records, ee.plant, main_free, oeo);
  if (!rep.fit.converged) rep.notes.push_back("Ceres: " + rep.fit.termination);
  if (!valve_free.empty()) {
    // Eq. (4) from the u -> x_v channel alone; the x, p_c fit is driven by the measured x_v and
    // does not involve the valve, so the two fits are separate and their cross-covariance is 0.
    rep.valve_fit = ValveFit(records, rep.fit.plant, valve_free, oeo);
    rep.valve_fitted = true;
    for (ParamId id : valve_free) ParamRef(rep.fit.plant, id) = ParamRef(rep.valve_fit.plant, id);
    if (!rep.valve_fit.converged) rep.notes.push_back("Ceres (valve): " + rep.valve_fit.termination);
  }
  // Covariance of `free` in --free order, block-diagonal over the two fits.
  const auto index_in = [](const std::vector<ParamId>& v, ParamId id) {
    return static_cast<std::size_t>(std::find(v.begin(), v.end(), id) - v.begin());
  };
  const std::size_t nf = free.size();
  rep.covariance = Eigen::MatrixXd::Zero(nf, nf);
  rep.covariance_white = Eigen::MatrixXd::Zero(nf, nf);
  bool cov_ok = main_free.empty() || rep.fit.covariance_ok;
  if (!valve_free.empty()) cov_ok = cov_ok && rep.valve_fit.covariance_ok;
  for (std::size_t i = 0; i < nf; ++i) {
    for (std::size_t j = 0; j < nf; ++j) {
      const bool vi = AllParams()[static_cast<int>(free[i])].valve;
      const bool vj = AllParams()[static_cast<int>(free[j])].valve;
      if (vi != vj) continue;
      const std::vector<ParamId>& group = vi ? valve_free : main_free;
      const OutputErrorResult& f = vi ? rep.valve_fit : rep.fit;
      const std::size_t a = index_in(group, free[i]), b = index_in(group, free[j]);
      rep.covariance(i, j) = f.covariance(a, b);
      rep.covariance_white(i, j) = f.covariance_white(a, b);
    }
  }

  const std::size_t n = free.size();
  rep.correlation = Eigen::MatrixXd::Constant(n, n, std::numeric_limits<double>::quiet_NaN());
  if (cov_ok) {
    for (std::size_t i = 0; i < n; ++i)
      for (std::size_t j = 0; j < n; ++j)
        rep.correlation(i, j) = rep.covariance(i, j) /
                                std::sqrt(rep.covariance(i, i) * rep.covariance(j, j));
  } else {
    rep.notes.push_back("covariance could not be computed (rank-deficient Jacobian)");
  }
  PlantParams<double> g = guess.params, e = ee.plant, f = rep.fit.plant;
  for (const ParamInfo& info : AllParams()) {
    ParamEstimate pe;
    pe.key = info.key;
    pe.guess = ParamRef(g, info.id);
    pe.equation_error = ParamRef(e, info.id);
    pe.value = ParamRef(f, info.id);
    const auto it = std::find(free.begin(), free.end(), info.id);
    pe.free = it != free.end();
    if (pe.free) {
      const std::size_t i = it - free.begin();
      pe.std = std::sqrt(rep.covariance(i, i));
      pe.std_white = std::sqrt(rep.covariance_white(i, i));
    }
    rep.params.push_back(pe);
  }

  report("validation replay (CVODE)", 0.0);
  try {
    LogData slice = SliceForReplay(validation, val_begin);
    // The replay starts from the validation data's first state. Its velocity is estimated like
    // the fit's, by shooting over the first segment with the identified parameters fixed: an SG
    // derivative there gave 4 % x NRMSE instead of 0.3 % (x is an integrator in open loop).
    const std::size_t n0 = std::min<std::size_t>(slice.rows(), 200);
    if (n0 >= 50) {
      const FitRecord head = MakeRecord(slice, rep.fit.plant, 0, n0);
      OutputErrorOptions so = oeo;
      so.progress = nullptr;
      so.segment_s = head.t.back() - head.t.front() + 1.0;
      const OutputErrorResult r0 = OutputErrorFit({head}, rep.fit.plant, {}, so);
      slice.v.assign(slice.rows(), 0.0);
      slice.v[0] = r0.first_states[0][1];
      if (validation.xv_dot.empty() && rep.fit.plant.valve.delay == 0.0) {
        const auto sp = SpoolInitialState(slice, rep.fit.plant, std::min<std::size_t>(n0, 30));
        slice.xv_dot.assign(slice.rows(), 0.0);
        slice.xv[0] = sp[0];
        slice.xv_dot[0] = sp[1];
      }
    }
    IntegratorConfig ic;
    ic.type = "cvode";
    rep.validation = Replay(slice, rep.fit.plant, ic);
    rep.validation_ok = true;
  } catch (const NumericalError& err) {
    rep.validation_error = err.what();
    rep.notes.push_back(std::string("validation replay failed: ") + err.what());
  }

  // The identified plant file: the guess with the fitted values, plus the record of the fit.
  rep.identified = guess;
  rep.identified.params = rep.fit.plant;
  Json id;
  id["hydtune_version"] = HYDTUNE_VERSION;
  Json params = Json::object();
  std::vector<std::string> free_keys;
  for (const ParamEstimate& pe : rep.params) {
    Json p = {{"value", pe.value}, {"free", pe.free}, {"guess", pe.guess}};
    if (pe.free) {
      p["std"] = std::isfinite(pe.std) ? Json(pe.std) : Json(nullptr);
      p["std_white_residuals"] = std::isfinite(pe.std_white) ? Json(pe.std_white) : Json(nullptr);
      p["equation_error"] = pe.equation_error;
      free_keys.push_back(pe.key);
    } else {
      p["std"] = 0.0;
    }
    params[pe.key] = p;
  }
  id["parameters"] = params;
  Json corr = Json::array();
  for (std::size_t i = 0; i < n; ++i) {
    Json row = Json::array();
    for (std::size_t j = 0; j < n; ++j)
      row.push_back(std::isfinite(rep.correlation(i, j)) ? Json(rep.correlation(i, j))
                                                         : Json(nullptr));
    corr.push_back(row);
  }
  // Free parameters in the order of --free.
  std::vector<std::string> order;
  for (ParamId pid : free) order.push_back(AllParams()[static_cast<int>(pid)].key);
  rep.free_keys = order;
  id["correlation"] = {{"parameters", order}, {"matrix", corr}};
  const OutputErrorResult& fit = rep.fit;
  id["final_cost"] = fit.final_cost;
  id["initial_cost"] = fit.initial_cost;
  id["iterations"] = fit.iterations;
  id["converged"] = fit.converged;
  id["residual_rms"] = {{"x_m", fit.x.rms}, {"pc_Pa", fit.pc.rms}};
  id["residual_autocorrelation"] = {
      {"x", {{"lag1", fit.x.rho1}, {"positive_sum", fit.x.acf_sum}}},
      {"pc", {{"lag1", fit.pc.rho1}, {"positive_sum", fit.pc.acf_sum}}}};
  id["sigma_method"] =
      "std: cluster-robust (sandwich) covariance H^-1 (sum_c g_c g_c^T) H^-1 x C/(C-1) over "
      "clusters of consecutive shooting segments (cluster_s), H = J^T J including the shooting "
      "states: it accounts for any autocorrelation of the 1 kHz residuals within a cluster. "
      "std_white_residuals: ceres::Covariance (SPARSE_QR) x residual variance "
      "sum(r^2)/(N - n_params), which assumes white residuals. correlation_factor: "
      "1 + 2 sum rho_k over the initial positive run of the residual autocorrelation (Geyer, "
      "lags 1..50, worst channel), the effective-sample-size inflation, for reference";
  id["sigma_clusters"] = fit.clusters;
  id["residual_variance"] = fit.residual_variance;
  id["correlation_factor"] = fit.correlation_factor;
  id["method"] = {
      {"equation_error", {{"savitzky_golay_window_s", options.equation_error.window_s},
                          {"savitzky_golay_order", options.equation_error.order}}},
      {"output_error",
       {{"segment_s", oeo.segment_s},
        {"integrator", "RK4 on ceres::Jet, " + std::to_string(oeo.substeps) +
                           " step(s) per sample, x_v and p_s cubic (4-point Lagrange) between samples"},
        {"shooting_states", "x, v, pc per segment"},
        {"loss", "Huber per sample (square-root transform inside the residual), scale in "
                 "noise sigmas of the channel"},
        {"huber_scale", oeo.huber_scale},
        {"segments", fit.segments},
        {"cluster_s", oeo.cluster_s},
        {"residuals", fit.residuals}}}};
  Json val = {{"source", rep.validation_source}, {"ok", rep.validation_ok}};
  if (rep.validation_ok) {
    val["x_nrmse_percent"] = rep.validation.fit.x_nrmse_percent;
    val["pc_nrmse_percent"] = rep.validation.fit.pc_nrmse_percent;
    val["x_rms_m"] = rep.validation.fit.x_rms_m;
    val["pc_rms_Pa"] = rep.validation.fit.pc_rms_Pa;
  } else {
    val["error"] = rep.validation_error;
  }
  id["validation"] = val;
  if (rep.valve_fitted) {
    const OutputErrorResult& v = rep.valve_fit;
    id["valve_fit"] = {{"channel", "u -> xv, eq. (4), command held over each sample"},
                       {"final_cost", v.final_cost},
                       {"iterations", v.iterations},
                       {"converged", v.converged},
                       {"segments", v.segments},
                       {"residual_rms_xv_m", v.x.rms},
                       {"residual_variance", v.residual_variance},
                       {"cross_covariance_with_other_parameters", 0}};
  }
  Json logs_j = Json::array();
  for (std::size_t i = 0; i < logs.size(); ++i)
    logs_j.push_back({{"path", logs[i].path},
                      {"sha256", Sha256File(logs[i].path)},
                      {"rows", logs[i].rows()},
                      {"rows_fitted", rows_fitted[i]},
                      {"pieces", pieces[i]},
                      {"skipped_rows", logs[i].skipped_lines.size()}});
  id["logs"] = logs_j;
  if (!options.validate.empty())
    id["validation_log"] = {{"path", options.validate}, {"sha256", Sha256File(options.validate)}};
  if (!options.columns.empty())
    id["columns"] = {{"path", options.columns}, {"sha256", Sha256File(options.columns)}};
  id["notes"] = rep.notes;
  rep.identified.identification = id;
  return rep;
}

}  // namespace hydtune
