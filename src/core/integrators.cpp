#include "core/integrators.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <exception>
#include <new>
#include <string>

#include <arkode/arkode_erkstep.h>
#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sundials/sundials_linearsolver.h>
#include <sunmatrix/sunmatrix_dense.h>

#include "core/errors.h"
#include "core/fixed_lu.h"
#include "hydtune/dual.h"
#include "hydtune/configuration.h"
#include "hydtune/rk.h"

namespace hydtune {
namespace {

// What an integrator needs of a configuration: its state, vector field, domain, a state to
// initialise the solver with, and per-component tolerances. The integrators below are written
// once over it; the three-way instantiation performs the operations it did before it existed.
// The integrators' view of a configuration (hydtune/configuration.h): its start, mid-stroke at
// rest, and its absolute tolerances.
struct ThreeWayModel : ThreeWayPlant {
  static State<double> Start(const PlantParams<double>& p) {
    return Rest(p, p.retracted_length + 0.5 * p.stroke, p.supply_pressure);
  }
  static State<double> Atol(const IntegratorConfig& c) { return c.atol; }
};

struct FourWayModel : FourWayPlant {
  static FourWayState<double> Start(const PlantParams<double>& p) {
    return Rest(p, p.retracted_length + 0.5 * p.stroke, p.supply_pressure);
  }
  // The p_c tolerance holds for each chamber pressure.
  static FourWayState<double> Atol(const IntegratorConfig& c) {
    return {c.atol[kX], c.atol[kV], c.atol[kPc], c.atol[kPc], c.atol[kXv], c.atol[kXvDot]};
  }
};

template <class Model>
void ThrowIfDomain(const PlantParams<double>& p, const typename Model::template StateT<double>& y,
                   double t) {
  const DomainStatus d = Model::Domain(p, y);
  if (d != DomainStatus::kOk)
    throw NumericalError(std::string("plant left its domain: ") + DomainStatusName(d), t);
}

// The PlantIntegrator overload of the model's state advances; the other one is a caller's bug.
template <class Model>
class TypedIntegrator : public PlantIntegrator {
 public:
  using Y = typename Model::template StateT<double>;
  void Advance(double t0, double t1, double u, State<double>& y) override {
    if constexpr (std::is_same_v<Y, State<double>>) {
      AdvanceState(t0, t1, u, y);
    } else {
      throw std::logic_error("a three-way state given to a four-way plant's integrator");
    }
  }
  void Advance(double t0, double t1, double u, FourWayState<double>& y) override {
    if constexpr (std::is_same_v<Y, FourWayState<double>>) {
      AdvanceState(t0, t1, u, y);
    } else {
      throw std::logic_error("a four-way state given to a three-way plant's integrator");
    }
  }

 protected:
  virtual void AdvanceState(double t0, double t1, double u, Y& y) = 0;
};

template <class Model>
class RkIntegrator final : public TypedIntegrator<Model> {
 public:
  using Y = typename Model::template StateT<double>;
  RkIntegrator(const IntegratorConfig& c, const PlantParams<double>& p, const Signal& supply)
      : n_(c.substeps),
        p_(p),
        supply_(supply),
        constant_supply_(supply.IsConstant()),
        ps_(constant_supply_ ? supply.Value(0.0) : 0.0) {}
  long rhs_evaluations() const override { return evals_; }

 private:
  // flatten: the vector field inlined into the RK4 stages (same operations, same bits).
  __attribute__((flatten)) void AdvanceState(double t0, double t1, double u, Y& y) override {
    // A constant supply is read once, not through a virtual call at every stage: same values.
    if (constant_supply_) {
      const double ps = ps_;
      Steps([&](double, const Y& s) { return Model::Rate(p_, s, u, ps); }, t0, t1, y);
    } else {
      Steps([&](double t, const Y& s) { return Model::Rate(p_, s, u, supply_.Value(t)); }, t0, t1,
            y);
    }
    evals_ += 4L * n_;
  }
  template <class F>
  void Steps(const F& f, double t0, double t1, Y& y) const {
    const double h = (t1 - t0) / n_;
    for (int i = 0; i < n_; ++i) {
      y = Rk4Step(f, t0 + i * h, y, h);
      ThrowIfDomain<Model>(p_, y, t0 + (i + 1) * h);
    }
  }

