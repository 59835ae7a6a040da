// What every simulation method shares: the argument checks and what each method supports,
// the breakpoints and output times, the whole-run budget, and the messages and errors of a run
// that cannot go on. The methods themselves: src/cvode_integrator.cpp (CVODES) and
// include/plantkit/detail/dopri5.hpp (Dormand-Prince).

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>

#include "plantkit/detail/integrator.hpp"
#include "plantkit/format.hpp"

namespace plantkit::detail {

namespace {

// t[k] > t[k - 1] for every k, on pairs of doubles at a time where the compiler has vector types:
// every run checks its output times, and a scalar loop was 5.5 instructions per time.
bool strictly_increasing(const double* t, std::size_t n) {
  std::size_t k = 1;
  bool ok = true;
#if defined(__GNUC__) || defined(__clang__)
  using Pair = double __attribute__((vector_size(16)));
  using Mask = decltype(Pair{} > Pair{});
  Mask ok0 = {-1, -1}, ok1 = {-1, -1};
  for (; k + 3 < n; k += 4) {
    Pair a0, b0, a1, b1;
    std::memcpy(&a0, t + k, sizeof a0);
    std::memcpy(&b0, t + k - 1, sizeof b0);
    std::memcpy(&a1, t + k + 2, sizeof a1);
    std::memcpy(&b1, t + k + 1, sizeof b1);
    ok0 &= a0 > b0;
    ok1 &= a1 > b1;
  }
  ok0 &= ok1;
  ok = (ok0[0] & ok0[1]) != 0;
#endif
  for (; k < n; ++k) ok &= t[k] > t[k - 1];
  return ok;
}

}  // namespace

void validate_simulation(int nx, const double* x0, const std::vector<double>& times, const SimulationOptions& opt,
                         std::size_t n_events) {
  const auto bad = [](const std::string& what) { throw std::invalid_argument("simulate: " + what); };
  // What each method supports.
  if (opt.method == Method::dopri5) {
    if (!PLANTKIT_HAS_ODEINT) bad("method dopri5 needs plantkit built with Boost.Odeint (libboost-dev)");
    if (n_events > 0) bad("events need a CVODE method (bdf or adams); dopri5 does not locate them");
    if (!opt.atol_per_state.empty()) bad("per-state absolute tolerances need a CVODE method (bdf or adams)");
  }
  if (times.empty()) bad("times must hold at least the start time");
  // Strictly increasing from a finite first to a finite last time means all finite (a NaN fails
  // every comparison): one comparison per time, and the exact search for the message only on failure.
  const bool increasing = strictly_increasing(times.data(), times.size()) && std::isfinite(times.front()) &&
                          std::isfinite(times.back());
  for (std::size_t k = 0; !increasing && k < times.size(); ++k) {
    if (!std::isfinite(times[k])) bad("times[" + std::to_string(k) + "] = " + format_double(times[k]) + " is not finite");
    if (k > 0 && !(times[k] > times[k - 1])) {
      bad("times must increase strictly: times[" + std::to_string(k) + "] = " + format_double(times[k]) +
          " after " + format_double(times[k - 1]));
    }
  }
  for (int i = 0; i < nx; ++i) {
    if (!std::isfinite(x0[i])) bad("x0[" + std::to_string(i) + "] = " + format_double(x0[i]) + " is not finite");
  }
  const auto positive = [&](double v, std::string_view name) {
    if (!(v > 0.0) || !std::isfinite(v)) bad(std::string(name) + " = " + format_double(v) + " must be finite and > 0");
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
  // A step bound below the spacing of doubles at the run's times cannot move time; CVODE works
  // with 1 / max_step, and a bound whose inverse overflows (a subnormal) became a step of 0 that
  // CVODE took as having reached the output time (a silent wrong answer before this check).
  if (!times.empty()) {
    const double t_scale = std::max(std::abs(times.front()), std::abs(times.back()));
    const double smallest = std::max(std::numeric_limits<double>::min(), 16 * std::numeric_limits<double>::epsilon() * t_scale);
    for (const auto& [v, name] : {std::pair{opt.max_step, "max_step"}, std::pair{opt.initial_step, "initial_step"}}) {
      if (v > 0.0 && v < smallest) {
        bad(std::string(name) + " = " + format_double(v) + " is too small: it must be 0 (none) or at least " +
            format_double(smallest) + " at these times");
      }
    }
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
      check_at_(std::min(4096L, max_evals_ == std::numeric_limits<long>::max() ? max_evals_ : max_evals_ + 1)),
      left_(check_at_),
      timed_(opt.time_limit > 0.0 || static_cast<bool>(opt.progress)),
      started_(timed_ ? seconds_now() : 0.0) {}

bool RunBudget::slow_tick(double t) {
  if (reason_) return false;
  const long count = evals();
  if (!(std::abs(t) <= std::numeric_limits<double>::max())) {
    reason_ = {"TIME_NOT_FINITE", "the integrator's time became " + format_double(t) + " (the step size overflowed)"};
    return false;
  }
  if (count > max_evals_) {
    reason_ = {"MAX_RHS_EVALS", "the run's limit of " + std::to_string(opt_->max_rhs_evals) +
                                    " evaluations of f and the event functions (max_rhs_evals) is spent"};
    return false;
  }
  const double elapsed = timed_ ? seconds_now() - started_ : 0.0;
  if (opt_->time_limit > 0.0 && elapsed > opt_->time_limit) {
    reason_ = {"TIME_LIMIT", "the run's wall-clock limit of " + format_double(opt_->time_limit) +
                                 " s (time_limit) is spent"};
    return false;
  }
  if (opt_->progress && !opt_->progress(SimulationProgress{t, t_start_, t_end_, count, elapsed})) {
    reason_ = {"CANCELLED", "cancelled by the progress callback"};
    return false;
  }
  check_at_ = (count / 4096 + 1) * 4096;
  if (max_evals_ < check_at_) check_at_ = max_evals_ + 1;  // max_evals_ < LONG_MAX here
  left_ = check_at_ - count;
  return true;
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
