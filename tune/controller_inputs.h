// What `check` and `analyze` (the CLI pages and the Python package) read from a controller
// file: the block `use`, its sample rate, and the plant to run on (the tune's, a plant file, or
// the law's inline model); and the two runs on them, the rest-point analysis and the check.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "core/controller_config.h"
#include "io/plant_config.h"
#include "io/tune_file.h"
#include "tune/analysis.h"
#include "tune/check_file.h"

namespace hydtune::tune {

struct ControllerInputs {
  ControllerConfig controller;
  double sample_rate = 0.0;  // [Hz], the file's
  std::optional<TuneConfig> tune;
  PlantConfig plant;
};

// The plant is the tune's (LoadTune, with `plant` over it) when `tune` is given, else `plant`,
// else the "controller" block's inline law model (the plant the law was designed for). With
// as_deployed, a file tuned on true velocities is run as a rig runs it: a backstepping law on
// the default observer, a PD that differentiates x. InputError (exit 2) on bad input, naming
// the file and key; a tune at another sample rate than the file is refused.
ControllerInputs ReadControllerInputs(const std::string& controller_file, const std::string& use,
                                      const std::string& tune_file, const std::string& plant_file,
                                      bool as_deployed);

// The tune a controller file was made from (its provenance.tune: file name and SHA-256), found
// beside the controller file, one folder up, or in the working directory with that content.
// InputError, naming the key, when the file records none or no such file matches.
std::string ProvenanceTune(const std::string& controller_file);

// The tune's stability options for the block `use` ("controller", "baseline", "pd_baseline"):
// that spec's; a tune without a "baseline" block gives its main controller's for "baseline".
const StabilityOptions& BlockStability(const TuneConfig& t, const std::string& use);

// analyze's rest points: `extensions`, else the tune's, else the default ones; InputError
// (naming --extensions) for one outside the stroke less its cushions.
std::vector<double> AnalysisRestPoints(const ControllerInputs& in, std::vector<double> extensions);
// Every point: each plant (nominal, or with `corners` the tune's corners) at each rest point,
// under the block's stability options with the loop margins reported; `frequencies` [Hz] join
// the response grid (InputError, naming --frequencies, outside 0 < f <= Nyquist).
std::vector<AnalysisPoint> AnalyzeControllerInputs(const ControllerInputs& in,
                                                   const std::string& use,
                                                   const std::vector<double>& extensions,
                                                   const std::vector<double>& frequencies,
                                                   bool corners);

// check's setup: the tune (when given), else the default check tune on the plant.
TuneConfig CheckSetup(const ControllerInputs& in, std::uint64_t seed);
// The nominal check of the block: `run` names the file, the block and the setup, and points at
// `config` (which must outlive it).
CheckRun CheckNominal(const ControllerInputs& in, const TuneConfig& config,
                      const std::string& controller_file, const std::string& use,
                      const std::string& tune_file, int threads);
// The Monte Carlo plants (tune_file's "ranges", else its plant's identification covariance;
// without a tune the default ranges) and the run over them. InputError naming the key when the
// tune has neither.
MonteCarloRun CheckSamples(const ControllerInputs& in, const CheckRun& run,
                           const std::string& tune_file, int samples, std::uint64_t seed,
                           int threads,
                           const std::function<void(std::size_t, std::size_t)>& progress = {});

}  // namespace hydtune::tune
