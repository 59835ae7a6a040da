// The CVODE integrator, on CVODES (CVODE with forward sensitivities: Debian's libsundials_cvode
// and libsundials_cvodes export the same CVode* symbols, so one binary links one of them): the
// only file of plantkit that includes SUNDIALS headers. Call order after SUNDIALS'
// examples/cvode/CXX_serial/cv_kpr.cpp; sensitivities after examples/cvodes/serial/cvsRoberts_FSA_dns.c.

#include "plantkit/detail/integrator.hpp"

#include <algorithm>
#include <limits>
#include <cmath>
#include <cstdlib>
#include <string>
#include <type_traits>

#include <cvodes/cvodes.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>
#include <sunnonlinsol/sunnonlinsol_fixedpoint.h>

#include "plantkit/format.hpp"

namespace plantkit::detail {
namespace {

// SUNDIALS 7 changed SUNContext_Create's first argument: keep the call here only.
SUNContext create_context() {
  SUNContext ctx = nullptr;
  if (SUNContext_Create(nullptr, &ctx) != 0 || ctx == nullptr) {
    throw std::runtime_error("simulate: SUNContext_Create failed");
  }
  return ctx;
}

struct ContextDeleter {
  void operator()(SUNContext c) const { SUNContext_Free(&c); }
};
struct VectorDeleter {
  void operator()(N_Vector v) const { N_VDestroy(v); }
};
struct MatrixDeleter {
  void operator()(SUNMatrix m) const { SUNMatDestroy(m); }
};
struct LinearSolverDeleter {
  void operator()(SUNLinearSolver s) const { SUNLinSolFree(s); }
};
struct NonlinearSolverDeleter {
  void operator()(SUNNonlinearSolver s) const { SUNNonlinSolFree(s); }
};
struct CvodeDeleter {
  void operator()(void* mem) const { CVodeFree(&mem); }
};

template <class Handle, class Deleter>
using Owner = std::unique_ptr<std::remove_pointer_t<Handle>, Deleter>;

// CVODE reports an output time reached when (tn - tout) h >= 0, so a step size that underflowed
// to 0 (h^2 terms of its step selection below the double range) "reaches" every output time from
// where it is. True if CVODE really got to `target`: its internal time is at or beyond it, within
// the rounding of a stop time.
bool reached(void* mem, double target) {
  double tn = 0.0, hu = 0.0;
  CVodeGetCurrentTime(mem, &tn);
  CVodeGetLastStep(mem, &hu);
  constexpr double eps = std::numeric_limits<double>::epsilon();
  return tn >= target - 1000 * eps * (std::abs(target) + std::abs(hu));
}

// How much looser the sensitivities' relative tolerance is than the state's (see discretize).
constexpr double kSensitivityRtolFactor = 10.0;

constexpr const char* kStepUnderflow =
    "the step size underflowed to 0 before the output time (max_step or the time scale too small for CVODE)";

std::string flag_name(long flag) {
  char* name = CVodeGetReturnFlagName(flag);  // malloc'd by SUNDIALS
  std::string s = name ? name : "CV_UNKNOWN";
  std::free(name);
  return s;
}

// Whether a callback that evaluates f may go on: not when an exception or a stop is pending (no
// user function is called again, and CVODE returns), and each evaluation counts towards the
// run's budget.
template <class Impl>
bool may_evaluate(Impl& self, double t) {
  if (self.error || self.stop) return false;
  if (!self.budget->tick(t)) {
    self.stop = self.budget->reason();
    return false;
  }
  return true;
}

// The tolerances and step bounds of the options (they persist in the CVODE memory, so every run
// sets all of them). `who` names the caller in the message of a failed call.
void set_step_options(void* mem, SUNContext ctx, int nx, const SimulationOptions& opt, const char* who) {
  const auto check = [who](int flag, const char* call) {
    if (flag < 0) throw std::runtime_error(std::string(who) + ": " + call + " failed: " + flag_name(flag));
  };
  if (opt.atol_per_state.empty()) {
    check(CVodeSStolerances(mem, opt.rtol, opt.atol), "CVodeSStolerances");
  } else {
    Owner<N_Vector, VectorDeleter> atol(N_VNew_Serial(nx, ctx));
    if (!atol) throw std::runtime_error(std::string(who) + ": N_VNew_Serial failed");
    std::copy(opt.atol_per_state.begin(), opt.atol_per_state.end(), N_VGetArrayPointer(atol.get()));
    check(CVodeSVtolerances(mem, opt.rtol, atol.get()), "CVodeSVtolerances");  // CVODE keeps a copy
  }
  check(CVodeSetMaxStep(mem, opt.max_step), "CVodeSetMaxStep");
  check(CVodeSetInitStep(mem, opt.initial_step), "CVodeSetInitStep");
}

}  // namespace

struct Integrator::Impl {
  // Declared so that they are destroyed in reverse: CVODE memory first, the context last.
  Owner<SUNContext, ContextDeleter> ctx;
  Owner<N_Vector, VectorDeleter> y;
  Owner<SUNMatrix, MatrixDeleter> J;
  Owner<SUNLinearSolver, LinearSolverDeleter> ls;
  Owner<SUNNonlinearSolver, NonlinearSolverDeleter> nls;
  Owner<void*, CvodeDeleter> mem;

