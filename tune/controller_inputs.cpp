#include "tune/controller_inputs.h"

#include <cmath>
#include <cstdio>
#include <string>
#include <utility>

#include "core/errors.h"
#include "core/plant_variation.h"
#include "hydtune/plant_fields.h"
#include "io/controller_reader.h"
#include "io/experiment.h"
#include "io/json_reader.h"
#include "io/sha256.h"
#include "tune/robustness.h"

namespace hydtune::tune {

ControllerInputs ReadControllerInputs(const std::string& controller_file, const std::string& use,
                                      const std::string& tune_file, const std::string& plant_file,
                                      bool as_deployed) {
  ControllerInputs in;
  const std::string file = AbsolutePath(controller_file, "controller file");
  const Json j = LoadJsonFile(file);
  ObjectReader root(j, controller_file, "");
  root.RequireSchema("hydtune.controller/1");
  in.sample_rate = root.Positive("sample_rate", Dimension::kCyclicFrequency);
  if (!(in.sample_rate >= 10.0 && in.sample_rate <= 1e6))
    root.Fail("sample_rate", "expected a controller rate from 10 Hz to 1 MHz");
  const ObjectReader main_block = root.Object("controller");
  if (use != "controller") root.Object(use).Object("controller");  // a missing block: exit 2
  if (!tune_file.empty()) {
    in.tune = tune::LoadTune(tune_file, plant_file);
    in.plant = in.tune->plant;
    if (in.tune->sample_rate != in.sample_rate)
      throw InputError(controller_file + ": key 'sample_rate': " + std::to_string(in.sample_rate) +
                       " Hz, but " + tune_file + " runs at " + std::to_string(in.tune->sample_rate) +
                       " Hz: a controller is checked at the rate it was tuned for");
  } else if (!plant_file.empty()) {
    in.plant =
        PlantFromReference(Json(AbsolutePath(plant_file, "plant file")), ".", plant_file, "plant");
  } else {
    const Json* model = main_block.json().contains("model") ? &main_block.json()["model"] : nullptr;
    // A four_way tune's file carries its plant (a pd law has no model of its own).
    if (!model && j.contains("plant")) {
      in.plant = PlantFromReference(j["plant"], DirName(file), controller_file, "plant");
    } else {
      if (!model)
        throw InputError(controller_file + ": key 'controller.model': missing: the check runs on "
                         "the law's inline model unless --plant or --tune gives a plant");
      in.plant = PlantFromReference(*model, DirName(file), controller_file, "controller.model");
    }
  }
  const Json ref = {{"file", file}, {"use", use}};
  in.controller =
      ControllerConfigFromJson(ObjectReader(ref, controller_file, ""), in.plant.params, ".");
  if (as_deployed) {
    // What the runtime needs of a file tuned on true velocities: a backstepping law on the
    // default observer, a PD that differentiates x (its default 1 ms filter).
    ControllerConfig& k = in.controller;
    const bool backstepping = k.type == "backstepping" || k.type == "adaptive_backstepping";
    if (backstepping && !k.backstepping.observer) k.backstepping.observer = ObserverConfig{};
    if (k.type == "pd" && k.pd.velocity == PdVelocity::kMeasured) k.pd.velocity = PdVelocity::kFilter;
  }
  return in;
}

std::string ProvenanceTune(const std::string& controller_file) {
  const Json j = LoadJsonFile(controller_file);
  const Json* t = j.contains("provenance") && j["provenance"].is_object() &&
                          j["provenance"].contains("tune") && j["provenance"]["tune"].is_object()
                      ? &j["provenance"]["tune"]
                      : nullptr;
  if (!t || !(*t).contains("file") || !(*t)["file"].is_string() || !(*t).contains("sha256"))
    throw InputError(controller_file + ": provenance.tune: the file does not record the tune "
                     "it was made from; pass --tune TUNE.json");
  const std::string name = (*t)["file"].get<std::string>();
  const std::string sha = (*t)["sha256"].is_string() ? (*t)["sha256"].get<std::string>() : "";
  const std::string dir = DirName(controller_file);
  std::vector<std::string> tried;
  for (const std::string& c : {dir + "/" + name, dir + "/../" + name, name}) {
    tried.push_back(c);
    std::FILE* f = std::fopen(c.c_str(), "rb");
    if (!f) continue;
    std::fclose(f);
    if (Sha256File(c) == sha) return c;
  }
  std::string list;
  for (const auto& c : tried) list += (list.empty() ? "" : ", ") + c;
  throw InputError(controller_file + ": provenance.tune: no file \"" + name + "\" with SHA-256 " +
                   sha.substr(0, 12) + "... (tried " + list + "); pass --tune TUNE.json");
}

const tune::StabilityOptions& BlockStability(const tune::TuneConfig& t, const std::string& use) {
  if (use == "pd_baseline") return t.pd.stability;
  if (use == "baseline" && t.baseline) return t.baseline->stability;
  return t.controller.stability;
}

std::vector<double> AnalysisRestPoints(const ControllerInputs& in, std::vector<double> ext) {
  const PlantParams<double>& nominal = in.plant.params;
  if (ext.empty()) ext = in.tune ? in.tune->extensions : DefaultRestPoints(nominal);
  const double lo = nominal.end_stops.cushion, hi = nominal.stroke - nominal.end_stops.cushion;
  for (double e : ext)
    if (!(e >= lo && e <= hi))
      throw InputError("--extensions: " + std::to_string(e) + " m is outside the stroke less "
                       "its cushions (" + std::to_string(lo) + " .. " + std::to_string(hi) + " m)");
  return ext;
}

std::vector<AnalysisPoint> AnalyzeControllerInputs(const ControllerInputs& in,
                                                   const std::string& use,
                                                   const std::vector<double>& ext,
                                                   const std::vector<double>& frequencies,
                                                   bool corners) {
  StabilityOptions o = in.tune ? BlockStability(*in.tune, use) : StabilityOptions{};
  o.report_loop = true;
  std::vector<std::pair<std::string, PlantParams<double>>> plants = {{"nominal", in.plant.params}};
  if (corners) {
    if (!in.tune) throw InputError("--corners: the stability corners are a tune's: give --tune");
    plants = in.tune->corners;
  }
  for (double f : frequencies)
    if (!(f > 0.0 && f <= 0.5 * in.sample_rate))
      throw InputError("--frequencies: " + std::to_string(f) + " Hz: expected 0 < f <= Nyquist (" +
                       std::to_string(0.5 * in.sample_rate) + " Hz)");
  const std::vector<double> hz = AnalysisFrequencies(in.sample_rate, frequencies);
  const auto law = MakeController(in.controller);
  std::vector<AnalysisPoint> pts;
  for (const auto& [name, p] : plants)
    for (double e : ext) pts.push_back(AnalyzeAtRest(p, *law, e, in.sample_rate, o, name, hz));
  return pts;
}

TuneConfig CheckSetup(const ControllerInputs& in, std::uint64_t seed) {
  return in.tune ? *in.tune : DefaultCheckTune(in.plant, in.sample_rate, seed);
}

CheckRun CheckNominal(const ControllerInputs& in, const TuneConfig& config,
                      const std::string& controller_file, const std::string& use,
                      const std::string& tune_file, int threads) {
  CheckRun run;
  run.controller_file = controller_file;
  run.use = use;
  run.controller_type = in.controller.type;
  run.setup = in.tune ? tune_file : "defaults";
  run.config = &config;
  run.stability = in.tune ? BlockStability(*in.tune, use) : config.stability;
  run.nominal = CheckController(config, *MakeController(in.controller), run.stability, threads);
  return run;
}

namespace {

// The Monte Carlo plants: the tune's "ranges", else its plant's identification covariance;
// without a tune, the default ranges (DefaultRanges) on the plant.
MonteCarloRun DrawCheckPlants(const ControllerInputs& in, const std::string& tune_file,
                              int samples, std::uint64_t seed) {
  MonteCarloRun mc;
  mc.seed = seed;
  const PlantParams<double>& nominal = in.plant.params;
  if (in.tune && in.tune->ranges.empty()) {
    if (!in.plant.covariance)
      throw InputError(tune_file + ": key 'ranges': missing: --samples draws plants within a "
                       "\"ranges\" block ({\"mass\": [\"0 %\", \"+10 %\"], ...}) or from an "
                       "identified plant's covariance (" + in.plant.no_covariance_reason + ")");
    mc.source = "identification covariance";
    const auto& cov = RequireCovariance(in.plant, tune_file, "plant.identification");
    const auto plants = DrawParameterSamples(cov, nominal, samples, mc.seed, 1.0, tune_file,
                                             "plant.identification");
    for (const auto& p : plants) {
      DrawnPlant d{p, {}};
      for (const std::string& name : cov.names) d.values.push_back({name, *ScalarField(p, name)});
      mc.plants.push_back(std::move(d));
    }
    return mc;
  }
  mc.source = "ranges";
  mc.ranges = in.tune ? in.tune->ranges : DefaultRanges();
  mc.plants = DrawRangeSamples(mc.ranges, nominal, samples, mc.seed,
                               in.tune ? tune_file : "check default ranges", "ranges");
  return mc;
}

}  // namespace

MonteCarloRun CheckSamples(const ControllerInputs& in, const CheckRun& run,
                           const std::string& tune_file, int samples, std::uint64_t seed,
                           int threads,
                           const std::function<void(std::size_t, std::size_t)>& progress) {
  MonteCarloRun mc = DrawCheckPlants(in, tune_file, samples, seed);
  const auto law = MakeController(in.controller);
  mc.result = MonteCarlo(*run.config, *law, run.stability, mc.plants, mc.seed, threads, progress);
  mc.summary = SummarizeMonteCarlo(mc.result);
  return mc;
}

}  // namespace hydtune::tune
