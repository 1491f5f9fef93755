// The slowest closed-loop mode at rest, identified from the stability check's linearisation:
// for a decay-rate floor that no gain meets, which mode sets the rate, whether any gain moves
// it, and the floor it allows.
#pragma once

#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "io/tune_file.h"

namespace hydtune::tune {

struct SlowMode {
  std::string point;                 // the rest point's name ("rest 0.25 m, nominal")
  double radius = 0.0;               // |z| of the slowest pole there
  double decay_rate = 0.0;           // -ln|z| / T [1/s]
  double fastest_decay_rate = 0.0;   // the same mode's rate at the rest point where it is fastest
  // The plant part of its eigenvector (scaled coordinates, unit length) projected on the
  // pressure-sum direction p_a + p_b (four-way; 0 for a three-way plant).
  double pressure_sum_share = 0.0;
  // The largest change of its decay rate when any one free gain is halved or doubled [1/s].
  double moved_by_gains = 0.0;
  bool gain_independent = false;  // moved_by_gains within 1 % of the rate (and 1e-6 1/s)
  // Every rest point's name and the decay rate of its slowest pole [1/s].
  std::vector<std::pair<std::string, double>> rest_rates;
};

// At every rest point of the tune (stroke points x corners) for the spec's controller with
// `gains`: the slowest pole, and at the point where it is slowest, its eigenvector and how the
// gains move it. nullopt when no rest point linearises.
std::optional<SlowMode> SlowestRestMode(const TuneConfig& c, const ControllerSpec& spec,
                                        const std::vector<double>& gains);

// In words, for a failed search's diagnosis and the report: the mode (named the pressure sum
// when its share is at least 0.9), that no gain moves it, and the floor it allows.
std::string DescribeSlowMode(const SlowMode& m, double floor_per_s);

}  // namespace hydtune::tune
