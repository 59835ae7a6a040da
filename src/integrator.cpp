// The CVODE integrator: the only file of plantkit that includes SUNDIALS headers.
// Call order after SUNDIALS' examples/cvode/CXX_serial/cv_kpr.cpp.

#include "plantkit/integrator.hpp"

#include <algorithm>
#include <chrono>
#include <limits>
#include <cmath>
#include <cstdlib>
#include <string>
#include <type_traits>

#include <cvode/cvode.h>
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

std::string flag_name(long flag) {
  char* name = CVodeGetReturnFlagName(flag);  // malloc'd by SUNDIALS
  std::string s = name ? name : "CV_UNKNOWN";
  std::free(name);
  return s;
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
  double segment_end = HUGE_VAL;     // the next breakpoint
  double before_segment_end = HUGE_VAL;  // the largest double below it
  std::exception_ptr error;          // thrown by a callback, rethrown after CVode returns
  StopReason stop;                   // why a callback stopped the run (unrecoverable)
  std::string message;               // CVODE's last error message
  std::string non_finite_f;          // the latest evaluation of f that was not finite, for messages

  void check(int flag, const char* call) const {
    if (flag < 0) throw std::runtime_error(std::string("simulate: ") + call + " failed: " + flag_name(flag));
  }

  // Inputs are evaluated as if inside the current segment, also at its very end: the step that
  // ends on a breakpoint still sees the input from before it.
  double input_time(double t) const { return t < segment_end ? t : before_segment_end; }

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
    if (self->error || self->stop) return -1;
    if (!self->budget->tick(t)) {
      self->stop = self->budget->reason();
      return -1;
    }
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
    if (self->error || self->stop) return -1;
    if (!self->budget->tick(t)) {  // root finding calls g without f: it counts towards the budget too
      self->stop = self->budget->reason();
      return -1;
    }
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

  // Ends the current segment at `t_end` (a breakpoint, or HUGE_VAL for none).
  void set_segment(double t_end) {
    segment_end = t_end;
    before_segment_end = std::nextafter(t_end, -HUGE_VAL);
    // Stop times persist across CVodeReInit and cannot be cleared in SUNDIALS 6: always set one.
    check(CVodeSetStopTime(mem.get(), t_end), "CVodeSetStopTime");
  }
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

void validate_simulation(int nx, const double* x0, const std::vector<double>& times, const SimulationOptions& opt) {
  const auto bad = [](const std::string& what) { throw std::invalid_argument("simulate: " + what); };
  if (times.empty()) bad("times must hold at least the start time");
  for (std::size_t k = 0; k < times.size(); ++k) {
    if (!std::isfinite(times[k])) bad("times[" + std::to_string(k) + "] = " + format_double(times[k]) + " is not finite");
    if (k > 0 && !(times[k] > times[k - 1])) {
      bad("times must increase strictly: times[" + std::to_string(k) + "] = " + format_double(times[k]) +
          " after " + format_double(times[k - 1]));
    }
  }
  for (int i = 0; i < nx; ++i) {
    if (!std::isfinite(x0[i])) bad("x0[" + std::to_string(i) + "] = " + format_double(x0[i]) + " is not finite");
  }
  const auto positive = [&](double v, const std::string& name) {
    if (!(v > 0.0) || !std::isfinite(v)) bad(name + " = " + format_double(v) + " must be finite and > 0");
  };
  positive(opt.rtol, "rtol");
  if (opt.atol_per_state.empty()) {
    positive(opt.atol, "atol");
  } else {
    if (static_cast<int>(opt.atol_per_state.size()) != nx) {
      bad("atol_per_state has " + std::to_string(opt.atol_per_state.size()) + " entries for " +
          std::to_string(nx) + " states");
    }
    for (std::size_t i = 0; i < opt.atol_per_state.size(); ++i) positive(opt.atol_per_state[i], "atol_per_state[" + std::to_string(i) + "]");
  }
  if (opt.max_steps <= 0) bad("max_steps = " + std::to_string(opt.max_steps) + " must be > 0");
  if (opt.max_total_steps < 0) bad("max_total_steps = " + std::to_string(opt.max_total_steps) + " must be >= 0 (0: no limit)");
  if (opt.max_rhs_evals < 0) bad("max_rhs_evals = " + std::to_string(opt.max_rhs_evals) + " must be >= 0 (0: no limit)");
  if (!(opt.time_limit >= 0.0) || !std::isfinite(opt.time_limit)) {
    bad("time_limit = " + format_double(opt.time_limit) + " must be finite and >= 0 (0: no limit)");
  }
  if (!(opt.max_step >= 0.0) || std::isnan(opt.max_step)) bad("max_step = " + format_double(opt.max_step) + " must be >= 0");
  if (!(opt.initial_step >= 0.0) || !std::isfinite(opt.initial_step)) {
    bad("initial_step = " + format_double(opt.initial_step) + " must be finite and >= 0");
  }
  const int top = opt.method == Method::bdf ? 5 : opt.method == Method::adams ? 12 : 0;
  if (opt.max_order < 0 || opt.max_order > top) {
    bad("max_order = " + std::to_string(opt.max_order) + " must be in [0, " + std::to_string(top) + "] for this method");
  }
  if (opt.stop_time && (!std::isfinite(*opt.stop_time) || *opt.stop_time < times.back())) {
    bad("stop_time = " + format_double(*opt.stop_time) + " must be finite and not before the last output time " +
        format_double(times.back()));
  }
  for (double b : opt.breakpoints) {
    if (!std::isfinite(b)) bad("breakpoint " + format_double(b) + " is not finite");
  }
}

namespace {

double seconds_now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

}  // namespace

int first_non_finite_slow(const double* d, int n) {
  for (int i = 0; i < n; ++i) {
    if (!std::isfinite(d[i])) return i;
  }
  return -1;
}

void throw_simulation_error(const char* how, const std::string& flag, const std::string& why, double t,
                            Trajectory& partial) {
  const auto n = static_cast<Eigen::Index>(partial.t.size());
  partial.x.conservativeResize(Eigen::NoChange, n);
  partial.u.conservativeResize(Eigen::NoChange, n);
  throw SimulationError("simulate: " + std::string(how) + " at t = " + format_double(t) + " with " + flag +
                            (why.empty() ? "" : ": " + why),
                        flag, t, std::move(partial));
}

void throw_not_finite(const char* how, const char* flag, const char* what, double t, const double* v, int n,
                      const double* x, int nx, double t_reached, Trajectory& partial) {
  throw_simulation_error(how, flag, not_finite_message(what, t, v, n, x, nx), t_reached, partial);
}

std::string not_finite_message(const char* what, double t, const double* v, int n, const double* x, int nx) {
  const std::string name = what;
  std::string s = "the " + name + " is not finite at t = " + format_double(t) + ": " +
                  (name == "state" ? "x" : name == "input" ? "u" : name) + " = " + format_values(v, n);
  if (x) s += " at x = " + format_values(x, nx);
  return s;
}

RunBudget::RunBudget(const SimulationOptions& opt, double t_start, double t_end)
    : opt_(&opt), t_start_(t_start), t_end_(t_end),
      max_evals_(opt.max_rhs_evals > 0 ? opt.max_rhs_evals : std::numeric_limits<long>::max()),
      started_(seconds_now()) {}

bool RunBudget::slow_tick(double t) {
  if (reason_) return false;
  if (!(std::abs(t) <= std::numeric_limits<double>::max())) {
    reason_ = {"TIME_NOT_FINITE", "the integrator's time became " + format_double(t) + " (the step size overflowed)"};
    return false;
  }
  if (evals_ > max_evals_) {
    reason_ = {"MAX_RHS_EVALS", "the run's limit of " + std::to_string(opt_->max_rhs_evals) +
                                    " evaluations of f and the event functions (max_rhs_evals) is spent"};
    return false;
  }
  const double elapsed = seconds_now() - started_;
  if (opt_->time_limit > 0.0 && elapsed > opt_->time_limit) {
    reason_ = {"TIME_LIMIT", "the run's wall-clock limit of " + format_double(opt_->time_limit) +
                                 " s (time_limit) is spent"};
    return false;
  }
  if (opt_->progress && !opt_->progress(SimulationProgress{t, t_start_, t_end_, evals_, elapsed})) {
    reason_ = {"CANCELLED", "cancelled by the progress callback"};
    return false;
  }
  return true;
}

Integrator::Integrator() : impl_(std::make_unique<Impl>()) {}
Integrator::~Integrator() = default;
Integrator::Integrator(Integrator&&) noexcept = default;
Integrator& Integrator::operator=(Integrator&&) noexcept = default;

Trajectory Integrator::run(const OdeSystem& sys, const double* x0, const std::vector<double>& times,
                           const SimulationOptions& opt) {
  validate_system(sys, opt);
  validate_simulation(sys.nx, x0, times, opt);
  Impl& im = *impl_;
  const double t0 = times.front();

  if (im.nx != sys.nx || im.method != opt.method || im.nevents != sys.event_directions.size() ||
      im.max_order != opt.max_order || !im.mem) {
    im.build(sys, opt, t0);
  }
  std::copy(x0, x0 + sys.nx, N_VGetArrayPointer(im.y.get()));
  im.check(CVodeReInit(im.mem.get(), t0, im.y.get()), "CVodeReInit");
  RunBudget budget(opt, t0, times.back());
  im.sys = &sys;
  im.budget = &budget;
  im.u.assign(static_cast<std::size_t>(sys.nu), 0.0);
  im.error = nullptr;
  im.stop = {};
  im.message.clear();
  im.non_finite_f.clear();

  // Options (they persist in the CVODE memory, so every run sets all of them).
  void* mem = im.mem.get();
  if (opt.atol_per_state.empty()) {
    im.check(CVodeSStolerances(mem, opt.rtol, opt.atol), "CVodeSStolerances");
  } else {
    Owner<N_Vector, VectorDeleter> atol(N_VNew_Serial(sys.nx, im.ctx.get()));
    if (!atol) throw std::runtime_error("simulate: N_VNew_Serial failed");
    std::copy(opt.atol_per_state.begin(), opt.atol_per_state.end(), N_VGetArrayPointer(atol.get()));
    im.check(CVodeSVtolerances(mem, opt.rtol, atol.get()), "CVodeSVtolerances");  // CVODE keeps a copy
  }
  im.check(CVodeSetMaxStep(mem, opt.max_step), "CVodeSetMaxStep");
  im.check(CVodeSetInitStep(mem, opt.initial_step), "CVodeSetInitStep");
  std::vector<int> directions;
  for (Direction d : sys.event_directions) directions.push_back(static_cast<int>(d));
  if (!directions.empty()) im.check(CVodeSetRootDirection(mem, directions.data()), "CVodeSetRootDirection");

  // Breakpoints strictly inside (t0, last output time], then the stop time.
  const std::vector<double> breaks = segment_breaks(opt.breakpoints, times);
  const double final_stop = opt.stop_time ? *opt.stop_time : HUGE_VAL;
  std::size_t next_break = 0;
  const auto segment_end = [&] { return next_break < breaks.size() ? breaks[next_break] : final_stop; };
  im.set_segment(segment_end());

  Trajectory tr;
  tr.t.reserve(times.size());
  tr.x.resize(sys.nx, static_cast<Eigen::Index>(times.size()));
  tr.u.resize(sys.nu, static_cast<Eigen::Index>(times.size()));
  double t_reached = t0;  // the last time with a finite state
  const auto finish = [&] {
    im.add_stats(tr.stats);
    const auto n = static_cast<Eigen::Index>(tr.t.size());
    tr.x.conservativeResize(Eigen::NoChange, n);
    tr.u.conservativeResize(Eigen::NoChange, n);
    im.sys = nullptr;
    im.budget = nullptr;
  };
  const auto stop_with = [&](const std::string& flag, const std::string& why) {
    finish();
    throw_simulation_error("stopped", flag, why, t_reached, tr);
  };
  const auto fail = [&](int flag, double t) {
    if (std::isfinite(t)) t_reached = std::max(t_reached, t);
    if (im.error) {
      finish();
      std::rethrow_exception(im.error);  // the user's exception, unchanged
    }
    if (im.stop) stop_with(im.stop.flag, im.stop.message);
    std::string why = im.message;
    if (!im.non_finite_f.empty()) why += (why.empty() ? "" : "; ") + im.non_finite_f;
    finish();
    throw_simulation_error("CVODE failed", flag_name(flag), why, t_reached, tr);
  };
  // The state CVODE returned at t: finite, or the run stops (the state overflowed).
  const auto require_finite_state = [&](double t, const double* x) {
    const int bad = first_non_finite(x, sys.nx);
    if (bad >= 0 || !std::isfinite(t)) {
      stop_with("STATE_NOT_FINITE", not_finite_message("state", t, x, sys.nx));
    }
    t_reached = t;
  };
  const auto record = [&](double t, const double* x) {
    require_finite_state(t, x);
    const auto k = static_cast<Eigen::Index>(tr.t.size());
    double* u = tr.u.col(k).data();
    sys.input(sys.context, t, x, u);
    if (first_non_finite(u, sys.nu) >= 0) {
      stop_with("INPUT_NOT_FINITE", not_finite_message("input", t, u, sys.nu));
    }
    tr.t.push_back(t);
    std::copy(x, x + sys.nx, tr.x.col(k).data());
  };
  // The run's step limit: CVODE counts steps per call, so each call gets what is left of it.
  const long total_limit = opt.max_total_steps > 0 ? opt.max_total_steps : std::numeric_limits<long>::max();
  const auto steps_so_far = [&] {
    long v = 0;
    CVodeGetNumSteps(mem, &v);
    return tr.stats.steps + v;  // tr.stats holds the segments before the last re-initialisation
  };

  double* y = N_VGetArrayPointer(im.y.get());
  record(t0, y);
  std::vector<int> found(directions.size());
  // Targets: every output time, and every breakpoint on the way.
  for (std::size_t k = 1; k < times.size();) {
    const bool at_break = next_break < breaks.size() && breaks[next_break] <= times[k];
    const double target = at_break ? breaks[next_break] : times[k];
    double t = 0.0;
    while (true) {
      const long left = total_limit - steps_so_far();
      if (left <= 0) {
        stop_with("MAX_TOTAL_STEPS", "the run's limit of " + std::to_string(opt.max_total_steps) +
                                         " steps (max_total_steps) is spent");
      }
      const bool total_binds = left < opt.max_steps;
      im.check(CVodeSetMaxNumSteps(mem, total_binds ? left : opt.max_steps), "CVodeSetMaxNumSteps");
      const int flag = CVode(mem, target, im.y.get(), &t, CV_NORMAL);
      if (flag == CV_TOO_MUCH_WORK && total_binds && !im.error && !im.stop) {
        if (std::isfinite(t)) t_reached = std::max(t_reached, t);
        stop_with("MAX_TOTAL_STEPS", "the run's limit of " + std::to_string(opt.max_total_steps) +
                                         " steps (max_total_steps) is spent");
      }
      if (flag < 0) fail(flag, t);
      if (flag == CV_ROOT_RETURN) {
        require_finite_state(t, y);
        im.check(CVodeGetRootInfo(mem, found.data()), "CVodeGetRootInfo");
        bool stop = false;
        for (std::size_t e = 0; e < found.size(); ++e) {
          if (found[e] == 0) continue;
          tr.events.push_back({e, t, Eigen::Map<const Eigen::VectorXd>(y, sys.nx), found[e]});
          stop = stop || sys.event_actions[e] == EventAction::stop;
        }
        if (stop) {
          tr.stopped_by_event = true;
          finish();
          return tr;
        }
        continue;
      }
      break;  // CV_SUCCESS or CV_TSTOP_RETURN: t == target
    }
    if (target == times[k]) {
      record(times[k], y);
      ++k;
    } else {
      require_finite_state(target, y);
    }
    if (at_break) {
      im.add_stats(tr.stats);
      im.check(CVodeReInit(mem, target, im.y.get()), "CVodeReInit");
      ++tr.stats.restarts;
      ++next_break;
      im.set_segment(segment_end());
    }
  }
  finish();
  return tr;
}

}  // namespace plantkit::detail

