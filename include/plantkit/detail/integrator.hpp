#pragma once
// The integrators' common ground, not API: the type-erased system every method integrates, the
// checks and output times every method shares (src/simulation.cpp), the segments between
// breakpoints with the input clamp, the trajectory recorder with its non-finite probe, and the
// CVODES integrator (src/cvode_integrator.cpp, the only file that includes SUNDIALS headers).

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <utility>
#include <functional>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "plantkit/simulation.hpp"

namespace plantkit::detail {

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
    if (--left_ <= 0 || !(std::abs(t) <= std::numeric_limits<double>::max())) [[unlikely]] return slow_tick(t);
    return true;
  }
  /// tick(t) for a method whose times are finite by construction (an explicit method's stages lie
  /// within a step that ends at or before a finite output time): one decrement and its branch.
  bool tick_at_finite_time(double t) {
    if (--left_ <= 0) [[unlikely]] return slow_tick(t);
    return true;
  }
  long evals() const { return check_at_ - left_; }
  const StopReason& reason() const { return reason_; }

 private:
  bool slow_tick(double t);

  const SimulationOptions* opt_;
  double t_start_, t_end_;
  long max_evals_;
  long check_at_;  // the next count at which slow_tick runs: a multiple of 4096, or max_evals_ + 1
  long left_;      // check_at_ minus the evaluations counted so far: a countdown, so that a tick is one decrement
  bool timed_;      // a time limit or a progress callback: the clock is read (at the start and every 4096 evaluations)
  double started_;  // steady clock, seconds (0 when not timed_)
  StopReason reason_;
};

int first_non_finite_slow(const double* d, int n);

