#pragma once
/// @file
/// The non-template front of the CVODE integrator: options, statistics, trajectories, events and
/// errors, and the type-erased system it integrates. No SUNDIALS header or type appears here;
/// src/integrator.cpp is the only file that includes <cvode/...>.

#include <cstddef>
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

/// Options of simulate(). Tolerances follow CVODE: the local error in x_i is kept below
/// rtol |x_i| + atol_i.
struct SimulationOptions {
  Method method = Method::bdf;
  double rtol = 1e-8;                ///< relative tolerance, > 0
  double atol = 1e-10;               ///< absolute tolerance for every state, > 0
  std::vector<double> atol_per_state;  ///< if not empty: one absolute tolerance per state, each > 0
  long max_steps = 100000;           ///< steps allowed between two output times (CVodeSetMaxNumSteps)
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

/// A numerical failure of the integrator. what() names CVODE's flag and the time reached;
/// trajectory() holds what was computed up to then.
class SimulationError : public std::runtime_error {
 public:
  SimulationError(const std::string& what, std::string flag, double t, Trajectory partial)
      : std::runtime_error(what), flag_(std::move(flag)), t_(t), partial_(std::move(partial)) {}
  const std::string& flag() const { return flag_; }  ///< CVODE's flag name, e.g. "CV_TOO_MUCH_WORK"
  double time() const { return t_; }                 ///< the time the integrator reached
  const Trajectory& trajectory() const { return partial_; }

 private:
  std::string flag_;
  double t_;
  Trajectory partial_;
};

namespace detail {

/// The system as the integrator sees it: plain functions on double arrays and a context.
/// `rhs` and `jac` may throw: the integrator catches at the C boundary and rethrows after CVODE
/// returns. `jac` writes the column-major nx x nx matrix df/dx.
struct OdeSystem {
  int nx = 0;
  int nu = 0;
  void* context = nullptr;
  void (*rhs)(void* context, double t, const double* x, double* xdot) = nullptr;
  void (*jac)(void* context, double t, const double* x, double* dfdx) = nullptr;
  void (*input)(void* context, double t, const double* x, double* u) = nullptr;  ///< for recording u
  /// Events: g_i(t, x) for i < events.size().
  void (*events)(void* context, double t, const double* x, double* g) = nullptr;
  std::vector<Direction> event_directions;
  std::vector<EventAction> event_actions;
};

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
