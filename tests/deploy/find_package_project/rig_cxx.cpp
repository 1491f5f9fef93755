// A C++ rig program against an installed hydtune (hydtune::deploy): the C smoke program's loop
// through hydtune::deploy::Runtime, printing the same line (install_test.sh compares them), and
// the error path as a hydtune::InputError. Usage: rig_cxx CONTROLLER.json.
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

#include <hydtune/hydtune_runtime.h>  // hydtune_version(): the archive holds the C ABI too

#include "core/errors.h"
#include "deploy/runtime.h"

namespace {

int failures = 0;

void Check(bool ok, const char* what) {
  if (ok) return;
  std::fprintf(stderr, "rig_cxx: %s\n", what);
  ++failures;
}

}  // namespace

int main(int argc, char** argv) {
  using hydtune::deploy::Runtime;
  if (argc != 2) {
    std::fprintf(stderr, "usage: rig_cxx CONTROLLER.json\n");
    return 2;
  }
  try {
    Runtime::Load("/nonexistent.json");
    Check(false, "a missing file loaded");
  } catch (const hydtune::InputError& e) {
    Check(std::string(e.what()).find("/nonexistent.json") != std::string::npos,
          "the error names the file");
  }
  Runtime rt = Runtime::Load(argv[1], "controller");
  const double dt = rt.sample_period(), x0 = 1.37 + 0.1;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  hydtune::deploy::RigMeasurement m{x0, 6.0e6, 10342135.939752, rt.safe_command(), nan, nan};
  rt.Start(m);
  hydtune::deploy::Command c;
  int k = 0;
  for (; k < 100; ++k) {
    c = rt.StepSetpoint(k * dt, m, x0 + 0.01);
    Check(c.faults == hydtune::deploy::kFaultNone && std::isfinite(c.u), "a clean step");
    m.x += 1e-7 * (k % 3);
  }
  m.pc = nan;
  c = rt.StepSetpoint(k * dt, m, x0);
  Check((c.faults & hydtune::deploy::kFaultNonFinite) != 0, "a NaN pressure is a fault");
  Check(c.u == rt.safe_command(), "the safe command on a fault");
  std::printf("hydtune %s, T = %g s, u = %.17g m\n", hydtune_version(), dt, c.u);
  return failures ? 1 : 0;
}
