#include "io/json_reader.h"

#include <gtest/gtest.h>
#include <stdlib.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <functional>
#include <iterator>
#include <stdexcept>
#include <string>

#include "core/errors.h"
#include "io/replace_file.h"

namespace hydtune {
namespace {

// A fresh folder per test: ctest runs tests in parallel.
class JsonReaderTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string templ = ::testing::TempDir() + "hydtune_json_XXXXXX";
    ASSERT_NE(mkdtemp(templ.data()), nullptr);
    dir_ = templ;
  }
  void TearDown() override {
    // Best effort: tests leave only small files.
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

std::string LoadError(const std::string& path, std::size_t max_bytes = kDefaultMaxConfigBytes) {
  try {
    LoadJsonFile(path, max_bytes);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

std::string ParseError(const std::string& text) {
  try {
    ParseJsonText(text, "t.json");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

bool Contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

TEST_F(JsonReaderTest, LoadsAFile) {
  const Json j = LoadJsonFile(Write("a.json", R"({"a": 1, "b": [true, "x"]})"));
  EXPECT_EQ(j.at("a"), 1);
  EXPECT_EQ(j.at("b").at(1), "x");
}

TEST_F(JsonReaderTest, MissingFile) {
  const std::string path = dir_ + "/nope.json";
  EXPECT_EQ(LoadError(path), path + ": cannot open (No such file or directory)");
}

TEST_F(JsonReaderTest, DirectoryIsRefused) {
  EXPECT_TRUE(Contains(LoadError(dir_), "cannot open"));
}

TEST_F(JsonReaderTest, OversizedFileRefused) {
  const std::string path = Write("big.json", "[" + std::string(2000, ' ') + "]");
  EXPECT_EQ(LoadError(path, 1000), path + ": file is 2002 bytes, over the limit of 1000 bytes");
  EXPECT_NO_THROW(LoadJsonFile(path, 2002));
}

TEST_F(JsonReaderTest, SyntaxErrorNamesLineAndColumn) {
  const std::string path = Write("bad.json", "{\n  \"a\": 1,\n  \"b\": tru\n}\n");
  const std::string err = LoadError(path);
  EXPECT_TRUE(Contains(err, path + ":3:")) << err;
  EXPECT_TRUE(Contains(err, "invalid JSON: ")) << err;
  EXPECT_FALSE(Contains(err, "json.exception")) << err;
}

TEST_F(JsonReaderTest, TruncatedFile) {
  const std::string err = LoadError(Write("cut.json", "{\"a\": [1, 2"));
  EXPECT_TRUE(Contains(err, ":1:")) << err;
  EXPECT_TRUE(Contains(err, "invalid JSON")) << err;
}

TEST(JsonParseTest, DeepNestingRefusedWithoutCrashing) {
  const std::string err = ParseError(std::string(100000, '['));
  EXPECT_EQ(err, "t.json:1:65: JSON nested deeper than 64 levels");
  const std::string objects = "{\n" + [] {
    std::string s;
    for (int i = 0; i < 70; ++i) s += "\"a\":{";
    return s;
  }();
  EXPECT_TRUE(Contains(ParseError(objects), "t.json:2:")) << ParseError(objects);
}

TEST(JsonParseTest, DepthLimitIsInclusive) {
  EXPECT_NO_THROW(ParseJsonText(std::string(64, '[') + std::string(64, ']'), "t.json"));
  EXPECT_NE(ParseError(std::string(65, '[') + std::string(65, ']')), "");
  // Brackets inside strings do not count.
  EXPECT_NO_THROW(ParseJsonText("{\"s\": \"" + std::string(1000, '[') + "\\\"\"}", "t.json"));
}

TEST(JsonParseTest, BinaryGarbageRefused) {
  EXPECT_TRUE(Contains(ParseError(std::string("{\"a\": 1}\0\0", 10)), "NUL byte"));
  EXPECT_TRUE(Contains(ParseError("\x89PNG\r\n\x1a\n"), "invalid UTF-8"));
  EXPECT_TRUE(Contains(ParseError("{\"a\": \"\xff\xfe\"}"), "t.json:1:8: invalid UTF-8"));
  // Overlong encoding and a surrogate.
  EXPECT_TRUE(Contains(ParseError("\"\xc0\xaf\""), "invalid UTF-8"));
  EXPECT_TRUE(Contains(ParseError("\"\xed\xa0\x80\""), "invalid UTF-8"));
  EXPECT_NO_THROW(ParseJsonText("{\"unit\": \"5 \u00b5m\"}", "t.json"));
}

TEST(JsonParseTest, NumberOverflowRefused) {
  const std::string err = ParseError("{\n \"a\": 1e999}");
  EXPECT_TRUE(Contains(err, "t.json:2:")) << err;
  EXPECT_TRUE(Contains(err, "number overflow")) << err;
}

TEST(JsonParseTest, DuplicateKeyRefused) {
  EXPECT_EQ(ParseError(R"({"valve": {"damping": 1, "damping": 2}})"),
            "t.json: duplicate key 'valve.damping'");
  EXPECT_EQ(ParseError(R"({"runs": [{}, {"a": 1, "a": 1}]})"), "t.json: duplicate key 'runs[1].a'");
}

TEST(JsonParseTest, TrailingDataRefused) { EXPECT_NE(ParseError("{} {}"), ""); }

TEST(ObjectReaderTest, NumbersAreSiOrUnitStrings) {
  const Json j = Json::parse(R"({"a": 0.005, "b": "5 mm", "c": 3})");
  ObjectReader r(j, "f.json", "valve");
  EXPECT_EQ(r.Number("a", Dimension::kLength), 0.005);
  EXPECT_EQ(r.Number("b", Dimension::kLength), 0.005);
  EXPECT_EQ(r.Number("c", Dimension::kLength), 3.0);
  EXPECT_EQ(r.Number("d", Dimension::kLength, 7.0), 7.0);
  EXPECT_FALSE(r.OptionalNumber("d", Dimension::kLength).has_value());
  EXPECT_NO_THROW(r.Finish());
}

std::string FailureOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(ObjectReaderTest, ErrorsNameFileKeyAndExpectation) {
  const Json j =
      Json::parse(R"({"spool_limit": "-3 mm", "p": "3 mm", "n": "NaN kg", "b": true, "s": 4})");
  ObjectReader r(j, "experiments/x.json", "valve");
  EXPECT_EQ(FailureOf([&] { r.Positive("spool_limit", Dimension::kLength); }),
            "experiments/x.json: key 'valve.spool_limit': expected a positive length, got -3 mm");
  EXPECT_EQ(FailureOf([&] { r.Number("p", Dimension::kPressure); }),
            "experiments/x.json: key 'valve.p': unit 'mm' is a length, expected a pressure "
            "(Pa, kPa, MPa, GPa, bar, psi)");
  EXPECT_EQ(FailureOf([&] { r.Number("n", Dimension::kMass); }),
            "experiments/x.json: key 'valve.n': 'NaN' is not a finite number");
  EXPECT_TRUE(Contains(FailureOf([&] { r.Number("b", Dimension::kMass); }),
                       "key 'valve.b': expected a mass"));
  EXPECT_EQ(FailureOf([&] { r.String("s"); }),
            "experiments/x.json: key 'valve.s': expected a string, got 4");
  EXPECT_EQ(FailureOf([&] { r.Number("missing", Dimension::kMass); }),
            "experiments/x.json: key 'valve.missing': required key is missing");
}

TEST(ObjectReaderTest, NonNegativeAndPositiveWithDefaults) {
  const Json j = Json::parse(R"({"z": 0, "neg": -1})");
  ObjectReader r(j, "f.json", "");
  EXPECT_EQ(r.NonNegative("z", Dimension::kTime, 5.0), 0.0);
  EXPECT_EQ(r.NonNegative("absent", Dimension::kTime, 5.0), 5.0);
  EXPECT_EQ(r.Positive("absent2", Dimension::kTime, 6.0), 6.0);
  EXPECT_EQ(FailureOf([&] { r.Positive("z", Dimension::kTime, 1.0); }),
            "f.json: key 'z': expected a positive time, got 0");
  EXPECT_EQ(FailureOf([&] { r.NonNegative("neg", Dimension::kTime, 1.0); }),
            "f.json: key 'neg': expected a non-negative time, got -1");
}

TEST(ObjectReaderTest, MissingKeyHintsAtAMisspelling) {
  const Json j = Json::parse(R"({"bulk_modulas": "700 MPa"})");
  ObjectReader r(j, "plant.json", "");
  EXPECT_EQ(FailureOf([&] { r.Number("bulk_modulus", Dimension::kPressure); }),
            "plant.json: key 'bulk_modulus': required key is missing (is 'bulk_modulas' a "
            "misspelling of it?)");
}

TEST(ObjectReaderTest, UnknownKeyWithSuggestion) {
  const Json j = Json::parse(R"({"bulk_modulas": 1, "mass": 2})");
  ObjectReader r(j, "plant.json", "");
  r.Number("bulk_modulus", Dimension::kPressure, 1.0);
  r.Number("mass", Dimension::kMass);
  EXPECT_EQ(FailureOf([&] { r.Finish(); }),
            "plant.json: unknown key 'bulk_modulas' (did you mean 'bulk_modulus'?)");
}

TEST(ObjectReaderTest, UnknownKeyInNestedObjectAndWithoutSuggestion) {
  const Json j = Json::parse(R"({"valve": {"dampng": 1}, "zzz_totally_else": 1})");
  ObjectReader r(j, "p.json", "");
  ObjectReader v = r.Object("valve");
  v.Number("damping", Dimension::kDimensionless, 0.6);
  EXPECT_EQ(FailureOf([&] { v.Finish(); }),
            "p.json: unknown key 'valve.dampng' (did you mean 'damping'?)");
  EXPECT_EQ(FailureOf([&] { r.Finish(); }),
            "p.json: unknown key 'zzz_totally_else' (known keys: valve)");
}

TEST(ObjectReaderTest, FinishReportsTheFirstUnknownKeyInSortedOrder) {
  const Json j = Json::parse(R"({"zeta": 1, "alpha": 2, "mid": 3})");
  ObjectReader r(j, "f.json", "");
  r.Has("mid");
  EXPECT_TRUE(Contains(FailureOf([&] { r.Finish(); }), "unknown key 'alpha'"));
}

TEST(ObjectReaderTest, IntegerBoolStringChoice) {
  const Json j = Json::parse(
      R"({"n": 5, "big": 1e6, "frac": 2.5, "neg": -3, "flag": true, "name": "rig",
          "kind": "rk4", "bad_kind": "rk5", "flag2": 1})");
  ObjectReader r(j, "f.json", "");
  EXPECT_EQ(r.Integer("n", 0, 1, 10), 5);
  EXPECT_EQ(r.Integer("absent", 7, 1, 10), 7);
  EXPECT_EQ(r.Integer("big", 0, 0, 10000000), 1000000);
  EXPECT_EQ(FailureOf([&] { r.Integer("frac", 0, 0, 10); }),
            "f.json: key 'frac': expected an integer in [0, 10], got 2.5");
  EXPECT_EQ(FailureOf([&] { r.Integer("neg", 0, 0, 10); }),
            "f.json: key 'neg': expected an integer in [0, 10], got -3");
  EXPECT_TRUE(r.Bool("flag", false));
  EXPECT_FALSE(r.Bool("absent_flag", false));
  EXPECT_EQ(FailureOf([&] { r.Bool("flag2", false); }),
            "f.json: key 'flag2': expected true or false, got 1");
  EXPECT_EQ(r.String("name"), "rig");
  EXPECT_EQ(r.String("absent_name", "dflt"), "dflt");
  EXPECT_EQ(r.Choice("kind", {"rk4", "cvode"}, "cvode"), "rk4");
  EXPECT_EQ(r.Choice("absent_kind", {"rk4", "cvode"}, "cvode"), "cvode");
  EXPECT_EQ(FailureOf([&] {
              r.Choice("bad_kind", {"rk4", "cvode"}, "cvode");
            }),
            "f.json: key 'bad_kind': expected one of 'rk4', 'cvode', got 'rk5' (did you mean "
            "'rk4'?)");
}

TEST(ObjectReaderTest, NumberArray) {
  const Json j = Json::parse(R"({"a": [1, "2 mm", 3e-3], "b": [1, "x"], "c": 5})");
  ObjectReader r(j, "f.json", "sig");
  const std::vector<double> a = r.NumberArray("a", Dimension::kLength);
  ASSERT_EQ(a.size(), 3u);
  EXPECT_EQ(a[1], 2e-3);
  EXPECT_TRUE(
      Contains(FailureOf([&] { r.NumberArray("b", Dimension::kLength); }), "key 'sig.b[1]'"));
  EXPECT_TRUE(
      Contains(FailureOf([&] { r.NumberArray("c", Dimension::kLength); }), "expected an array"));
}

TEST(ObjectReaderTest, ObjectsElementsAndRaw) {
  const Json j = Json::parse(R"({"runs": [{"k": 1}, 2], "ctl": "pid", "o": {}, "s": "x"})");
  ObjectReader r(j, "e.json", "");
  ObjectReader e0 = r.Element("runs", 0);
  EXPECT_EQ(e0.path(), "runs[0]");
  EXPECT_EQ(e0.KeyPath("k"), "runs[0].k");
  EXPECT_EQ(FailureOf([&] { r.Element("runs", 1); }),
            "e.json: key 'runs[1]': expected an object, got 2");
  EXPECT_THROW(r.Element("runs", 2), std::logic_error);
  EXPECT_EQ(r.Raw("ctl"), "pid");
  EXPECT_EQ(r.OptionalRaw("nothing"), nullptr);
  EXPECT_TRUE(r.OptionalObject("o").has_value());
  EXPECT_FALSE(r.OptionalObject("nothing").has_value());
  EXPECT_EQ(FailureOf([&] { r.Object("s"); }),
            "e.json: key 's': expected an object, got the string \"x\"");
  EXPECT_EQ(FailureOf([&] { r.Object("absent"); }),
            "e.json: key 'absent': required key is missing");
  EXPECT_NO_THROW(r.Finish());
}

TEST(ObjectReaderTest, RootMustBeAnObject) {
  const Json j = Json::parse("[1]");
  EXPECT_EQ(FailureOf([&] { ObjectReader(j, "f.json", ""); }),
            "f.json: expected a JSON object at the top level, got an array");
}

TEST(NearestNameTest, Levenshtein) {
  const std::vector<std::string> c = {"bulk_modulus", "mass", "stroke"};
  EXPECT_EQ(NearestName("bulk_modulas", c), "bulk_modulus");
  EXPECT_EQ(NearestName("mas", c), "mass");
  EXPECT_EQ(NearestName("strok", c), "stroke");
  EXPECT_EQ(NearestName("zzzzzzzz", c), "");
  EXPECT_EQ(NearestName("x", {}), "");
  // max(2, len/3): 12 characters allow 4 edits.
  EXPECT_EQ(NearestName("bxlk_mxdxlxs", c), "bulk_modulus");
  EXPECT_EQ(NearestName("bxlk_mxdxlxx", c), "");
}

TEST_F(JsonReaderTest, WriteFileAtomicReplacesTheFile) {
  const std::string path = dir_ + "/out.json";
  WriteFileAtomic(path, "first\n");
  WriteFileAtomic(path, "second\n");
  std::ifstream in(path);
  EXPECT_EQ(std::string(std::istreambuf_iterator<char>(in), {}), "second\n");
  // No temporary left behind.
  struct stat st {};
  EXPECT_NE(::stat((path + ".tmp." + std::to_string(::getpid())).c_str(), &st), 0);
}

TEST_F(JsonReaderTest, WriteFileAtomicFailureNamesThePath) {
  const std::string path = dir_ + "/no_such_dir/out.json";
  const std::string err = FailureOf([&] { WriteFileAtomic(path, "x"); });
  EXPECT_TRUE(Contains(err, path + ": cannot write")) << err;
  // Renaming onto a directory fails after the temporary was written: it must be removed.
  const std::string sub = dir_ + "/sub";
  ASSERT_EQ(::mkdir(sub.c_str(), 0700), 0);
  ASSERT_EQ(::mkdir((sub + "/inner").c_str(), 0700), 0);
  EXPECT_TRUE(Contains(FailureOf([&] { WriteFileAtomic(sub, "x"); }), sub + ": cannot write"));
  struct stat st {};
  EXPECT_NE(::stat((sub + ".tmp." + std::to_string(::getpid())).c_str(), &st), 0);
}

namespace {
std::string Slurp(const std::string& path) {
  std::ifstream in(path);
  return std::string(std::istreambuf_iterator<char>(in), {});
}
void Spit(const std::string& path, const std::string& text) { std::ofstream(path) << text; }
bool Exists(const std::string& path) {
  struct stat st {};
  return ::lstat(path.c_str(), &st) == 0;
}
}  // namespace

// The exchange path (an existing file) and the rename path (none) both leave the new content at
// `path` and nothing at the temporary name.
TEST_F(JsonReaderTest, ReplaceFileSwapsInTheNewFileAndRemovesTheOld) {
  const std::string path = dir_ + "/run.csv", tmp = dir_ + "/run.csv.tmp";
  Spit(tmp, "new\n");
  ASSERT_EQ(ReplaceFile(tmp, path), 0);  // no previous file
  EXPECT_EQ(Slurp(path), "new\n");
  EXPECT_FALSE(Exists(tmp));
  // A second name for the previous file keeps its content: it was replaced, not overwritten.
  const std::string other = dir_ + "/kept.csv";
  ASSERT_EQ(::link(path.c_str(), other.c_str()), 0);
  Spit(tmp, "newer\n");
  ASSERT_EQ(ReplaceFile(tmp, path), 0);
  EXPECT_EQ(Slurp(path), "newer\n");
  EXPECT_EQ(Slurp(other), "new\n");
  EXPECT_FALSE(Exists(tmp));
}

TEST_F(JsonReaderTest, ReplaceFileReplacesALinkAndNotItsTarget) {
  const std::string target = dir_ + "/target.csv", path = dir_ + "/link.csv";
  const std::string tmp = dir_ + "/link.csv.tmp";
  Spit(target, "target\n");
  ASSERT_EQ(::symlink(target.c_str(), path.c_str()), 0);
  Spit(tmp, "new\n");
  ASSERT_EQ(ReplaceFile(tmp, path), 0);
  struct stat st {};
  ASSERT_EQ(::lstat(path.c_str(), &st), 0);
  EXPECT_TRUE(S_ISREG(st.st_mode));
  EXPECT_EQ(Slurp(path), "new\n");
  EXPECT_EQ(Slurp(target), "target\n");
  EXPECT_FALSE(Exists(tmp));
}

// An exchange with a folder would succeed and move the folder to the temporary name.
TEST_F(JsonReaderTest, ReplaceFileRefusesAFolderAndLeavesIt) {
  const std::string path = dir_ + "/out", tmp = dir_ + "/out.tmp";
  ASSERT_EQ(::mkdir(path.c_str(), 0700), 0);
  Spit(path + "/inside", "x");
  Spit(tmp, "new\n");
  EXPECT_NE(ReplaceFile(tmp, path), 0);
  struct stat st {};
  ASSERT_EQ(::lstat(path.c_str(), &st), 0);
  EXPECT_TRUE(S_ISDIR(st.st_mode));
  EXPECT_EQ(Slurp(path + "/inside"), "x");
  EXPECT_EQ(Slurp(tmp), "new\n");  // left to the caller, which removes it
  // An empty folder too: rename(2) of a file onto any folder fails (EISDIR).
  const std::string empty = dir_ + "/empty";
  ASSERT_EQ(::mkdir(empty.c_str(), 0700), 0);
  EXPECT_NE(ReplaceFile(tmp, empty), 0);
  ASSERT_EQ(::lstat(empty.c_str(), &st), 0);
  EXPECT_TRUE(S_ISDIR(st.st_mode));
}

TEST(DumpJsonTest, PrettyRoundTripWithNewline) {
  const Json j = {{"b", 0.1}, {"a", 1.0 / 3.0}, {"c", {1, 2}}};
  const std::string text = DumpJson(j);
  EXPECT_EQ(text.back(), '\n');
  EXPECT_TRUE(Contains(text, "\n  \"a\": "));
  const Json back = ParseJsonText(text, "t.json");
  EXPECT_EQ(back.at("a").get<double>(), 1.0 / 3.0);
  EXPECT_EQ(back, j);
}

}  // namespace
}  // namespace hydtune
