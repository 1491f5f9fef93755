#include "core/plant_variation.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

#include <Eigen/Cholesky>
#include <Eigen/Dense>

#include "core/errors.h"
#include "core/run_variation.h"
#include "hydtune/plant_fields.h"

namespace hydtune::tune {

const std::vector<std::string>& VariableFieldNames(Configuration c) {
  auto names = [](Configuration c) {
    std::vector<std::string> names;
    VisitFieldInfo([&](const FieldInfo& f) {
      if (f.variable && f.AppliesTo(c)) names.emplace_back(f.name);
    });
    return names;
  };
  static const std::vector<std::string> kThree = names(Configuration::kThreeWay),
                                        kFour = names(Configuration::kFourWay);
  return c == Configuration::kFourWay ? kFour : kThree;
}

std::optional<PlantIssue> CheckVariableField(const std::string& name,
                                             const PlantParams<double>& nominal) {
  const auto field = FindField(name);
  if (!field || !field->variable) return PlantIssue{name, "not a variable plant parameter"};
  if (!field->AppliesTo(nominal.configuration))
    return PlantIssue{name, OtherConfigurationKey(*field, nominal.configuration)};
  return std::nullopt;
}

std::optional<PlantIssue> ScalePlant(const PlantParams<double>& nominal,
                                     const std::vector<FieldScale>& scales,
                                     PlantParams<double>* out) {
  PlantParams<double> q = nominal;
  for (const FieldScale& s : scales) {
    if (auto issue = CheckVariableField(s.name, nominal)) return issue;
    if (!(std::isfinite(s.factor) && s.factor > 0.0))
      return PlantIssue{s.name, "expected a positive scale factor"};
    *ScalarField(q, s.name) *= s.factor;
  }
  if (auto issue = CheckPlant(q)) return issue;
  *out = q;
  return std::nullopt;
}

std::optional<PlantIssue> SetPlant(const PlantParams<double>& nominal,
                                   const std::vector<FieldValue>& values, PlantParams<double>* out) {
  PlantParams<double> q = nominal;
  for (const FieldValue& v : values) {
    if (auto issue = CheckVariableField(v.name, nominal)) return issue;
    if (!std::isfinite(v.value)) return PlantIssue{v.name, "expected a finite value"};
    *ScalarField(q, v.name) = v.value;
  }
  if (auto issue = CheckPlant(q)) return issue;
  *out = q;
  return std::nullopt;
}

std::optional<PlantIssue> CornerPlants(const PlantParams<double>& nominal,
                                       const std::vector<CornerAxis>& axes,
                                       std::vector<NamedPlant>* out) {
  HYDTUNE_CHECK(axes.size() < 31, "too many corner axes");
  std::vector<NamedPlant> corners;
  for (unsigned mask = 0; mask < (1u << axes.size()); ++mask) {
    std::vector<FieldScale> scales;
    std::vector<FieldValue> values;
    std::string name;
    for (std::size_t a = 0; a < axes.size(); ++a) {
      const double f = (mask >> a) & 1u ? axes[a].high : axes[a].low;
      char buf[96];
      if (axes[a].absolute) {
        values.push_back({axes[a].name, f});
        const auto field = FindField(axes[a].name);
        std::snprintf(buf, sizeof buf, "%s%s %g %s", name.empty() ? "" : ", ",
                      axes[a].name.c_str(), f, field ? std::string(field->unit).c_str() : "");
      } else {
        scales.push_back({axes[a].name, f});
        std::snprintf(buf, sizeof buf, "%s%s x%g", name.empty() ? "" : ", ",
                      axes[a].name.c_str(), f);
      }
      name += buf;
    }
    PlantParams<double> scaled, q;
    if (auto issue = ScalePlant(nominal, scales, &scaled)) return issue;
    if (auto issue = SetPlant(scaled, values, &q)) return issue;
    corners.emplace_back(std::move(name), q);
  }
  *out = std::move(corners);
  return std::nullopt;
}

std::vector<PlantParams<double>> DrawParameterSamples(const IdentifiedCovariance& covariance,
                                                      const PlantParams<double>& nominal,
                                                      int count, std::uint64_t seed,
                                                      double sigma_scale, const std::string& file,
                                                      const std::string& key) {
  auto fail = [&](const std::string& what) {
    throw InputError(file + ": key '" + key + "': " + what);
  };
  const std::vector<std::string>& keys = covariance.names;
  const std::size_t n = keys.size();
  HYDTUNE_CHECK(n > 0 && covariance.std_dev.size() == n && covariance.correlation.size() == n * n,
                "IdentifiedCovariance sizes do not match");
  Eigen::MatrixXd R(n, n);
  Eigen::VectorXd sd(n);
  for (std::size_t i = 0; i < n; ++i) {
    sd[i] = covariance.std_dev[i];
    for (std::size_t j = 0; j < n; ++j) R(i, j) = covariance.correlation[i * n + j];
  }
  const Eigen::LLT<Eigen::MatrixXd> llt(R);
  if (llt.info() != Eigen::Success)
    fail("identification.correlation.matrix is not positive definite");
  const Eigen::MatrixXd L = sd.asDiagonal() * llt.matrixL().toDenseMatrix();
  // The centre: the plant's own values of the identified fields.
  std::vector<int> fields(n);
  Eigen::VectorXd mean(n);
  for (std::size_t i = 0; i < n; ++i) {
    fields[i] = FieldIndex(keys[i]);
    const double* v = ScalarFieldAt(nominal, fields[i]);
    if (v == nullptr)
      fail("identified parameter '" + keys[i] + "' is not a plain number in the plant");
    mean[i] = *v;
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
      PlantParams<double> q = nominal;
      for (std::size_t i = 0; i < n; ++i) *ScalarFieldAt(q, fields[i]) = theta[i];
      // A non-physical draw (e.g. a negative friction) is drawn again.
      if (!CheckPlant(q)) {
        out.push_back(q);
        break;
      }
    }
  }
  return out;
}

