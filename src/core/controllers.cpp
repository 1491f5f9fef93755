#include "core/controller.h"

#include "core/backstepping.h"
#include "core/errors.h"

#include <utility>

namespace hydtune {
namespace {

class Pd final : public Controller {
 public:
  explicit Pd(const PdGains& g) : g_(g) {}
  std::string type() const override { return "pd"; }
  void Reset() override {}
  double Step(double, const Measurement& m, const SignalSample& ref, double) override {
    return g_.kp * (ref[0] - m.x) + g_.kd * (ref[1] - m.v);
  }
  std::unique_ptr<Controller> Clone() const override { return std::make_unique<Pd>(*this); }

 private:
  PdGains g_;
};

class OpenLoop final : public Controller {
 public:
  explicit OpenLoop(std::unique_ptr<Signal> s) : s_(std::move(s)) {}
  std::string type() const override { return "open_loop"; }
  void Reset() override {}
  double Step(double t, const Measurement&, const SignalSample&, double) override {
    return s_->Value(t);
  }
  std::unique_ptr<Controller> Clone() const override {
    return std::make_unique<OpenLoop>(s_->Clone());
  }

 private:
  std::unique_ptr<Signal> s_;
};

}  // namespace

std::unique_ptr<Controller> MakePd(const PdGains& g) { return std::make_unique<Pd>(g); }
std::unique_ptr<Controller> MakeOpenLoop(std::unique_ptr<Signal> command) {
  return std::make_unique<OpenLoop>(std::move(command));
}

std::unique_ptr<Controller> ControllerFromJson(ObjectReader r, const PlantParams<double>& plant,
                                               const std::string& base_dir) {
  // {"file": "CONTROLLER.json", "use": "controller" | "pd_baseline"}: a tuned controller file
  // (hydtune.controller/1) in place of inline gains; its block carries the law's own model.
  if (r.Has("file")) {
    std::string f = r.String("file");
    if (!f.empty() && f[0] != '/') f = base_dir + "/" + f;
    const std::string use = r.Choice("use", {"controller", "pd_baseline"}, "controller");
    r.Finish();
    const Json j = LoadJsonFile(f);
    if (!j.is_object() || j.value("schema", "") != "hydtune.controller/1")
      throw InputError(f + ": key 'schema': expected \"hydtune.controller/1\"");
    ObjectReader root(j, f, "");
    ObjectReader block = use == "controller" ? root.Object("controller")
                                             : root.Object("pd_baseline").Object("controller");
    if (block.json().contains("file"))  // no chains: a self-reference would recurse forever
      block.Fail("file", "a controller file's block must hold gains, not another file");
    const auto slash = f.find_last_of('/');
    return ControllerFromJson(block, plant, slash == std::string::npos ? "." : f.substr(0, slash));
  }
  if (!r.Has("type"))
    r.Fail("type", "missing: expected one of open_loop, pd, backstepping, adaptive_backstepping");
  const std::string type =
      r.Choice("type", {"open_loop", "pd", "backstepping", "adaptive_backstepping"}, "pd");
  std::unique_ptr<Controller> c;
  if (type == "pd") {
    PdGains g;
    g.kp = r.NonNegative("kp", Dimension::kDimensionless, g.kp);
    g.kd = r.NonNegative("kd", Dimension::kTime, g.kd);
    c = MakePd(g);
  } else if (type == "open_loop") {
    c = MakeOpenLoop(SignalFromJson(r.Object("command"), Dimension::kLength, base_dir));
  } else {
    c = BacksteppingFromJson(r, type, plant, base_dir);
  }
  r.Finish();
  return c;
}

}  // namespace hydtune
