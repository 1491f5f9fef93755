// Where the tests find the source tree and the hydtune program, as runtime values. They are
// compile definitions of test_paths.cpp alone, so that a fresh clone in another folder compiles
// only that unit anew and takes every other test unit from ccache (docs/testing.md).
#pragma once

#include <string>

namespace hydtune::test {

std::string SourceDir();                         // the source tree, no trailing slash
std::string Source(const std::string& relative);  // SourceDir() + relative ("/models/...")
std::string Binary();                            // the hydtune program

}  // namespace hydtune::test
