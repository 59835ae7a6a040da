#pragma once
// Dormand-Prince 5(4) with dense output on the plant's fixed-size Eigen state, built on
// Boost.Odeint's runge_kutta_dopri5 and its controlled stepper. Included by simulate.hpp only when
// plantkit was configured with Boost (PLANTKIT_HAS_ODEINT). Not API: use Method::dopri5.

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include <boost/numeric/odeint.hpp>
#include <boost/numeric/odeint/external/eigen/eigen.hpp>

#include "plantkit/detail/checks.hpp"
#include "plantkit/detail/macros.hpp"
#include "plantkit/format.hpp"
#include "plantkit/detail/integrator.hpp"

namespace plantkit::detail {

// Odeint copies its steppers, whose fixed-size Eigen work vectors are uninitialised until the
// first step: GCC 12 reports the copy as a use of uninitialised storage (a false positive).
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif

// The rare ends of an evaluation of f, out of line and cold, so that the evaluation itself (which
// the stepper makes six times a step) stays small: a spent budget, and an input that is not
// finite at a finite state.
[[noreturn, gnu::cold, gnu::noinline]] inline void dopri5_out_of_budget(Recorder& rec, const RunBudget& budget) {
  rec.fail("stopped", budget.reason().flag, budget.reason().message);
}
[[gnu::cold, gnu::noinline]] inline void dopri5_check_input(Recorder& rec, double t, const double* u, int nu, const double* x,
                                                            int nx) {
  if (first_non_finite(u, nu) >= 0 && first_non_finite(x, nx) < 0) {
    rec.fail_not_finite("stopped", "INPUT_NOT_FINITE", "input", t, u, nu, x, nx);
  }
}

/// Integrates x' = f(x, input(t, x)) through `times` with breakpoints (f: (const State&, const
/// Input&) -> State; input: (double, const State&) -> Input), recording x and u at each output time.
/// The checks, limits, segments and recording are those of the CVODE path (detail/integrator.hpp).
/// With InputIsConstant (a ConstantInput), the input is screened once, when the run starts, and not again.
template <class State, class Input, bool InputIsConstant, class Rhs, class InputFn>
[[gnu::flatten]] Trajectory run_dopri5(const Rhs& f, const InputFn& input, const State& x0, const std::vector<double>& times,
                      const SimulationOptions& opt, std::size_t n_events) {
  namespace odeint = boost::numeric::odeint;
  using Stepper = odeint::runge_kutta_dopri5<State, double, State, double, odeint::vector_space_algebra>;
  const int nx = static_cast<int>(x0.size());
  const int nu = static_cast<int>(Input::RowsAtCompileTime);
  validate_simulation(nx, x0.data(), times, opt, n_events);

  const double t0 = times.front(), t_last = times.back();
  // The segments of the CVODE path; the last ends at the last output time (an explicit method
  // never steps past it).
  Segments segments(opt.breakpoints, times, t_last);
  Recorder rec(nx, nu, times);
  rec.start_at(t0);
  SimulationStats& stats = rec.stats();
  const auto fail = [&](const std::string& flag, const std::string& why) {
    rec.fail(flag.rfind("DOPRI5_", 0) == 0 ? "Dormand-Prince failed" : "stopped", flag, why);
  };
  // The outputs, written in order into the columns the Recorder reserved (one per output time).
  // The state is screened (it comes from finite states, but the dense output could overflow), then
  // the input there is evaluated and screened; the Recorder's exact checks, which name the entry,
  // run only when a screen fails.
  Trajectory& tr = rec.trajectory();
  double* x_slot = tr.x.data();
  double* u_slot = tr.u.data();
  const auto record = [&](double t, const State& x) PLANTKIT_ALWAYS_INLINE_LAMBDA {
    if (screen_fails(entry_sum(x))) [[unlikely]] rec.reach(t, x.data());
    const Input u = input(t, x);
    Eigen::Map<Input>{u_slot} = u;
    if (!InputIsConstant && screen_fails(entry_sum(u))) [[unlikely]] {
      rec.reached(t);
      rec.record(t, x.data());
    } else {
      Eigen::Map<State>{x_slot} = x;
      rec.recorded();
    }
    x_slot += nx;
    u_slot += nu;
  };

  // Every evaluation of f counts towards the run's budget, which is also the statistics' count. A
  // stage's time lies within its step, which ends at or before a finite output time.
  RunBudget budget(opt, t0, t_last);
  rec.on_finish([](void* b, SimulationStats& st) { st.rhs_evals = static_cast<const RunBudget*>(b)->evals(); }, &budget);
  const auto system = [&](const State& x, State& dxdt, double t) PLANTKIT_ALWAYS_INLINE_LAMBDA {
    if (!budget.tick_at_finite_time(t)) [[unlikely]] dopri5_out_of_budget(rec, budget);
    const Input u = input(segments.input_time(t), x);
    if (!InputIsConstant && screen_fails(entry_sum(u))) [[unlikely]] dopri5_check_input(rec, t, u.data(), nu, x.data(), nx);
    dxdt = f(x, u);
  };
  if constexpr (InputIsConstant) {  // the screen of every evaluation, once, when the run starts (x0 is finite: validated)
    const Input u = input(t0, x0);
    if (screen_fails(entry_sum(u))) [[unlikely]] {
      if (!budget.tick_at_finite_time(t0)) [[unlikely]] dopri5_out_of_budget(rec, budget);  // as the first evaluation would
      dopri5_check_input(rec, t0, u.data(), nu, x0.data(), nx);
    }
  }

  auto controlled = opt.max_step > 0.0 ? odeint::make_controlled(opt.atol, opt.rtol, opt.max_step, Stepper())
                                       : odeint::make_controlled(opt.atol, opt.rtol, Stepper());
  State x = x0, dxdt, x_new, dxdt_new, x_out;
  double t = t0;
  system(x, dxdt, t);
  if (!dxdt.allFinite()) fail("DOPRI5_RHS_NOT_FINITE", "f is not finite at the initial state");
  // Initial step: Hairer, Norsett and Wanner's algorithm (Solving ODEs I, II.4) for order 5,
  // in the weighted RMS norm with w_i = atol + rtol |x_i|. Costs one evaluation of f.
  double dt = opt.initial_step;
  if (dt == 0.0) {
    const auto w = (opt.atol + opt.rtol * x.array().abs()).eval();
    const double n = static_cast<double>(x.size());
    const auto wnorm = [&](const State& v) { return std::sqrt((v.array() / w).square().sum() / n); };
    const double d0 = wnorm(x), d1 = wnorm(dxdt);
    const double h0 = (!(d0 >= 1e-5) || !(d1 >= 1e-5) || !std::isfinite(d0 / d1)) ? 1e-6 : 0.01 * d0 / d1;
    const State x1 = x + h0 * dxdt;
    State f1;
    system(x1, f1, t + h0);
    const double d2 = f1.allFinite() ? wnorm((f1 - dxdt).eval()) / h0 : HUGE_VAL;
    const double dmax = std::max(d1, d2);
    const double h1 = dmax <= 1e-15 ? std::max(1e-6, h0 * 1e-3) : std::pow(0.01 / dmax, 1.0 / 5.0);
    dt = std::min(100 * h0, h1);
    if (!(dt > 0.0) || !std::isfinite(dt)) dt = 1e-6 * std::max(1.0, t_last - t0);  // NaN weights: start small
    if (opt.max_step > 0.0) dt = std::min(dt, opt.max_step);
  }
  const long total_limit = opt.max_total_steps > 0 ? opt.max_total_steps : std::numeric_limits<long>::max();
  // The smallest step that still moves t: a step size below it (or NaN) ends the run.
  const auto too_small = [&](double h) {
    return !(h >= 16 * std::numeric_limits<double>::epsilon() * std::max(1.0, std::abs(t)));
  };
  // The output times through a pointer: stores into the trajectory cannot change them.
  const double* const out_time = times.data();
  const std::size_t n_times = times.size();
  std::size_t next = 0;
  if (out_time[0] == t0) record(t0, x), ++next;
  long attempts_since_output = 0, attempts = 0;
  for (std::size_t seg = 0; seg < segments.count() && t < t_last; ++seg) {
    segments.enter(seg);
    const double segment_end = segments.end();
    if (seg > 0) {  // restart after a breakpoint: the derivative changes with the input
      system(x, dxdt, t);
      ++stats.restarts;
    }
    while (t < segment_end) {
      // Every attempt, accepted or rejected, counts towards the limits.
      if (++attempts_since_output > opt.max_steps) {
        fail("DOPRI5_TOO_MUCH_WORK", std::to_string(opt.max_steps) + " steps (max_steps) taken before the next output time");
      }
      if (++attempts > total_limit) {
        fail("MAX_TOTAL_STEPS", "the run's limit of " + std::to_string(opt.max_total_steps) + " steps (max_total_steps) is spent");
      }
      const bool last = dt >= segment_end - t;
      double h = last ? segment_end - t : dt;
      const double t_old = t, h_tried = h;
      const auto result = controlled.try_step(system, x, dxdt, t, x_new, dxdt_new, h);
      if (result == odeint::fail) {
        ++stats.error_test_failures;
        dt = h;
        if (too_small(h)) fail("DOPRI5_STEP_TOO_SMALL", "the step size " + format_double(h) + " fell below rounding");
        continue;
      }
      // A NaN error estimate passes the test: reject by hand (an overflowing sum of finite entries
      // fails the screen but passes the exact check).
      if (screen_fails(entry_sum(x_new) + entry_sum(dxdt_new)) && !(x_new.allFinite() && dxdt_new.allFinite())) {
        t = t_old;
        dt = 0.25 * h_tried;
        ++stats.error_test_failures;
        if (too_small(dt)) fail("DOPRI5_RHS_NOT_FINITE", "f is not finite and the step cannot be reduced further");
        continue;
      }
      ++stats.steps;
      if (last) t = segment_end;  // land exactly
      if (!last || h > dt) dt = h;  // keep the controller's proposal unless the step was truncated
      if (too_small(dt)) fail("DOPRI5_STEP_TOO_SMALL", "the proposed step size " + format_double(dt) + " fell below rounding");
      // Every output time passed by this step, by the method's dense output.
      while (next < n_times && out_time[next] <= t) {
        if (out_time[next] == t) {
          record(t, x_new);
        } else {
          controlled.stepper().calc_state(out_time[next], x_out, x, dxdt, t_old, x_new, dxdt_new, t);
          record(out_time[next], x_out);
        }
        ++next;
        attempts_since_output = 0;
      }
      x.swap(x_new);
      dxdt.swap(dxdt_new);
      rec.reached(t);  // x is finite: checked above
    }
  }
  return rec.take();
}

#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic pop
#endif

}  // namespace plantkit::detail