  // What the CVODE objects were built for; a run with another shape rebuilds them.
  int nx = -1;
  Method method = Method::bdf;
  std::size_t nevents = 0;
  int max_order = 0;

  // State of the current run, read by the callbacks.
  const OdeSystem* sys = nullptr;
  RunBudget* budget = nullptr;
  std::vector<double> u;             // the input at the latest evaluation
  const Segments* segments = nullptr;  // where the run is, for the input clamp
  std::exception_ptr error;          // thrown by a callback, rethrown after CVode returns
  StopReason stop;                   // why a callback stopped the run (unrecoverable)
  std::string message;               // CVODE's last error message
  std::string non_finite_f;          // the latest evaluation of f that was not finite, for messages

  void check(int flag, const char* call) const {
    if (flag < 0) throw std::runtime_error(std::string("simulate: ") + call + " failed: " + flag_name(flag));
  }

  double input_time(double t) const { return segments->input_time(t); }

  // The input at (t, x), checked: false (and `stop` set) if it is not finite at a finite state,
  // which no smaller step can mend. At a non-finite state (a failed trial step) it is left to
  // CVODE's recovery.
  bool evaluate_input(double t, const double* x) {
    sys->input(sys->context, input_time(t), x, u.data());
    const int bad = first_non_finite(u.data(), sys->nu);
    if (bad < 0 || first_non_finite(x, nx) >= 0) return true;
    stop = {"INPUT_NOT_FINITE", not_finite_message("input", t, u.data(), sys->nu, x, nx)};
    return false;
  }

  // Every callback returns -1 (unrecoverable) at once when an exception or a stop is pending: no
  // user function is called again, and CVODE returns.
  static int rhs(sunrealtype t, N_Vector y, N_Vector ydot, void* user) {
    auto* self = static_cast<Impl*>(user);
    if (!may_evaluate(*self, t)) return -1;
    const double* x = NV_DATA_S(y);  // serial vectors: direct access, no call through the ops table
    double* out = NV_DATA_S(ydot);
    try {
      if (!self->evaluate_input(t, x)) return -1;
      self->sys->rhs(self->sys->context, x, self->u.data(), out);
    } catch (...) {
      self->error = std::current_exception();
      return -1;  // never unwind through C
    }
    const int bad = first_non_finite(out, self->nx);
    if (bad < 0) return 0;
    self->non_finite_f = "f was not finite at t = " + format_double(t) + ": xdot[" + std::to_string(bad) +
                         "] = " + format_double(out[bad]);
    return 1;  // recoverable: CVODE retries with a smaller step
  }

  static int jac(sunrealtype t, N_Vector y, N_Vector /*fy*/, SUNMatrix J, void* user, N_Vector, N_Vector, N_Vector) {
    auto* self = static_cast<Impl*>(user);
    if (self->error || self->stop) return -1;
    const double* x = NV_DATA_S(y);
    double* out = SM_DATA_D(J);  // column-major nx x nx
    try {
      if (!self->evaluate_input(t, x)) return -1;
      self->sys->jac(self->sys->context, self->input_time(t), x, self->u.data(), out);
    } catch (...) {
      self->error = std::current_exception();
      return -1;
    }
    return first_non_finite(out, self->nx * self->nx) < 0 ? 0 : 1;
  }

