// Is the identified model right? The statistics that say whether the residuals and the
// validation are what the measurement noise explains, which fixed parameter is most likely
// wrong (score tests, score_test.h), and the plain-sentence warnings identify prints.
#pragma once

#include <array>
#include <cstddef>
#include <string>
#include <vector>

#include "core/identification_record.h"  // ScoreTest, WhitenessTest, NoiseRatio, Diagnostics

namespace hydtune {

// Ljung-Box over lags 1..acf.size()-1 of an autocorrelation acf[0..] of n samples.
WhitenessTest LjungBox(const std::string& channel, const std::vector<double>& acf,
                       std::size_t n);

// The upper tail of the chi^2 distribution with k degrees of freedom at q (Wilson-Hilferty for
// k > 1, exact for k = 1).
double ChiSquareUpperTail(double q, int k);

// The two-sided critical |z| at `level` for a score whose variance rests on `clusters`
// independent blocks: Student's t with clusters - 1 degrees of freedom, since a robust variance
// over few blocks is itself uncertain.
double CriticalZ(double level, std::size_t clusters);

}  // namespace hydtune
