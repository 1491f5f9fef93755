#include "io/log.h"

#include <gtest/gtest.h>
#include <stdlib.h>
#include <sys/stat.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/errors.h"

namespace hydtune {
namespace {

class LogTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string templ = ::testing::TempDir() + "hydtune_log_XXXXXX";
    ASSERT_NE(mkdtemp(templ.data()), nullptr);
    dir_ = templ;
  }
  void TearDown() override {
    std::string cmd = "rm -rf '" + dir_ + "'";
    [[maybe_unused]] int rc = std::system(cmd.c_str());
  }
  std::string Write(const std::string& name, const std::string& content) {
    const std::string path = dir_ + "/" + name;
    std::ofstream(path, std::ios::binary) << content;
    return path;
  }
  std::string dir_;
};

std::string FailureOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

bool Contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

constexpr const char* kSiLog =
    "t,x,xv,pc,ps,u\n"
    "0,1.45,1e-05,5400000,10342135.94,0\n"
    "0.001,1.4501,2e-05,5410000,10342135.94,0.0001\n"
    "0.002,1.4503,-1e-05,5390000,10342135.94,-0.0002\n";

TEST_F(LogTest, ReadsAGoodLog) {
  const std::string path = Write("good.csv", kSiLog);
  const LogData log = ReadLog(path);
  EXPECT_EQ(log.path, path);
  ASSERT_EQ(log.rows(), 3u);
  EXPECT_EQ(log.t[1], 0.001);
  EXPECT_EQ(log.x[2], 1.4503);
  EXPECT_EQ(log.xv[2], -1e-05);
  EXPECT_EQ(log.pc[0], 5.4e6);
  ASSERT_EQ(log.ps.size(), 3u);
  EXPECT_EQ(log.ps[0], 10342135.94);
  EXPECT_EQ(log.u[2], -0.0002);
  EXPECT_TRUE(log.v.empty());
  EXPECT_TRUE(log.xv_dot.empty());
  EXPECT_EQ(log.line, (std::vector<std::size_t>{2, 3, 4}));
}

TEST_F(LogTest, HeaderVariantsAndExtraColumns) {
  // BOM, quotes, spaces, CRLF, any order, an extra column and a trailing blank line.
  const std::string path = Write("variants.csv",
                                 "\xEF\xBB\xBF\"u\", x ,xv,pc,t,note,v,xv_dot\r\n"
                                 "0,1.5,0,5e6,0,7,0.1,0.2\r\n"
                                 "1e-4,1.5,0,5e6,0.5,7,0.1,0.2\r\n"
                                 "\r\n");
  const LogData log = ReadLog(path);
  ASSERT_EQ(log.rows(), 2u);
  EXPECT_EQ(log.t[1], 0.5);
  EXPECT_EQ(log.u[1], 1e-4);
  EXPECT_TRUE(log.ps.empty());
  EXPECT_EQ(log.v[0], 0.1);
  EXPECT_EQ(log.xv_dot[1], 0.2);
}

TEST_F(LogTest, NanNamesTheLine) {
  const std::string path = Write("nan.csv",
                                 "t,x,xv,pc,u\n"
                                 "0,1.5,0,5e6,0\n"
                                 "0.1,1.5,0,nan,0\n");
  EXPECT_EQ(FailureOf([&] { ReadLog(path); }),
            path + ":3: column 'pc': 'nan' is not a finite number");
}

