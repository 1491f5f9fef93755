#include "io/analysis_file.h"

#include <Eigen/Dense>
#include <cctype>
#include <cmath>
#include <cstdio>

#include "core/signals.h"

namespace hydtune::tune {
namespace {

Eigen::MatrixXd Square(const std::vector<double>& a, int n) {
  Eigen::MatrixXd m(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) m(i, j) = a[static_cast<std::size_t>(i * n + j)];
  return m;
}

Json Nullable(double v) { return std::isfinite(v) ? Json(v) : Json(nullptr); }

Json Matrix(const Eigen::MatrixXd& m) {
  Json rows = Json::array();
  for (int i = 0; i < m.rows(); ++i) {
    Json r = Json::array();
    for (int j = 0; j < m.cols(); ++j) r.push_back(m(i, j));
    rows.push_back(r);
  }
  return rows;
}

}  // namespace

std::string PointLabel(const AnalysisPoint& p) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "x%.3f_", p.extension_m);
  std::string s = buf;
  for (char c : p.plant) s += (std::isalnum(static_cast<unsigned char>(c)) || c == '.') ? c : '_';
  return s;
}

Json AnalysisJson(const std::string& use, double sample_rate,
                  const std::vector<AnalysisPoint>& points) {
  Json pts = Json::array();
  for (const AnalysisPoint& p : points) {
    const PointReport& r = p.lin.report;
    Json j = {{"extension_m", p.extension_m}, {"plant", p.plant}, {"label", PointLabel(p)}};
    if (!r.error.empty()) {
      j["error"] = r.error;
      pts.push_back(j);
      continue;
    }
    const bool stable = r.spectral_radius < 1.0;
    j["stable"] = stable;
    j["spectral_radius"] = r.spectral_radius;
    j["decay_rate_per_s"] = Nullable(r.decay_rate);
    j["bandwidth_hz"] = Nullable(p.bandwidth_hz);
    j["loop"] = {{"gain_margin", Nullable(r.gain_margin)},
                 {"phase_margin_deg", Nullable(r.phase_margin_deg)},
                 {"delay_margin_s", Nullable(r.delay_margin_s)},
                 {"crossover_rad_s", stable ? Json(r.crossover_rad_s) : Json(nullptr)},
                 {"modulus_margin", Nullable(r.modulus_margin)}};
    Json cl = Json::array(), lo = Json::array(), se = Json::array(), po = Json::array();
    for (const ResponsePoint& q : p.closed_loop)
      cl.push_back({{"frequency_hz", q.frequency_hz},
                    {"magnitude_db", q.magnitude_db},
                    {"phase_deg", q.phase_deg}});
    for (const ResponsePoint& q : p.loop)
      lo.push_back({{"frequency_hz", q.frequency_hz},
                    {"magnitude_db", q.magnitude_db},
                    {"phase_deg", q.phase_deg}});
    for (const ResponsePoint& q : p.sensitivity)
      se.push_back({{"frequency_hz", q.frequency_hz}, {"magnitude_db", q.magnitude_db}});
    for (const auto& z : p.poles) po.push_back({{"re", z.real()}, {"im", z.imag()}});
    j["closed_loop"] = cl;
    j["loop_response"] = lo;
    j["sensitivity"] = se;
    j["poles"] = po;
    pts.push_back(j);
  }
  return {{"schema", "hydtune.analysis/1"},
          {"controller", use},
          {"sample_rate_hz", sample_rate},
          {"points", pts}};
}

Json StateSpaceJson(const AnalysisPoint& p) {
  const RestLinearization& l = p.lin;
  const int n = l.n;
  Eigen::MatrixXd B(n, kSignalOrder), Cm = Eigen::MatrixXd::Zero(1, n),
                                      D = Eigen::MatrixXd::Zero(1, kSignalOrder);
  for (int i = 0; i < n; ++i)
    for (int k = 0; k < kSignalOrder; ++k)
      B(i, k) = l.b[static_cast<std::size_t>(i * kSignalOrder + k)];
  Cm(0, 0) = l.scale[0];
  Json states = Json::array();
  const char* plant_names[] = {"x [m]", "v [m/s]", "p_c [Pa]", "x_v [m]", "x_v' [m/s]"};
  for (int i = 0; i < n; ++i) {
    std::string s;
    if (i < 5)
      s = plant_names[i];
    else if (i < 5 + l.report.delay_states)
      s = "delayed command " + std::to_string(5 + l.report.delay_states - i) + " [m]";
    else
      s = "controller state " + std::to_string(i - 5 - l.report.delay_states);
    states.push_back(s);
  }
  return {{"schema", "hydtune.statespace/1"},
          {"description",
           "Discrete closed loop linearised at rest: w[k+1] = A w[k] + B r[k], y[k] = C w[k] + D "
           "r[k]. w = (z - z_rest) / state_scale (z in SI); r = the position reference's "
           "deviation from rest and its derivatives 1..5; y = the true position's deviation "
           "from rest [m]. Zero-order hold on the command, sample time dt."},
          {"extension_m", p.extension_m},
          {"plant", p.plant},
          {"dt", l.dt},
          {"A", Matrix(Square(l.a, n))},
          {"B", Matrix(B)},
          {"C", Matrix(Cm)},
          {"D", Matrix(D)},
          {"inputs",
           {"x_ref [m]", "x_ref' [m/s]", "x_ref'' [m/s^2]", "x_ref''' [m/s^3]", "x_ref'''' [m/s^4]",
            "x_ref''''' [m/s^5]"}},
          {"outputs", {"x [m]"}},
          {"states", states},
          {"state_scale", l.scale},
          {"rest_state", l.z}};
}

}  // namespace hydtune::tune
