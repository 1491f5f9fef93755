// Claims: ClaimsFromJson reads defaults and names the file and key path in every error;
// EvaluateClaims decides holds / robust at and around the threshold for each operator, divides
// ratio claims, follows nested metrics, and refuses a missing run or metric.
#include "test_util.h"
#include "io/claims.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <string>

#include "core/errors.h"

namespace hydtune {
namespace {

using ::hydtune::testing::Contains;
using ::hydtune::testing::FailureOf;

std::string ClaimsError(const std::string& text) {
  return FailureOf([&] { ClaimsFromJson(Json::parse(text), "exp.json"); });
}

TEST(Claims, ReadsAValueClaimWithItsDefaults) {
  const auto c = ClaimsFromJson(Json::parse(R"([
    {"id": "c1", "claim": "tracks", "value": "sine.rms_error_m", "threshold": 0.002}])"),
                                "exp.json");
  ASSERT_EQ(c.size(), 1u);
  EXPECT_EQ(c[0].id, "c1");
  EXPECT_EQ(c[0].text, "tracks");
  EXPECT_EQ(c[0].figure, "");
  EXPECT_EQ(c[0].value, "sine.rms_error_m");
  EXPECT_TRUE(c[0].ratio_of.empty());
  EXPECT_EQ(c[0].op, "<=");
  EXPECT_EQ(c[0].threshold, 0.002);
  EXPECT_TRUE(c[0].expected_holds);
  EXPECT_EQ(c[0].margin, 0.1);
  EXPECT_TRUE(ClaimsFromJson(Json(nullptr), "exp.json").empty());  // no "claims" key
}

TEST(Claims, ReadsARatioClaimAndEveryField) {
  const auto c = ClaimsFromJson(Json::parse(R"([
    {"id": "a", "claim": "x", "value": "r.m", "threshold": 1},
    {"id": "b", "figure": "Fig. 4", "claim": "halves", "ratio": ["bs.rms_error_m", "pd.rms_error_m"],
     "op": ">", "threshold": 0.5, "expected": "fails", "margin": 0.2}])"),
                                "exp.json");
  ASSERT_EQ(c.size(), 2u);
  EXPECT_EQ(c[1].figure, "Fig. 4");
  EXPECT_TRUE(c[1].value.empty());
  EXPECT_EQ(c[1].ratio_of, "bs.rms_error_m");
  EXPECT_EQ(c[1].ratio_to, "pd.rms_error_m");
  EXPECT_EQ(c[1].op, ">");
  EXPECT_EQ(c[1].threshold, 0.5);
  EXPECT_FALSE(c[1].expected_holds);
  EXPECT_EQ(c[1].margin, 0.2);
}

TEST(Claims, ReadErrorsNameTheFileAndTheKey) {
  const struct {
    const char* json;
    const char* key;   // the key path the message must name
    const char* also;  // and this
  } cases[] = {
      {R"({"id": "a"})", "'claims'", "expected an array"},
      {R"([{"claim": "t", "value": "r.m", "threshold": 1}])", "claims[0].id", "missing"},
      {R"([{"id": "a", "value": "r.m", "threshold": 1}])", "claims[0].claim", "missing"},
      {R"([{"id": "a", "claim": "t", "value": "r.m"}])", "claims[0].threshold", "missing"},
      {R"([{"id": "a", "claim": "t", "threshold": 1}])", "claims[0].ratio", "missing"},
      {R"([{"id": "a", "claim": "t", "value": "r.m", "threshold": 1},
           {"id": "b", "claim": "t", "ratio": ["r.m"], "threshold": 1}])",
       "claims[1].ratio", "expected [\"run.metric\", \"run.metric\"]"},
      {R"([{"id": "a", "claim": "t", "ratio": ["r.m", 3], "threshold": 1}])", "claims[0].ratio",
       "run.metric"},
      {R"([{"id": "a", "claim": "t", "value": "r.m", "threshold": 1, "op": "=<"}])",
       "claims[0].op", "'<='"},
      {R"([{"id": "a", "claim": "t", "value": "r.m", "threshold": 1, "expected": "hold"}])",
       "claims[0].expected", "did you mean 'holds'"},
      {R"([{"id": "a", "claim": "t", "value": "r.m", "threshold": 1, "margin": -0.1}])",
       "claims[0].margin", "non-negative"},
      {R"([{"id": "a", "claim": "t", "value": "r.m", "threshold": "1 m"}])",
       "claims[0].threshold", ""},
      {R"([{"id": "a", "claim": "t", "value": "r.m", "thresold": 1}])", "claims[0].threshold",
       "'thresold' a misspelling"},
      {R"([{"id": "a", "claim": "t", "value": "r.m", "threshold": 1, "margn": 0.1}])",
       "unknown key 'claims[0].margn'", "did you mean 'margin'"},
      {R"([{"id": "a", "claim": "t", "value": "r.m", "ratio": ["r.m", "r.n"], "threshold": 1}])",
       "unknown key 'claims[0].ratio'", ""},
  };
  for (const auto& c : cases) {
    const std::string e = ClaimsError(c.json);
    EXPECT_TRUE(Contains(e, "exp.json: ")) << c.json << "\n -> " << e;
    EXPECT_TRUE(Contains(e, c.key)) << c.json << "\n -> " << e;
    EXPECT_TRUE(Contains(e, c.also)) << c.json << "\n -> " << e;
  }
}

