// `hydtune check`: a controller's given gains judged with no search. CheckController runs the
// sampled-data stability check and the scenarios' simulations as optimize would judge a
// candidate; MonteCarlo repeats the scenarios and the rest-point check on drawn plants
// (DrawRangeSamples or the identification covariance) and summarises the spread. Typed: the
// tune file's "ranges" are read by LoadTune, CHECK.json is written by check_file.h.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "core/controller.h"
#include "core/plant_variation.h"
#include "io/plant_config.h"
#include "io/tune_file.h"
#include "tune/evaluation.h"
#include "tune/stability.h"

namespace hydtune::tune {

// Scenario limits of the default check (no tune file).
inline constexpr double kCheckMaxSaturation = 0.05;      // fraction of the metrics window
inline constexpr double kCheckMaxRmsError = 5e-3;        // [m], the tune default
inline constexpr double kCheckMaxResidualMotion = 20e-6;  // [m], holding still (rig conditions)

// The check's setup without a tune file, on `plant` at `sample_rate`: a 6 Hz 10 mm sine about
// mid-stroke for 2 s ("sine_6hz"), and holding still for 1 s at each DefaultRestPoints point
// from 1 mm nearer mid-stroke ("hold_low", "hold_mid" (from 1 mm above), "hold_high"); RK4
// with 4 substeps; rig sensors (x 1 um, p_c 10 kPa, x_v 0.1 um noise; v and x_v' not provided)
// seeded with `seed`; limits kCheck*. Stability: StabilityOptions{} at DefaultRestPoints on the
// nominal plant only.
TuneConfig DefaultCheckTune(const PlantConfig& plant, double sample_rate, std::uint64_t seed);

struct CheckResult {
  Evaluation evaluation;  // stability points (loop margins reported) and scenarios
  bool pass = false;      // every point and every scenario within its limits
  std::string why;        // DescribeViolation; "" when it passes
};

// EvaluateController of `proto` under `o` with the loop margins reported at every point and the
// scenarios simulated whatever the stability check says.
CheckResult CheckController(const TuneConfig& c, const Controller& proto, const StabilityOptions& o,
                            int threads);

struct MonteCarloResult {
  // One per drawn plant, in draw order: points "rest <x> m" at c.extensions, then the scenarios
  // (no "along" points). Evaluation::feasible is the plant's pass.
  std::vector<Evaluation> samples;
  // The highest violation, then the most failing points and scenarios, then the first drawn.
  std::size_t worst = 0;
};

// The scenarios and the rest-point check of `proto` on each drawn plant. The drawn plant
// replaces each scenario's plant (a scenario's own plant_scale/plant_set is not re-applied); a
// scenario that starts at rest at the nominal equilibrium starts at the drawn plant's; the
// sensor noise of scenario j on plant k is seeded with StreamSeed(StreamSeed(seed, k), j).
// Plants run in parallel on `threads`; the result is the same for any thread count.
// `progress(done, total)` is called on the calling thread. `streams` (optional, one per plant):
// the index k each plant had in its draw, for its noise seeds, so that a subset of a draw (the
// Monte Carlo stage's failing plants) runs as it did in the whole draw; empty: its position.
MonteCarloResult MonteCarlo(const TuneConfig& c, const Controller& proto, const StabilityOptions& o,
                            const std::vector<DrawnPlant>& plants, std::uint64_t seed, int threads,
                            const std::function<void(std::size_t, std::size_t)>& progress = {},
                            const std::vector<std::size_t>& streams = {});

// A metric's spread over the plants: order statistics by nearest rank.
struct Spread {
  double min = 0.0, p5 = 0.0, median = 0.0, p95 = 0.0, max = 0.0;
  std::size_t count = 0;  // values summarised
};
Spread SpreadOf(std::vector<double> values);

struct ScenarioSpread {
  std::string name;
  Spread rms_error_m, saturation_fraction, residual_motion_m;  // simulated plants only
  std::size_t failed = 0;                                      // not simulated (NumericalError)
  double pass_fraction = 0.0;
};
struct PointSpread {
  std::string name;
  // An unstable loop has no margins: it counts as gain margin 1 and delay margin 0 here.
  Spread decay_rate_per_s, gain_margin, delay_margin_s;
  double pass_fraction = 0.0;
};
struct MonteCarloSummary {
  std::size_t count = 0;
  double pass_fraction = 0.0, stability_pass_fraction = 0.0, scenarios_pass_fraction = 0.0;
  std::vector<ScenarioSpread> scenarios;
  std::vector<PointSpread> points;
};
MonteCarloSummary SummarizeMonteCarlo(const MonteCarloResult& r);

}  // namespace hydtune::tune
