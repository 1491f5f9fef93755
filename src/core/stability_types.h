// The stability check's typed vocabulary: its options (a tune file's "stability" block) and its
// verdict on one operating point. Plain values, below io, so that the tune file's reader and the
// check and controller files' writers (src/io) and the check itself (tune/stability.h) share
// them.
#pragma once

#include <cmath>
#include <string>
#include <vector>

namespace hydtune::tune {

enum class Criterion { kDamping, kMargins, kBoth };
const char* CriterionName(Criterion c);

struct StabilityOptions {
  double min_decay_rate = 5.0;  // [1/s]: spectral radius <= exp(-min_decay_rate T)
  Criterion criterion = Criterion::kMargins;
  double min_damping = 0.1;       // zeta floor on every discrete mode
  double min_gain_margin = 2.0;   // factor (6 dB), either direction
  double min_delay_margin = 0.0;  // [s]; 0 = one sample period
  int substeps = 4;  // RK4 steps per sample in the map (the scenarios' RK4/4), at least: raised
                     // so that h |lambda| <= 1 on the plant's stiffest mode (MapSubsteps)
  double fd_step = 1e-4;     // central-difference step, relative to each state's scale
  double settle_time = 0.5;  // [s] along a reference: the transient not judged
  // Compute the loop margins for the report even when the criterion does not judge them.
  bool report_loop = false;
};

// What a point's margins are: the LTI loop at a rest point, the Floquet (periodic) loop over
// whole periods of a periodic reference, or the worst frozen-time loop along any other reference.
enum class MarginKind { kRest, kFloquet, kFrozenTime };
const char* MarginKindName(MarginKind k);  // "rest", "floquet", "frozen-time"

struct PointReport {
  std::string name;
  MarginKind kind = MarginKind::kRest;
  int substeps = 0;  // RK4 steps per sample the map used
  // Floquet points: the window [window_start_s, + window_s) of whole reference periods, and the
  // command scalings at which the loop loses stability (0 / infinite: none within the search).
  double window_start_s = 0.0, window_s = 0.0, period_s = 0.0;
  double gain_low = 0.0, gain_high = INFINITY;
  // Frozen-time points: how many sample instants were linearised, and the worst's time.
  long frozen_samples = 0;
  double worst_time_s = 0.0;
  double spectral_radius = 0.0;  // per sample (monodromy: its N-th root)
  double decay_rate = 0.0;       // -ln(radius) / T [1/s] (negative: growing)
  int delay_states = 0;          // valve delay-line states in the map
  double min_damping = 1.0;      // over the modes (frozen points only)
  double radius_margin = 0.0;    // exp(-min_decay_rate T) - radius: >= 0 passes
  double damping_margin = 0.0;   // min_damping - floor: >= 0 passes
  // Loop at the valve command (worst over the point's linearisations), when the criterion
  // asks for it. No crossing: infinite (written as null); an unstable loop: NaN (null).
  bool has_loop = false;
  double gain_margin = INFINITY;  // factor: exp(min |ln |L|| over phase crossings)
  double phase_margin_deg = INFINITY;
  double delay_margin_s = INFINITY;           // extra loop delay that reaches -1 [s]
  double crossover_rad_s = 0.0;               // gain crossover of the worst delay margin
  double modulus_margin = 1.0;                // min |1 + L| (inverse peak sensitivity)
  double gain_margin_margin = 0.0;            // relative: gm / floor - 1, >= 0 passes
  double delay_margin_margin = 0.0;           // relative: dm / floor - 1, >= 0 passes
  Criterion criterion = Criterion::kDamping;  // which margins decide `pass`
  bool pass = false;
  std::string error;  // a failed linearisation (non-finite, no equilibrium, ...)
  // Constraint value for the optimizer: <= 0 passes; finite and clamped to [-1, 10].
  double violation() const;
};

// LinearizeAtRest's result (tune/stability.h): the rest point's report, and for `hydtune
// analyze` the fixed point with its linearisations in scaled coordinates.
struct RestLinearization {
  PointReport report;            // as CheckEquilibrium judges it, with the loop margins
  int n = 0;                     // state size; 0 when report.error is set
  double dt = 0.0;               // [s]
  std::vector<double> z, scale;  // the fixed point [SI] and the state scales
  std::vector<double> a;         // n x n, row-major
  std::vector<double> b;         // n x kSignalOrder, row-major
  std::vector<double> loop_a, loop_b, loop_k;  // n x n, n, n
};

}  // namespace hydtune::tune