// metrics.json "runs" as SimulateExperiment writes them (only the fields used here).
Json Runs() {
  return Json::parse(R"([
    {"name": "pd", "rms_error_m": 0.004, "saturation_fraction": 0.0,
     "step": {"settling_time_s": null, "settled": false, "overshoot_percent": 12.5}},
    {"name": "bs", "rms_error_m": 0.001, "saturation_fraction": 0.25,
     "step": {"settling_time_s": 0.08, "settled": true, "overshoot_percent": 1.5}},
    {"name": "zero", "rms_error_m": 0.0}
  ])");
}

Claim ValueClaim(const std::string& value, const std::string& op, double threshold,
                 double margin = 0.25) {
  Claim c;
  c.id = std::string("t");  // not = "t", which GCC 12 flags (a false -Wrestrict)
  c.value = value;
  c.op = op;
  c.threshold = threshold;
  c.margin = margin;
  return c;
}

ClaimResult Evaluate(const Claim& c, const Json& runs = Runs()) {
  const auto r = EvaluateClaims({c}, runs, "exp.json");
  EXPECT_EQ(r.size(), 1u);
  return r.at(0);
}

// Threshold 4 with margin 0.25: the robustness band is 1 either side, exactly representable.
// Robust means the same verdict with the threshold moved by the band toward the measurement.
TEST(Claims, HoldsAndRobustAtAndAroundTheThresholdForEachOperator) {
  const struct {
    const char* op;
    double measured;
    bool holds, robust;
  } cases[] = {
      {"<=", 2.5, true, true},   {"<=", 3.0, true, true},   {"<=", 3.5, true, false},
      {"<=", 4.0, true, false},  {"<=", 4.5, false, false}, {"<=", 5.0, false, false},
      {"<=", 5.5, false, true},
      {"<", 2.5, true, true},    {"<", 3.0, true, false},   {"<", 4.0, false, false},
      {"<", 4.5, false, false},  {"<", 5.0, false, true},   {"<", 5.5, false, true},
      {">=", 5.5, true, true},   {">=", 5.0, true, true},   {">=", 4.5, true, false},
      {">=", 4.0, true, false},  {">=", 3.5, false, false}, {">=", 3.0, false, false},
      {">=", 2.5, false, true},
      {">", 5.5, true, true},    {">", 5.0, true, false},   {">", 4.0, false, false},
      {">", 3.5, false, false},  {">", 3.0, false, true},
  };
  for (const auto& c : cases) {
    Json runs = Runs();
    runs[0]["metric"] = c.measured;
    const ClaimResult r = Evaluate(ValueClaim("pd.metric", c.op, 4.0), runs);
    EXPECT_EQ(r.measured, c.measured);
    EXPECT_EQ(r.holds, c.holds) << c.measured << " " << c.op << " 4";
    EXPECT_EQ(r.robust, c.robust) << c.measured << " " << c.op << " 4 (band 1)";
  }
}

