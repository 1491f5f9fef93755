// Backstepping (eqs. 9, 13, 17, 21) and adaptive backstepping (eqs. 24-34, corrected) behind the
// Controller interface.
#pragma once

#include <memory>
#include <string>

#include "core/backstepping_law.h"
#include "core/controller.h"

namespace hydtune {

// How x3d', x4d', x5d' are obtained.
//   analytic : exact, by nested forward-mode AD of the law along the model's vector field.
//   numerical: as in the paper's experiment, alpha-beta filters (or backward differences) on
//              the sampled virtual controls, at the sample rate.
enum class DerivativeMode { kAnalytic, kNumerical };

struct BacksteppingConfig {
  BacksteppingGains gains;
  DerivativeMode derivatives = DerivativeMode::kAnalytic;
  FlowVariant flow = FlowVariant::kExact;
  double guard = 0.02;
  std::string filter = "alpha_beta";  // numerical mode: "alpha_beta" | "difference"
  double alpha = 0.5, beta = 0.1;     // alpha-beta filter constants
  PlantParams<double> model;          // the law's model (default: the experiment's plant)
};

// Adaptation of theta1 = beta and theta2 = beta c, eqs. (33)-(34) in gradient form
// (docs/paper_corrections.md#eq-32-34):
//   theta_i' = (gamma3 / gamma_theta_i) e3 Y_i,  Y_i = d(p_c')/d(theta_i)  (the regressor of
// eq. 24, f3' = -x2/(x1 - L): docs/paper_corrections.md#eq-24-25), projected onto [min_i, max_i].
// Completing the design past the e3 stage is certainty-equivalent: x4d' and x5d' contain x3',
// which depends on the unknown theta, so the theta~ terms left in V'3 and V'4 (the paper's
// numbering) are not cancelled by (33)-(34), and the paper's convergence claim is not proven for
// the full design (docs/paper_corrections.md#adaptive-completion). Tuning functions
// (Krstic-Kanellakopoulos-Kokotovic) would give a proof; not implemented.
struct AdaptiveConfig {
  double gamma_theta1 = 0.25e-14, gamma_theta2 = 0.25e-6;  // paper Section 4.2
  bool adapt_theta1 = true, adapt_theta2 = true;
  double theta1_initial = 0.0, theta2_initial = 0.0;  // 0: the model's values
  double theta1_min = 0.0, theta1_max = 0.0;          // 0: [0.1, 10] x the model's values
  double theta2_min = 0.0, theta2_max = 0.0;
};

std::unique_ptr<Controller> MakeBackstepping(const BacksteppingConfig& c);
std::unique_ptr<Controller> MakeAdaptiveBackstepping(const BacksteppingConfig& c,
                                                     const AdaptiveConfig& a);

}  // namespace hydtune
