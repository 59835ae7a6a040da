#pragma once
/// @file
/// The non-template front of the CVODE integrator: options, statistics, trajectories, events and
/// errors, and the type-erased system it integrates. No SUNDIALS header or type appears here;
/// src/integrator.cpp is the only file that includes <cvode/...>.

#include <cstddef>
#include <cmath>
#include <exception>
#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace plantkit {

/// Integration method.
enum class Method {
  bdf,    ///< CVODE BDF (orders 1-5), Newton iteration with the dense solver and the plant's dfdx: stiff or not
  adams,  ///< CVODE Adams-Moulton (orders 1-12), fixed-point iteration: non-stiff problems
  /// Dormand-Prince 5(4) with dense output (Boost.Odeint), explicit: small non-stiff plants.
  /// Present when plantkit was built with Boost (PLANTKIT_HAS_ODEINT); refuses events.
  dopri5,
};

/// Where a running simulation is, for SimulationOptions::progress.
struct SimulationProgress {
  double t = 0.0;          ///< time the integrator has reached (about: the latest evaluation of f)
  double t_start = 0.0;    ///< first output time
  double t_end = 0.0;      ///< last output time
  long rhs_evals = 0;      ///< evaluations of f so far
  double elapsed = 0.0;    ///< wall-clock seconds since the run started
};

/// Options of simulate(). Tolerances follow CVODE: the local error in x_i is kept below
/// rtol |x_i| + atol_i.
struct SimulationOptions {
  Method method = Method::bdf;
  double rtol = 1e-8;                ///< relative tolerance, > 0
  double atol = 1e-10;               ///< absolute tolerance for every state, > 0
  std::vector<double> atol_per_state;  ///< if not empty: one absolute tolerance per state, each > 0
  long max_steps = 100000;           ///< steps (accepted or rejected) allowed between two output times
  /// Limits over the whole run, so that every call returns (SimulationError when one is spent;
  /// 0 = no limit). The defaults bound a run to seconds or minutes of work for small plants.
  long max_total_steps = 10'000'000;   ///< steps over the whole run, across output times and restarts
  long max_rhs_evals = 100'000'000;    ///< evaluations of f and of the event functions over the whole run (rejected steps count)
  double time_limit = 0.0;             ///< wall-clock seconds for the run; 0 = none
  /// Called about every 4096 evaluations of f with where the run is; returning false cancels it
  /// (SimulationError "CANCELLED"). Empty: no calls.
  std::function<bool(const SimulationProgress&)> progress;
  double max_step = 0.0;             ///< largest step; 0 = no limit
  double initial_step = 0.0;         ///< first step; 0 = CVODE's estimate
  int max_order = 0;                 ///< largest method order; 0 = the method's (5 BDF, 12 Adams)
  /// The integrator never steps beyond this time (CVodeSetStopTime); output times after it are
  /// refused. Unset: CVODE may step past the last output time and interpolate back.
  std::optional<double> stop_time;
  /// Times where the input is discontinuous, in addition to those the input names itself: the
  /// integration stops exactly there and restarts, so that no step jumps across a discontinuity.
  std::vector<double> breakpoints;
};

/// Counters of one simulation, summed over its restarts.
struct SimulationStats {
  long steps = 0;                           ///< internal steps taken
  long rhs_evals = 0;                       ///< evaluations of f (including those for root finding)
  long jac_evals = 0;                       ///< evaluations of dfdx (BDF)
  long error_test_failures = 0;             ///< steps rejected by the local error test
  long nonlinear_iterations = 0;            ///< Newton or fixed-point iterations
  long nonlinear_convergence_failures = 0;  ///< steps whose nonlinear iteration failed to converge
  long root_evals = 0;                      ///< evaluations of the event functions
  int restarts = 0;                         ///< re-initialisations at input breakpoints
};

/// Which sign changes of an event function count.
enum class Direction {
  both = 0,      ///< any zero crossing
  rising = 1,    ///< from negative to positive
  falling = -1,  ///< from positive to negative
};