namespace plantkit {

std::vector<double> detail::segment_breaks(const std::vector<double>& breakpoints, const std::vector<double>& times) {
  const double t0 = times.front(), t_last = times.back();
  const auto close = [](double a, double b) {
    return std::abs(a - b) <= 8.0 * std::numeric_limits<double>::epsilon() * std::max(std::abs(a), std::abs(b));
  };
  std::vector<double> breaks;
  for (double b : breakpoints) {
    // Onto the nearest output time when within rounding of it.
    const auto it = std::lower_bound(times.begin(), times.end(), b);
    if (it != times.end() && close(*it, b)) b = *it;
    else if (it != times.begin() && close(*(it - 1), b)) b = *(it - 1);
    if (b > t0 && b <= t_last) breaks.push_back(b);
  }
  std::sort(breaks.begin(), breaks.end());
  std::vector<double> out;
  for (double b : breaks) {
    if (out.empty() ? !close(b, t0) : !close(b, out.back())) out.push_back(b);
  }
  return out;
}

std::vector<double> output_times(double t0, double t_end, double dt) {
  if (!std::isfinite(t0) || !std::isfinite(t_end) || !(t_end > t0)) {
    throw std::invalid_argument("output_times: need finite t0 < t_end, got t0 = " + format_double(t0) +
                                ", t_end = " + format_double(t_end));
  }
  if (!(dt > 0.0) || !std::isfinite(dt)) {
    throw std::invalid_argument("output_times: dt = " + format_double(dt) + " must be finite and > 0");
  }
  const double n = std::floor((t_end - t0) / dt * (1.0 + 1e-12));
  if (n > 1e7) throw std::invalid_argument("output_times: more than 10^7 output times; use a larger dt");
  std::vector<double> t;
  t.reserve(static_cast<std::size_t>(n) + 2);
  for (long k = 0; k <= static_cast<long>(n); ++k) t.push_back(t0 + static_cast<double>(k) * dt);
  if (t_end - t.back() > 1e-9 * dt) t.push_back(t_end);
  else t.back() = t_end;  // absorb rounding: the last time is t_end exactly
  for (std::size_t k = 1; k < t.size(); ++k) {
    if (!(t[k] > t[k - 1])) {
      throw std::invalid_argument("output_times: dt = " + format_double(dt) + " is below the spacing of doubles near t = " +
                                  format_double(t[k]) + ": the output times would repeat");
    }
  }
  return t;
}

}  // namespace plantkit
