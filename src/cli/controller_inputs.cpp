#include "cli/controller_inputs.h"

#include <cmath>
#include <cstdio>

#include "core/errors.h"
#include "io/controller_reader.h"
#include "io/experiment.h"
#include "io/json_reader.h"
#include "io/sha256.h"

namespace hydtune::cli {

std::string Num(double v, const char* fmt) {
  if (std::isnan(v)) return "-";
  if (std::isinf(v)) return "inf";
  char buf[32];
  std::snprintf(buf, sizeof buf, fmt, v);
  return buf;
}

void AddControllerFileOptions(CLI::App* s, std::string* controller, std::string* use,
                              std::string* plant, std::string* tune, bool* as_deployed,
                              const std::string& tune_help, const std::string& verb) {
  s->add_option("controller", *controller, "controller file (hydtune.controller/1)")->required();
  s->add_option("--use", *use,
                "which block: controller (default), baseline (the industrial pd_ff) or "
                "pd_baseline (the paper's bare PD)")
      ->check(CLI::IsMember({"controller", "baseline", "pd_baseline"}));
  s->add_option("--tune", *tune, "tune file: " + tune_help);
  s->add_option("--plant", *plant,
                "plant file to " + verb + " on (default: the tune's, else the law's inline model)");
  s->add_flag("--as-deployed", *as_deployed,
              verb + " a file tuned on true velocities as a rig would run it: backstepping on the "
              "default observer, PD on its x filter (velocity_filter)");
}

}  // namespace hydtune::cli
