#include "identify/identify.h"

#include <algorithm>
#include <chrono>

#include "core/errors.h"
#include "io/json_reader.h"
#include "identify/valve_fit.h"

namespace hydtune {
namespace {

// The piston fit from the equation-error start, then the valve's own fit (eq. (4) from the
// u -> x_v channel alone: the x, p_c fit is driven by the measured x_v and does not involve
// the valve). Sets fit, valve_fit, valve_fitted and plant.
void RunFits(const std::vector<FitRecord>& records, const PlantParams<double>& start,
             const std::vector<ParamId>& free, const OutputErrorOptions& options,
             Identification* id) {
  std::vector<ParamId> piston_free, valve_free;
  for (ParamId p : free)
    (AllParams()[static_cast<int>(p)].valve ? valve_free : piston_free).push_back(p);
  id->fit = OutputErrorFit(records, start, piston_free, options);
  if (!id->fit.converged) id->notes.push_back("output-error fit: " + id->fit.termination);
  id->plant = id->fit.plant;
  if (valve_free.empty()) return;
  id->valve_fit = ValveFit(records, id->fit.plant, valve_free, options);
  id->valve_fitted = true;
  for (ParamId p : valve_free) ParamRef(id->plant, p) = ParamRef(id->valve_fit.plant, p);
  if (!id->valve_fit.converged) id->notes.push_back("valve fit: " + id->valve_fit.termination);
}

// Sigmas, correlation and the table of estimates.
void Summarize(const PlantParams<double>& guess, const PlantParams<double>& equation_error,
               const std::vector<ParamId>& free, Identification* id) {
  const CombinedCovariance c =
      CombineCovariance(free, id->fit, id->valve_fitted ? &id->valve_fit : nullptr);
  id->covariance = c.covariance;
  id->covariance_white = c.covariance_white;
  id->correlation = c.correlation;
  if (!c.ok) id->notes.push_back("covariance could not be computed (rank-deficient Jacobian)");
  id->params = Estimates(guess, equation_error, id->plant, free, c);
  for (ParamId p : free) id->free_keys.push_back(AllParams()[static_cast<int>(p)].key);
}

// The separate validation log, or the held-out tail of the last fitted log.
void Validate(const std::vector<LogData>& logs, const std::optional<LogData>& validation,
              std::size_t holdout_begin, const IdentifyOptions& options,
              const OutputErrorOptions& shooting, Identification* id) {
  const LogData& log = validation ? *validation : logs.back();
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
}

}  // namespace

std::vector<ParamId> ParseFreeParams(const std::vector<std::string>& keys) {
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

Identification Identify(const PlantParams<double>& guess, const std::vector<LogData>& logs,
                        const std::optional<LogData>& validation,
                        const IdentifyOptions& options) {
  if (logs.empty()) throw InputError("identify needs at least one --log");
  const std::vector<ParamId> free = options.free.empty() ? ParseFreeParams({}) : options.free;
  for (std::size_t i = 0; i < free.size(); ++i)
    HYDTUNE_CHECK(std::find(free.begin() + i + 1, free.end(), free[i]) == free.end(),
                  "IdentifyOptions::free holds a parameter twice");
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
  const EquationErrorResult ee =
      EquationErrorFit(cut.records, guess, free, options.equation_error);
  id.notes.insert(id.notes.end(), ee.notes.begin(), ee.notes.end());
  report("equation error", ee.pressure_residual_rms);

  OutputErrorOptions shooting = options.output_error;
  shooting.progress = options.progress;
  RunFits(cut.records, ee.plant, free, shooting, &id);
  Summarize(guess, ee.plant, free, &id);
  report("validation replay (CVODE)", 0.0);
  Validate(logs, validation, cut.holdout_begin, options, shooting, &id);
  return id;
}

}  // namespace hydtune