namespace {

std::uint64_t SplitMix64(std::uint64_t z) {
  z += 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

}  // namespace

std::uint64_t StreamSeed(std::uint64_t seed, std::uint64_t k) {
  return SplitMix64(SplitMix64(seed) ^ SplitMix64(k + 0x632be59bd9b4e019ULL));
}

double RangeValue(const ParameterRange& r, const RangeBound& b, const PlantParams<double>& nominal) {
  if (!b.relative) return b.value;
  const double* v = ScalarField(nominal, r.name);
  HYDTUNE_CHECK(v != nullptr, "range of an unknown field " + r.name);
  return *v * (1.0 + b.value);
}

std::vector<ParameterRange> DefaultRanges() {
  return {{"valve.natural_frequency", {-0.2, true}, {0.2, true}},
          {"mass", {0.0, true}, {0.1, true}},
          {"bulk_modulus", {-0.2, true}, {0.0, true}},
          {"friction.coulomb", {0.0, false}, {60.0, false}},
          {"valve.delay", {0.0, false}, {5e-4, false}}};
}

namespace {

// A range of a run setting (run_variation.h): absolute bounds, low <= high, each a value the
// setting can take.
std::optional<PlantIssue> CheckRunRange(const ParameterRange& r, Configuration c) {
  const RunFieldInfo f = *FindRunField(r.name);
  const std::string unit(f.unit);
  if (r.low.relative || r.high.relative)
    return PlantIssue{r.name, "a run setting has no nominal value to take a percentage of: give "
                              "absolute values with units (e.g. [\"0 " + unit + "\", ...])"};
  for (const double v : {r.low.value, r.high.value})
    if (auto issue = CheckRunValue(r.name, v, c)) return issue;
  if (r.low.value > r.high.value) {
    char buf[160];
    std::snprintf(buf, sizeof buf, "the low bound %g %s is above the high bound %g %s",
                  r.low.value, unit.c_str(), r.high.value, unit.c_str());
    return PlantIssue{r.name, buf};
  }
  return std::nullopt;
}

}  // namespace

std::optional<PlantIssue> CheckRange(const ParameterRange& r, const PlantParams<double>& nominal) {
  if (FindRunField(r.name)) return CheckRunRange(r, nominal.configuration);
  if (auto issue = CheckVariableField(r.name, nominal)) return issue;
  const auto field = FindField(r.name);
  const double nom = *ScalarField(nominal, r.name);
  if ((r.low.relative || r.high.relative) && nom == 0.0)
    return PlantIssue{r.name, "the nominal value is 0, which no percentage moves: give absolute "
                              "values with units (e.g. [\"0 " + std::string(field->unit) +
                                  "\", ...])"};
  const double lo = RangeValue(r, r.low, nominal), hi = RangeValue(r, r.high, nominal);
  if (!(std::isfinite(lo) && std::isfinite(hi)))
    return PlantIssue{r.name, "expected finite bounds"};
  if (lo > hi) {
    char buf[160];
    std::snprintf(buf, sizeof buf, "the low bound %g %s is above the high bound %g %s", lo,
                  std::string(field->unit).c_str(), hi, std::string(field->unit).c_str());
    return PlantIssue{r.name, buf};
  }
  for (const double v : {lo, hi}) {
    PlantParams<double> q;
    if (auto issue = SetPlant(nominal, {{r.name, v}}, &q)) {
      char buf[96];
      std::snprintf(buf, sizeof buf, "the bound %g %s leaves the physical domain: ", v,
                    std::string(field->unit).c_str());
      return PlantIssue{r.name, buf + issue->message};
    }
  }
  return std::nullopt;
}

std::vector<DrawnPlant> DrawRangeSamples(const std::vector<ParameterRange>& ranges,
                                         const PlantParams<double>& nominal, int count,
                                         std::uint64_t seed, const std::string& file,
                                         const std::string& key) {
  std::vector<double> lo, hi;
  for (const ParameterRange& r : ranges) {
    if (auto issue = CheckRange(r, nominal))
      throw InputError(PlantIssueText(*issue, file, key));
    lo.push_back(RangeValue(r, r.low, nominal));
    hi.push_back(RangeValue(r, r.high, nominal));
  }
  std::vector<DrawnPlant> out(static_cast<std::size_t>(std::max(count, 0)));
  for (std::size_t k = 0; k < out.size(); ++k) {
    std::mt19937_64 rng(StreamSeed(seed, k));
    for (int attempt = 0;; ++attempt) {
      std::vector<FieldValue> values, plant_values;
      for (std::size_t i = 0; i < ranges.size(); ++i) {
        const double u = static_cast<double>(rng() >> 11) * 0x1.0p-53;  // [0, 1)
        values.push_back({ranges[i].name, lo[i] + u * (hi[i] - lo[i])});
        // A run setting's value travels in `values` only (ApplyRunValues).
        if (!FindRunField(ranges[i].name)) plant_values.push_back(values.back());
      }
      PlantParams<double> q;
      const auto issue = SetPlant(nominal, plant_values, &q);
      if (!issue) {
        out[k] = {q, std::move(values)};
        break;
      }
      if (attempt == 99)
        throw InputError(file + ": key '" + key + "': 100 draws in a row left the physical " +
                         "domain (last: '" + issue->key + "': " + issue->message +
                         "): narrow the ranges");
    }
  }
  return out;
}

}  // namespace hydtune::tune
