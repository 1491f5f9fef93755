#include "identify/identify.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>

#include "core/errors.h"
#include "io/json_reader.h"
#include "io/units.h"
#include "identify/log_check.h"
#include "identify/valve_fit.h"

namespace hydtune {
namespace {

// The piston fit from the equation-error start, then the valve's own fit (eq. (4) from the
// u -> x_v channel alone: the x, p_c fit is driven by the measured x_v and does not involve
// the valve). Sets fit, valve_fit, valve_fitted and plant.
// Every fixed parameter is score-tested in the fit of its channels; with the valve pair fixed,
// a valve fit of the shooting states alone tests it (valve_check).
void RunFits(const std::vector<FitRecord>& records, const PlantParams<double>& start,
             const SensorBias<double>& start_bias, const std::vector<ParamId>& free,
             const OutputErrorOptions& options, Identification* id) {
  std::vector<ParamId> piston_free, valve_free, piston_fixed, valve_fixed;
  for (const ParamInfo& p : ParamsOf(start.configuration)) {
    const bool is_free = std::find(free.begin(), free.end(), p.id) != free.end();
    if (!is_free) (p.valve ? valve_fixed : piston_fixed).push_back(p.id);
  }
  for (ParamId p : free)
    (AllParams()[static_cast<int>(p)].valve ? valve_free : piston_free).push_back(p);
  OutputErrorOptions piston = options, valve = options;
  piston.score_candidates = piston_fixed;
  valve.score_candidates = valve_fixed;
  // The valve fit is driven by the exact command, so a right valve model leaves white x_v
  // residuals (Ljung-Box p = 0.95 on the example) and the scores need no long bandwidth; 0.3 s
  // there hid a 10 % slow valve on a 12 s log (z -3.1).
  valve.score_bandwidth_s = 0.02;
  id->fit = OutputErrorFit(records, start, piston_free, piston, start_bias);
  if (!id->fit.converged) id->notes.push_back("output-error fit: " + id->fit.termination);
  id->plant = id->fit.plant;
  id->bias = id->fit.bias;
  if (valve_free.empty()) {
    if (!valve_fixed.empty()) id->valve_check = ValveFit(records, id->fit.plant, {}, valve);
    return;
  }
  id->valve_fit = ValveFit(records, id->fit.plant, valve_free, valve);
  id->valve_fitted = true;
  for (ParamId p : valve_free) ParamRef(id->plant, p) = ParamRef(id->valve_fit.plant, p);
  if (!id->valve_fit.converged) id->notes.push_back("valve fit: " + id->valve_fit.termination);
}

// Sigmas, correlation and the table of estimates.
void Summarize(const PlantParams<double>& guess, const PlantParams<double>& equation_error,
               const SensorBias<double>& start_bias, const std::vector<ParamId>& free,
               Identification* id) {
  const CombinedCovariance c =
      CombineCovariance(free, id->fit, id->valve_fitted ? &id->valve_fit : nullptr);
  id->covariance = c.covariance;
  id->covariance_white = c.covariance_white;
  id->correlation = c.correlation;
  if (!c.ok) id->notes.push_back("covariance could not be computed (rank-deficient Jacobian)");
  id->params = Estimates({guess, {}}, {equation_error, start_bias}, {id->plant, id->bias}, free, c);
  for (ParamId p : free) id->free_keys.push_back(AllParams()[static_cast<int>(p)].key);
}

// `log` as the identified sensors would have read it without their biases.
LogData Unbiased(const LogData& log, const SensorBias<double>& bias) {
  LogData out = log;
  for (double& p : out.pc) p -= bias.pc;
  for (double& p : out.ps) p -= bias.ps;
  return out;
}

// The separate validation log, or the held-out tail of the last fitted log, with the identified
// sensor biases taken off its p_c and p_s.
void Validate(const std::vector<LogData>& logs, const std::optional<LogData>& validation,
              std::size_t holdout_begin, const IdentifyOptions& options,
              const OutputErrorOptions& shooting, Identification* id) {
  const LogData log = Unbiased(validation ? *validation : logs.back(), id->bias);
  id->validation = ReplayHoldout(log, validation ? 0 : holdout_begin, id->plant, shooting);
  if (validation) {
    id->validation.source = validation->path;
    id->validation.log_path = validation->path;
  } else {
    id->validation.source = logs.back().path + " (last " +
                            std::to_string(static_cast<int>(100 * options.holdout_fraction)) +
                            " %, held out of the fit)";
  }
  if (!id->validation.ok)
    id->notes.push_back("validation replay failed: " + id->validation.error);
  NoiseFloor(log, validation ? 0 : holdout_begin, id->plant, shooting, options.seed,
             &id->validation);
}

// A figure in a sentence: 3 significant digits (io's message formatter).
std::string Figure(double v) { return ShortNumber(3, v); }

// The channels' noise ratios and whiteness, and the validation's figures against its noise
// floor (diagnostics.h).
void DiagnoseChannels(const OutputErrorResult& vf, bool has_valve, Identification* id) {
  Diagnostics& d = id->diagnostics;
  const OutputErrorResult& f = id->fit;
  // A right model leaves the sensor noise and the response to the supply's noise, which drives
  // the piston fit: the ratio is against both.
  auto channel = [&](const std::string& name, const ChannelStats& st) {
    const double n = std::hypot(st.noise_estimate, st.supply_response);
    d.noise.push_back(
        {name, st.rms, n, st.noise_estimate, st.supply_response, n > 0.0 ? st.rms / n : 0.0});
    d.whiteness.push_back(LjungBox(name, st.acf, st.samples));
    // The pressures only: x's response is an integrated, slow walk that the segments' shooting
    // states absorb in the fit, so its simulated factor over-states a right model's (13.3
    // against a measured 6.0 on the designed excite log; x's response RMS 1.4 x its residual
    // with x_v noise, tests/unit/identify_test.cpp); a pressure's is within the segment.
    if (name != "xv" && name != "x")
      d.expected_autocorrelation_factor =
          std::max(d.expected_autocorrelation_factor, 1.0 + 2.0 * st.expected_acf_sum);
  };
  channel("x", f.x);
  if (d.four_way) {
    channel("pa", f.pa);
    channel("pb", f.pb);
  } else {
    channel("pc", f.pc);
  }
  if (has_valve) channel("xv", vf.x);
  d.validation_nrmse = d.validation_pc_nrmse = std::numeric_limits<double>::quiet_NaN();
  d.validation_pa_nrmse = d.validation_pb_nrmse = std::numeric_limits<double>::quiet_NaN();
  if (id->validation.ok) {
    const ReplayFit& rf = id->validation.replay.fit;
    d.validation_nrmse = rf.x_nrmse_percent;
    d.validation_pc_nrmse = rf.pc_nrmse_percent;
    d.validation_pa_nrmse = rf.pa_nrmse_percent;
    d.validation_pb_nrmse = rf.pb_nrmse_percent;
  }
  d.validation_noise_floor = id->validation.x_noise_floor_percent;
  d.validation_pc_noise_floor = id->validation.pc_noise_floor_percent;
  d.validation_pa_noise_floor = id->validation.pa_noise_floor_percent;
  d.validation_pb_noise_floor = id->validation.pb_noise_floor_percent;
}

// The score tests (d.scores, both fits'), their p-values (one-sided for a parameter at 0 that may
// not go below it; two-sided for the null offset and the sensor biases, which may) and
// significance, largest statistic first, and the significant ones' keys.
void DiagnoseScores(const ConsistencyLimits& lim, Diagnostics* diagnostics) {
  Diagnostics& d = *diagnostics;
  for (ScoreTest& s : d.scores) {
    s.p_value = std::erfc(std::abs(s.z) / std::sqrt(2.0));
    const auto info = FindParam(s.key);
    const bool at_floor =
        s.value == 0.0 && info && !info->strictly_positive && !info->may_be_negative;
    if (at_floor && s.step < 0.0) s.p_value = 1.0;
    s.significant = s.statistic > 0.0 && std::abs(s.z) > CriticalZ(lim.score_level, s.clusters) &&
                    s.p_value < 1.0;
  }
  std::stable_sort(d.scores.begin(), d.scores.end(),
                   [](const ScoreTest& a, const ScoreTest& b) { return a.statistic > b.statistic; });
  for (const ScoreTest& s : d.scores)
    if (s.significant) d.suggested_free.push_back(s.key);
}

// Each failed consistency check in a sentence, and `consistent`.
void ConsistencyWarnings(const ConsistencyLimits& lim, bool validation_ok,
                         Diagnostics* diagnostics) {
  Diagnostics& d = *diagnostics;
  std::vector<std::string>& w = d.warnings;
  for (const NoiseRatio& n : d.noise) {
    if (n.ratio > lim.max_noise_ratio)
      w.push_back("The " + n.channel + " residuals are " + Figure(n.ratio) +
                  " times the measurement noise (at most " + Figure(lim.max_noise_ratio) +
                  " for a right model): the model does not explain the " + n.channel + " data.");
  }
  if (d.autocorrelation_factor > d.autocorrelation_limit)
    w.push_back("The residuals are strongly autocorrelated (factor " +
                Figure(d.autocorrelation_factor) + ", at most " +
                Figure(d.autocorrelation_limit) +
                " for a right model): a systematic error is left in them.");
  if (std::isfinite(d.validation_nrmse) && std::isfinite(d.validation_noise_floor) &&
      d.validation_nrmse > lim.max_validation_ratio * d.validation_noise_floor)
    w.push_back("The validation x NRMSE is " + Figure(d.validation_nrmse) + " %, " +
                Figure(d.validation_nrmse / d.validation_noise_floor) +
                " times the " + Figure(d.validation_noise_floor) +
                " % a perfect model would get from the noise alone: the model does not predict "
                "data it was not fitted to.");
  if (!validation_ok)
    w.push_back("The validation replay failed, so the model could not be checked on data it "
                "was not fitted to.");
  for (const WhitenessTest& t : d.whiteness) {
    // The valve fit is driven by the exact command, so a right model leaves white x_v residuals;
    // the piston fit is driven by the measured (noisy) x_v and p_s, which colours even a right
    // model's x and p_c residuals, so their tests are reported but do not decide.
    if (t.channel == "xv" && t.p_value < lim.whiteness_level)
      w.push_back("The xv residuals are not white (Ljung-Box p = " + Figure(t.p_value) +
                  "): the valve model does not explain the command-to-spool response.");
  }
  if (!d.suggested_free.empty()) {
    std::string list;
    for (const std::string& k : d.suggested_free) list += (list.empty() ? "" : ", ") + k;
    w.push_back("Fixed parameters the data say are wrong, most significant first: " + list +
                " (score tests; try --free auto).");
  }
  d.consistent = w.empty();
  if (!d.consistent)
    w.insert(w.begin(), "The model is not consistent with the data: the reported sigma covers "
                        "the measurement noise only, not the model error, and the estimates "
                        "may be biased by more than it says.");
}

// The diagnostics of one identification (diagnostics.h).
void Diagnose(const ConsistencyLimits& lim, Identification* id) {
  Diagnostics& d = id->diagnostics;
  d = Diagnostics{};
  const OutputErrorResult& vf = id->valve_fitted ? id->valve_fit : id->valve_check;
  const bool has_valve = id->valve_fitted || vf.segments > 0;
  d.residual_variance = id->fit.residual_variance;
  d.autocorrelation_factor = id->fit.correlation_factor;
  d.four_way = id->plant.configuration == Configuration::kFourWay;
  DiagnoseChannels(vf, has_valve, id);
  // The supply's noise colours even a right model's residuals: the limit is twice the factor
  // that its simulated residual has, when that is above half the calibrated limit.
  d.autocorrelation_limit =
      std::max(lim.max_autocorrelation_factor, 2.0 * d.expected_autocorrelation_factor);
  d.scores = id->fit.scores;
  if (has_valve) d.scores.insert(d.scores.end(), vf.scores.begin(), vf.scores.end());
  DiagnoseScores(lim, &d);
  ConsistencyWarnings(lim, id->validation.ok, &d);
}

// A non-finite equation-error residual is a named numerical failure (its rows met a value the
// model cannot take), never a "nan" cost passed on to the output-error fit.
void RequireFinite(const EquationErrorResult& ee, const std::vector<FitRecord>& records) {
  const bool p = std::isfinite(ee.pressure_residual_rms), l = std::isfinite(ee.load_residual_rms);
  if (p && l) return;
  throw NumericalError(std::string("identify: the equation-error stage failed: the residual of ") +
                           (p ? "the load equation (6)" : "the pressure equation (1)-(3)") +
                           " is not finite over the logs; check the logs' units (--columns) "
                           "and the guess",
                       records.empty() || records[0].t.empty() ? 0.0 : records[0].t[0]);
}

}  // namespace

std::vector<ParamId> ParseFreeParams(const std::vector<std::string>& keys,
                                     Configuration configuration, const std::string& model) {
  const std::vector<ParamInfo>& params = ParamsOf(configuration);
  std::vector<std::string> names;
  std::string list;
  for (const auto& p : params) {
    names.push_back(p.key);
    list += (list.empty() ? "" : ", ") + std::string(p.key);
  }
  const bool four_way = configuration == Configuration::kFourWay;
  std::vector<ParamId> out;
  for (const std::string& k : keys.empty() ? DefaultFreeParams() : keys) {
    const auto info = FindParam(k);
    const bool here = info && std::any_of(params.begin(), params.end(),
                                          [&](const ParamInfo& p) { return p.id == info->id; });
    if (info && !here) {
      // A parameter of the other configuration: named with the plant file's key that says so.
      const std::string other = four_way ? "three_way" : "four_way";
      std::string hint;
      if (k == "leakage") hint = " (did you mean 'leakage_internal'?)";
      if (k == "leakage_internal") hint = " (did you mean 'leakage'?)";
      if (k == "dead_volume") hint = " (did you mean 'dead_volume_a' or 'dead_volume_b'?)";
      if (k == "dead_volume_a" || k == "dead_volume_b") hint = " (did you mean 'dead_volume'?)";
      throw InputError("--free: '" + k + "' is a parameter of a \"" + other + "\" plant only; " +
                       (model.empty() ? std::string("the plant") : model) +
                       " is \"" + (four_way ? "four_way" : "three_way") +
                       "\" (key 'configuration')" + hint + "; expected some of " + list);
    }
    if (!info) {
      const std::string near = NearestName(k, names);
      throw InputError("--free: unknown parameter '" + k + "'" +
                       (near.empty() ? "" : " (did you mean '" + near + "'?)") +
                       "; expected some of " + list + ", or auto");
    }
    if (std::find(out.begin(), out.end(), info->id) != out.end())
      throw InputError("--free: '" + k + "' given twice");
    out.push_back(info->id);
  }
  return out;
}

Identification Identify(const PlantParams<double>& guess, const std::vector<LogData>& logs,
                        const std::optional<LogData>& validation,
                        const IdentifyOptions& options) {
  if (logs.empty()) throw InputError("identify needs at least one --log");
  const std::vector<ParamId> free =
      options.free.empty() ? ParseFreeParams({}, guess.configuration) : options.free;
  for (ParamId p : free) {
    const ParamInfo& info = AllParams()[static_cast<int>(p)];
    const auto& mine = ParamsOf(guess.configuration);
    if (std::none_of(mine.begin(), mine.end(), [&](const ParamInfo& q) { return q.id == p; }))
      throw InputError(std::string("identify: ") + info.key + " is no parameter of a " +
                       (guess.configuration == Configuration::kFourWay ? "four-way" : "three-way") +
                       " plant");
  }
  for (std::size_t i = 0; i < free.size(); ++i)
    HYDTUNE_CHECK(std::find(free.begin() + i + 1, free.end(), free[i]) == free.end(),
                  "IdentifyOptions::free holds a parameter twice");
  // A log that cavitates, exceeds the supply, hits an end stop or limit-cycles is named as such
  // (log_check.h) before a fit fails on it.
  for (const LogData& log : logs) CheckLogConditions(log, guess);
  if (validation) CheckLogConditions(*validation, guess);
  Identification id;
  const RecordCut cut = CutRecords(logs, guess, validation ? 0.0 : options.holdout_fraction);
  id.logs = cut.logs;
  id.notes = cut.notes;

  const auto t0 = std::chrono::steady_clock::now();
  auto report = [&](const std::string& stage, double cost) {
    if (options.progress)
      options.progress({stage, 0, cost,
                        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0)
                            .count()});
  };
  report("read logs", 0.0);
  EquationErrorResult ee;
  SensorBias<double> start_bias;  // 0, but in --free auto's refits
  if (options.start) {
    ee.plant = *options.start;  // --free auto's refit: from the step before, not the guess
    start_bias = options.start_bias;
  } else {
    ee = EquationErrorFit(cut.records, guess, free, options.equation_error);
    RequireFinite(ee, cut.records);
    id.notes.insert(id.notes.end(), ee.notes.begin(), ee.notes.end());
    report("equation error", ee.pressure_residual_rms);
  }

