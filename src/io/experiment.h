// The experiment file, "schema": "hydtune.experiment/1": a plant, run settings shared by its
// runs (each run may override them), and one or more named runs with their controller.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "io/claims.h"
#include "io/metrics_json.h"
#include "core/controller.h"
#include "io/json_reader.h"
#include "core/metrics.h"
#include "io/plant_config.h"
#include "core/simulate.h"

namespace hydtune {

struct RunConfig {
  std::string name;
  std::unique_ptr<Controller> controller;
  RunSettings settings;
  std::optional<StepSpec> step;  // set when the reference is a step
};

struct ExperimentConfig {
  std::string name, description, source;  // source: the experiment file
  PlantConfig plant;
  std::vector<RunConfig> runs;
  std::vector<Claim> claims;  // optional "claims" array
};

// Parses and validates; InputError naming file and key on any problem.
// `controller_file` (optional, a path from the working directory) replaces the file of every
// run whose controller is {"file": ..., "use": ...}: one experiment re-simulates any tuned
// controller. InputError if no run takes a controller file.
ExperimentConfig LoadExperiment(const std::string& path, const std::string& controller_file = "");
ExperimentConfig ExperimentFromJson(const Json& j, const std::string& file);

// A run's settings read as an experiment run's are ("duration", "sample_rate", "seed",
// "integrator", "sensors", "supply", "command_dither", "initial", "reference",
// "metrics_window"): `base`, then the keys of `shared` (experiment-level settings; may be
// null), then the run's own, resolved on `plant` (initial equilibrium, absolute reference).
// Marks the keys it reads; InputError naming file and key. For runs outside an experiment
// file (tune scenarios).
struct ResolvedRunSettings {
  RunSettings settings;
  std::optional<StepSpec> step;  // set when the reference is a step
};
ResolvedRunSettings ReadRunSettings(const RunSettings& base, ObjectReader* shared,
                                    ObjectReader& run, const PlantConfig& plant,
                                    const std::string& base_dir);

struct RunOutcome {
  RunTrace trace;
  RunMetrics metrics;
  double wall_seconds = 0.0;  // for the terminal only; never written to files
};

struct ExperimentOutcome {
  std::string name;
  std::vector<RunOutcome> runs;
  std::vector<ClaimResult> claims;
  std::vector<std::string> written;   // files written
  std::vector<std::string> warnings;  // e.g. gnuplot missing
};

struct SimulateOptions {
  bool plots = true;
  bool report = false;  // DIR/report.html (io/simulate_report.h); the CLI writes it by default
};

// Runs every run of the experiment and writes DIR/<run>.csv, DIR/<run>_measured.csv (when
// sensors are configured), DIR/<run>.svg, DIR/metrics.json and DIR/report.html (built from
// those, read back). NumericalError on failure.
ExperimentOutcome SimulateExperiment(const ExperimentConfig& e, const std::string& out_dir,
                                     const SimulateOptions& options);

// `hydtune simulate DIR`: every hydtune.experiment/1 file directly in `dir` (sorted), each to
// out_dir/<file stem>/. Files of other schemas (tune files) are skipped and listed.
struct FolderOutcome {
  std::vector<std::pair<std::string, ExperimentOutcome>> experiments;  // (file, outcome)
  std::vector<std::string> skipped;
};
FolderOutcome SimulateFolder(const std::string& dir, const std::string& out_dir,
                             const SimulateOptions& options);
bool IsDirectory(const std::string& path);

// A trace as CSV (round-trip precision): the run's columns, and the sensors' view
// (kMeasuredColumns). WriteTraceCsv streams the same bytes into `path` atomically
// (CsvFileWriter); a simulated run's files go through TraceCsvStream (io/trace_stream.h) as the
// run goes on. The string forms are for tests and small outputs.
void WriteTraceCsv(const std::string& path, const RunTrace& tr);
std::string TraceCsv(const RunTrace& tr);
std::string MeasuredCsv(const RunTrace& tr);

// InputError (exit 2) if any output path is the same file as an input (same inode).
void RefuseOverwrite(const std::vector<std::string>& outputs,
                     const std::vector<std::string>& inputs);

// Directory helpers shared by subcommands.
std::string DirName(const std::string& path);
void EnsureDirectory(const std::string& dir);
// The absolute, resolved path of an existing file; InputError "<path>: cannot open the <what>
// (<reason>)" otherwise.
std::string AbsolutePath(const std::string& path, const std::string& what);

}  // namespace hydtune