TEST_F(LogTest, BadFieldsNamed) {
  const std::string head = "t,x,xv,pc,u\n0,1.5,0,5e6,0\n";
  const std::string p1 = Write("text.csv", head + "0.1,1.5,abc,5e6,0\n");
  EXPECT_EQ(FailureOf([&] { ReadLog(p1); }), p1 + ":3: column 'xv': 'abc' is not a number");
  const std::string p2 = Write("count.csv", head + "0.1,1.5,0,5e6\n");
  EXPECT_EQ(FailureOf([&] { ReadLog(p2); }), p2 + ":3: 4 fields, expected 5 as in the header");
  const std::string p3 = Write("inf.csv", head + "0.1,inf,0,5e6,0\n");
  EXPECT_EQ(FailureOf([&] { ReadLog(p3); }), p3 + ":3: column 'x': 'inf' is not a finite number");
  const std::string p4 = Write("empty.csv", head + "0.1,1.5,,5e6,0\n");
  EXPECT_EQ(FailureOf([&] { ReadLog(p4); }), p4 + ":3: column 'xv': empty field");
  const std::string p5 = Write("over.csv", head + "0.1,1.5,0,1e999,0\n");
  EXPECT_TRUE(Contains(FailureOf([&] { ReadLog(p5); }), p5 + ":3: column 'pc':"));
  const std::string p6 = Write("blank.csv", head + "\n0.1,1.5,0,5e6,0\n");
  EXPECT_EQ(FailureOf([&] { ReadLog(p6); }), p6 + ":3: blank line inside the data");
}

TEST_F(LogTest, TimeMustIncrease) {
  const std::string path = Write("time.csv",
                                 "t,x,xv,pc,u\n"
                                 "0,1.5,0,5e6,0\n"
                                 "0.5,1.5,0,5e6,0\n"
                                 "0.5,1.5,0,5e6,0\n");
  EXPECT_EQ(FailureOf([&] { ReadLog(path); }),
            path +
                ":4: time 0.5 is not after the previous row's 0.5 (time must be strictly "
                "increasing)");
}

TEST_F(LogTest, PositionAtOrBelowRetractedLengthWithPlant) {
  const std::string path = Write("domain.csv",
                                 "t,x,xv,pc,u\n"
                                 "0,1.5,0,5e6,0\n"
                                 "0.1,1.2,0,5e6,0\n");
  EXPECT_NO_THROW(ReadLog(path));   // without a plant there is no domain to check
  const PlantParams<double> plant;  // L = 1.37 m
  EXPECT_EQ(FailureOf([&] { ReadLog(path, {}, &plant); }),
            path +
                ":3: x = 1.2 m is at or below the retracted length L = 1.37 m: outside the "
                "model's domain (x > L)");
}

TEST_F(LogTest, TooFewRowsAndEmptyFile) {
  const std::string one = Write("one.csv", "t,x,xv,pc,u\n0,1.5,0,5e6,0\n");
  EXPECT_TRUE(Contains(FailureOf([&] { ReadLog(one); }), "at least 2"));
  const std::string empty = Write("empty.csv", "");
  EXPECT_TRUE(Contains(FailureOf([&] { ReadLog(empty); }), "empty file"));
  EXPECT_TRUE(Contains(FailureOf([&] { ReadLog(dir_ + "/none.csv"); }),
                       "none.csv: cannot open (No such file or directory)"));
}

TEST_F(LogTest, MissingColumn) {
  const std::string path = Write("nopc.csv", "t,x,xv,u\n0,1.5,0,0\n0.1,1.5,0,0\n");
  EXPECT_TRUE(Contains(FailureOf([&] { ReadLog(path); }), path + ":1: missing column 'pc'"));
  ColumnMap map;
  map["pc"].column = "P_A";
  EXPECT_EQ(FailureOf([&] { ReadLog(path, map); }),
            path +
                ":1: missing column 'P_A' (mapped to 'pc' by the column map); required "
                "columns: t, x, xv, pc, u");
  // An optional signal the map asks for must be there too.
  const std::string full = Write("full.csv", kSiLog);
  ColumnMap vmap;
  vmap["v"].column = "speed";
  EXPECT_TRUE(Contains(FailureOf([&] { ReadLog(full, vmap); }), "missing column 'speed'"));
  ColumnMap bad;
  bad["pcc"].column = "pc";
  EXPECT_TRUE(Contains(FailureOf([&] { ReadLog(full, bad); }), "did you mean 'pc'?"));
}