  int n_;
  PlantParams<double> p_;
  const Signal& supply_;
  bool constant_supply_;
  double ps_;  // the supply pressure when constant_supply_
  long evals_ = 0;
};

// --- SUNDIALS: RAII owners, context declared first so that it is destroyed last. ---
struct ContextDeleter {
  void operator()(SUNContext c) const { SUNContext_Free(&c); }
};
struct VectorDeleter {
  void operator()(N_Vector v) const { N_VDestroy(v); }
};
struct MatrixDeleter {
  void operator()(SUNMatrix m) const { SUNMatDestroy(m); }
};
struct SolverDeleter {
  void operator()(SUNLinearSolver s) const { SUNLinSolFree(s); }
};
struct CvodeDeleter {
  void operator()(void* m) const { CVodeFree(&m); }
};
struct ErkDeleter {
  void operator()(void* m) const { ERKStepFree(&m); }
};
using ContextPtr = std::unique_ptr<std::remove_pointer_t<SUNContext>, ContextDeleter>;
using VectorPtr = std::unique_ptr<std::remove_pointer_t<N_Vector>, VectorDeleter>;
using MatrixPtr = std::unique_ptr<std::remove_pointer_t<SUNMatrix>, MatrixDeleter>;
using SolverPtr = std::unique_ptr<std::remove_pointer_t<SUNLinearSolver>, SolverDeleter>;

ContextPtr MakeContext() {
  SUNContext ctx = nullptr;
  if (SUNContext_Create(nullptr, &ctx) != 0 || !ctx)
    throw NumericalError("SUNContext_Create failed", 0.0);
  return ContextPtr(ctx);
}

// CVODE's linear solver over FixedLu* (core/fixed_lu.h): SUNLinSol_Dense's results, bit for
// bit, for the plant's N x N Newton matrices, without its generic loops.
template <std::size_t N>
class FixedLuSolver {
 public:
  static constexpr int kN = static_cast<int>(N);

  static SUNLinearSolver Make(SUNContext ctx) {
    SUNLinearSolver s = SUNLinSolNewEmpty(ctx);
    if (s == nullptr) return nullptr;
    s->content = new (std::nothrow) FixedLuSolver;
    if (s->content == nullptr) {
      SUNLinSolFreeEmpty(s);
      return nullptr;
    }
    s->ops->gettype = [](SUNLinearSolver) { return SUNLINEARSOLVER_DIRECT; };
    s->ops->getid = [](SUNLinearSolver) { return SUNLINEARSOLVER_CUSTOM; };
    s->ops->initialize = [](SUNLinearSolver s) {
      Self(s).last_flag_ = 0;
      return 0;
    };
    s->ops->setup = [](SUNLinearSolver s, SUNMatrix a) {
      FixedLuSolver& self = Self(s);
      self.last_flag_ = FixedLuFactor<kN>(SM_DATA_D(a), self.pivots_);
      // A zero pivot is recoverable: CVODE retries with a smaller step.
      return self.last_flag_ == 0 ? 0 : SUNLS_LUFACT_FAIL;
    };
    s->ops->solve = [](SUNLinearSolver s, SUNMatrix a, N_Vector x, N_Vector b, realtype) {
      double* xd = NV_DATA_S(x);
      const double* bd = NV_DATA_S(b);
      for (int i = 0; i < kN; ++i) xd[i] = bd[i];
      FixedLuSolve<kN>(SM_DATA_D(a), Self(s).pivots_, xd);
      Self(s).last_flag_ = 0;
      return 0;
    };
    s->ops->lastflag = [](SUNLinearSolver s) { return Self(s).last_flag_; };
    s->ops->free = [](SUNLinearSolver s) {
      if (s == nullptr) return 0;
      delete static_cast<FixedLuSolver*>(s->content);
      s->content = nullptr;
      SUNLinSolFreeEmpty(s);
      return 0;
    };
    return s;
  }

