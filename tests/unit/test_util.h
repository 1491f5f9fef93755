// Helpers shared by the unit tests.
#pragma once

#include <functional>
#include <string>

#include "core/errors.h"

namespace hydtune::testing {

// The InputError message f throws, or "(no InputError)".
inline std::string FailureOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no InputError)";
}

inline bool Contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

}  // namespace hydtune::testing
