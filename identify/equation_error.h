// Stage 1 of identification: the equation-error fit. Eqs. (1)-(3) and (5) are linear in
// (beta, beta c, beta c_l) and in (m, b, F_c, F_s) once p_c', x', x'' are known; these come from
// Savitzky-Golay derivatives of the measured signals. Biased for beta (it enters through -A x',
// and x' from differentiated data is noisy and lagged), but independent of the starting guess:
// it only gives the start of the output-error fit.
#pragma once

#include <string>
#include <vector>

#include "hydtune/plant.h"
#include "identify/fit_record.h"
#include "identify/parameters.h"

namespace hydtune {

struct EquationErrorOptions {
  double window_s = 0.015;  // SG window length [s] (shorter than a dither period)
  int order = 3;
};

struct EquationErrorResult {
  PlantParams<double> plant;       // the guess with the free parameters re-estimated
  std::vector<std::string> notes;  // parameters kept at the guess, and why
  double pressure_residual_rms = 0.0;  // [Pa/s * m^3] units of the pressure equation's LHS
  double load_residual_rms = 0.0;      // [N]
};

// Samples of the SG half-width for a window of window_s at the record's median step.
int SgHalfWidth(const std::vector<double>& t, double window_s, int order);

EquationErrorResult EquationErrorFit(const std::vector<FitRecord>& records,
                                     const PlantParams<double>& guess,
                                     const std::vector<ParamId>& free,
                                     const EquationErrorOptions& options);

}  // namespace hydtune
