/* The C ABI from C99: load a controller file, start from a measured rest, step a set-point,
 * and check the error path. Built with the C compiler (-std=c99 -pedantic), in this tree and
 * against an installed prefix (pkg-config, find_package). Usage: c_smoke CONTROLLER.json.
 * Prints the version, the sample period and the last command; exit 0 when all checks hold. */
#include <hydtune/hydtune_runtime.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

static int failures = 0;
#define CHECK(c)                                                       \
  do {                                                                 \
    if (!(c)) {                                                        \
      fprintf(stderr, "c_smoke: %s:%d: %s\n", __FILE__, __LINE__, #c); \
      ++failures;                                                      \
    }                                                                  \
  } while (0)

int main(int argc, char** argv) {
  char error[512];
  hydtune_runtime* rt;
  hydtune_measurement m;
  hydtune_command c = {0.0, 0u};
  double dt, x0 = 1.37 + 0.1;
  int k;
  if (argc != 2) {
    fprintf(stderr, "usage: c_smoke CONTROLLER.json\n");
    return 2;
  }
  CHECK(hydtune_runtime_load("/nonexistent.json", "controller", error, sizeof error) == NULL);
  CHECK(strstr(error, "/nonexistent.json") != NULL);
  rt = hydtune_runtime_load(argv[1], "controller", error, sizeof error);
  if (!rt) {
    fprintf(stderr, "c_smoke: %s\n", error);
    return 1;
  }
  dt = hydtune_runtime_sample_period(rt);
  CHECK(dt > 0.0 && dt < 1.0);
  /* A three-way rig at rest mid-stroke: pc near its static value, pa and pb absent. */
  m.x = x0;
  m.pc = 6.0e6;
  m.ps = 10342135.939752;
  m.xv = hydtune_runtime_safe_command(rt);
  m.pa = NAN;
  m.pb = NAN;
  hydtune_runtime_start(rt, &m);
  for (k = 0; k < 100; ++k) {
    c = hydtune_runtime_step_setpoint(rt, k * dt, &m, x0 + 0.01);
    CHECK(c.faults == HYDTUNE_FAULT_NONE);
    CHECK(isfinite(c.u));
    m.x += 1e-7 * (k % 3); /* a moving position: no frozen-sensor fault */
  }
  m.pc = NAN;
  c = hydtune_runtime_step_setpoint(rt, k * dt, &m, x0);
  CHECK(c.faults & HYDTUNE_FAULT_NONFINITE);
  CHECK(c.u == hydtune_runtime_safe_command(rt));
  printf("hydtune %s, T = %g s, u = %.17g m\n", hydtune_version(), dt, c.u);
  hydtune_runtime_free(rt);
  return failures ? 1 : 0;
}
