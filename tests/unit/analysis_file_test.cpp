// The analysis files' writer (io/analysis_file.h) on hand-made typed points: analysis.json's
// keys and nulls (an infinite margin, an unstable point's crossover), a failed point written as
// its error alone, the state-space export's shapes and state names, and the file-name-safe
// point label.
#include "io/analysis_file.h"

#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <string>

#include "core/signals.h"

namespace hydtune::tune {
namespace {

// A stable two-state point (no delay line, no controller state) with a response of one
// frequency each.
AnalysisPoint StablePoint() {
  AnalysisPoint p;
  p.extension_m = 0.15;
  p.plant = "bulk_modulus x0.8, mass x1.2";
  RestLinearization& l = p.lin;
  l.report.name = "rest 0.15 m, " + p.plant;
  l.report.spectral_radius = 0.9;
  l.report.decay_rate = 105.0;
  l.report.gain_margin = INFINITY;  // no phase crossing
  l.report.phase_margin_deg = 60.0;
  l.report.delay_margin_s = 1e-3;
  l.report.crossover_rad_s = 500.0;
  l.report.modulus_margin = 0.7;
  l.n = 2;
  l.dt = 1e-3;
  l.z = {0.2, 0.0};
  l.scale = {1e-3, 1e-2};
  l.a = {0.9, 0.1, 0.0, 0.8};
  l.b.assign(2 * kSignalOrder, 0.0);
  l.b[0] = 1.0;                 // B(0, 0)
  l.b[kSignalOrder + 1] = 2.0;  // B(1, 1)
  p.closed_loop = {{10.0, -1.0, -20.0}};
  p.loop = {{10.0, 12.0, -100.0}};
  p.sensitivity = {{10.0, -6.0, 0.0}};
  p.poles = {{0.9, 0.0}, {0.8, 0.1}};
  p.bandwidth_hz = NAN;  // none below Nyquist
  return p;
}

TEST(AnalysisFile, PointsWithTheirMarginsResponsesAndPoles) {
  AnalysisPoint unstable = StablePoint();
  unstable.lin.report.spectral_radius = 1.2;
  unstable.lin.report.gain_margin = NAN;
  unstable.bandwidth_hz = 40.0;
  AnalysisPoint failed;
  failed.extension_m = 0.05;
  failed.plant = "nominal";
  failed.lin.report.error = "no equilibrium found near rest";
  const Json j = AnalysisJson("pd_baseline", 1000.0, {StablePoint(), unstable, failed});
  EXPECT_EQ(j["schema"], "hydtune.analysis/1");
  EXPECT_EQ(j["controller"], "pd_baseline");
  EXPECT_EQ(j["sample_rate_hz"], 1000.0);
  ASSERT_EQ(j["points"].size(), 3u);
  const Json& s = j["points"][0];
  EXPECT_EQ(s["label"], "x0.150_bulk_modulus_x0.8__mass_x1.2");
  EXPECT_EQ(s["stable"], true);
  EXPECT_EQ(s["spectral_radius"], 0.9);
  EXPECT_TRUE(s["bandwidth_hz"].is_null());
  EXPECT_TRUE(s["loop"]["gain_margin"].is_null());
  EXPECT_EQ(s["loop"]["phase_margin_deg"], 60.0);
  EXPECT_EQ(s["loop"]["crossover_rad_s"], 500.0);
  EXPECT_EQ(s["closed_loop"][0],
            Json({{"frequency_hz", 10.0}, {"magnitude_db", -1.0}, {"phase_deg", -20.0}}));
  EXPECT_EQ(s["loop_response"][0]["magnitude_db"], 12.0);
  // The sensitivity's phase is not written.
  EXPECT_EQ(s["sensitivity"][0], Json({{"frequency_hz", 10.0}, {"magnitude_db", -6.0}}));
  EXPECT_EQ(s["poles"][1], Json({{"re", 0.8}, {"im", 0.1}}));
  const Json& u = j["points"][1];
  EXPECT_EQ(u["stable"], false);
  EXPECT_TRUE(u["loop"]["crossover_rad_s"].is_null());  // an unstable loop has no crossover
  EXPECT_EQ(u["bandwidth_hz"], 40.0);
  EXPECT_EQ(j["points"][2], Json({{"extension_m", 0.05},
                                  {"plant", "nominal"},
                                  {"label", "x0.050_nominal"},
                                  {"error", "no equilibrium found near rest"}}));
}

TEST(AnalysisFile, StateSpaceExportShapesAndNames) {
  AnalysisPoint p = StablePoint();
  const Json j = StateSpaceJson(p);
  EXPECT_EQ(j["schema"], "hydtune.statespace/1");
  EXPECT_EQ(j["dt"], 1e-3);
  EXPECT_EQ(j["A"], Json({{0.9, 0.1}, {0.0, 0.8}}));
  ASSERT_EQ(j["B"].size(), 2u);
  ASSERT_EQ(j["B"][0].size(), static_cast<std::size_t>(kSignalOrder));
  EXPECT_EQ(j["B"][0][0], 1.0);
  EXPECT_EQ(j["B"][1][1], 2.0);
  EXPECT_EQ(j["B"][1][0], 0.0);
  // The true position is the first state times its scale.
  EXPECT_EQ(j["C"], Json({{1e-3, 0.0}}));
  EXPECT_EQ(j["D"].size(), 1u);
  EXPECT_EQ(j["D"][0].size(), static_cast<std::size_t>(kSignalOrder));
  EXPECT_EQ(j["states"], Json({"x [m]", "v [m/s]"}));
  EXPECT_EQ(j["inputs"].size(), static_cast<std::size_t>(kSignalOrder));
  EXPECT_EQ(j["state_scale"], Json({1e-3, 1e-2}));
  EXPECT_EQ(j["rest_state"], Json({0.2, 0.0}));
}

// Past the plant's five states: the delay line (oldest command first), then the controller's.
TEST(AnalysisFile, StateNamesOfTheDelayLineAndController) {
  AnalysisPoint p = StablePoint();
  RestLinearization& l = p.lin;
  l.n = 8;
  l.report.delay_states = 2;
  l.a.assign(64, 0.0);
  l.b.assign(8 * kSignalOrder, 0.0);
  l.scale.assign(8, 1.0);
  l.z.assign(8, 0.0);
  const Json j = StateSpaceJson(p);
  EXPECT_EQ(j["states"],
            Json({"x [m]", "v [m/s]", "p_c [Pa]", "x_v [m]", "x_v' [m/s]", "delayed command 2 [m]",
                  "delayed command 1 [m]", "controller state 0"}));
}

}  // namespace
}  // namespace hydtune::tune
