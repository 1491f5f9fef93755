#include "io/signal_reader.h"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <numbers>
#include <stdexcept>
#include <utility>
#include <vector>

#include "core/errors.h"
#include "io/log.h"

namespace hydtune {

std::unique_ptr<Signal> SignalFromJson(ObjectReader r, Dimension dim, const std::string& base_dir) {
  if (!r.Has("type"))
    r.Fail("type", "missing: expected one of constant, sine, multisine, step, chirp, sum, csv");
  const std::string type =
      r.Choice("type", {"constant", "sine", "multisine", "step", "chirp", "sum", "csv", "file"},
               "sine");
  std::unique_ptr<Signal> out;
  if (type == "file") {
    r.Fail("type", "a \"file\" excitation (hydtune excite's CSV) drives the reference and the "
                   "spool dither together, so it is a run's \"reference\" on its own, not a term "
                   "of a sum or another signal");
  } else if (type == "constant") {
    out = MakeConstant(r.Number("value", dim));
  } else if (type == "sine") {
    const double a = r.Number("amplitude", dim);
    const double f = r.Positive("frequency", Dimension::kCyclicFrequency);
    const double ph = r.Number("phase_deg", Dimension::kDimensionless, 0.0) * std::numbers::pi / 180;
    out = MakeSine(a, f, ph, r.Number("offset", dim, 0.0));
  } else if (type == "multisine") {
    std::vector<std::unique_ptr<Signal>> terms;
    const Json& comps = r.Raw("components");
    if (!comps.is_array() || comps.empty())
      r.Fail("components", "expected a non-empty array of {amplitude, frequency, phase_deg}");
    for (std::size_t i = 0; i < comps.size(); ++i) {
      ObjectReader c = r.Element("components", i);
      const double a = c.Number("amplitude", dim);
      const double f = c.Positive("frequency", Dimension::kCyclicFrequency);
      const double ph =
          c.Number("phase_deg", Dimension::kDimensionless, 0.0) * std::numbers::pi / 180;
      c.Finish();
      terms.push_back(MakeSine(a, f, ph, 0.0));
    }
    terms.push_back(MakeConstant(r.Number("offset", dim, 0.0)));
    out = MakeSum(std::move(terms));
  } else if (type == "step") {
    const double t0 = r.NonNegative("time", Dimension::kTime, 0.0);
    const double a = r.Number("amplitude", dim);
    const double w = r.Positive("bandwidth", Dimension::kFrequency, kSmoothStepBandwidth);
    const long long n =
        r.Integer("order", kSmoothStepOrder, kSmoothStepMinOrder, kSmoothStepMaxOrder);
    const double off = r.Number("offset", dim, 0.0);
    std::vector<std::unique_ptr<Signal>> terms;
    terms.push_back(MakeSmoothStep(t0, a, w, static_cast<int>(n)));
    terms.push_back(MakeConstant(off));
    out = MakeSum(std::move(terms));
  } else if (type == "chirp") {
    const double a = r.Number("amplitude", dim);
    const double f0 = r.Positive("f0", Dimension::kCyclicFrequency);
    const double f1 = r.Positive("f1", Dimension::kCyclicFrequency);
    const double T = r.Positive("duration", Dimension::kTime);
    out = MakeChirp(a, f0, f1, T, r.Number("offset", dim, 0.0));
  } else if (type == "sum") {
    const Json& terms_json = r.Raw("terms");
    if (!terms_json.is_array() || terms_json.empty())
      r.Fail("terms", "expected a non-empty array of signal objects");
    std::vector<std::unique_ptr<Signal>> terms;
    for (std::size_t i = 0; i < terms_json.size(); ++i)
      terms.push_back(SignalFromJson(r.Element("terms", i), dim, base_dir));
    out = MakeSum(std::move(terms));
  } else if (type == "csv") {
    std::string file = r.String("file");
    if (!file.empty() && file[0] != '/' && !base_dir.empty()) file = base_dir + "/" + file;
    const std::string column = r.String("column");
    const std::string time_column = r.String("time_column", "t");
    const std::string unit = r.String("unit", "");
    auto cols = ReadCsvColumns(file, {time_column, column});
    double factor = 1.0;
    if (!unit.empty()) {
      try {
        factor = ParseQuantity("1 " + unit, dim);
      } catch (const std::invalid_argument& e) {
        r.Fail("unit", e.what());
      }
    }
    for (double& v : cols[1]) v *= factor;
    out = MakeInterpolated(std::move(cols[0]), std::move(cols[1]));
  }
  r.Finish();
  return out;
}

bool IsExcitationFile(const Json& signal) {
  return signal.is_object() && signal.contains("type") && signal["type"] == "file";
}

PlayedExcitation ExcitationFromJson(ObjectReader r, const std::string& base_dir) {
  r.Choice("type", {"file"}, "file");
  std::string file = r.String("path");
  if (file.empty()) r.Fail("path", "expected the excitation CSV (t,reference,dither)");
  if (file[0] != '/' && !base_dir.empty()) file = base_dir + "/" + file;
  if (std::FILE* f = std::fopen(file.c_str(), "rb")) {
    std::fclose(f);
  } else {
    r.Fail("path", "cannot open " + file + " (" + std::strerror(errno) +
                       "); expected hydtune excite's CSV with columns t,reference,dither");
  }
  r.Finish();
  auto cols = ReadCsvColumns(file, {"t", "reference", "dither"});
  ExcitationSamples s{std::move(cols[0]), std::move(cols[1]), std::move(cols[2])};
  try {
    return PlayExcitation(s);
  } catch (const InputError& e) {
    throw InputError(file + ": " + e.what());
  }
}

}  // namespace hydtune