TEST_F(LogTest, OverlongLineRefusedWithoutReadingItWhole) {
  const std::string path = dir_ + "/long.csv";
  {
    std::ofstream out(path, std::ios::binary);
    out << "t,x,xv,pc,u\n";
    const std::string chunk(1 << 20, '1');
    for (int i = 0; i < 20; ++i) out << chunk;  // one 20 MiB line
    out << "\n";
  }
  LogLimits limits;
  limits.max_file_bytes = 64u << 20;
  EXPECT_EQ(FailureOf([&] { ReadLog(path, {}, nullptr, limits); }),
            path + ":2: line longer than 1048576 bytes");
}

TEST_F(LogTest, FileSizeLimit) {
  const std::string path = Write("small.csv", kSiLog);
  LogLimits limits;
  limits.max_file_bytes = 10;
  EXPECT_TRUE(Contains(FailureOf([&] { ReadLog(path, {}, nullptr, limits); }),
                       "over the limit of 10 bytes"));
}

TEST_F(LogTest, ColumnMapGivesTheSameSiValues) {
  const std::string si_path = Write("si.csv", kSiLog);
  // The same data in ms, mm, psi and a spool command logged in volts (1 V = 0.5 mm).
  const std::string rig_path = Write("rig.csv",
                                     "time_ms,pos_mm,spool_mm,p_a_psi,p_s_psi,cmd_V\n"
                                     "0,1450,0.01,783.2037837431708,1500,0\n"
                                     "1,1450.1,0.02,784.654161120473,1500,0.2\n"
                                     "2,1450.3,-0.01,781.7534063658687,1500,-0.4\n");
  const std::string map_path = Write("map.json", R"({
    "t": {"column": "time_ms", "unit": "ms"},
    "x": {"column": "pos_mm", "unit": "mm"},
    "xv": {"column": "spool_mm", "unit": "mm"},
    "pc": {"column": "p_a_psi", "unit": "psi"},
    "ps": {"column": "p_s_psi", "unit": "psi"},
    "u": {"column": "cmd_V", "unit": "mm", "gain": 0.5, "offset": 0}
  })");
  const ColumnMap map = LoadColumnMap(map_path);
  ASSERT_EQ(map.size(), 6u);
  EXPECT_EQ(map.at("u").gain, 0.5);
  const LogData si = ReadLog(si_path);
  const LogData rig = ReadLog(rig_path, map);
  ASSERT_EQ(rig.rows(), si.rows());
  for (std::size_t i = 0; i < si.rows(); ++i) {
    SCOPED_TRACE(i);
    EXPECT_NEAR(rig.t[i], si.t[i], 1e-15);
    EXPECT_NEAR(rig.x[i], si.x[i], 1e-12);
    EXPECT_NEAR(rig.xv[i], si.xv[i], 1e-15);
    EXPECT_NEAR(rig.pc[i], si.pc[i], si.pc[i] * 1e-9);
    EXPECT_NEAR(rig.ps[i], si.ps[i], si.ps[i] * 1e-9);
    EXPECT_NEAR(rig.u[i], si.u[i], 1e-15);
  }
}

TEST_F(LogTest, ColumnMapErrors) {
  const std::string unknown = Write("m1.json", R"({"pcc": {"column": "a"}})");
  EXPECT_EQ(FailureOf([&] { LoadColumnMap(unknown); }),
            unknown + ": unknown key 'pcc' (did you mean 'pc'?)");
  const std::string wrong_unit = Write("m2.json", R"({"t": {"column": "a", "unit": "mm"}})");
  EXPECT_EQ(FailureOf([&] { LoadColumnMap(wrong_unit); }),
            wrong_unit + ": key 't.unit': unit 'mm' is a length, expected a time (s, ms, \u00b5s, us)");
  const std::string no_column = Write("m3.json", R"({"x": {"unit": "mm"}})");
  EXPECT_EQ(FailureOf([&] { LoadColumnMap(no_column); }),
            no_column + ": key 'x.column': required key is missing");
  const std::string extra = Write("m4.json", R"({"x": {"column": "a", "gian": 2}})");
  EXPECT_TRUE(Contains(FailureOf([&] { LoadColumnMap(extra); }),
                       "unknown key 'x.gian' (did you mean 'gain'?)"));
}

