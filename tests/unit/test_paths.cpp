#include "test_paths.h"

namespace hydtune::test {

std::string SourceDir() { return HYDTUNE_SOURCE_DIR; }
std::string Source(const std::string& relative) { return SourceDir() + relative; }
std::string Binary() { return HYDTUNE_BINARY; }

}  // namespace hydtune::test