 private:
  static FixedLuSolver& Self(SUNLinearSolver s) { return *static_cast<FixedLuSolver*>(s->content); }

  int pivots_[kN] = {};
  sunindextype last_flag_ = 0;
};

// N_VWrmsNorm_Serial, sqrt(sum_i (x_i w_i)^2 / n), with the same operations in the same order
// for the plant's N states: CVODE takes the norm several times a step, and the generic
// loop behind two calls was a tenth of a CVODE run. Set on the vector that the solver clones.
template <std::size_t N>
realtype FixedWrmsNorm(N_Vector x, N_Vector w) {
  const double* xd = NV_DATA_S(x);
  const double* wd = NV_DATA_S(w);
  double sum = 0.0;
  for (std::size_t i = 0; i < N; ++i) {
    const double p = xd[i] * wd[i];
    sum += p * p;
  }
  sum /= static_cast<double>(N);
  return sum <= 0.0 ? 0.0 : std::sqrt(sum);
}

// Shared by both SUNDIALS integrators: the plant right-hand side and the error plumbing. The
// callbacks are noexcept; they catch, store the message, and return a SUNDIALS error code.
template <class Model>
class SundialsBase : public TypedIntegrator<Model> {
 public:
  static constexpr std::size_t kN = Model::kN;
  using Y = typename Model::template StateT<double>;
  using YD = typename Model::template StateT<Dual<double>>;
  SundialsBase(const IntegratorConfig& c, const PlantParams<double>& p, const Signal& supply)
      : config_(c),
        p_(p),
        pd_(p.Cast<Dual<double>>()),
        supply_(supply),
        constant_supply_(supply.IsConstant()),
        ps_(constant_supply_ ? supply.Value(0.0) : 0.0),
        ctx_(MakeContext()) {
    y_.reset(N_VNew_Serial(kN, ctx_.get()));
    atol_.reset(N_VNew_Serial(kN, ctx_.get()));
    if (!y_ || !atol_) throw NumericalError("N_VNew_Serial failed", 0.0);
    y_->ops->nvwrmsnorm = FixedWrmsNorm<kN>;
    const Y atol = Model::Atol(c);
    for (std::size_t i = 0; i < kN; ++i) NV_Ith_S(atol_.get(), i) = atol[i];
  }
  long rhs_evaluations() const override { return evals_; }

 protected:
  static int Rhs(realtype t, N_Vector y, N_Vector ydot, void* user) noexcept {
    auto* self = static_cast<SundialsBase*>(user);
    try {
      Y s;
      for (std::size_t i = 0; i < kN; ++i) s[i] = NV_Ith_S(y, i);
      ++self->evals_;
      // Outside the domain the model is undefined: a recoverable error makes the solver retry
      // with a smaller step.
      const DomainStatus d = Model::Domain(self->p_, s);
      if (d == DomainStatus::kNotFinite || d == DomainStatus::kRetracted ||
          d == DomainStatus::kExtended)
        return 1;
      const Y f = Model::Rate(self->p_, s, self->u_, self->Supply(t));
      for (std::size_t i = 0; i < kN; ++i) {
        if (!std::isfinite(f[i])) return 1;
        NV_Ith_S(ydot, i) = f[i];
      }
      return 0;
    } catch (const std::exception& e) {
      self->callback_error_ = e.what();
      return -1;
    } catch (...) {
      self->callback_error_ = "unknown exception in right-hand side";
      return -1;
    }
  }

  // Jacobian of eq. (6) by forward-mode duals, one column per pass: exact, no second copy.
  static int Jac(realtype t, N_Vector y, N_Vector, SUNMatrix J, void* user, N_Vector, N_Vector,
                 N_Vector) noexcept {
    auto* self = static_cast<SundialsBase*>(user);
    if (self->reuse_jacobian_) {
      // warm_start: the first setup after a restart takes the last interval's Jacobian.
      self->reuse_jacobian_ = false;
      if (SUNMatCopy(self->saved_jacobian_, J) == 0) return 0;
    }
    try {
      const Dual<double> u(self->u_), ps(self->Supply(t));
      for (std::size_t j = 0; j < kN; ++j) {
        YD s;
        for (std::size_t i = 0; i < kN; ++i) s[i] = Dual<double>(NV_Ith_S(y, i), i == j);
        const YD f = Model::Rate(self->pd_, s, u, ps);
        for (std::size_t i = 0; i < kN; ++i) {
          if (!std::isfinite(f[i].d)) return 1;
          SM_ELEMENT_D(J, i, j) = f[i].d;
        }
      }
      if (self->saved_jacobian_ != nullptr) {
        self->have_saved_jacobian_ = SUNMatCopy(J, self->saved_jacobian_) == 0;
        self->evaluated_jacobian_ = true;
      }
      return 0;
    } catch (...) {
      self->callback_error_ = "exception in Jacobian";
      return -1;
    }
  }