  static int roots(sunrealtype t, N_Vector y, sunrealtype* g, void* user) {
    auto* self = static_cast<Impl*>(user);
    if (!may_evaluate(*self, t)) return -1;  // root finding calls g without f: it counts towards the budget too
    const int n = static_cast<int>(self->sys->event_directions.size());
    try {
      self->sys->events(self->sys->context, t, NV_DATA_S(y), g);
    } catch (...) {
      self->error = std::current_exception();
      return -1;
    }
    const int bad = first_non_finite(g, n);
    if (bad < 0 || first_non_finite(NV_DATA_S(y), self->nx) >= 0) return 0;
    const auto& names = self->sys->event_names;
    self->stop = {"EVENT_NOT_FINITE", "event " + std::to_string(bad) +
                                          (static_cast<std::size_t>(bad) < names.size() && !names[static_cast<std::size_t>(bad)].empty()
                                               ? " '" + names[static_cast<std::size_t>(bad)] + "'" : std::string()) +
                                          " is not finite at t = " + format_double(t) + ": g = " + format_double(g[bad])};
    return -1;
  }

  static void on_error(int /*code*/, const char* /*module*/, const char* /*function*/, char* msg, void* user) {
    static_cast<Impl*>(user)->message = msg ? msg : "";  // kept for the exception, not printed
  }

  void build(const OdeSystem& s, const SimulationOptions& opt, double t0) {
    mem.reset();
    nls.reset();
    ls.reset();
    J.reset();
    y.reset();
    ctx.reset(create_context());
    y.reset(N_VNew_Serial(s.nx, ctx.get()));
    if (!y) throw std::runtime_error("simulate: N_VNew_Serial failed");
    mem.reset(CVodeCreate(opt.method == Method::bdf ? CV_BDF : CV_ADAMS, ctx.get()));
    if (!mem) throw std::runtime_error("simulate: CVodeCreate failed");
    check(CVodeSetErrHandlerFn(mem.get(), &Impl::on_error, this), "CVodeSetErrHandlerFn");
    check(CVodeInit(mem.get(), &Impl::rhs, t0, y.get()), "CVodeInit");
    check(CVodeSetUserData(mem.get(), this), "CVodeSetUserData");
    if (opt.method == Method::bdf) {
      J.reset(SUNDenseMatrix(s.nx, s.nx, ctx.get()));
      ls.reset(SUNLinSol_Dense(y.get(), J.get(), ctx.get()));
      if (!J || !ls) throw std::runtime_error("simulate: the dense linear solver could not be created");
      check(CVodeSetLinearSolver(mem.get(), ls.get(), J.get()), "CVodeSetLinearSolver");
      check(CVodeSetJacFn(mem.get(), &Impl::jac), "CVodeSetJacFn");
    } else {
      nls.reset(SUNNonlinSol_FixedPoint(y.get(), 0, ctx.get()));
      if (!nls) throw std::runtime_error("simulate: SUNNonlinSol_FixedPoint failed");
      check(CVodeSetNonlinearSolver(mem.get(), nls.get()), "CVodeSetNonlinearSolver");
    }
    if (!s.event_directions.empty()) {
      check(CVodeRootInit(mem.get(), static_cast<int>(s.event_directions.size()), &Impl::roots), "CVodeRootInit");
      check(CVodeSetNoInactiveRootWarn(mem.get()), "CVodeSetNoInactiveRootWarn");
    }
    if (opt.max_order > 0) check(CVodeSetMaxOrd(mem.get(), opt.max_order), "CVodeSetMaxOrd");
    nx = s.nx;
    method = opt.method;
    nevents = s.event_directions.size();
    max_order = opt.max_order;
  }

  void add_stats(SimulationStats& st) const {
    long v = 0;
    if (CVodeGetNumSteps(mem.get(), &v) == CV_SUCCESS) st.steps += v;
    if (CVodeGetNumRhsEvals(mem.get(), &v) == CV_SUCCESS) st.rhs_evals += v;
    if (CVodeGetNumErrTestFails(mem.get(), &v) == CV_SUCCESS) st.error_test_failures += v;
    if (CVodeGetNumNonlinSolvIters(mem.get(), &v) == CV_SUCCESS) st.nonlinear_iterations += v;
    if (CVodeGetNumNonlinSolvConvFails(mem.get(), &v) == CV_SUCCESS) st.nonlinear_convergence_failures += v;
    if (method == Method::bdf && CVodeGetNumJacEvals(mem.get(), &v) == CV_SUCCESS) st.jac_evals += v;
    if (nevents > 0 && CVodeGetNumGEvals(mem.get(), &v) == CV_SUCCESS) st.root_evals += v;
  }

