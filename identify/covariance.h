// The estimates of an identification, from its two fits: the piston fit (x, p_c channels) and
// the valve fit (u -> x_v). They use separate channels, so their cross-covariance is 0 and the
// covariance of all free parameters is block-diagonal over the two.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Dense>

#include "core/identification_record.h"  // ParamEstimate
#include "hydtune/plant.h"
#include "identify/output_error.h"
#include "identify/parameters.h"

namespace hydtune {

struct CombinedCovariance {
  Eigen::MatrixXd covariance, covariance_white;  // of `free`, in its order [SI]
  Eigen::MatrixXd correlation;                   // NaN where !ok
  bool ok = false;                               // both fits' covariances were computed
};

// The p-quantile of Student's t distribution with `df` > 0 degrees of freedom, 0 < p < 1.
double StudentTQuantile(double p, double df);

// The small-sample factor of a cluster-robust sigma over `clusters` clusters:
// t_{C-1, 0.975} / z_{0.975}, so that value +- 2 sigma is about the t interval with C - 1 degrees
// of freedom (the sandwich's meat is a sum of C outer products, so it is known to about C - 1
// degrees of freedom, and a normal quantile over-covers it: 1.094 for C = 15). 1 for C < 2.
double ClusterSigmaFactor(std::size_t clusters);

// `valve_fit` is null when no valve parameter is free. Each fit's `free` says which of `free`
// it holds.
CombinedCovariance CombineCovariance(const std::vector<ParamId>& free,
                                     const OutputErrorResult& fit,
                                     const OutputErrorResult* valve_fit);

// A plant and its sensors' biases: what identification fits.
struct FittedValues {
  PlantParams<double> plant;
  SensorBias<double> bias;
};

// Every identifiable parameter of the guess's configuration, free or not, in AllParams() order.
std::vector<ParamEstimate> Estimates(FittedValues guess, FittedValues equation_error,
                                     FittedValues identified, const std::vector<ParamId>& free,
                                     const CombinedCovariance& covariance);

}  // namespace hydtune
