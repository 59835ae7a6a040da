#pragma once
/// @file
/// What users of the simulation layer use, whatever the method: Method, SimulationOptions,
/// statistics, events, Trajectory and SimulationError. The integrators themselves are behind
/// detail/integrator.hpp (the type-erased system, CVODES in src/cvode_integrator.cpp, Dormand-Prince
/// in detail/dopri5.hpp); simulate.hpp is the template front for plants.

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

#include "plantkit/config.hpp"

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
///   CV_CONV_FAILURE, ...), STEP_UNDERFLOW (CVODE's step size underflowed to 0), and
///   Dormand-Prince's (DOPRI5_TOO_MUCH_WORK, DOPRI5_STEP_TOO_SMALL, DOPRI5_RHS_NOT_FINITE);
/// - the whole-run limits: MAX_TOTAL_STEPS, MAX_RHS_EVALS, TIME_LIMIT, CANCELLED (progress
///   returned false);
/// - results that are not finite: STATE_NOT_FINITE (the state overflowed), INPUT_NOT_FINITE (the
///   input gave Inf or NaN at a finite state), TIME_NOT_FINITE (the step size overflowed),
///   EVENT_NOT_FINITE (an event function gave Inf or NaN), SENSITIVITY_NOT_FINITE (discretize).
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

/// Output times t0, t0 + dt, ..., up to and including t_end (t_end is the last even when it is
/// not a multiple of dt). @throws std::invalid_argument unless dt > 0 and t_end > t0, finite.
std::vector<double> output_times(double t0, double t_end, double dt);

}  // namespace plantkit