  OutputErrorOptions shooting = options.output_error;
  shooting.progress = options.progress;
  shooting.supply_noise_seed = options.seed;
  RunFits(cut.records, ee.plant, start_bias, free, shooting, &id);
  Summarize(guess, ee.plant, start_bias, free, &id);
  report("validation replay (CVODE)", 0.0);
  Validate(logs, validation, cut.holdout_begin, options, shooting, &id);
  Diagnose(options.limits, &id);
  return id;
}

namespace {

// What every refit of --free auto fits.
struct AutoData {
  const PlantParams<double>& guess;
  const std::vector<LogData>& logs;
  const std::optional<LogData>& validation;
};

// The refit with candidate `s` freed, from `prev`'s solution with the candidate moved by its
// score test's step (kept inside its bound), so that the refit starts near the optimum it
// points to. Nothing, with `why`, when the data cannot pin it: its correlation with another
// free parameter, or its sigma.
std::optional<Identification> RefitWith(const AutoData& data, const ScoreTest& s,
                                        const Identification& prev, const IdentifyOptions& o,
                                        std::string* why) {
  IdentifyOptions next = o;
  const ParamInfo info = *FindParam(s.key);
  next.free.push_back(info.id);
  PlantParams<double> start = prev.plant;
  SensorBias<double> bias = prev.bias;
  double& p = ParamRef(start, bias, info.id);
  const double v = p + s.step;
  p = info.may_be_negative ? v : std::max(v, info.strictly_positive ? 0.5 * p : 0.0);
  next.start = start;
  next.start_bias = bias;
  Identification trial = Identify(data.guess, data.logs, data.validation, next);
  const std::size_t k = trial.free_keys.size() - 1;
  double worst = 0.0;
  std::string with;
  for (std::size_t j = 0; j < k; ++j) {
    const double c = std::abs(trial.correlation(k, j));
    if (std::isfinite(c) && c > worst) {
      worst = c;
      with = trial.free_keys[j];
    }
  }
  SensorBias<double> trial_bias = trial.bias;
  const double value = ParamRef(trial.plant, trial_bias, info.id);
  const double sigma = std::sqrt(trial.covariance(k, k));
  if (worst > 0.99)
    *why = s.key + ": correlated " + Figure(worst) + " with " + with +
           ", so the data cannot tell them apart";
  else if (!(sigma <= std::abs(value)))
    *why = s.key + ": its sigma (" + Figure(sigma) + ") exceeds its value (" + Figure(value) + ")";
  if (!why->empty()) return std::nullopt;
  return trial;
}

// On a four-way plant the valve's null offset passes a flow between the chambers as the internal
// leakage does (correlated 0.998 on the four-way case's log), and its one-step refit left less
// misfit than the leakage that was the truth: --free auto does not add it there (--free can).
bool NotAnAutoCandidate(const PlantParams<double>& plant, const std::string& key) {
  return plant.configuration == Configuration::kFourWay && key == "valve.null_offset";
}

// One step of --free auto: the largest significant scores not refused before are refitted (up
// to o.auto_trials of them, the score being a one-step linearisation) and the one that leaves
// the least misfit in noise units, sum over channels of (residual RMS / noise)^2, is returned.
// The fits' own costs are not comparable: each is weighted by its own residual RMS. `step`
// gets added, z, tried and rejected; a rejected candidate joins `refused`.
std::optional<Identification> AutoTrials(const AutoData& data, const Identification& prev,
                                         const IdentifyOptions& o,
                                         std::vector<std::string>* refused, AutoStep* step) {
  std::optional<Identification> best;
  double best_misfit = std::numeric_limits<double>::infinity();
  int tried = 0;
  for (const ScoreTest& s : prev.diagnostics.scores) {
    if (tried >= o.auto_trials) break;
    if (!s.significant || std::find(refused->begin(), refused->end(), s.key) != refused->end())
      continue;
    if (NotAnAutoCandidate(prev.plant, s.key)) continue;
    ++tried;
    std::string why;
    std::optional<Identification> trial = RefitWith(data, s, prev, o, &why);
    if (!trial) {
      step->rejected.push_back(why);
      refused->push_back(s.key);
      continue;
    }
    double misfit = 0.0;
    for (const NoiseRatio& n : trial->diagnostics.noise) misfit += n.ratio * n.ratio;
    step->tried.push_back(s.key + ": misfit " + Figure(misfit));
    if (misfit < best_misfit) {
      best_misfit = misfit;
      step->added = s.key;
      step->z = s.z;
      best = std::move(trial);
    }
  }
  return best;
}

}  // namespace