  // Stop times persist across CVodeReInit and cannot be cleared in SUNDIALS 6: always set one.
  void set_stop_time(double t_end) { check(CVodeSetStopTime(mem.get(), t_end), "CVodeSetStopTime"); }

  static void add_stats_to(void* self, SimulationStats& st) { static_cast<Impl*>(self)->add_stats(st); }
};

namespace {

void validate_system(const OdeSystem& sys, const SimulationOptions& opt) {
  const auto bad = [](const std::string& what) { throw std::invalid_argument("simulate: " + what); };
  if (sys.nx <= 0 || sys.nu < 0 || !sys.rhs || !sys.input || (opt.method == Method::bdf && !sys.jac)) bad("incomplete system");
  if (sys.event_directions.size() != sys.event_actions.size() || (!sys.event_directions.empty() && !sys.events)) {
    bad("incomplete event list");
  }
}

}  // namespace

// The CVODE memory is made by the first run, so that a Simulator that runs only Dormand-Prince
// (or never runs) allocates none.
Integrator::Integrator() = default;
Integrator::~Integrator() = default;
Integrator::Integrator(Integrator&&) noexcept = default;
Integrator& Integrator::operator=(Integrator&&) noexcept = default;

Trajectory Integrator::run(const OdeSystem& sys, const double* x0, const std::vector<double>& times,
                           const SimulationOptions& opt) {
  validate_system(sys, opt);
  validate_simulation(sys.nx, x0, times, opt, sys.event_directions.size());
  if (!impl_) impl_ = std::make_unique<Impl>();
  Impl& im = *impl_;
  const double t0 = times.front();

  if (im.nx != sys.nx || im.method != opt.method || im.nevents != sys.event_directions.size() ||
      im.max_order != opt.max_order || !im.mem) {
    im.build(sys, opt, t0);
  }
  std::copy(x0, x0 + sys.nx, N_VGetArrayPointer(im.y.get()));
  im.check(CVodeReInit(im.mem.get(), t0, im.y.get()), "CVodeReInit");
  RunBudget budget(opt, t0, times.back());
  Segments segments(opt.breakpoints, times, opt.stop_time ? *opt.stop_time : HUGE_VAL);
  im.sys = &sys;
  im.budget = &budget;
  im.segments = &segments;
  im.u.assign(static_cast<std::size_t>(sys.nu), 0.0);
  im.error = nullptr;
  im.stop = {};
  im.message.clear();
  im.non_finite_f.clear();
  struct Detach {  // the callbacks' view of this run ends with it, however it ends
    Impl& im;
    ~Detach() { im.sys = nullptr, im.budget = nullptr, im.segments = nullptr; }
  } detach{im};

  void* mem = im.mem.get();
  set_step_options(mem, im.ctx.get(), sys.nx, opt, "simulate");
  std::vector<int> directions;
  for (Direction d : sys.event_directions) directions.push_back(static_cast<int>(d));
  if (!directions.empty()) im.check(CVodeSetRootDirection(mem, directions.data()), "CVodeSetRootDirection");
  im.set_stop_time(segments.end());

  Recorder rec(sys.nx, sys.nu, times);
  rec.start_at(t0);
  rec.on_finish(&Impl::add_stats_to, &im);
  const auto fail = [&](int flag, double t) {
    rec.reached_at_least(t);
    if (im.error) {
      rec.take();  // the statistics, as for any other end
      std::rethrow_exception(im.error);  // the user's exception, unchanged
    }
    if (im.stop) rec.fail("stopped", im.stop.flag, im.stop.message);
    std::string why = im.message;
    if (!im.non_finite_f.empty()) why += (why.empty() ? "" : "; ") + im.non_finite_f;
    rec.fail("CVODE failed", flag_name(flag), why);
  };
  const auto record = [&](double t, const double* x) {
    rec.reach(t, x);
    sys.input(sys.context, t, x, rec.next_input());
    rec.record(t, x);
  };
  // The run's step limit: CVODE counts steps per call, so each call gets what is left of it.
  const long total_limit = opt.max_total_steps > 0 ? opt.max_total_steps : std::numeric_limits<long>::max();
  const auto steps_so_far = [&] {
    long v = 0;
    CVodeGetNumSteps(mem, &v);
    return rec.stats().steps + v;  // stats() holds the segments before the last re-initialisation
  };
  const auto out_of_steps = [&] {
    rec.fail("stopped", "MAX_TOTAL_STEPS",
             "the run's limit of " + std::to_string(opt.max_total_steps) + " steps (max_total_steps) is spent");
  };

  double* y = N_VGetArrayPointer(im.y.get());
  record(t0, y);
  std::vector<int> found(directions.size());
  // Targets: every output time, and every breakpoint on the way.
  for (std::size_t k = 1; k < times.size();) {
    const bool at_break = segments.ends_at_break() && segments.end() <= times[k];
    const double target = at_break ? segments.end() : times[k];
    double t = 0.0;
    while (true) {
      const long left = total_limit - steps_so_far();
      if (left <= 0) out_of_steps();
      const bool total_binds = left < opt.max_steps;
      im.check(CVodeSetMaxNumSteps(mem, total_binds ? left : opt.max_steps), "CVodeSetMaxNumSteps");
      const int flag = CVode(mem, target, im.y.get(), &t, CV_NORMAL);
      if (flag == CV_TOO_MUCH_WORK && total_binds && !im.error && !im.stop) {
        rec.reached_at_least(t);
        out_of_steps();
      }
      if (flag < 0) fail(flag, t);
      if (flag != CV_ROOT_RETURN && !reached(mem, target)) rec.fail("CVODE failed", "STEP_UNDERFLOW", kStepUnderflow);
      if (flag == CV_ROOT_RETURN) {
        rec.reach(t, y);
        im.check(CVodeGetRootInfo(mem, found.data()), "CVodeGetRootInfo");
        bool stop = false;
        for (std::size_t e = 0; e < found.size(); ++e) {
          if (found[e] == 0) continue;
          rec.trajectory().events.push_back({e, t, Eigen::Map<const Eigen::VectorXd>(y, sys.nx), found[e]});
          stop = stop || sys.event_actions[e] == EventAction::stop;
        }
        if (stop) {
          rec.trajectory().stopped_by_event = true;
          return rec.take();
        }
        continue;
      }
      break;  // CV_SUCCESS or CV_TSTOP_RETURN: t == target
    }
    if (target == times[k]) {
      record(times[k], y);
      ++k;
    } else {
      rec.reach(target, y);
    }
    // A restart after a breakpoint, unless the run ends there.
    if (at_break && k < times.size()) {
      im.add_stats(rec.stats());
      im.check(CVodeReInit(mem, target, im.y.get()), "CVodeReInit");
      ++rec.stats().restarts;
      segments.enter(segments.current() + 1);
      im.set_stop_time(segments.end());
    }
  }
  return rec.take();
}

}  // namespace plantkit::detail


