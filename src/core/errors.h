// The two failure classes of hydtune. Only main() catches them; it prints the message and exits
// with 2 (InputError: the user's files) or 3 (NumericalError: a solver or the model's domain).
#pragma once

#include <cstdio>
#include <stdexcept>
#include <string>

namespace hydtune {

// Bad input: a malformed or non-physical config, an unknown key, a bad log row. The message
// names the file and the key (JSON path) or line, and what was expected.
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A solver failure or a simulated state leaving the model's domain, at simulated time t [s].
class NumericalError : public std::runtime_error {
 public:
  NumericalError(const std::string& what, double t)
      : std::runtime_error(what + " (at simulated t = " + FormatTime(t) + " s)"), t_(t) {}
  double time() const { return t_; }

 private:
  static std::string FormatTime(double t) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.6f", t);
    return buf;
  }
  double t_;
};

// The user interrupted a long run (SIGINT): exit 130, as a shell reports 128 + SIGINT.
class Interrupted : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A broken invariant inside hydtune (a bug, not the user's input): HYDTUNE_CHECK(cond, msg).
class InternalError : public std::logic_error {
 public:
  using std::logic_error::logic_error;
};
#define HYDTUNE_CHECK(cond, msg)                                                         \
  do {                                                                                   \
    if (!(cond))                                                                         \
      throw ::hydtune::InternalError(std::string(__FILE__) + ":" +                       \
                                     std::to_string(__LINE__) + ": check failed: " + (msg)); \
  } while (0)

inline constexpr int kExitInputError = 2;
inline constexpr int kExitNumericalError = 3;
inline constexpr int kExitInterrupted = 130;

}  // namespace hydtune