/// What happens when an event fires.
enum class EventAction {
  stop,    ///< end the simulation at the event
  record,  ///< note it and go on
};

/// An event that fired: which one, when, and the state then.
struct EventRecord {
  std::size_t index;  ///< position in the list of events given to simulate()
  double t;           ///< time of the zero crossing (CVODE's root finding, to about 100 eps (|t| + |h|))
  Eigen::VectorXd x;  ///< state at that time
  int direction;      ///< +1 rising, -1 falling
};

/// A simulation's result: one column of x and u per output time.
struct Trajectory {
  std::vector<double> t;   ///< output times reached
  Eigen::MatrixXd x;       ///< nx x t.size(): x.col(k) is the state at t[k]
  Eigen::MatrixXd u;       ///< nu x t.size(): the input at t[k] (right-continuous at breakpoints)
  SimulationStats stats;
  std::vector<EventRecord> events;  ///< every event that fired, in time order
  bool stopped_by_event = false;    ///< true if an EventAction::stop event ended it before the last output time
};

/// A simulation that could not go on. what() names the flag and the time reached; trajectory()
/// holds what was computed up to then (every entry finite). The flags:
/// - CVODE's own (CV_TOO_MUCH_WORK: max_steps spent between two output times, CV_TOO_MUCH_ACC,
///   CV_CONV_FAILURE, ...) and Dormand-Prince's (DOPRI5_TOO_MUCH_WORK, DOPRI5_STEP_TOO_SMALL,
///   DOPRI5_RHS_NOT_FINITE);
/// - the whole-run limits: MAX_TOTAL_STEPS, MAX_RHS_EVALS, TIME_LIMIT, CANCELLED (progress
///   returned false);
/// - results that are not finite: STATE_NOT_FINITE (the state overflowed), INPUT_NOT_FINITE (the
///   input gave Inf or NaN at a finite state), TIME_NOT_FINITE (the step size overflowed),
///   EVENT_NOT_FINITE (an event function gave Inf or NaN).
class SimulationError : public std::runtime_error {
 public:
  SimulationError(const std::string& what, std::string flag, double t, Trajectory partial)
      : std::runtime_error(what), flag_(std::move(flag)), t_(t), partial_(std::move(partial)) {}
  const std::string& flag() const { return flag_; }  ///< e.g. "CV_TOO_MUCH_WORK", "MAX_RHS_EVALS"
  double time() const { return t_; }                 ///< the last finite time the integrator reached
  const Trajectory& trajectory() const { return partial_; }

 private:
  std::string flag_;
  double t_;
  Trajectory partial_;
};

namespace detail {

/// The breakpoints of a run through `times`, as every method takes them: those in
/// (t0, t_last], sorted, without repeats, each within a few units of rounding of an output time
/// (or of the one before it) moved onto it, so that no integration segment is shorter than the
/// integrator can resolve (CVODE refuses a target within rounding of its start).
std::vector<double> segment_breaks(const std::vector<double>& breakpoints, const std::vector<double>& times);

/// The system as the integrator sees it: plain functions on double arrays and a context. The
/// integrator evaluates the input first (u = input(t, x)) and checks it, then f(x, u).
/// The functions may throw: the integrator catches at the C boundary, calls no user function
/// again, and rethrows after CVODE returns. `jac` writes the column-major nx x nx Jacobian of
/// x' = f(x, input(t, x)) with respect to x: df/dx, plus df/du du/dx when the input declares
/// its state Jacobian (a state feedback), so that BDF's Newton iteration sees the closed loop.
struct OdeSystem {
  int nx = 0;
  int nu = 0;
  void* context = nullptr;
  void (*input)(void* context, double t, const double* x, double* u) = nullptr;
  void (*rhs)(void* context, const double* x, const double* u, double* xdot) = nullptr;
  void (*jac)(void* context, double t, const double* x, const double* u, double* dfdx) = nullptr;
  /// Events: g_i(t, x) for i < events.size().
  void (*events)(void* context, double t, const double* x, double* g) = nullptr;
  std::vector<Direction> event_directions;
  std::vector<EventAction> event_actions;
  std::vector<std::string> event_names;  ///< for messages
};

/// Why plantkit (not the method) stopped a run: a flag such as "MAX_RHS_EVALS" and a sentence.
struct StopReason {
  std::string flag;
  std::string message;
  explicit operator bool() const { return !flag.empty(); }
};

/// The whole-run limits of SimulationOptions that every method shares (evaluations of f, wall
/// clock, a time that is not finite, progress and cancellation), counted at every evaluation of f.
class RunBudget {
 public:
  RunBudget(const SimulationOptions& opt, double t_start, double t_end);
  /// Counts one evaluation of f at time t: true while the run may go on. Cheap: the clock and the
  /// progress callback are consulted every 4096 evaluations only.
  bool tick(double t) {
    ++evals_;
    if (evals_ > max_evals_ || (evals_ & 4095) == 0 || !(std::abs(t) <= std::numeric_limits<double>::max())) {
      return slow_tick(t);
    }
    return true;
  }
  const StopReason& reason() const { return reason_; }

