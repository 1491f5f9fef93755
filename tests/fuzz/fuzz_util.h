// Shared by the libFuzzer targets: a private scratch folder per process (targets that take a
// path get their input written there) and the rule for what counts as a finding.
#pragma once

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>

#include "core/errors.h"

namespace hydtune::fuzz {

// Created on first use; per pid so parallel fuzzing jobs (-jobs/-fork) do not share files.
inline const std::string& ScratchDir() {
  static const std::string dir = [] {
    std::string tmpl = "/tmp/hydtune_fuzz_" + std::to_string(::getpid()) + "_XXXXXX";
    if (::mkdtemp(tmpl.data()) == nullptr) {
      std::perror("hydtune fuzz: mkdtemp");
      std::abort();
    }
    // Best-effort cleanup on normal exit; a crash leaves the folder for inspection.
    static std::string to_remove;
    to_remove = tmpl;
    std::atexit([] { std::system(("rm -rf '" + to_remove + "'").c_str()); });
    return tmpl;
  }();
  return dir;
}

inline void WriteBytes(const std::string& path, const uint8_t* data, size_t size) {
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  f.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  if (!f) {
    std::perror(("hydtune fuzz: cannot write " + path).c_str());
    std::abort();
  }
}

// Runs `body`; InputError and NumericalError are the documented outcomes of bad input. Any other
// exception escapes to libFuzzer, which reports it as a crash (a finding).
// HYDTUNE_FUZZ_VERBOSE=1 prints them, to check that a seed gets as far as intended.
template <class F>
void ExpectOnlyHydtuneErrors(F&& body) {
  static const bool verbose = std::getenv("HYDTUNE_FUZZ_VERBOSE") != nullptr;
  try {
    body();
  } catch (const hydtune::InputError& e) {
    if (verbose) std::fprintf(stderr, "InputError: %s\n", e.what());
  } catch (const hydtune::NumericalError& e) {
    if (verbose) std::fprintf(stderr, "NumericalError: %s\n", e.what());
  }
}

}  // namespace hydtune::fuzz
