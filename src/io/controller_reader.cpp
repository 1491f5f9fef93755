#include "io/controller_reader.h"

#include "core/controller_fields.h"
#include "core/errors.h"
#include "core/four_way_law.h"
#include "io/plant_config.h"
#include "io/signal_reader.h"

namespace hydtune {
namespace {

void ReadObserver(ObjectReader& r, ControllerConfig& out);

// The observer's rig settings: the offsets' initial spreads, the valve delay it models and the
// disturbance limit (core/observer.h).
void ReadObserverRigSettings(ObjectReader& o, ObserverConfig& oc) {
  oc.flow_offset_initial =
      o.NonNegative("flow_offset_initial", Dimension::kLength, oc.flow_offset_initial);
  oc.command_offset_initial =
      o.NonNegative("command_offset_initial", Dimension::kLength, oc.command_offset_initial);
  oc.delay = o.NonNegative("delay", Dimension::kTime, oc.delay);
  oc.disturbance_limit = o.NonNegative("disturbance_limit", Dimension::kForce, oc.disturbance_limit);
}
PlantParams<double> ReadLawModel(ObjectReader& r, const PlantParams<double>& plant,
                                 const std::string& base_dir);

// One gain of the field list from `r` (its leaf key), the field's current value as default.
void ReadGain(ObjectReader& r, const GainInfo& info, double& field) {
  const std::string key(info.leaf());
  field = info.bound == GainBound::kPositive ? r.Positive(key, info.dimension, field)
                                             : r.NonNegative(key, info.dimension, field);
}

// The gains of out's field list in `group` ("" for the top level), from `r`.
void ReadGains(ObjectReader& r, ControllerConfig& out, std::string_view group) {
  VisitGains(out, [&](const GainInfo& info, double& field) {
    if (info.group() == group) ReadGain(r, info, field);
  });
}

// The gains and options of a "backstepping" or "adaptive_backstepping" object (type read).
void ReadBackstepping(ObjectReader& r, const std::string& type, const PlantParams<double>& plant,
                      const std::string& base_dir, ControllerConfig& out) {
  BacksteppingConfig& c = out.backstepping;
  const bool four_way = plant.configuration == Configuration::kFourWay;
  if (four_way && type == "adaptive_backstepping")
    r.Fail("type", "\"adaptive_backstepping\" is not implemented for four_way: use "
                   "\"backstepping\" (the law on the load force A p_a - a p_b), \"pd\" or "
                   "\"open_loop\" on a four_way plant");
  c.model = ReadLawModel(r, plant, base_dir);
  if (four_way) out.backstepping.gains = FourWayDefaultGains();
  ReadGains(r, out, "");
  c.derivatives = r.Choice("derivatives", {"analytic", "numerical"}, "analytic") == "analytic"
                      ? DerivativeMode::kAnalytic
                      : DerivativeMode::kNumerical;
  c.flow = r.Choice("flow", {"exact", "paper"}, "exact") == "exact" ? FlowVariant::kExact
                                                                     : FlowVariant::kPaper;
  if (four_way && c.flow == FlowVariant::kPaper)
    r.Fail("flow", "expected \"exact\": eq. (6)'s \"paper\" approximation is a three-way "
                   "flow model, not implemented for four_way");
  c.guard = r.Number("guard", Dimension::kDimensionless, c.guard);
  if (!(c.guard > 0.0 && c.guard < 0.5)) r.Fail("guard", "expected 0 < guard < 0.5");
  if (auto f = r.OptionalObject("filter")) {
    c.filter = f->Choice("method", {"alpha_beta", "difference"}, c.filter);
    ReadAlphaBeta(*f, c.alpha, c.beta);
    f->Finish();
  }
  ReadObserver(r, out);
  if (type == "backstepping") return;
  AdaptiveConfig& a = out.adaptive;
  a.adapt_theta1 = r.Bool("adapt_theta1", true);
  a.adapt_theta2 = r.Bool("adapt_theta2", true);
  a.theta1_initial = r.Positive("theta1_initial", Dimension::kPressure, c.model.bulk_modulus);
  a.theta2_initial = r.Positive("theta2_initial", Dimension::kDimensionless,
                                c.model.bulk_modulus * c.model.flow_coefficient);
  a.theta1_min = r.Positive("theta1_min", Dimension::kPressure, 0.1 * c.model.bulk_modulus);
  a.theta1_max = r.Positive("theta1_max", Dimension::kPressure, 10.0 * c.model.bulk_modulus);
  a.theta2_min = r.Positive("theta2_min", Dimension::kDimensionless,
                            0.1 * c.model.bulk_modulus * c.model.flow_coefficient);
  a.theta2_max = r.Positive("theta2_max", Dimension::kDimensionless,
                            10.0 * c.model.bulk_modulus * c.model.flow_coefficient);
  if (!(a.theta1_min < a.theta1_max)) r.Fail("theta1_max", "expected theta1_min < theta1_max");
  if (!(a.theta2_min < a.theta2_max)) r.Fail("theta2_max", "expected theta2_min < theta2_max");
}

// "observer" {...} (ObserverConfig's fields; processes in SI per sqrt(s), see core/observer.h;
// on a four-way plant the pc_* keys serve each chamber),
// "disturbance_compensation" (only with an observer) and "friction_smoothing" [m/s] of a
// backstepping object.
void ReadObserver(ObjectReader& r, ControllerConfig& out) {
  BacksteppingConfig& c = out.backstepping;
  if (auto o = r.OptionalObject("observer")) {
    c.observer = ObserverConfig{};
    ObserverConfig& oc = *c.observer;
    oc.x_noise = o->Positive("x_noise", Dimension::kLength, oc.x_noise);
    oc.pc_noise = o->Positive("pc_noise", Dimension::kPressure, oc.pc_noise);
    oc.xv_noise = o->Positive("xv_noise", Dimension::kLength, oc.xv_noise);
    ReadGains(*o, out, "observer");  // process intensities (the field list)
    oc.x_initial = o->Positive("x_initial", Dimension::kLength, oc.x_initial);
    oc.v_initial = o->Positive("v_initial", Dimension::kVelocity, oc.v_initial);
    oc.pc_initial = o->Positive("pc_initial", Dimension::kPressure, oc.pc_initial);
    oc.xv_initial = o->Positive("xv_initial", Dimension::kLength, oc.xv_initial);
    oc.xv_dot_initial = o->Positive("xv_dot_initial", Dimension::kVelocity, oc.xv_dot_initial);
    oc.disturbance_initial =
        o->Positive("disturbance_initial", Dimension::kForce, oc.disturbance_initial);
    oc.substeps = static_cast<int>(o->Integer("substeps", oc.substeps, 1, 1000));
    oc.min_extension = o->NonNegative("min_extension", Dimension::kLength, oc.min_extension);
    oc.pc_min = o->Number("pc_min", Dimension::kPressure, oc.pc_min);
    oc.pc_max = o->Number("pc_max", Dimension::kPressure, oc.pc_max);
    if (o->Has("friction_smoothing"))
      oc.friction_smoothing = o->Positive("friction_smoothing", Dimension::kVelocity);
    ReadObserverRigSettings(*o, oc);
    const std::string bad = ValidateObserverConfig(oc);
    if (!bad.empty()) r.Fail("observer", bad);
    o->Finish();
  }
  if (r.Has("disturbance_compensation")) {
    if (!c.observer)
      r.Fail("disturbance_compensation", "needs an \"observer\" (d is the observer's estimate)");
    c.disturbance_compensation = r.Bool("disturbance_compensation", true);
  }
  if (r.Has("friction_smoothing"))
    c.friction_smoothing = r.Positive("friction_smoothing", Dimension::kVelocity);
  if (auto o = r.OptionalObject("supply_rate")) {
    c.supply_rate = o->Bool("enabled", true);
    c.supply_rate_bandwidth =
        o->Positive("bandwidth", Dimension::kFrequency, c.supply_rate_bandwidth);
    o->Finish();
  }
}

// "velocity": "measured" | "filter" of a pd; its "velocity_filter" [s] (the field list's,
// only with "filter") is refused without it.
void ReadPdVelocity(ObjectReader& r, PdGains& g) {
  g.velocity = r.Choice("velocity", {"measured", "filter"}, "measured") == "filter"
                   ? PdVelocity::kFilter
                   : PdVelocity::kMeasured;
  if (g.velocity != PdVelocity::kFilter && r.json().contains("velocity_filter"))
    r.Fail("velocity_filter", "needs \"velocity\": \"filter\"");
}

// The law's model of a model-based type: `plant`, or "model" (a path relative to base_dir, or an
// inline plant) of the same configuration.
PlantParams<double> ReadLawModel(ObjectReader& r, const PlantParams<double>& plant,
                                 const std::string& base_dir) {
  const Json* mj = r.OptionalRaw("model");
  if (!mj) return plant;
  PlantParams<double> m = PlantFromReference(*mj, base_dir, r.file(), r.KeyPath("model")).params;
  // The three-way law is on eq. (6)'s p_c, the four-way one on (F6)'s force: a model of the
  // other configuration would be read as the wrong plant.
  const bool four_way = plant.configuration == Configuration::kFourWay;
  if (m.configuration != plant.configuration)
    r.Fail("model", std::string("expected a \"") + (four_way ? "four_way" : "three_way") +
                        "\" model (\"configuration\"), as the experiment's plant; got a \"" +
                        (four_way ? "three_way" : "four_way") + "\" one");
  return m;
}

// A "pd_ff" object (core/pd_ff.h): its field list's gains, "pressure_feedback" (which adds
// "kf"), "guard" and the law's "model".
void ReadPdFf(ObjectReader& r, const PlantParams<double>& plant, const std::string& base_dir,
              ControllerConfig& out) {
  PdFfConfig& c = out.pd_ff;
  c.model = ReadLawModel(r, plant, base_dir);
  c.gains.pressure_feedback = r.Bool("pressure_feedback", false);
  if (!c.gains.pressure_feedback && r.json().contains("kf"))
    r.Fail("kf", "needs \"pressure_feedback\": true");
  ReadGains(r, out, "");
  c.guard = r.Number("guard", Dimension::kDimensionless, c.guard);
  if (!(c.guard > 0.0 && c.guard < 0.5)) r.Fail("guard", "expected 0 < guard < 0.5");
}

// "computation_delay": 0 | 1 samples, any controller type.
int ReadComputationDelay(ObjectReader& r) {
  return static_cast<int>(r.Integer("computation_delay", 0, 0, 1));
}

// "deadband_compensation": {"positive": "20 um", "negative": "10 um"} and
// "backlash_compensation": "25 um", any controller type: the valve's command deadband (eq. V1)
// and backlash (eq. V2) compensated on the way out (eqs. C1, C2); absent: off. `given`: whether
// r has either key.
ValveCompensation ReadValveCompensation(ObjectReader& r, bool* given = nullptr) {
  ValveCompensation d;
  if (given) *given = r.Has("deadband_compensation") || r.Has("backlash_compensation");
  if (auto o = r.OptionalObject("deadband_compensation")) {
    d.deadband_positive = o->NonNegative("positive", Dimension::kLength, 0.0);
    d.deadband_negative = o->NonNegative("negative", Dimension::kLength, 0.0);
    o->Finish();
  }
  d.backlash = r.NonNegative("backlash_compensation", Dimension::kLength, 0.0);
  return d;
}

// A channel's keys over `base` (a four-way chamber channel starts from the pc channel's).
ChannelConfig ChannelFromJson(ObjectReader r, Dimension dim, ChannelConfig base = {}) {
  ChannelConfig c = base;
  c.noise = r.NonNegative("noise", dim, c.noise);
  c.quantization = r.NonNegative("quantization", dim, c.quantization);
  c.bias = r.Number("bias", dim, c.bias);
  r.Finish();
  return c;
}

VelocityConfig VelocityFromJson(ObjectReader r) {
  VelocityConfig c;
  c.source = r.Choice("source", {"true", "alpha_beta", "difference", "none"}, "true");
  c.channel.noise = r.NonNegative("noise", Dimension::kVelocity, 0.0);
  c.channel.quantization = r.NonNegative("quantization", Dimension::kVelocity, 0.0);
  ReadAlphaBeta(r, c.alpha, c.beta);
  r.Finish();
  return c;
}

}  // namespace

SensorsConfig SensorsFromJson(ObjectReader r) {
  SensorsConfig c;
  if (auto o = r.OptionalObject("x")) c.x = ChannelFromJson(*o, Dimension::kLength);
  if (auto o = r.OptionalObject("pc")) c.pc = ChannelFromJson(*o, Dimension::kPressure);
  // A four-way plant's chambers: the pc channel's config with these keys over it.
  if (auto o = r.OptionalObject("pa")) c.pa = ChannelFromJson(*o, Dimension::kPressure, c.pc);
  if (auto o = r.OptionalObject("pb")) c.pb = ChannelFromJson(*o, Dimension::kPressure, c.pc);
  if (auto o = r.OptionalObject("ps")) c.ps = ChannelFromJson(*o, Dimension::kPressure);
  if (auto o = r.OptionalObject("xv")) c.xv = ChannelFromJson(*o, Dimension::kLength);
  if (auto o = r.OptionalObject("v")) c.v = VelocityFromJson(*o);
  if (auto o = r.OptionalObject("xv_dot")) c.xv_dot = VelocityFromJson(*o);
  r.Finish();
  return c;
}


// The block `use` of the controller file f (already resolved against the referring file).
static ControllerConfig ControllerFromFile(const std::string& f, const std::string& use,
                                           const PlantParams<double>& plant) {
  const Json j = LoadJsonFile(f);
  if (!j.is_object() || j.value("schema", "") != "hydtune.controller/1")
    throw InputError(f + ": key 'schema': expected \"hydtune.controller/1\"");
  ObjectReader root(j, f, "");
  ObjectReader block =
      use == "controller" ? root.Object("controller") : root.Object(use).Object("controller");
  if (block.json().contains("file"))  // no chains: a self-reference would recurse forever
    block.Fail("file", "a controller file's block must hold gains, not another file");
  const auto slash = f.find_last_of('/');
  return ControllerConfigFromJson(block, plant,
                                  slash == std::string::npos ? "." : f.substr(0, slash));
}

ControllerConfig ControllerConfigFromJson(ObjectReader r, const PlantParams<double>& plant,
                                          const std::string& base_dir) {
  // {"file": "CONTROLLER.json", "use": "controller" | "baseline" | "pd_baseline"}: a tuned
  // controller file (hydtune.controller/1) in place of inline gains; its block carries the
  // law's own model. A "deadband_compensation" or "backlash_compensation" beside "file"
  // replaces the block's compensation (both keys), so a run tries one on a tuned file.
  if (r.Has("file")) {
    std::string f = r.String("file");
    if (!f.empty() && f[0] != '/') f = base_dir + "/" + f;
    const std::string use =
        r.Choice("use", {"controller", "baseline", "pd_baseline"}, "controller");
    bool replace_compensation = false;
    const ValveCompensation compensation = ReadValveCompensation(r, &replace_compensation);
    r.Finish();
    ControllerConfig c = ControllerFromFile(f, use, plant);
    if (replace_compensation) c.valve_compensation = compensation;
    return c;
  }
  if (!r.Has("type"))
    r.Fail("type",
           "missing: expected one of open_loop, pd, pd_ff, backstepping, adaptive_backstepping");
  const std::string type =
      r.Choice("type", {"open_loop", "pd", "pd_ff", "backstepping", "adaptive_backstepping"}, "pd");
  ControllerConfig c;
  c.type = type;
  if (type == "pd") {
    ReadPdVelocity(r, c.pd);
    ReadGains(r, c, "");
  } else if (type == "pd_ff") {
    ReadPdFf(r, plant, base_dir, c);
  } else if (type == "open_loop") {
    c.command = SignalFromJson(r.Object("command"), Dimension::kLength, base_dir);
  } else {
    ReadBackstepping(r, type, plant, base_dir, c);
  }
  c.computation_delay = ReadComputationDelay(r);
  c.valve_compensation = ReadValveCompensation(r);
  r.Finish();
  return c;
}

namespace {

// The observer block's settings that are not gains (the field list writes those).
Json ObserverToJson(const ObserverConfig& o) {
  Json j = {{"x_noise", o.x_noise},
            {"pc_noise", o.pc_noise},
            {"xv_noise", o.xv_noise},
            {"x_initial", o.x_initial},
            {"v_initial", o.v_initial},
            {"pc_initial", o.pc_initial},
            {"xv_initial", o.xv_initial},
            {"xv_dot_initial", o.xv_dot_initial},
            {"disturbance_initial", o.disturbance_initial},
            {"substeps", o.substeps},
            {"min_extension", o.min_extension},
            {"pc_min", o.pc_min},
            {"pc_max", o.pc_max}};
  // Only where set, so files without them keep their bytes.
  if (o.friction_smoothing > 0.0) j["friction_smoothing"] = o.friction_smoothing;
  if (o.flow_offset_process > 0.0) j["flow_offset_initial"] = o.flow_offset_initial;
  if (o.command_offset_process > 0.0) j["command_offset_initial"] = o.command_offset_initial;
  if (o.delay > 0.0) j["delay"] = o.delay;
  if (o.disturbance_limit > 0.0) j["disturbance_limit"] = o.disturbance_limit;
  return j;
}

// Every gain of c's field list into j (a dotted key into its group's object).
void WriteGains(const ControllerConfig& c, Json& j) {
  VisitGains(c, [&](const GainInfo& info, const double& v) {
    if (info.group().empty())
      j[std::string(info.key)] = v;
    else
      j[std::string(info.group())][std::string(info.leaf())] = v;
  });
}

// The law's model inline: `model` as read (its name and identification record) with the law's
// parameters, which must be its own.
Json LawModelJson(const PlantParams<double>& params, const PlantConfig& model) {
  PlantConfig law_model = model;
  law_model.params = params;
  Json model_json = PlantToJson(law_model);
  HYDTUNE_CHECK(model_json == PlantToJson(model), "the model given is not the law's model");
  return model_json;
}

}  // namespace

Json ControllerConfigToJson(const ControllerConfig& c, const PlantConfig& model) {
  Json j;
  j["type"] = c.type;
  // Output-feedback options only where set, so files without them keep their bytes.
  if (c.computation_delay != 0) j["computation_delay"] = c.computation_delay;
  const ValveCompensation& vc = c.valve_compensation;
  if (vc.deadband_positive > 0.0 || vc.deadband_negative > 0.0)
    j["deadband_compensation"] = {{"positive", vc.deadband_positive},
                                  {"negative", vc.deadband_negative}};
  if (vc.backlash > 0.0) j["backlash_compensation"] = vc.backlash;
  if (c.type == "pd") {
    if (c.pd.velocity == PdVelocity::kFilter) j["velocity"] = "filter";
    WriteGains(c, j);
    return j;
  }
  if (c.type == "pd_ff") {
    WriteGains(c, j);
    j["pressure_feedback"] = c.pd_ff.gains.pressure_feedback;
    j["guard"] = c.pd_ff.guard;
    j["model"] = LawModelJson(c.pd_ff.model, model);
    return j;
  }
  HYDTUNE_CHECK(c.type == "backstepping" || c.type == "adaptive_backstepping",
                "no controller writer for type " + c.type);
  const BacksteppingConfig& b = c.backstepping;
  if (b.observer) {
    j["observer"] = ObserverToJson(*b.observer);
    j["disturbance_compensation"] = b.disturbance_compensation;
  }
  WriteGains(c, j);
  if (b.friction_smoothing > 0.0) j["friction_smoothing"] = b.friction_smoothing;
  if (b.supply_rate)
    j["supply_rate"] = {{"bandwidth", b.supply_rate_bandwidth}};
  j["model"] = LawModelJson(b.model, model);
  j["derivatives"] = b.derivatives == DerivativeMode::kAnalytic ? "analytic" : "numerical";
  j["flow"] = b.flow == FlowVariant::kExact ? "exact" : "paper";
  j["guard"] = b.guard;
  j["filter"] = {{"method", b.filter}, {"alpha", b.alpha}, {"beta", b.beta}};
  if (c.type == "backstepping") return j;
  // The adaptation's bounds and start as the law resolves them (0: from the model's values).
  const AdaptiveConfig& a = c.adaptive;
  const double t1 = b.model.bulk_modulus, t2 = b.model.bulk_modulus * b.model.flow_coefficient;
  auto or_default = [](double v, double d) { return v > 0.0 ? v : d; };
  j["adapt_theta1"] = a.adapt_theta1;
  j["adapt_theta2"] = a.adapt_theta2;
  j["theta1_initial"] = or_default(a.theta1_initial, t1);
  j["theta2_initial"] = or_default(a.theta2_initial, t2);
  j["theta1_min"] = or_default(a.theta1_min, 0.1 * t1);
  j["theta1_max"] = or_default(a.theta1_max, 10.0 * t1);
  j["theta2_min"] = or_default(a.theta2_min, 0.1 * t2);
  j["theta2_max"] = or_default(a.theta2_max, 10.0 * t2);
  return j;
}

void ReadAlphaBeta(ObjectReader& r, double& alpha, double& beta) {
  alpha = r.Number("alpha", Dimension::kDimensionless, alpha);
  beta = r.Number("beta", Dimension::kDimensionless, beta);
  if (!(alpha > 0.0 && alpha < 1.0)) r.Fail("alpha", "expected 0 < alpha < 1");
  if (!(beta > 0.0 && beta < 4.0 - 2.0 * alpha))
    r.Fail("beta", "expected 0 < beta < 4 - 2 alpha (stable alpha-beta filter)");
}


}  // namespace hydtune
