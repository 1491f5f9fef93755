// The HTML report writer (io/report.h): escaping, inline SVG, the heat map, the CSV read-back,
// and simulate's report on a small experiment (io/simulate_report.h).
#include "io/report.h"

#include <gtest/gtest.h>

#include <stdlib.h>

#include <fstream>
#include <sstream>
#include <string>

#include "io/experiment.h"
#include "test_util.h"
#include "test_paths.h"

namespace hydtune::report {
namespace {

using ::hydtune::testing::Contains;
using ::hydtune::testing::FailureOf;

std::string TempDir(const std::string& stem) {
  std::string tmpl = ::testing::TempDir() + "/" + stem + "_XXXXXX";
  char* made = mkdtemp(tmpl.data());
  EXPECT_NE(made, nullptr);
  return tmpl;
}

std::string ReadText(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::size_t Count(const std::string& s, const std::string& part) {
  std::size_t n = 0;
  for (std::size_t i = s.find(part); i != std::string::npos; i = s.find(part, i + 1)) ++n;
  return n;
}

TEST(Report, EscapesMarkupAndQuotes) {
  EXPECT_EQ(Escape("<run a=\"1\" b='2'> & co"),
            "&lt;run a=&quot;1&quot; b=&#39;2&#39;&gt; &amp; co");
  EXPECT_EQ(Value(Json("<b>")), "&lt;b&gt;");
  EXPECT_EQ(Value(Json(nullptr)), "-");
  EXPECT_EQ(Value(Json(true)), "yes");
  EXPECT_EQ(Value(Json(0.000123456)), "0.0001235");
  EXPECT_EQ(Num(NAN), "-");
  EXPECT_EQ(Num(INFINITY), "inf");
}

TEST(Report, TableAlignsNumbersAndKeepsGivenClasses) {
  Table t;
  t.header = {"name", "value"};
  t.rows = {{"pd", "0.25"}, {"bs", Styled("bad", "NO")}};
  const std::string h = t.Html();
  EXPECT_TRUE(Contains(h, "<td>pd</td><td class=\"n\">0.25</td>")) << h;
  EXPECT_TRUE(Contains(h, "<td class=\"bad\">NO</td>")) << h;
}

// A gnuplot-like SVG: prolog, DOCTYPE, comment, namespaces, a title, ids and references.
const char* kSvg = R"svg(<?xml version="1.0" encoding="utf-8"  standalone="no"?>
<!DOCTYPE svg PUBLIC "-//W3C//DTD SVG 1.1//EN" "http://www.w3.org/Graphics/SVG/1.1/DTD/svg11.dtd">
<!-- a comment with <svg> in it -->
<svg
 viewBox="0 0 600 400"
 xmlns="http://www.w3.org/2000/svg"
 xmlns:xlink="http://www.w3.org/1999/xlink"
>
<title>Gnuplot</title>
<desc>Produced by GNUPLOT 5.4</desc>
<defs><path id='gpPt1' d='M0,0'/><path id='gpPt10' d='M1,1'/>
<clipPath id="clip1"><rect width="1" height="1"/></clipPath></defs>
<script>alert(1)</script>
<use xlink:href='#gpPt1'/><use xlink:href='#gpPt10'/><g clip-path="url(#clip1)" fill="#ff0000"/>
<image href="https://example.org/x.png"/>
</svg>
)svg";

TEST(Report, InlineSvgDropsPrologNamespacesScriptsAndExternalReferences) {
  const std::string s = InlineSvg(kSvg, "p1-");
  EXPECT_EQ(s.rfind("<svg", 0), 0u) << s;
  EXPECT_FALSE(Contains(s, "<?xml"));
  EXPECT_FALSE(Contains(s, "DOCTYPE"));
  EXPECT_FALSE(Contains(s, "http"));
  EXPECT_FALSE(Contains(s, "<script"));
  EXPECT_FALSE(Contains(s, "Gnuplot"));
  EXPECT_TRUE(Contains(s, "width=\"600\" height=\"400\"")) << s;
  EXPECT_TRUE(Contains(s, "class=\"plot\"")) << s;
  // Every id and reference prefixed, the longer id kept apart from its prefix; colours untouched.
  EXPECT_TRUE(Contains(s, "id='p1-gpPt1'"));
  EXPECT_TRUE(Contains(s, "id='p1-gpPt10'"));
  EXPECT_TRUE(Contains(s, "'#p1-gpPt1'"));
  EXPECT_TRUE(Contains(s, "'#p1-gpPt10'"));
  EXPECT_TRUE(Contains(s, "url(#p1-clip1)"));
  EXPECT_TRUE(Contains(s, "fill=\"#ff0000\""));
  EXPECT_TRUE(Contains(s, "href=\"\"")) << s;  // the external image emptied
  EXPECT_EQ(InlineSvg("not an svg", "p-"), "");
}

TEST(Report, HeatMapHasACellAndAValuePerEntry) {
  const std::string s = HeatMap({"beta", "<c>"}, {{1.0, -0.5}, {-0.5, 1.0}});
  EXPECT_EQ(s.rfind("<svg", 0), 0u);
  EXPECT_EQ(Count(s, "<text"), 4u + 2u + 2u + 3u);  // values, row and column labels, scale
  EXPECT_EQ(Count(s, "-0.500"), 2u);
  EXPECT_TRUE(Contains(s, "&lt;c&gt;"));
  EXPECT_FALSE(Contains(s, "<c>"));
  EXPECT_TRUE(Contains(s, "rgb(178,24,43)"));   // +1
  EXPECT_TRUE(Contains(s, "rgb(144,178,213)"));  // -0.5
}

TEST(Report, ReadsCsvBackWithTextAndEmptyFields) {
  const std::string dir = TempDir("report_csv");
  WriteFileAtomic(dir + "/a.csv", "search,evaluation,cost\npd,3,0.5\npd,7,\n");
  const Csv c = ReadCsv(dir + "/a.csv");
  ASSERT_EQ(c.header.size(), 3u);
  ASSERT_EQ(c.rows.size(), 2u);
  EXPECT_EQ(c.text[1][0], "pd");
  EXPECT_EQ(c.Values("evaluation"), (std::vector<double>{3, 7}));
  EXPECT_TRUE(std::isnan(c.rows[1][2]));
  EXPECT_TRUE(std::isnan(c.rows[0][0]));
  EXPECT_EQ(c.Column("nope"), -1);
  EXPECT_TRUE(Contains(FailureOf([&] { ReadCsv(dir + "/missing.csv"); }), "missing.csv"));
}

TEST(Report, PageIsSelfContainedAndSaysWhereAPlotIsMissing) {
  const std::string dir = TempDir("report_page");
  WriteFileAtomic(dir + "/p.svg", kSvg);
  Page page("run <1>");
  page.Plot(dir + "/p.svg", true, "drawn", "");
  page.Plot(dir + "/q.svg", false, "not drawn", "--no-plots was given");
  const std::string h = page.Html();
  EXPECT_EQ(h.rfind("<!DOCTYPE html>", 0), 0u);
  EXPECT_TRUE(Contains(h, "<title>run &lt;1&gt;</title>"));
  EXPECT_EQ(Count(h, "<svg"), 1u);
  EXPECT_TRUE(Contains(h, "Plot not drawn (q.svg): --no-plots was given")) << h;
  EXPECT_FALSE(Contains(h, "<script"));
  EXPECT_FALSE(Contains(h, "http"));
  // An input is never overwritten.
  EXPECT_TRUE(Contains(FailureOf([&] { WriteReport(dir + "/p.svg", h, {dir + "/p.svg"}); }),
                       "refusing to overwrite"));
  EXPECT_TRUE(Contains(ReadText(dir + "/p.svg"), "Gnuplot"));
}

TEST(Report, SimulateWritesItsReportFromMetricsJson) {
  const std::string dir = TempDir("report_sim");
  const Json j = Json::parse(R"({
    "schema": "hydtune.experiment/1", "name": "exp", "description": "a <b>bold</b> claim",
    "plant": "../models/paper_rig.json", "duration": "0.1 s", "sample_rate": "500 Hz",
    "integrator": { "type": "rk", "substeps": 4 }, "initial": { "extension": "0.15 m" },
    "reference": { "type": "sine", "amplitude": "5 mm", "frequency": "4 Hz", "offset": "0.15 m" },
    "runs": [ { "name": "pd", "controller": { "type": "pd", "kp": 0.3, "kd": 5e-4 } } ],
    "claims": [ { "id": "c", "claim": "PD tracks", "value": "pd.rms_error_m",
                  "op": "<=", "threshold": 0.01 } ] })");
  const ExperimentConfig e =
      ExperimentFromJson(j, hydtune::test::Source("/experiments/exp.json"));
  SimulateOptions o;
  o.plots = false;
  o.report = true;
  const ExperimentOutcome out = SimulateExperiment(e, dir, o);
  EXPECT_EQ(out.written.back(), dir + "/report.html");
  const std::string h = ReadText(dir + "/report.html");
  const Json m = LoadJsonFile(dir + "/metrics.json");
  EXPECT_TRUE(Contains(h, "a &lt;b&gt;bold&lt;/b&gt; claim"));
  EXPECT_TRUE(Contains(h, "<th>RMS error [m]</th>"));
  std::string cell = ">";  // (not ">" + string: GCC 12 -Wrestrict false positive)
  cell += Value(m["runs"][0]["rms_error_m"]) + "<";
  EXPECT_TRUE(Contains(h, cell)) << cell;
  EXPECT_TRUE(Contains(h, "1 of 1 claims have their expected status"));
  EXPECT_TRUE(Contains(h, "Plot not drawn (pd.svg): --no-plots was given"));
  // Without the report option, none.
  const std::string dir2 = TempDir("report_sim_none");
  SimulateExperiment(e, dir2, SimulateOptions{false});
  EXPECT_TRUE(ReadText(dir2 + "/report.html").empty());
}

}  // namespace
}  // namespace hydtune::report