  static void ErrHandler(int, const char* module, const char* function, char* msg,
                         void* user) noexcept {
    auto* self = static_cast<SundialsBase*>(user);
    try {
      self->solver_message_ = std::string(module) + "::" + function + ": " + msg;
    } catch (...) {
    }
  }

  [[noreturn]] void Fail(const char* flag_name, double t) {
    std::string msg = std::string("integrator '") + config_.type + "' failed with " + flag_name;
    if (!solver_message_.empty()) msg += ": " + solver_message_;
    if (!callback_error_.empty()) msg += " (" + callback_error_ + ")";
    solver_message_.clear();
    callback_error_.clear();
    throw NumericalError(msg, t);
  }

  // p_s(t); a constant supply without a virtual call per evaluation (same value).
  double Supply(double t) const { return constant_supply_ ? ps_ : supply_.Value(t); }

  void Load(const Y& y) {
    for (std::size_t i = 0; i < kN; ++i) NV_Ith_S(y_.get(), i) = y[i];
  }
  void Store(Y& y) const {
    for (std::size_t i = 0; i < kN; ++i) y[i] = NV_Ith_S(y_.get(), i);
  }

  IntegratorConfig config_;
  PlantParams<double> p_;
  PlantParams<Dual<double>> pd_;
  const Signal& supply_;
  bool constant_supply_;
  double ps_;  // the supply pressure when constant_supply_
  double u_ = 0.0;
  long evals_ = 0;
  // warm_start: a copy of the latest evaluated Jacobian (owned by the CVODE integrator).
  SUNMatrix saved_jacobian_ = nullptr;
  bool have_saved_jacobian_ = false, reuse_jacobian_ = false, evaluated_jacobian_ = false;
  std::string solver_message_, callback_error_;
  ContextPtr ctx_;  // first of the SUNDIALS members: destroyed last
  VectorPtr y_, atol_;
};

template <class Model>
class CvodeIntegrator final : public SundialsBase<Model> {
  using Base = SundialsBase<Model>;
  using Base::config_, Base::ctx_, Base::y_, Base::atol_, Base::u_, Base::p_, Base::kN,
      Base::saved_jacobian_, Base::have_saved_jacobian_, Base::reuse_jacobian_,
      Base::evaluated_jacobian_, Base::Load, Base::Store, Base::Rhs, Base::Jac, Base::ErrHandler,
      Base::Fail;
  using Y = typename Base::Y;