Identification IdentifyAuto(const PlantParams<double>& guess, const std::vector<LogData>& logs,
                            const std::optional<LogData>& validation,
                            const IdentifyOptions& options) {
  IdentifyOptions o = options;
  o.free_auto = false;
  if (o.free.empty()) o.free = ParseFreeParams({}, guess.configuration);
  const AutoData data{guess, logs, validation};
  Identification result = Identify(guess, logs, validation, o);
  std::vector<AutoStep> steps = {
      {result.free_keys, "", 0.0, result.fit.final_cost, result.diagnostics.consistent, {}, {}}};
  std::vector<std::string> refused;  // candidates the data cannot pin, never retried
  std::string stop;
  for (int added = 0;; ++added) {
    if (result.diagnostics.consistent) {
      stop = "the fit is consistent with the noise";
      break;
    }
    if (added >= o.max_auto_steps) {
      stop = "the limit of " + std::to_string(o.max_auto_steps) + " added parameters";
      break;
    }
    AutoStep step;
    std::optional<Identification> best = AutoTrials(data, result, o, &refused, &step);
    if (!best) {
      stop = "no significant fixed parameter is left that the data can pin";
      if (!step.rejected.empty()) steps.back().rejected = step.rejected;
      break;
    }
    o.free.push_back(FindParam(step.added)->id);
    result = std::move(*best);
    step.free = result.free_keys;
    step.final_cost = result.fit.final_cost;
    step.consistent = result.diagnostics.consistent;
    steps.push_back(step);
  }
  result.auto_steps = std::move(steps);
  result.auto_stop = stop;
  return result;
}

}  // namespace hydtune
