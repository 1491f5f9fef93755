// The unit tests' main. Each process gets its own scratch folder as GoogleTest's TempDir()
// (TEST_TMPDIR): CTest runs every test as its own process, two at a time, and fixed file names
// in a shared /tmp let one test rewrite another's input mid-test (a Pareto tune file changed
// between two runs of the same tune, whose provenance hashes it: a flaky inequality in CI).
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <system_error>

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  std::error_code ec;
  const std::filesystem::path base = std::filesystem::temp_directory_path(ec);
  std::string templ = (ec ? std::filesystem::path("/tmp") : base) / "hydtune_unit_XXXXXX";
  if (!::mkdtemp(templ.data())) {
    std::perror(("hydtune_unit_tests: cannot create a scratch folder from " + templ).c_str());
    return 1;
  }
  ::setenv("TEST_TMPDIR", templ.c_str(), 1);
  const int rc = RUN_ALL_TESTS();
  std::filesystem::remove_all(templ, ec);  // left behind only if a test aborts the process
  return rc;
}