TEST_F(LogTest, ReadCsvColumnsInTheOrderAsked) {
  const std::string path = Write("sig.csv", "time, ref ,other\n0,1.5,x\n0.5,2.5,y\n\n");
  const auto cols = ReadCsvColumns(path, {"ref", "time"});
  ASSERT_EQ(cols.size(), 2u);
  EXPECT_EQ(cols[0], (std::vector<double>{1.5, 2.5}));
  EXPECT_EQ(cols[1], (std::vector<double>{0.0, 0.5}));
}

TEST_F(LogTest, ReadCsvColumnsErrors) {
  const std::string path = Write("sig.csv", "t,ref\n0,1\n0.1,NaN\n");
  EXPECT_EQ(FailureOf([&] {
              ReadCsvColumns(path, {"t", "reff"});
            }),
            path + ":1: missing column 'reff'; the header has 't', 'ref'");
  EXPECT_EQ(FailureOf([&] {
              ReadCsvColumns(path, {"t", "ref"});
            }),
            path + ":3: column 'ref': 'NaN' is not a finite number");
  const std::string header_only = Write("head.csv", "t,ref\n");
  EXPECT_EQ(FailureOf([&] {
              ReadCsvColumns(header_only, {"t", "ref"});
            }),
            header_only + ": no data rows");
  const std::string dup = Write("dup.csv", "t,ref,ref\n0,1,2\n");
  EXPECT_EQ(FailureOf([&] { ReadCsvColumns(dup, {"ref"}); }),
            dup + ":1: column 'ref' appears more than once");
  const std::string long_line = Write("long.csv", "t,ref\n" + std::string(5000, '1') + "\n");
  LogLimits limits;
  limits.max_line_bytes = 4096;
  EXPECT_EQ(FailureOf([&] { ReadCsvColumns(long_line, {"t"}, limits); }),
            long_line + ":2: line longer than 4096 bytes");
}

TEST(CsvWriterTest, RoundTripPrecision) {
  CsvWriter w({"t", "x"});
  w.Row({0.1, 1.0 / 3.0});
  const double row[] = {1e-300, -2.5};
  w.Row(row, 2);
  EXPECT_EQ(w.text().substr(0, 4), "t,x\n");
  // Parse back the second line.
  const std::string line = w.text().substr(4, w.text().find('\n', 4) - 4);
  const std::size_t comma = line.find(',');
  EXPECT_EQ(std::strtod(line.substr(0, comma).c_str(), nullptr), 0.1);
  EXPECT_EQ(std::strtod(line.substr(comma + 1).c_str(), nullptr), 1.0 / 3.0);
  EXPECT_TRUE(Contains(w.text(), "\n1e-300,-2.5\n"));
}

TEST(CsvWriterTest, WrongCountIsAProgrammerError) {
  CsvWriter w({"a", "b", "c"});
  EXPECT_THROW(w.Row({1.0, 2.0}), std::logic_error);
}

std::string ReadAll(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
}

// Files in `dir` whose name contains ".tmp": leftovers of a write that was not atomic.
int Temporaries(const std::string& dir) {
  int n = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir))
    n += e.path().filename().string().find(".tmp") != std::string::npos;
  return n;
}