 public:
  CvodeIntegrator(const IntegratorConfig& c, const PlantParams<double>& p, const Signal& supply)
      : Base(c, p, supply) {
    Load(Model::Start(p));
    A_.reset(SUNDenseMatrix(kN, kN, ctx_.get()));
    mem_.reset(CVodeCreate(CV_BDF, ctx_.get()));
    if (!A_ || !mem_) throw NumericalError("CVODE allocation failed", 0.0);
    ls_.reset(FixedLuSolver<kN>::Make(ctx_.get()));
    if (!ls_) throw NumericalError("linear solver allocation failed", 0.0);
    Check(CVodeInit(mem_.get(), Rhs, 0.0, y_.get()), "CVodeInit");
    Check(CVodeSetUserData(mem_.get(), this), "CVodeSetUserData");
    Check(CVodeSetErrHandlerFn(mem_.get(), ErrHandler, this), "CVodeSetErrHandlerFn");
    Check(CVodeSVtolerances(mem_.get(), c.rtol, atol_.get()), "CVodeSVtolerances");
    Check(CVodeSetLinearSolver(mem_.get(), ls_.get(), A_.get()), "CVodeSetLinearSolver");
    Check(CVodeSetJacFn(mem_.get(), Jac), "CVodeSetJacFn");
    Check(CVodeSetMaxNumSteps(mem_.get(), c.max_steps), "CVodeSetMaxNumSteps");
    if (c.warm_start) {
      jacobian_copy_.reset(SUNDenseMatrix(kN, kN, ctx_.get()));
      if (!jacobian_copy_) throw NumericalError("CVODE allocation failed", 0.0);
      saved_jacobian_ = jacobian_copy_.get();
    }
  }
  void AdvanceState(double t0, double t1, double u, Y& y) override {
    u_ = u;
    Load(y);
    Check(CVodeReInit(mem_.get(), t0, y_.get()), "CVodeReInit", t0);
    Check(CVodeSetStopTime(mem_.get(), t1), "CVodeSetStopTime", t0);
    realtype tret = t0;
    int flag;
    if (config_.warm_start) {
      // Each restart begins at order 1, so the last interval's first accepted step (an order-1
      // step) is the initial step; 0 lets CVODE estimate it on the first interval. The first
      // Newton setup reuses the Jacobian of the interval before if it is that recent: J does
      // not depend on the held command, CVODE itself keeps a Jacobian for up to 51 steps (two
      // intervals here), and a Newton failure with it gets a fresh one.
      Check(CVodeSetInitStep(mem_.get(), std::min(h_first_, t1 - t0)), "CVodeSetInitStep", t0);
      reuse_jacobian_ = have_saved_jacobian_ && jacobian_age_ < kJacobianMaxAge;
      evaluated_jacobian_ = false;
      flag = CVode(mem_.get(), t1, y_.get(), &tret, CV_ONE_STEP);
      realtype h = 0.0;
      if (flag >= 0 && CVodeGetLastStep(mem_.get(), &h) == CV_SUCCESS && h > 0.0) h_first_ = h;
      if (flag >= 0 && tret < t1) flag = CVode(mem_.get(), t1, y_.get(), &tret, CV_NORMAL);
      reuse_jacobian_ = false;
      jacobian_age_ = evaluated_jacobian_ ? 1 : jacobian_age_ + 1;
    } else {
      // The last interval's step as the first guess. At order 1 the error test rejects it
      // about three times a sample, and a Jacobian is evaluated again after most of those
      // failures: warm_start, or even CVODE's own estimate, is cheaper. Kept as the default
      // because another first step is another step sequence, hence other bytes in the
      // committed CVODE outputs.
      Check(CVodeSetInitStep(mem_.get(), std::min(h_last_, t1 - t0)), "CVodeSetInitStep", t0);
      flag = CVode(mem_.get(), t1, y_.get(), &tret, CV_NORMAL);
      realtype h = 0.0;
      if (flag >= 0 && CVodeGetLastStep(mem_.get(), &h) == CV_SUCCESS && h > 0.0) h_last_ = h;
    }
    if (flag < 0) {
      realtype tcur = tret;
      CVodeGetCurrentTime(mem_.get(), &tcur);
      FailFlag(flag, tcur);
    }
    Store(y);
    ThrowIfDomain<Model>(p_, y, t1);
  }

 private:
  void Check(int flag, const char* what, double t = 0.0) {
    if (flag < 0) FailFlag(flag, t, what);
  }
  [[noreturn]] void FailFlag(int flag, double t, const char* call = nullptr) {
    char* name = CVodeGetReturnFlagName(flag);
    std::string n = name ? name : "unknown flag";
    std::free(name);
    if (call) n = std::string(call) + " -> " + n;
    Fail(n.c_str(), t);
  }
  MatrixPtr A_, jacobian_copy_;
  SolverPtr ls_;
  std::unique_ptr<void, CvodeDeleter> mem_;
  double h_last_ = 1e-6;
  double h_first_ = 0.0;  // warm_start: the last interval's first accepted step; 0 = estimate
  // warm_start: restarts since the saved Jacobian's interval (1 = it was the last one).
  static constexpr int kJacobianMaxAge = 2;
  int jacobian_age_ = 0;
};

template <class Model>
class ArkodeIntegrator final : public SundialsBase<Model> {
  using Base = SundialsBase<Model>;
  using Base::config_, Base::ctx_, Base::y_, Base::atol_, Base::u_, Base::p_, Base::Load,
      Base::Store, Base::Rhs, Base::ErrHandler, Base::Fail;
  using Y = typename Base::Y;

