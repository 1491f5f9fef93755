#include "io/units.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

namespace hydtune {
namespace {

// The std::invalid_argument message of ParseQuantity, or "" if it did not throw.
std::string ErrorOf(const std::string& text, Dimension dim) {
  try {
    ParseQuantity(text, dim);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

void ExpectRel(double actual, double expected, double rel = 1e-12) {
  EXPECT_NEAR(actual, expected, std::abs(expected) * rel) << "expected " << expected;
}

struct Case {
  const char* text;
  Dimension dim;
  double si;
};

TEST(UnitsTest, EveryUnitInTheTableConverts) {
  constexpr double kPi = std::numbers::pi;
  const Case cases[] = {
      {"2 Pa", Dimension::kPressure, 2.0},
      {"2 kPa", Dimension::kPressure, 2e3},
      {"2 MPa", Dimension::kPressure, 2e6},
      {"2 bar", Dimension::kPressure, 2e5},
      {"2 psi", Dimension::kPressure, 2 * 6894.757293168},
      {"2 m", Dimension::kLength, 2.0},
      {"2 cm", Dimension::kLength, 2e-2},
      {"2 mm", Dimension::kLength, 2e-3},
      {"2 \u00b5m", Dimension::kLength, 2e-6},
      {"2 \u03bcm", Dimension::kLength, 2e-6},
      {"2 um", Dimension::kLength, 2e-6},
      {"2 m^2", Dimension::kArea, 2.0},
      {"2 cm^2", Dimension::kArea, 2e-4},
      {"2 mm^2", Dimension::kArea, 2e-6},
      {"2 m^3", Dimension::kVolume, 2.0},
      {"2 L", Dimension::kVolume, 2e-3},
      {"2 cm^3", Dimension::kVolume, 2e-6},
      {"2 m^3/s", Dimension::kFlow, 2.0},
      {"2 L/min", Dimension::kFlow, 2e-3 / 60.0},
      {"2 kg", Dimension::kMass, 2.0},
      {"2 s", Dimension::kTime, 2.0},
      {"2 ms", Dimension::kTime, 2e-3},
      {"2 rad/s", Dimension::kFrequency, 2.0},
      {"2 Hz", Dimension::kFrequency, 4 * kPi},
      {"2 Hz", Dimension::kCyclicFrequency, 2.0},
      {"2 rad/s", Dimension::kCyclicFrequency, 1.0 / kPi},
      {"2 N", Dimension::kForce, 2.0},
      {"2 N*s/m", Dimension::kViscousFriction, 2.0},
      {"2 N.s/m", Dimension::kViscousFriction, 2.0},
      {"2 N s/m", Dimension::kViscousFriction, 2.0},
      {"2 Ns/m", Dimension::kViscousFriction, 2.0},
      {"2 N\u00b7s/m", Dimension::kViscousFriction, 2.0},
      {"2 m/s", Dimension::kVelocity, 2.0},
      {"2 mm/s", Dimension::kVelocity, 2e-3},
      {"2 m/s^2", Dimension::kAcceleration, 2.0},
      {"2", Dimension::kDimensionless, 2.0},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.text);
    ExpectRel(ParseQuantity(c.text, c.dim), c.si);
  }
}

TEST(UnitsTest, PsiMatchesThePaperSupplyPressure) {
  ExpectRel(ParseQuantity("1500 psi", Dimension::kPressure), 10.342e6, 1e-4);
  ExpectRel(ParseQuantity("1500 psi", Dimension::kPressure), 1500 * 6894.757293168, 1e-9);
}

// Prefixes divide by an exact power of ten; for these shipped values that gives exactly the
// double of the SI literal.
TEST(UnitsTest, DecimalPrefixesAreExactForShippedValues) {
  EXPECT_EQ(ParseQuantity("11.4 cm^2", Dimension::kArea), 1.14e-3);
  EXPECT_EQ(ParseQuantity("5 mm", Dimension::kLength), 5e-3);
  EXPECT_EQ(ParseQuantity("55.4 um", Dimension::kLength), 55.4e-6);
  EXPECT_EQ(ParseQuantity("700 MPa", Dimension::kPressure), 7e8);
}

TEST(UnitsTest, SpacingAndSignsAreFlexible) {
  EXPECT_EQ(ParseQuantity("5mm", Dimension::kLength), 5e-3);
  EXPECT_EQ(ParseQuantity("  5   mm  ", Dimension::kLength), 5e-3);
  EXPECT_EQ(ParseQuantity("-3 mm", Dimension::kLength), -3e-3);
  EXPECT_EQ(ParseQuantity("+3 mm", Dimension::kLength), 3e-3);
  EXPECT_EQ(ParseQuantity("2.5e-3 m", Dimension::kLength), 2.5e-3);
  EXPECT_EQ(ParseQuantity("1000 N  s/m", Dimension::kViscousFriction), 1000.0);
  EXPECT_EQ(ParseQuantity("0.6", Dimension::kDimensionless), 0.6);
}

TEST(UnitsTest, WrongDimensionSaysWhatWasExpected) {
  EXPECT_EQ(ErrorOf("3 mm", Dimension::kPressure),
            "unit 'mm' is a length, expected a pressure (Pa, kPa, MPa, GPa, bar, psi)");
  EXPECT_EQ(ErrorOf("3 Pa", Dimension::kArea),
            "unit 'Pa' is a pressure, expected an area (m^2, cm^2, mm^2)");
  EXPECT_EQ(ErrorOf("0.6 kg", Dimension::kDimensionless),
            "unit 'kg' is a mass, expected a dimensionless number (no unit)");
}

TEST(UnitsTest, UnknownUnit) {
  EXPECT_EQ(ErrorOf("3 furlong", Dimension::kPressure),
            "unknown unit 'furlong'; expected a pressure (Pa, kPa, MPa, GPa, bar, psi)");
  EXPECT_NE(ErrorOf("3 kpa", Dimension::kPressure).find("did you mean 'kPa'?"), std::string::npos);
}

TEST(UnitsTest, RejectsNonFiniteAndOverflow) {
  EXPECT_EQ(ErrorOf("NaN kg", Dimension::kMass), "'NaN' is not a finite number");
  EXPECT_EQ(ErrorOf("nan", Dimension::kDimensionless), "'nan' is not a finite number");
  EXPECT_EQ(ErrorOf("inf Pa", Dimension::kPressure), "'inf' is not a finite number");
  EXPECT_EQ(ErrorOf("-Infinity m", Dimension::kLength), "'-Infinity' is not a finite number");
  EXPECT_EQ(ErrorOf("1e999 Pa", Dimension::kPressure), "'1e999' is outside the range of a double");
  // Finite number, but the SI value overflows.
  EXPECT_EQ(ErrorOf("1e308 psi", Dimension::kPressure),
            "'1e308 psi' is outside the range of a double");
}

TEST(UnitsTest, RejectsEmptyGarbageAndMissingUnit) {
  EXPECT_EQ(ErrorOf("", Dimension::kLength), "empty value; expected a length (m, cm, mm, µm, um)");
  EXPECT_EQ(ErrorOf("   ", Dimension::kLength),
            "empty value; expected a length (m, cm, mm, µm, um)");
  EXPECT_NE(ErrorOf("mm", Dimension::kLength).find("does not start with a number"),
            std::string::npos);
  EXPECT_NE(ErrorOf("5 mm extra", Dimension::kLength).find("unknown unit 'mm extra'"),
            std::string::npos);
  EXPECT_NE(ErrorOf("5 5 mm", Dimension::kLength), "");
  EXPECT_NE(ErrorOf("0x10 m", Dimension::kLength), "");
  EXPECT_EQ(ErrorOf("5", Dimension::kLength),
            "'5' has no unit; expected a length (m, cm, mm, µm, um)");
}

TEST(UnitsTest, DimensionNames) {
  EXPECT_STREQ(DimensionName(Dimension::kPressure), "pressure");
  EXPECT_STREQ(DimensionName(Dimension::kFrequency), "angular frequency");
  EXPECT_STREQ(DimensionName(Dimension::kCyclicFrequency), "frequency");
}

}  // namespace
}  // namespace hydtune