TEST_F(LogTest, FileWriterStreamsTheSameBytesAsTheTextWriter) {
  // Wide rows, extreme, special and repeated values, and enough rows to refill the 256 KiB
  // buffer several times.
  const std::vector<std::string> header = {"t", "a", "b", "c", "d", "e", "f", "g"};
  CsvWriter text(header);
  const std::string path = dir_ + "/run.csv";
  CsvFileWriter file(path, header);
  std::mt19937_64 rng(7);
  const double specials[] = {0.0, -0.0, 1e-300, -2.2250738585072014e-308, 4.9406564584124654e-324,
                             -1.7976931348623157e308, 1e22, 123456789012345680000.0, 0.1, 1.0 / 3};
  for (int i = 0; i < 20000; ++i) {
    double row[8];
    row[0] = i * 1e-3;
    for (int k = 1; k < 8; ++k) {
      const std::uint64_t bits = rng();
      double v;
      std::memcpy(&v, &bits, sizeof v);
      row[k] = std::isfinite(v) ? v : specials[bits % std::size(specials)];
    }
    // Repeats: a constant, runs of a value, and +0 / -0 (equal as numbers, not as text).
    row[5] = 1.0342e7;
    if (i % 3 != 0) row[6] = i / 3 * 0.1;
    row[7] = (i / 2) % 2 == 0 ? 0.0 : -0.0;
    text.Row(row, 8);
    file.Row(row, 8);
  }
  file.Commit();
  EXPECT_GT(text.text().size(), 3u * 256 * 1024);
  EXPECT_EQ(ReadAll(path), text.text());
  EXPECT_EQ(Temporaries(dir_), 0);
}

TEST_F(LogTest, FileWriterReplacesOnlyOnCommit) {
  const std::string path = Write("run.csv", "old\n");
  {
    CsvFileWriter w(path, {"t", "x"});
    const double row[] = {0.0, 1.5};
    w.Row(row, 2);
    // Destroyed without Commit, as when an exception passes: the old file stays, no temporary.
  }
  EXPECT_EQ(ReadAll(path), "old\n");
  EXPECT_EQ(Temporaries(dir_), 0);
  CsvFileWriter w(path, {"t", "x"});
  const double row[] = {0.0, 1.5};
  w.Row(row, 2);
  w.Commit();
  EXPECT_EQ(ReadAll(path), "t,x\n0,1.5\n");
}

TEST_F(LogTest, FileWriterFailuresNameThePathAndLeaveNoTemporary) {
  const std::string missing = dir_ + "/no/such/dir/run.csv";
  EXPECT_EQ(FailureOf([&] { CsvFileWriter w(missing, {"t"}); }),
            missing + ": cannot write (No such file or directory)");
  // The rename onto a directory fails after the text was written.
  const std::string dir_target = dir_ + "/run.csv";
  ASSERT_EQ(mkdir(dir_target.c_str(), 0777), 0);
  ASSERT_EQ(mkdir((dir_target + "/x").c_str(), 0777), 0);  // not empty: rename must fail
  EXPECT_TRUE(Contains(FailureOf([&] {
                         CsvFileWriter w(dir_target, {"t"});
                         const double v = 1.0;
                         w.Row(&v, 1);
                         w.Commit();
                       }),
                       dir_target + ": cannot write (rename failed: "));
  EXPECT_EQ(Temporaries(dir_), 0);
  CsvFileWriter w(dir_ + "/ok.csv", {"a", "b"});
  const double one = 1.0;
  EXPECT_THROW(w.Row(&one, 1), std::logic_error);
}

TEST_F(LogTest, WriterOutputIsAValidLog) {
  CsvWriter w({"t", "x", "xv", "pc", "ps", "u", "extra"});
  w.Row({0.0, 1.4 + 1.0 / 3.0, 1e-6 / 3.0, 5.4e6 / 7.0, 1.0342e7, 0.0, 42.0});
  w.Row({1e-3, 1.5, 2e-6, 5.5e6, 1.0342e7, 1e-4, 43.0});
  const LogData log = ReadLog(Write("run.csv", w.text()));
  ASSERT_EQ(log.rows(), 2u);
  EXPECT_EQ(log.x[0], 1.4 + 1.0 / 3.0);
  EXPECT_EQ(log.xv[0], 1e-6 / 3.0);
  EXPECT_EQ(log.pc[0], 5.4e6 / 7.0);
}

}  // namespace
}  // namespace hydtune