 private:
  bool slow_tick(double t);

  const SimulationOptions* opt_;
  double t_start_, t_end_;
  long evals_ = 0;
  long max_evals_;
  double started_;  // steady clock, seconds
  StopReason reason_;
};

int first_non_finite_slow(const double* d, int n);

/// Index of the first entry of d[0..n) that is not finite, or -1.
inline int first_non_finite(const double* d, int n) {
  // x * 0 is 0 for finite x and NaN for NaN or Inf: one test for the whole vector in the common case.
  double probe = 0.0;
  for (int i = 0; i < n; ++i) probe += d[i] * 0.0;
  return probe == 0.0 ? -1 : first_non_finite_slow(d, n);
}

/// Ends a run: trims `partial` to its recorded times and throws SimulationError with the message
/// "simulate: <how> at t = <t> with <flag>: <why>" (how: "stopped", "CVODE failed", ...).
[[noreturn, gnu::cold]] void throw_simulation_error(const char* how, const std::string& flag, const std::string& why,
                                                    double t, Trajectory& partial);

/// The same for a value that is not finite: the message is not_finite_message(what, t, v, n, x, nx).
/// Out of line and cold, so that the callers' hot paths stay small.
[[noreturn, gnu::cold, gnu::noinline]] void throw_not_finite(const char* how, const char* flag, const char* what, double t,
                                                             const double* v, int n, const double* x, int nx,
                                                             double t_reached, Trajectory& partial);

/// "the input is not finite at t = 0.5: u = [nan]" (and " at x = [...]" when x is given).
[[gnu::cold]] std::string not_finite_message(const char* what, double t, const double* v, int n,
                                             const double* x = nullptr, int nx = 0);

/// Checks what every method needs: x0 finite, times finite and strictly increasing, tolerances
/// finite and > 0, step options >= 0, max_order within the method's, stop time not before the end.
/// @throws std::invalid_argument naming the argument.
void validate_simulation(int nx, const double* x0, const std::vector<double>& times, const SimulationOptions& opt);

/// Owns every SUNDIALS object of one simulation setup and re-initialises it for each run
/// (CVodeReInit), so that many runs share one allocation.
class Integrator {
 public:
  Integrator();
  ~Integrator();
  Integrator(const Integrator&) = delete;
  Integrator& operator=(const Integrator&) = delete;
  Integrator(Integrator&&) noexcept;
  Integrator& operator=(Integrator&&) noexcept;

  /// Integrates `sys` from x0 at times[0] through every output time.
  /// @throws std::invalid_argument for bad options, times, breakpoints or x0;
  ///         SimulationError for a CVODE failure; any exception thrown by sys' functions, unchanged.
  Trajectory run(const OdeSystem& sys, const double* x0, const std::vector<double>& times,
                 const SimulationOptions& opt);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace detail
}  // namespace plantkit
