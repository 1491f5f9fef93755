#include "tune/plant_variation.h"

#include <cmath>
#include <random>

#include <Eigen/Cholesky>
#include <Eigen/Dense>

#include "core/errors.h"

namespace hydtune::tune {

// Multiplicative parameter variation: {"bulk_modulus": 0.8, ...}.
PlantParams<double> VaryPlant(const PlantParams<double>& p, ObjectReader r) {
  PlantParams<double> q = p;
  auto scale = [&](const char* key, double& v) {
    if (r.Has(key)) v *= r.Positive(key, Dimension::kDimensionless);
  };
  scale("bulk_modulus", q.bulk_modulus);
  scale("flow_coefficient", q.flow_coefficient);
  scale("mass", q.mass);
  scale("underlap", q.underlap);
  scale("viscous", q.friction.viscous);
  scale("valve_frequency", q.valve.natural_frequency);
  scale("supply_pressure", q.supply_pressure);
  r.Finish();
  ValidatePlant(q, r.file(), r.path());
  return q;
}

std::vector<PlantParams<double>> DrawParameterSamples(const PlantConfig& plant, int count,
                                                      std::uint64_t seed, double sigma_scale,
                                                      const std::string& file,
                                                      const std::string& key) {
  const Json& id = plant.identification;
  auto fail = [&](const std::string& what) {
    throw InputError(file + ": key '" + key + "': " + what);
  };
  if (!id.is_object() || !id.contains("correlation") || !id.contains("parameters"))
    fail("the plant has no identification covariance (an \"identification\" block with "
         "\"parameters\" and \"correlation\", as `hydtune identify` writes)");
  const Json& corr = id["correlation"];
  if (!corr.contains("parameters") || !corr["parameters"].is_array() || !corr.contains("matrix"))
    fail("identification.correlation: expected {parameters: [...], matrix: [[...]]}");
  const std::vector<std::string> keys = corr["parameters"].get<std::vector<std::string>>();
  const std::size_t n = keys.size();
  if (n == 0) fail("identification.correlation lists no parameters");
  const Json& mj = corr["matrix"];
  Eigen::MatrixXd R(n, n);
  Eigen::VectorXd sd(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Json* pj = id["parameters"].contains(keys[i]) ? &id["parameters"][keys[i]] : nullptr;
    if (!pj || !pj->contains("std") || !(*pj)["std"].is_number() ||
        !((*pj)["std"].get<double>() >= 0.0))
      fail("identification.parameters." + keys[i] + ".std: expected a number >= 0");
    sd[i] = (*pj)["std"].get<double>();
    if (!mj.is_array() || mj.size() != n || !mj[i].is_array() || mj[i].size() != n)
      fail("identification.correlation.matrix: expected " + std::to_string(n) + " x " +
           std::to_string(n) + " numbers");
    for (std::size_t j = 0; j < n; ++j) {
      if (!mj[i][j].is_number())
        fail("identification.correlation.matrix: a null entry (the fit's covariance failed)");
      R(i, j) = mj[i][j].get<double>();
    }
  }
  const Eigen::LLT<Eigen::MatrixXd> llt(R);
  if (llt.info() != Eigen::Success)
    fail("identification.correlation.matrix is not positive definite");
  const Eigen::MatrixXd L = sd.asDiagonal() * llt.matrixL().toDenseMatrix();
  // The centre: the plant's own values, reached through the plant file's key paths.
  const Json centre = PlantToJson(plant);
  auto at = [](Json& j, const std::string& path) -> Json& {
    Json* p = &j;
    for (std::size_t a = 0, b; a <= path.size(); a = b + 1) {
      b = path.find('.', a);
      if (b == std::string::npos) b = path.size();
      p = &(*p)[path.substr(a, b - a)];
    }
    return *p;
  };
  Eigen::VectorXd mean(n);
  for (std::size_t i = 0; i < n; ++i) {
    Json c = centre;
    const Json& v = at(c, keys[i]);
    if (!v.is_number()) fail("identified parameter '" + keys[i] + "' is not a plain number in the plant");
    mean[i] = v.get<double>();
  }
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::vector<PlantParams<double>> out;
  for (int k = 0; k < count; ++k) {
    for (int attempt = 0;; ++attempt) {
      if (attempt == 100) fail("100 draws in a row left the physical domain: sigma too large");
      Eigen::VectorXd z(n);
      for (std::size_t i = 0; i < n; ++i) z[i] = gauss(rng);
      const Eigen::VectorXd theta = mean + sigma_scale * (L * z);
      Json j = centre;
      for (std::size_t i = 0; i < n; ++i) at(j, keys[i]) = theta[i];
      j.erase("identification");
      try {
        out.push_back(PlantFromJson(j, file, key).params);
        break;
      } catch (const InputError&) {
        // non-physical draw (e.g. a negative friction): draw again
      }
    }
  }
  return out;
}

}  // namespace hydtune::tune
