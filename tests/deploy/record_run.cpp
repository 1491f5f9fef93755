// Records a closed loop of the C++ deploy::Runtime for the other front ends to replay:
//   hydtune_deploy_record CONTROLLER.json USE setpoint|reference OUT.csv
// The rig is the paper's plant (RK4) with sensor noise, set-point steps (or a 2 Hz sine
// reference with its derivatives), a NaN burst and a position spike. Each row: t, the
// measurement (x, pc, ps, xv, pa, pb), the set-point and the reference (r0..r5), the command u
// and the fault mask; doubles in hexadecimal (%a), so a replay compares bits.
#include <cmath>
#include <cstdio>
#include <random>
#include <string>

#include "deploy/runtime.h"
#include "hydtune/plant.h"
#include "hydtune/rk.h"
#include "io/plant_config.h"

using namespace hydtune;

int main(int argc, char** argv) {
  if (argc != 5) {
    std::fprintf(stderr, "usage: %s CONTROLLER.json USE setpoint|reference OUT.csv\n", argv[0]);
    return 2;
  }
  const bool setpoint = std::string(argv[3]) == "setpoint";
  const auto p = LoadPlantFile(HYDTUNE_SOURCE_DIR "/models/paper_rig.json").params;
  deploy::Runtime rt = deploy::Runtime::Load(argv[1], argv[2]);
  const double dt = rt.sample_period(), ps = p.supply_pressure, nan = std::nan("");
  State<double> y = Equilibrium(p, p.retracted_length + 0.1, ps);
  std::mt19937 gen(11);
  std::normal_distribution<double> noise(0.0, 1.0);
  FILE* f = std::fopen(argv[4], "w");
  if (!f) return 1;
  std::fprintf(f, "t,x,pc,ps,xv,pa,pb,setpoint,r0,r1,r2,r3,r4,r5,u,faults\n");
  for (int k = 0; k < 2000; ++k) {
    const double t = k * dt, sp = p.retracted_length + (k < 300 ? 0.1 : k < 1200 ? 0.15 : 0.08);
    deploy::RigMeasurement m{y[kX] + 1e-6 * noise(gen), y[kPc] + 1e4 * noise(gen),
                             ps + 1e4 * noise(gen), y[kXv] + 1e-7 * noise(gen)};
    if (k >= 700 && k < 710) m.pc = nan;
    if (k == 900) m.x += 0.005;
    if (k == 0) rt.Start(m);
    const double w = 2 * M_PI * 2.0, r = 0.02;
    const SignalSample ref{sp + r * std::sin(w * t),
                           r * w * std::cos(w * t),
                           -r * w * w * std::sin(w * t),
                           -r * std::pow(w, 3) * std::cos(w * t),
                           r * std::pow(w, 4) * std::sin(w * t),
                           r * std::pow(w, 5) * std::cos(w * t)};
    const deploy::Command c = setpoint ? rt.StepSetpoint(t, m, sp) : rt.Step(t, m, ref);
    std::fprintf(f, "%a,%a,%a,%a,%a,%a,%a,%a", t, m.x, m.pc, m.ps, m.xv, m.pa, m.pb, sp);
    for (double v : ref) std::fprintf(f, ",%a", v);
    std::fprintf(f, ",%a,%u\n", c.u, c.faults);
    auto rhs = [&](double, const State<double>& s) { return Derivatives(p, s, c.u, ps); };
    y = Rk4Integrate(rhs, t, t + dt, y, 10);
  }
  return std::fclose(f) == 0 ? 0 : 1;
}