/// Index of the first entry of d[0..n) that is not finite, or -1.
inline int first_non_finite(const double* d, int n) {
  // s - s is 0 for a finite sum s and NaN for an infinite or NaN one: one test for the whole vector
  // in the common case; the exact scan runs only when the sum is not finite (a non-finite entry,
  // or finite ones whose sum overflows).
  double sum = 0.0;
  for (int i = 0; i < n; ++i) sum += d[i];
  return sum - sum == 0.0 ? -1 : first_non_finite_slow(d, n);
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
/// finite and > 0, step options >= 0, max_order within the method's, stop time not before the end;
/// and what the method supports (decided here only): dopri5 needs Boost.Odeint, and takes no
/// events and no per-state absolute tolerances.
/// @throws std::invalid_argument naming the argument.
void validate_simulation(int nx, const double* x0, const std::vector<double>& times, const SimulationOptions& opt,
                         std::size_t n_events);

/// The segments of a run between its breakpoints (segment_breaks), as every method walks them,
/// and the input clamp: inside a segment the input is evaluated at t, and at the segment's very
/// end at the largest double below it, so that the step that lands on a breakpoint still sees
/// the input from before it. The last segment ends at `final_end` (HUGE_VAL: open).
class Segments {
 public:
  Segments(const std::vector<double>& breakpoints, const std::vector<double>& times, double final_end)
      : breaks_(segment_breaks(breakpoints, times)), final_end_(final_end) {
    enter(0);
  }
  /// The breakpoint that ends segment i, or final_end for the last.
  double end_of(std::size_t i) const { return i < breaks_.size() ? breaks_[i] : final_end_; }
  std::size_t count() const { return breaks_.size() + 1; }
  std::size_t current() const { return current_; }
  /// True if the current segment ends at a breakpoint (not at the final end).
  bool ends_at_break() const { return current_ < breaks_.size(); }
  double end() const { return end_; }
  void enter(std::size_t i) {
    current_ = i;
    end_ = end_of(i);
    before_end_ = std::nextafter(end_, -HUGE_VAL);
  }
  double input_time(double t) const { return t < end_ ? t : before_end_; }

 private:
  std::vector<double> breaks_;
  double final_end_;
  std::size_t current_ = 0;
  double end_ = HUGE_VAL, before_end_ = HUGE_VAL;
};

/// The trajectory of a run, recorded the same way by every method: at each output time the state
/// and the input there (right-continuous at a breakpoint), both checked finite; the last time
/// with a finite state; and the end of a run that cannot go on (SimulationError with the
/// trajectory recorded so far). Every method records the output times in order, so the times of
/// the trajectory are the first n of them, copied once when the run ends rather than one by one.
class Recorder {
 public:
  Recorder(int nx, int nu, const std::vector<double>& times) : nx_(nx), nu_(nu), times_(&times) {
    tr_.x.resize(nx, static_cast<Eigen::Index>(times.size()));
    tr_.u.resize(nu, static_cast<Eigen::Index>(times.size()));
  }
  /// Where the input at the next output time is to be written before record().
  double* next_input() { return tr_.u.col(static_cast<Eigen::Index>(n_)).data(); }
  /// A state the method reached at t: finite, or the run stops with STATE_NOT_FINITE (at the
  /// time reached: the later of the last noted and the last recorded).
  void reach(double t, const double* x) {
    if (first_non_finite(x, nx_) >= 0 || !std::isfinite(t)) [[unlikely]] {
      finish();
      if (!tr_.t.empty() && tr_.t.back() > t_reached_) t_reached_ = tr_.t.back();
      throw_not_finite("stopped", "STATE_NOT_FINITE", "state", t, x, nx_, nullptr, 0, t_reached_, tr_);
    }
    t_reached_ = t;
  }
  /// Records the state x at the next output time t, already checked by reach(t, x) (before the
  /// input is evaluated there), with the input written to next_input().
  void record(double t, const double* x) {
    const auto k = static_cast<Eigen::Index>(n_);
    const double* u = tr_.u.col(k).data();
    if (first_non_finite(u, nu_) >= 0) [[unlikely]] {
      finish();
      throw_not_finite("stopped", "INPUT_NOT_FINITE", "input", t, u, nu_, nullptr, 0, t_reached_, tr_);
    }
    ++n_;
    std::copy(x, x + nx_, tr_.x.col(k).data());
  }
  /// Counts the next output time as recorded: the method has written (and checked) its state and
  /// input into the next columns of trajectory().x and .u itself.
  void recorded() { ++n_; }
  /// Notes a time reached without a state to check (a failed call's last time), if finite.
  void reached_at_least(double t) {
    if (std::isfinite(t) && t > t_reached_) t_reached_ = t;
  }
  /// Notes a finite time t >= t_reached() whose state the method has already checked finite.
  void reached(double t) { t_reached_ = t; }
  /// Ends the run on a value that is not finite: throw_not_finite(how, flag, what, t, v, n, x, nx)
  /// with the trajectory recorded so far.
  [[noreturn]] void fail_not_finite(const char* how, const char* flag, const char* what, double t, const double* v, int n,
                                    const double* x, int nx) {
    finish();
    throw_not_finite(how, flag, what, t, v, n, x, nx, t_reached_, tr_);
  }
  double t_reached() const { return t_reached_; }
  void start_at(double t0) { t_reached_ = t0; }
  SimulationStats& stats() { return tr_.stats; }
  Trajectory& trajectory() { return tr_; }
  /// Ends the run: SimulationError "simulate: <how> at t = <t reached> with <flag>: <why>".
  [[noreturn]] void fail(const char* how, const std::string& flag, const std::string& why) {
    finish();
    throw_simulation_error(how, flag, why, t_reached_, tr_);
  }
  /// Called once before the trajectory is handed out, returned or thrown: a method that counts
  /// its statistics elsewhere (CVODE) adds them to stats() here.
  void on_finish(void (*fn)(void* context, SimulationStats& stats), void* context) {
    finish_ = fn;
    finish_context_ = context;
  }
  /// The trajectory, trimmed to the times recorded.
  Trajectory take() {
    finish();
    const auto n = static_cast<Eigen::Index>(n_);
    tr_.x.conservativeResize(Eigen::NoChange, n);
    tr_.u.conservativeResize(Eigen::NoChange, n);
    return std::move(tr_);
  }

 private:
  void finish() {
    tr_.t.assign(times_->begin(), times_->begin() + static_cast<std::ptrdiff_t>(n_));
    if (finish_) finish_(finish_context_, tr_.stats);
    finish_ = nullptr;
  }

  int nx_, nu_;
  const std::vector<double>* times_;
  std::size_t n_ = 0;  // the output times recorded
  Trajectory tr_;
  double t_reached_ = 0.0;
  void (*finish_)(void*, SimulationStats&) = nullptr;
  void* finish_context_ = nullptr;
};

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

/// One sample of x' = f(x, u) with u held, for a discretised plant: the plant's f and its
/// analytic Jacobians as plain functions (dfdx and dfdu column-major, nx x nx and nx x nu).
struct SampleSystem {
  int nx = 0;
  int nu = 0;
  void* context = nullptr;
  void (*rhs)(void* context, const double* x, const double* u, double* xdot) = nullptr;
  void (*jacobians)(void* context, const double* x, const double* u, double* dfdx, double* dfdu) = nullptr;
};

/// Integrates one sample, x(Ts) from x(0) = x0 with u held, and optionally its forward
/// sensitivities S = [dx(Ts)/dx0, dx(Ts)/du] (nx x (nx + nu), column-major) by CVODES: BDF with
/// the dense solver and the analytic dfdx, the sensitivity equations S' = dfdx S + [0, dfdu]
/// with S(0) = [I, 0] solved by the staggered corrector, and the sensitivities in the error test
/// (so they are as accurate as the state). Keeps its CVODES memory between calls. A copy starts
/// with memory of its own (none is shared).
class SampleIntegrator {
 public:
  SampleIntegrator();
  ~SampleIntegrator();
  SampleIntegrator(const SampleIntegrator&);
  SampleIntegrator& operator=(const SampleIntegrator&);
  SampleIntegrator(SampleIntegrator&&) noexcept;
  SampleIntegrator& operator=(SampleIntegrator&&) noexcept;

  /// @param S nullptr for the state alone.
  /// @throws std::invalid_argument for bad options, Ts or a non-finite x0 or u;
  ///         SimulationError when CVODES fails, a limit of the options is spent or the result
  ///         is not finite; whatever the plant throws, unchanged.
  void step(const SampleSystem& sys, const double* x0, const double* u, double Ts, const SimulationOptions& opt,
            double* x1, double* S, SimulationStats* stats = nullptr);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace plantkit::detail
