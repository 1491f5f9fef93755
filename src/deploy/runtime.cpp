#include "deploy/runtime.h"

#include <cmath>

#include "core/errors.h"
#include "core/plant_config.h"

namespace hydtune::deploy {

Runtime Runtime::Load(const std::string& file, const std::string& use,
                      const RuntimeOptions& options) {
  const Json j = LoadJsonFile(file);
  if (!j.is_object() || j.value("schema", "") != "hydtune.controller/1")
    throw InputError(file + ": key 'schema': expected \"hydtune.controller/1\"");
  ObjectReader root(j, file, "");
  Runtime r;
  r.o_ = options;
  const double rate = root.Positive("sample_rate", Dimension::kCyclicFrequency);
  r.dt_ = 1.0 / rate;
  // The law's model: the controller block's own "model" (model-based laws), else the spool
  // limit from "saturation" on the default plant.
  const Json& block = use == "pd_baseline" ? j.at("pd_baseline").at("controller") : j.at("controller");
  PlantParams<double> model;
  const Json& ctl = j.at("controller");
  if (ctl.contains("model")) model = PlantFromJson(ctl["model"], file, "controller.model").params;
  model.valve.spool_limit = root.Object("saturation").Positive("spool_limit", Dimension::kLength);
  r.model_ = model;
  const std::string slash = file.substr(0, file.find_last_of('/') == std::string::npos
                                               ? 0 : file.find_last_of('/'));
  r.law_ = ControllerFromJson(ObjectReader(block, file, use == "pd_baseline"
                                                            ? "pd_baseline.controller"
                                                            : "controller"),
                              model, slash.empty() ? "." : slash);
  r.null_ = NullSpool(model, StaticPressure(model, model.supply_pressure), model.supply_pressure);
  r.Reset();
  return r;
}

void Runtime::Reset() noexcept {
  law_->Reset();
  last_u_ = null_;
}

Command Runtime::Step(double t, const Measurement& m, const SignalSample& ref) noexcept {
  Command c;
  const double vals[] = {m.x, m.v, m.pc, m.ps, m.xv, m.xv_dot};
  for (double v : vals)
    if (!std::isfinite(v)) c.faults |= kFaultNonFinite;
  for (double v : ref)
    if (!std::isfinite(v)) c.faults |= kFaultNonFinite;
  const double ext = m.x - model_.retracted_length;
  if (!c.faults &&
      (!(ext > 0.0 && ext < model_.stroke) || !(m.ps > 0.0 && m.ps < 2.0 * model_.supply_pressure) ||
       !(m.pc > model_.cavitation_pressure && m.pc < 2.0 * model_.supply_pressure)))
    c.faults |= kFaultOutOfRange;
  double u = null_;
  if (!c.faults) {
    u = law_->Step(t, m, ref, dt_);
    if (!std::isfinite(u)) {
      c.faults |= kFaultBadCommand;
      u = null_;
    }
  }
  u = SaturateCommand(model_, u);
  // Rate-limited from the last command; after Reset that is the safe null (a bumpless start).
  if (o_.rate_limit > 0.0) {
    const double du = o_.rate_limit * dt_;
    u = std::fmin(std::fmax(u, last_u_ - du), last_u_ + du);
  }
  last_u_ = u;
  c.u = u;
  return c;
}

}  // namespace hydtune::deploy