// ---- One sample with forward sensitivities (CVODES) ------------------------------------------

namespace plantkit::detail {

struct SampleIntegrator::Impl {
  Owner<SUNContext, ContextDeleter> ctx;
  Owner<N_Vector, VectorDeleter> y;
  Owner<SUNMatrix, MatrixDeleter> J;
  Owner<SUNLinearSolver, LinearSolverDeleter> ls;
  Owner<void*, CvodeDeleter> mem;
  N_Vector* yS = nullptr;     // nx + nu sensitivity vectors (N_VCloneVectorArray)
  N_Vector* atolS = nullptr;  // their absolute tolerances
  int ns = 0;
  int nx = -1, nu = -1;
  bool sens_initialised = false;

  // The current call, read by the callbacks.
  const SampleSystem* sys = nullptr;
  const double* u = nullptr;
  RunBudget* budget = nullptr;
  std::vector<double> dfdx, dfdu;  // scratch for the sensitivity right-hand side
  std::exception_ptr error;
  StopReason stop;
  std::string message;

  ~Impl() {
    mem.reset();  // CVODES first: it refers to the vectors
    if (yS) N_VDestroyVectorArray(yS, ns);
    if (atolS) N_VDestroyVectorArray(atolS, ns);
  }

  void check(int flag, const char* call) const {
    if (flag < 0) throw std::runtime_error(std::string("discretize: ") + call + " failed: " + flag_name(flag));
  }