// The band is relative to |threshold|; at threshold 0 it is the margin itself.
TEST(Claims, RobustnessBandScalesWithTheThresholdMagnitude) {
  auto robust = [](double measured, const char* op, double threshold, double margin) {
    Json runs = Runs();
    runs[1]["metric"] = measured;
    return Evaluate(ValueClaim("bs.metric", op, threshold, margin), runs).robust;
  };
  EXPECT_TRUE(robust(-3.0, ">=", -4.0, 0.25));   // band 1 above -4
  EXPECT_FALSE(robust(-3.5, ">=", -4.0, 0.25));
  EXPECT_TRUE(robust(0.2, ">=", 0.0, 0.1));      // band 0.1 above 0
  EXPECT_FALSE(robust(0.05, ">=", 0.0, 0.1));
  EXPECT_TRUE(robust(-0.2, ">=", 0.0, 0.1));     // fails by more than 0.1
  EXPECT_TRUE(robust(4e-4, "<=", 1e-3, 0.5));    // band 5e-4 below 1e-3
  EXPECT_FALSE(robust(6e-4, "<=", 1e-3, 0.5));
  EXPECT_TRUE(robust(4.0, "<=", 4.0, 0.0));      // no margin: only the verdict counts
}

TEST(Claims, RatioClaimsDivideTheTwoMetrics) {
  Claim c;
  c.id = "ratio";
  c.ratio_of = "bs.rms_error_m";
  c.ratio_to = "pd.rms_error_m";
  c.op = "<=";
  c.threshold = 0.3;
  c.margin = 0.1;
  ClaimResult r = Evaluate(c);
  EXPECT_DOUBLE_EQ(r.measured, 0.25);
  EXPECT_TRUE(r.holds);
  EXPECT_TRUE(r.robust);  // 0.25 <= 0.3 - 0.03
  c.threshold = 0.26;     // holds, but not by 0.026
  r = Evaluate(c);
  EXPECT_TRUE(r.holds);
  EXPECT_FALSE(r.robust);
  c.threshold = 0.2;  // 0.25 fails, by more than 0.02
  r = Evaluate(c);
  EXPECT_FALSE(r.holds);
  EXPECT_TRUE(r.robust);
  std::swap(c.ratio_of, c.ratio_to);  // 4
  c.op = ">=";
  c.threshold = 3.0;
  r = Evaluate(c);
  EXPECT_DOUBLE_EQ(r.measured, 4.0);
  EXPECT_TRUE(r.holds);
  EXPECT_TRUE(r.robust);
  // The JSON record names the ratio and says whether the verdict is the expected one.
  c.expected_holds = false;
  const Json j = ClaimResultsToJson(EvaluateClaims({c}, Runs(), "exp.json"));
  ASSERT_EQ(j.size(), 1u);
  EXPECT_EQ(j[0]["metric"], "pd.rms_error_m / bs.rms_error_m");
  EXPECT_EQ(j[0]["measured"].get<double>(), 4.0);
  EXPECT_EQ(j[0]["holds"], true);
  EXPECT_EQ(j[0]["expected"], "fails");
  EXPECT_EQ(j[0]["as_expected"], false);
  EXPECT_EQ(j[0]["robust"], true);
}

