#include "io/units.h"

#include <cstdio>
#include <algorithm>
#include <charconv>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>
#include <string_view>
#include <system_error>

namespace hydtune {
namespace {

// value_SI = number * multiply / divide. Decimal prefixes divide by an exact power of ten, so
// "11.4 cm^2" gives the double nearest 1.14e-3 rather than 11.4 * 1e-4 (inexact factor).
struct UnitEntry {
  Dimension dim;
  std::string_view symbol;
  double multiply;
  double divide;
};

constexpr double kTwoPi = 2.0 * std::numbers::pi;

// Per dimension in the order shown in messages; "µ" is accepted both as U+00B5 (micro sign)
// and U+03BC (Greek mu), "·" as U+00B7.
constexpr UnitEntry kUnits[] = {
    {Dimension::kPressure, "Pa", 1.0, 1.0},
    {Dimension::kPressure, "kPa", 1e3, 1.0},
    {Dimension::kPressure, "MPa", 1e6, 1.0},
    {Dimension::kPressure, "GPa", 1e9, 1.0},  // a bulk modulus is quoted in GPa
    {Dimension::kPressure, "bar", 1e5, 1.0},
    {Dimension::kPressure, "psi", 6894.757293168, 1.0},
    {Dimension::kLength, "m", 1.0, 1.0},
    {Dimension::kLength, "cm", 1.0, 1e2},
    {Dimension::kLength, "mm", 1.0, 1e3},
    {Dimension::kLength, "\u00b5m", 1.0, 1e6},
    {Dimension::kLength, "um", 1.0, 1e6},
    {Dimension::kLength, "\u03bcm", 1.0, 1e6},
    {Dimension::kArea, "m^2", 1.0, 1.0},
    {Dimension::kArea, "cm^2", 1.0, 1e4},
    {Dimension::kArea, "mm^2", 1.0, 1e6},
    {Dimension::kVolume, "m^3", 1.0, 1.0},
    {Dimension::kVolume, "L", 1.0, 1e3},
    {Dimension::kVolume, "cm^3", 1.0, 1e6},
    {Dimension::kFlow, "m^3/s", 1.0, 1.0},
    {Dimension::kFlow, "L/min", 1.0, 6e4},
    {Dimension::kMass, "kg", 1.0, 1.0},
    {Dimension::kMass, "g", 1.0, 1e3},
    {Dimension::kTime, "s", 1.0, 1.0},
    {Dimension::kTime, "ms", 1.0, 1e3},
    {Dimension::kTime, "\u00b5s", 1.0, 1e6},
    {Dimension::kTime, "us", 1.0, 1e6},
    {Dimension::kFrequency, "rad/s", 1.0, 1.0},
    {Dimension::kFrequency, "Hz", kTwoPi, 1.0},
    {Dimension::kCyclicFrequency, "Hz", 1.0, 1.0},
    {Dimension::kCyclicFrequency, "rad/s", 1.0, kTwoPi},
    {Dimension::kForce, "N", 1.0, 1.0},
    {Dimension::kViscousFriction, "N*s/m", 1.0, 1.0},
    {Dimension::kViscousFriction, "N.s/m", 1.0, 1.0},
    {Dimension::kViscousFriction, "N s/m", 1.0, 1.0},
    {Dimension::kViscousFriction, "Ns/m", 1.0, 1.0},
    {Dimension::kViscousFriction, "N\u00b7s/m", 1.0, 1.0},
    {Dimension::kVelocity, "m/s", 1.0, 1.0},
    {Dimension::kVelocity, "mm/s", 1.0, 1e3},
    {Dimension::kAcceleration, "m/s^2", 1.0, 1.0},
    {Dimension::kSignal, "A", 1.0, 1.0},
    {Dimension::kSignal, "mA", 1.0, 1e3},
    {Dimension::kSignal, "V", 1.0, 1.0},
    {Dimension::kSignal, "mV", 1.0, 1e3},
};

bool IsSpace(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r'; }

std::string_view Trim(std::string_view s) {
  while (!s.empty() && IsSpace(s.front())) s.remove_prefix(1);
  while (!s.empty() && IsSpace(s.back())) s.remove_suffix(1);
  return s;
}

// "N   s/m" matches "N s/m".
std::string CollapseSpaces(std::string_view s) {
  std::string out;
  for (char c : s) {
    if (IsSpace(c)) {
      if (!out.empty() && out.back() != ' ') out += ' ';
    } else {
      out += c;
    }
  }
  return out;
}

std::string Lower(std::string_view s) {
  std::string out(s);
  for (char& c : out)
    if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
  return out;
}

std::string WithArticle(const std::string& noun) {
  const char c = noun.empty() ? 'x' : noun[0];
  const bool vowel = c == 'a' || c == 'e' || c == 'i' || c == 'o' || c == 'u';
  return (vowel ? "an " : "a ") + noun;
}

// "a pressure (Pa, kPa, MPa, GPa, bar, psi)"
std::string Expected(Dimension dim) {
  std::string out = WithArticle(DimensionName(dim));
  if (dim == Dimension::kDimensionless) return out + " (no unit)";
  out += " (";
  bool first = true;
  for (const auto& u : kUnits) {
    if (u.dim != dim || u.symbol == "\u03bcm") continue;  // one spelling of µm is enough
    if (!first) out += ", ";
    out += u.symbol;
    first = false;
  }
  return out + ")";
}

}  // namespace

std::vector<std::string> UnitSymbols(Dimension dim) {
  const auto ascii = [](std::string_view s) {
    for (char c : s)
      if (static_cast<unsigned char>(c) >= 0x80) return false;
    return true;
  };
  std::vector<std::string> out;
  std::vector<double> factors;
  for (const auto& u : kUnits) {
    if (u.dim != dim) continue;
    const double f = u.multiply / u.divide;
    const auto it = std::find(factors.begin(), factors.end(), f);
    if (it == factors.end()) {
      out.emplace_back(u.symbol);
      factors.push_back(f);
    } else if (std::string& kept = out[it - factors.begin()]; !ascii(kept) && ascii(u.symbol)) {
      kept = std::string(u.symbol);  // "um" rather than "µm"
    }
  }
  return out;
}

const char* DimensionName(Dimension d) {
  switch (d) {
    case Dimension::kDimensionless:
      return "dimensionless number";
    case Dimension::kPressure:
      return "pressure";
    case Dimension::kLength:
      return "length";
    case Dimension::kArea:
      return "area";
    case Dimension::kVolume:
      return "volume";
    case Dimension::kFlow:
      return "volume flow";
    case Dimension::kMass:
      return "mass";
    case Dimension::kTime:
      return "time";
    case Dimension::kFrequency:
      return "angular frequency";
    case Dimension::kCyclicFrequency:
      return "frequency";
    case Dimension::kForce:
      return "force";
    case Dimension::kViscousFriction:
      return "viscous friction coefficient";
    case Dimension::kVelocity:
      return "velocity";
    case Dimension::kAcceleration:
      return "acceleration";
    case Dimension::kSignal:
      return "current or voltage";
  }
  return "quantity";
}

double ParseQuantity(const std::string& text, Dimension dim) {
  const std::string_view s = Trim(text);
  if (s.empty()) throw std::invalid_argument("empty value; expected " + Expected(dim));

  // from_chars is locale independent but takes no leading '+'.
  const char* begin = s.data();
  const char* end = s.data() + s.size();
  const char* num_begin = (*begin == '+') ? begin + 1 : begin;
  double value = 0.0;
  const auto [ptr, ec] = std::from_chars(num_begin, end, value);
  if (ec == std::errc::invalid_argument || ptr == num_begin) {
    throw std::invalid_argument("'" + std::string(s) + "' does not start with a number; expected " +
                                Expected(dim));
  }
  const std::string number(begin, ptr);
  if (ec == std::errc::result_out_of_range)
    throw std::invalid_argument("'" + number + "' is outside the range of a double");
  if (!std::isfinite(value)) throw std::invalid_argument("'" + number + "' is not a finite number");

  const std::string unit = CollapseSpaces(Trim(std::string_view(ptr, end - ptr)));
  if (unit.empty()) {
    if (dim == Dimension::kDimensionless) return value;
    throw std::invalid_argument("'" + std::string(s) + "' has no unit; expected " + Expected(dim));
  }
  const UnitEntry* other = nullptr;
  for (const auto& u : kUnits) {
    if (u.symbol != unit) continue;
    if (u.dim == dim) {
      const double si = value * u.multiply / u.divide;
      if (!std::isfinite(si))
        throw std::invalid_argument("'" + std::string(s) + "' is outside the range of a double");
      return si;
    }
    if (other == nullptr) other = &u;
  }
  if (other != nullptr) {
    throw std::invalid_argument("unit '" + unit + "' is " + WithArticle(DimensionName(other->dim)) +
                                ", expected " + Expected(dim));
  }
  std::string hint;
  for (const auto& u : kUnits) {
    if (u.dim == dim && Lower(u.symbol) == Lower(unit)) {
      hint = " (did you mean '" + std::string(u.symbol) + "'? units are case-sensitive)";
      break;
    }
  }
  throw std::invalid_argument("unknown unit '" + unit + "'; expected " + Expected(dim) + hint);
}

std::string ShortNumber(int digits, double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.*g", digits, v);
  std::string s = buf;
  const auto e = s.find('e');
  if (e == std::string::npos) return s;
  std::string exp = s.substr(e + 1);
  const bool negative = exp[0] == '-';
  if (exp[0] == '+' || exp[0] == '-') exp.erase(0, 1);
  while (exp.size() > 1 && exp[0] == '0') exp.erase(0, 1);
  return s.substr(0, e) + "e" + (negative ? "-" : "") + exp;
}

}  // namespace hydtune