  static int rhs(sunrealtype t, N_Vector y, N_Vector ydot, void* user) {
    auto* self = static_cast<Impl*>(user);
    if (!may_evaluate(*self, t)) return -1;
    try {
      self->sys->rhs(self->sys->context, NV_DATA_S(y), self->u, NV_DATA_S(ydot));
    } catch (...) {
      self->error = std::current_exception();
      return -1;
    }
    return first_non_finite(NV_DATA_S(ydot), self->nx) < 0 ? 0 : 1;  // recoverable: a smaller step
  }

  static int jac(sunrealtype, N_Vector y, N_Vector, SUNMatrix Jm, void* user, N_Vector, N_Vector, N_Vector) {
    auto* self = static_cast<Impl*>(user);
    if (self->error || self->stop) return -1;
    try {
      self->sys->jacobians(self->sys->context, NV_DATA_S(y), self->u, SM_DATA_D(Jm), self->dfdu.data());
    } catch (...) {
      self->error = std::current_exception();
      return -1;
    }
    return first_non_finite(SM_DATA_D(Jm), self->nx * self->nx) < 0 ? 0 : 1;
  }

  // S_j' = dfdx S_j (+ dfdu e_(j - nx) for the input columns), all columns at once: the
  // Jacobians are evaluated once per call.
  static int sens_rhs(int ns, sunrealtype, N_Vector y, N_Vector, N_Vector* yS, N_Vector* ySdot, void* user, N_Vector,
                      N_Vector) {
    auto* self = static_cast<Impl*>(user);
    if (self->error || self->stop) return -1;
    const int nx = self->nx;
    try {
      self->sys->jacobians(self->sys->context, NV_DATA_S(y), self->u, self->dfdx.data(), self->dfdu.data());
    } catch (...) {
      self->error = std::current_exception();
      return -1;
    }
    if (first_non_finite(self->dfdx.data(), nx * nx) >= 0 || first_non_finite(self->dfdu.data(), nx * self->nu) >= 0) {
      return 1;
    }
    const Eigen::Map<const Eigen::MatrixXd> A(self->dfdx.data(), nx, nx);
    for (int j = 0; j < ns; ++j) {
      Eigen::Map<Eigen::VectorXd> out(NV_DATA_S(ySdot[j]), nx);
      out.noalias() = A * Eigen::Map<const Eigen::VectorXd>(NV_DATA_S(yS[j]), nx);
      if (j >= nx) out += Eigen::Map<const Eigen::VectorXd>(self->dfdu.data() + (j - nx) * nx, nx);
    }
    return 0;
  }

  static void on_error(int, const char*, const char*, char* msg, void* user) {
    static_cast<Impl*>(user)->message = msg ? msg : "";
  }