TEST(Claims, NestedBooleanAndNullMetrics) {
  ClaimResult r = Evaluate(ValueClaim("bs.step.settling_time_s", "<=", 0.1, 0.1));
  EXPECT_DOUBLE_EQ(r.measured, 0.08);
  EXPECT_TRUE(r.holds);
  EXPECT_TRUE(r.robust);  // 0.08 <= 0.09
  r = Evaluate(ValueClaim("bs.step.settled", ">=", 1.0, 0.0));
  EXPECT_EQ(r.measured, 1.0);  // true -> 1
  EXPECT_TRUE(r.holds);
  r = Evaluate(ValueClaim("pd.step.settled", ">=", 1.0, 0.0));
  EXPECT_EQ(r.measured, 0.0);  // false -> 0
  EXPECT_FALSE(r.holds);
  // A settling time that never settled is null: the claim fails, clearly (robustly), and
  // metrics.json records the measurement as null.
  const Claim never = ValueClaim("pd.step.settling_time_s", "<=", 0.1, 0.1);
  r = Evaluate(never);
  EXPECT_TRUE(std::isnan(r.measured));
  EXPECT_FALSE(r.holds);
  EXPECT_TRUE(r.robust);
  EXPECT_TRUE(ClaimResultsToJson(EvaluateClaims({never}, Runs(), "f"))[0]["measured"].is_null());
  // A ratio over a zero metric is not finite: it does not hold, whatever the operator.
  Claim c;
  c.id = "z";
  c.ratio_of = "pd.rms_error_m";
  c.ratio_to = "zero.rms_error_m";
  c.op = ">=";
  c.threshold = 1.0;
  EXPECT_FALSE(Evaluate(c).holds);
}

TEST(Claims, MissingRunOrMetricIsAnInputErrorNamingTheClaim) {
  const struct {
    const char* value;
    const char* message;
  } cases[] = {
      {"lqr.rms_error_m", "no run named 'lqr'"},
      {"pd.rms_eror_m", "run 'pd' has no metric 'rms_eror_m'"},
      {"pd.step.rise_time_s", "run 'pd' has no metric 'rise_time_s'"},
      {"pd.rms_error_m.value", "run 'pd' has no metric 'value'"},
      {"zero.step.settled", "run 'zero' has no metric 'step'"},
      {"rms_error_m", "expected \"run.metric\""},
  };
  for (const auto& c : cases) {
    Claim claim = ValueClaim(c.value, "<=", 1.0);
    claim.id = "fig4_speed";
    const std::string e = FailureOf([&] { EvaluateClaims({claim}, Runs(), "exp.json"); });
    EXPECT_TRUE(Contains(e, "exp.json: claim 'fig4_speed': ")) << e;
    EXPECT_TRUE(Contains(e, c.message)) << c.value << " -> " << e;
  }
  Claim ratio;
  ratio.id = "r";
  ratio.ratio_of = "pd.rms_error_m";
  ratio.ratio_to = "bs.nothing";
  ratio.op = "<=";
  EXPECT_TRUE(Contains(FailureOf([&] { EvaluateClaims({ratio}, Runs(), "e.json"); }),
                       "run 'bs' has no metric 'nothing'"));
}

TEST(Claims, EveryClaimIsEvaluatedInOrder) {
  const auto claims = ClaimsFromJson(Json::parse(R"([
    {"id": "one", "claim": "a", "value": "bs.rms_error_m", "threshold": 0.002},
    {"id": "two", "claim": "b", "value": "pd.rms_error_m", "threshold": 0.002},
    {"id": "three", "claim": "c", "value": "bs.saturation_fraction", "op": "<", "threshold": 0.1,
     "expected": "fails"}])"),
                                     "exp.json");
  const auto r = EvaluateClaims(claims, Runs(), "exp.json");
  ASSERT_EQ(r.size(), 3u);
  EXPECT_EQ(r[0].claim.id, "one");
  EXPECT_TRUE(r[0].holds);    // 0.001 <= 0.002
  EXPECT_FALSE(r[1].holds);   // 0.004 > 0.002
  EXPECT_TRUE(r[1].robust);   // and beyond 0.0022
  EXPECT_FALSE(r[2].holds);   // 0.25 >= 0.1
  const Json j = ClaimResultsToJson(r);
  EXPECT_EQ(j[0]["as_expected"], true);
  EXPECT_EQ(j[1]["as_expected"], false);
  EXPECT_EQ(j[2]["as_expected"], true);
  EXPECT_EQ(j[2]["op"], "<");
  EXPECT_EQ(j[2]["threshold"].get<double>(), 0.1);
}

}  // namespace
}  // namespace hydtune