 public:
  ArkodeIntegrator(const IntegratorConfig& c, const PlantParams<double>& p, const Signal& supply)
      : Base(c, p, supply) {
    Load(Model::Start(p));
    mem_.reset(ERKStepCreate(Rhs, 0.0, y_.get(), ctx_.get()));
    if (!mem_) throw NumericalError("ERKStepCreate failed", 0.0);
    Check(ERKStepSetUserData(mem_.get(), this), "ERKStepSetUserData");
    Check(ERKStepSetErrHandlerFn(mem_.get(), ErrHandler, this), "ERKStepSetErrHandlerFn");
    Check(ERKStepSVtolerances(mem_.get(), c.rtol, atol_.get()), "ERKStepSVtolerances");
    Check(ERKStepSetTableNum(mem_.get(), ARKODE_DORMAND_PRINCE_7_4_5), "ERKStepSetTableNum");
    Check(ERKStepSetMaxNumSteps(mem_.get(), c.max_steps), "ERKStepSetMaxNumSteps");
  }
  void AdvanceState(double t0, double t1, double u, Y& y) override {
    u_ = u;
    Load(y);
    Check(ERKStepReInit(mem_.get(), Rhs, t0, y_.get()), "ERKStepReInit", t0);
    Check(ERKStepSetStopTime(mem_.get(), t1), "ERKStepSetStopTime", t0);
    Check(ERKStepSetInitStep(mem_.get(), std::min(h_last_, t1 - t0)), "ERKStepSetInitStep", t0);
    realtype tret = t0;
    const int flag = ERKStepEvolve(mem_.get(), t1, y_.get(), &tret, ARK_NORMAL);
    realtype h = 0.0;
    if (flag >= 0 && ERKStepGetLastStep(mem_.get(), &h) == ARK_SUCCESS && h > 0.0) h_last_ = h;
    if (flag < 0) {
      realtype tcur = tret;
      ERKStepGetCurrentTime(mem_.get(), &tcur);
      FailFlag(flag, tcur);
    }
    Store(y);
    ThrowIfDomain<Model>(p_, y, t1);
  }

 private:
  void Check(int flag, const char* what, double t = 0.0) {
    if (flag < 0) FailFlag(flag, t, what);
  }
  [[noreturn]] void FailFlag(int flag, double t, const char* call = nullptr) {
    char* name = ERKStepGetReturnFlagName(flag);
    std::string n = name ? name : "unknown flag";
    std::free(name);
    if (call) n = std::string(call) + " -> " + n;
    Fail(n.c_str(), t);
  }
  std::unique_ptr<void, ErkDeleter> mem_;
  double h_last_ = 1e-6;
};

template <class Model>
std::unique_ptr<PlantIntegrator> Make(const IntegratorConfig& config,
                                      const PlantParams<double>& params, const Signal& supply) {
  if (config.type == "rk") return std::make_unique<RkIntegrator<Model>>(config, params, supply);
  if (config.type == "cvode")
    return std::make_unique<CvodeIntegrator<Model>>(config, params, supply);
  if (config.type == "arkode")
    return std::make_unique<ArkodeIntegrator<Model>>(config, params, supply);
  throw std::logic_error("unknown integrator type " + config.type);
}

}  // namespace

std::unique_ptr<PlantIntegrator> MakeIntegrator(const IntegratorConfig& config,
                                                const PlantParams<double>& params,
                                                const Signal& supply) {
  if (params.configuration == Configuration::kFourWay) return Make<FourWayModel>(config, params, supply);
  return Make<ThreeWayModel>(config, params, supply);
}

}  // namespace hydtune