  void build(const SampleSystem& s) {
    mem.reset();
    if (yS) N_VDestroyVectorArray(yS, ns);
    if (atolS) N_VDestroyVectorArray(atolS, ns);
    yS = atolS = nullptr;
    ls.reset();
    J.reset();
    y.reset();
    ctx.reset(create_context());
    y.reset(N_VNew_Serial(s.nx, ctx.get()));
    if (!y) throw std::runtime_error("discretize: N_VNew_Serial failed");
    mem.reset(CVodeCreate(CV_BDF, ctx.get()));
    if (!mem) throw std::runtime_error("discretize: CVodeCreate failed");
    check(CVodeSetErrHandlerFn(mem.get(), &Impl::on_error, this), "CVodeSetErrHandlerFn");
    N_VConst(0.0, y.get());
    check(CVodeInit(mem.get(), &Impl::rhs, 0.0, y.get()), "CVodeInit");
    check(CVodeSetUserData(mem.get(), this), "CVodeSetUserData");
    J.reset(SUNDenseMatrix(s.nx, s.nx, ctx.get()));
    ls.reset(SUNLinSol_Dense(y.get(), J.get(), ctx.get()));
    if (!J || !ls) throw std::runtime_error("discretize: the dense linear solver could not be created");
    check(CVodeSetLinearSolver(mem.get(), ls.get(), J.get()), "CVodeSetLinearSolver");
    check(CVodeSetJacFn(mem.get(), &Impl::jac), "CVodeSetJacFn");
    ns = s.nx + s.nu;
    yS = N_VCloneVectorArray(ns, y.get());
    atolS = N_VCloneVectorArray(ns, y.get());
    if (!yS || !atolS) throw std::runtime_error("discretize: N_VCloneVectorArray failed");
    sens_initialised = false;
    nx = s.nx;
    nu = s.nu;
    dfdx.assign(static_cast<std::size_t>(nx * nx), 0.0);
    dfdu.assign(static_cast<std::size_t>(nx * nu), 0.0);
  }
};

SampleIntegrator::SampleIntegrator() : impl_(std::make_unique<Impl>()) {}
SampleIntegrator::~SampleIntegrator() = default;
SampleIntegrator::SampleIntegrator(const SampleIntegrator&) : impl_(std::make_unique<Impl>()) {}
SampleIntegrator& SampleIntegrator::operator=(const SampleIntegrator& other) {
  if (this != &other) impl_ = std::make_unique<Impl>();
  return *this;
}
SampleIntegrator::SampleIntegrator(SampleIntegrator&&) noexcept = default;
SampleIntegrator& SampleIntegrator::operator=(SampleIntegrator&&) noexcept = default;

void SampleIntegrator::step(const SampleSystem& sys, const double* x0, const double* u, double Ts,
                            const SimulationOptions& opt, double* x1, double* S, SimulationStats* stats) {
  if (sys.nx <= 0 || sys.nu < 0 || !sys.rhs || !sys.jacobians) throw std::invalid_argument("discretize: incomplete system");
  if (!(Ts > 0.0) || !std::isfinite(Ts)) {
    throw std::invalid_argument("discretize: the sample time " + format_double(Ts) + " must be finite and > 0");
  }
  if (opt.method != Method::bdf) throw std::invalid_argument("discretize: the sensitivities need method bdf");
  const std::vector<double> times{0.0, Ts};
  validate_simulation(sys.nx, x0, times, opt, 0);
  for (int j = 0; j < sys.nu; ++j) {
    if (!std::isfinite(u[j])) throw std::invalid_argument("discretize: u[" + std::to_string(j) + "] = " + format_double(u[j]) + " is not finite");
  }
  Impl& im = *impl_;
  if (im.nx != sys.nx || im.nu != sys.nu || !im.mem) im.build(sys);
  void* mem = im.mem.get();
  std::copy(x0, x0 + sys.nx, N_VGetArrayPointer(im.y.get()));
  im.check(CVodeReInit(mem, 0.0, im.y.get()), "CVodeReInit");
  RunBudget budget(opt, 0.0, Ts);
  im.sys = &sys;
  im.u = u;
  im.budget = &budget;
  im.error = nullptr;
  im.stop = {};
  im.message.clear();
  struct Detach {
    Impl& im;
    ~Detach() { im.sys = nullptr, im.u = nullptr, im.budget = nullptr; }
  } detach{im};

  const int nx = sys.nx;
  set_step_options(mem, im.ctx.get(), nx, opt, "discretize");
  im.check(CVodeSetMaxOrd(mem, opt.max_order > 0 ? opt.max_order : 5), "CVodeSetMaxOrd");
  const long total = opt.max_total_steps > 0 ? std::min(opt.max_total_steps, opt.max_steps) : opt.max_steps;
  im.check(CVodeSetMaxNumSteps(mem, total), "CVodeSetMaxNumSteps");
  im.check(CVodeSetStopTime(mem, Ts), "CVodeSetStopTime");  // never evaluate f beyond the sample

  if (S) {
    // S(0) = [I, 0].
    for (int j = 0; j < im.ns; ++j) {
      N_VConst(0.0, im.yS[j]);
      if (j < nx) NV_Ith_S(im.yS[j], j) = 1.0;
    }
    if (!im.sens_initialised) {
      im.check(CVodeSensInit(mem, im.ns, CV_STAGGERED, &Impl::sens_rhs, im.yS), "CVodeSensInit");
      im.sens_initialised = true;
    } else {
      im.check(CVodeSensReInit(mem, CV_STAGGERED, im.yS), "CVodeSensReInit");
    }
    // Column j's error weights are those of the state divided by the scale of its parameter
    // (|x0_j| or |u_j|), so that the sensitivities' tolerances follow the units as the state's do.
    const auto atol = [&](int i) { return opt.atol_per_state.empty() ? opt.atol : opt.atol_per_state[static_cast<std::size_t>(i)]; };
    for (int j = 0; j < im.ns; ++j) {
      const double p = j < nx ? std::abs(x0[j]) : std::abs(u[j - nx]);
      const double scale = p > 0.0 ? p : j < nx ? atol(j) / opt.rtol : 1.0;
      // Keep the scale where dividing by it neither underflows nor overflows.
      const double pbar = std::isfinite(scale) ? std::clamp(scale, 1e-100, 1e100) : 1.0;
      double* a = NV_DATA_S(im.atolS[j]);
      for (int i = 0; i < nx; ++i) a[i] = std::min(atol(i) / pbar, std::numeric_limits<double>::max());
    }
    // The sensitivities' relative tolerance is kSensitivityRtolFactor times the state's (at most
    // 1e-3 unless rtol itself is looser): at rtol 1e-10 the Jacobians' error (7e-11 on the
    // swinging cart) stays below the map's own (1e-9), for 5 % fewer instructions than at rtol.
    const double rtol_s = std::max(opt.rtol, std::min(kSensitivityRtolFactor * opt.rtol, 1e-3));
    im.check(CVodeSensSVtolerances(mem, rtol_s, im.atolS), "CVodeSensSVtolerances");
    im.check(CVodeSetSensErrCon(mem, SUNTRUE), "CVodeSetSensErrCon");
  } else if (im.sens_initialised) {
    im.check(CVodeSensToggleOff(mem), "CVodeSensToggleOff");
  }

  const auto fail = [&](const std::string& flag, const std::string& why, double t) {
    if (im.error) std::rethrow_exception(im.error);
    const std::string f = im.stop ? im.stop.flag : flag;
    const std::string w = im.stop ? im.stop.message : why;
    Trajectory partial;
    partial.x.resize(nx, 0);
    partial.u.resize(sys.nu, 0);
    throw_simulation_error(im.stop ? "stopped" : "CVODES failed", f, w, std::isfinite(t) ? t : 0.0, partial);
  };
  double t = 0.0;
  const int flag = CVode(mem, Ts, im.y.get(), &t, CV_NORMAL);
  if (flag < 0) fail(flag_name(flag), im.message, t);
  if (!reached(mem, Ts)) fail("STEP_UNDERFLOW", kStepUnderflow, 0.0);
  const double* y = N_VGetArrayPointer(im.y.get());
  if (first_non_finite(y, nx) >= 0) fail("STATE_NOT_FINITE", not_finite_message("state", Ts, y, nx), Ts);
  std::copy(y, y + nx, x1);
  if (S) {
    im.check(CVodeGetSens(mem, &t, im.yS), "CVodeGetSens");
    for (int j = 0; j < im.ns; ++j) std::copy(NV_DATA_S(im.yS[j]), NV_DATA_S(im.yS[j]) + nx, S + j * nx);
    if (first_non_finite(S, nx * im.ns) >= 0) {
      fail("SENSITIVITY_NOT_FINITE", "the sensitivities are not finite at t = " + format_double(Ts), Ts);
    }
  }
  if (stats) {
    long v = 0;
    if (CVodeGetNumSteps(mem, &v) == CV_SUCCESS) stats->steps += v;
    if (CVodeGetNumRhsEvals(mem, &v) == CV_SUCCESS) stats->rhs_evals += v;
    if (CVodeGetNumErrTestFails(mem, &v) == CV_SUCCESS) stats->error_test_failures += v;
    if (CVodeGetNumNonlinSolvIters(mem, &v) == CV_SUCCESS) stats->nonlinear_iterations += v;
    if (CVodeGetNumNonlinSolvConvFails(mem, &v) == CV_SUCCESS) stats->nonlinear_convergence_failures += v;
    if (CVodeGetNumJacEvals(mem, &v) == CV_SUCCESS) stats->jac_evals += v;
  }
}

}  // namespace plantkit::detail
