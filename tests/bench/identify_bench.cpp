// Identification from a rig-like 1 kHz log (the scenario of tests/cases/identify_recovers_
// parameters.json: PD on steps and a multisine, spool dither, supply ripple, sensor noise) of
// 5, 10 and 20 s: the whole `identify` path (read, equation error, Ceres, covariance, CVODE
// validation). Goal: 20 s in < 10 s; the cost should grow linearly with the log length.
#include <benchmark/benchmark.h>

#include <stdlib.h>

#include <fstream>
#include <sstream>
#include <string>

#include "io/experiment.h"
#include "io/log.h"
#include "io/plant_config.h"
#include "identify/identify.h"

namespace hydtune {
namespace {

// Writes the case's inline files into a fresh folder, with the run's duration set; returns the
// folder holding guess.json and run/pd_measured.csv.
std::string MakeLog(double duration_s) {
  std::string dir = "/tmp/hydtune_identify_bench_XXXXXX";
  if (!mkdtemp(dir.data())) return "";
  std::ifstream f(HYDTUNE_SOURCE_DIR "/tests/cases/identify_recovers_parameters.json");
  std::stringstream ss;
  ss << f.rdbuf();
  Json c = Json::parse(ss.str());
  Json& files = c["files"];
  files["exp.json"]["duration"] = std::to_string(duration_s) + " s";
  for (const auto& [name, content] : files.items())
    std::ofstream(dir + "/" + name) << content.dump(2);
  const ExperimentConfig e = LoadExperiment(dir + "/exp.json");
  SimulateOptions opt;
  opt.plots = false;
  SimulateExperiment(e, dir + "/run", opt);
  return dir;
}

void BM_Identify(benchmark::State& state) {
  const double duration = static_cast<double>(state.range(0));
  const std::string dir = MakeLog(duration);
  const PlantConfig guess = LoadPlantFile(dir + "/guess.json");
  Identification r;
  for (auto _ : state) {
    // Reading is part of `identify` (and of the goal).
    const std::vector<LogData> logs = {ReadLog(dir + "/run/pd_measured.csv", {}, &guess.params)};
    r = Identify(guess.params, logs, std::nullopt, {});
    benchmark::DoNotOptimize(r.fit.final_cost);
  }
  state.counters["log_s"] = duration;
  state.counters["iterations"] = r.fit.iterations;
  state.counters["beta_rel_err"] = r.plant.bulk_modulus / 1e9 - 1.0;
  state.counters["c_rel_err"] = r.plant.flow_coefficient / 1.2e-4 - 1.0;
  std::system(("rm -rf '" + dir + "'").c_str());
}
BENCHMARK(BM_Identify)->Arg(5)->Arg(10)->Arg(20)->Unit(benchmark::kSecond)->Iterations(3);

}  // namespace
}  // namespace hydtune

BENCHMARK_MAIN();
