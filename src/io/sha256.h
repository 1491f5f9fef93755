// SHA-256 (FIPS 180-4), self-contained: identification records each log's digest so a result
// can be traced to the exact bytes it was fitted to.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

namespace hydtune {

// Lower-case hex digest of `data`.
std::string Sha256Hex(const std::string& data);
// Digest of a file's bytes; InputError if it cannot be read.
std::string Sha256File(const std::string& path);

}  // namespace hydtune
