// Helpers shared by the unit tests.
#pragma once

#include <cmath>
#include <functional>
#include <memory>
#include <string>

#include "core/controller.h"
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

// A controller that goes NaN mid-run (e.g. a division by a vanishing estimate): 0 before t [s],
// NaN from then on.
class NanAfter final : public Controller {
 public:
  explicit NanAfter(double t) : t_(t) {}
  std::string type() const override { return "nan_after"; }
  void Reset() override {}
  double Step(double t, const Measurement&, const SignalSample&, double) override {
    return t >= t_ ? std::nan("") : 0.0;
  }
  std::unique_ptr<Controller> Clone() const override { return std::make_unique<NanAfter>(*this); }

 private:
  double t_;
};

// A controller whose command is `u` [m] whatever it measures (an open-loop command held from
// t = 0, or one a test sets per step), and that records the command it was last told was
// applied (CommandApplied; -1 before any).
class FixedCommand final : public Controller {
 public:
  explicit FixedCommand(double command) : u(command) {}
  std::string type() const override { return "fixed"; }
  void Reset() override {}
  double Step(double, const Measurement&, const SignalSample&, double) override { return u; }
  std::unique_ptr<Controller> Clone() const override {
    return std::make_unique<FixedCommand>(*this);
  }
  void CommandApplied(double applied) override { told = applied; }
  double u;
  double told = -1.0;
};

}  // namespace hydtune::testing
