#pragma once
/// @file
/// Simulation of any Plant: the template glue from a plant and an input to the integrators
/// (simulation.hpp for the types, detail/integrator.hpp behind them).

#include <algorithm>
#include <cmath>
#include <concepts>
#include <functional>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "plantkit/detail/checks.hpp"
#include "plantkit/config.hpp"
#include "plantkit/detail/integrator.hpp"
#include "plantkit/detail/macros.hpp"
#include "plantkit/plant.hpp"
#include "plantkit/simulation.hpp"

#if PLANTKIT_HAS_ODEINT
#include "plantkit/detail/dopri5.hpp"
#endif

namespace plantkit {

/// An event: the simulation notes (or stops at) each zero crossing of g(t, x) in `direction`.
template <Plant P>
struct Event {
  std::function<double(double, const typename P::State&)> g;
  Direction direction = Direction::both;
  EventAction action = EventAction::stop;
  std::string name;  ///< for reports
};

/// A piecewise-constant input: values[0] before switch_times[0], values[k] from switch_times[k-1]
/// on. It names its switching times, so that simulate() stops and restarts exactly there.
template <Plant P>
class PiecewiseConstantInput {
 public:
  /// @throws std::invalid_argument unless values.size() == switch_times.size() + 1 and the
  ///         switching times increase strictly.
  PiecewiseConstantInput(std::vector<double> switch_times, std::vector<typename P::Input> values)
      : times_(std::move(switch_times)), values_(std::move(values)) {
    if (values_.size() != times_.size() + 1) {
      throw std::invalid_argument("PiecewiseConstantInput: need one more value than switching times");
    }
    for (std::size_t k = 1; k < times_.size(); ++k) {
      if (!(times_[k] > times_[k - 1])) throw std::invalid_argument("PiecewiseConstantInput: switching times must increase");
    }
  }
  typename P::Input operator()(double t, const typename P::State& /*x*/) const {
    std::size_t k = 0;
    while (k < times_.size() && t >= times_[k]) ++k;
    return values_[k];
  }
  const std::vector<double>& breakpoints() const { return times_; }

 private:
  std::vector<double> times_;
  std::vector<typename P::Input> values_;
};

/// How a tabulated signal is read between its rows.
enum class Hold {
  zoh,     ///< each row's value holds until the next row (right-continuous)
  linear,  ///< linear interpolation between rows
};

/// A recorded or designed input signal: rows (t_k, u_k) with strictly increasing times, read with
/// a zero-order or a linear hold; before the first row the first value, after the last row the
/// last value. Every row time is a breakpoint, so that simulate() restarts there (where a zoh
/// signal jumps and a linear one has a kink).
template <Plant P>
class TabulatedInput {
 public:
  /// @throws std::invalid_argument unless there is a value per time, at least one row, the times
  ///         are finite and strictly increasing and every value is finite (the message names the row).
  TabulatedInput(std::vector<double> times, std::vector<typename P::Input> values, Hold hold = Hold::zoh)
      : times_(std::move(times)), values_(std::move(values)), hold_(hold) {
    if (times_.empty() || values_.size() != times_.size()) {
      throw std::invalid_argument("TabulatedInput: need one value per time, and at least one row");
    }
    for (std::size_t k = 0; k < times_.size(); ++k) {
      if (!std::isfinite(times_[k]) || (k > 0 && !(times_[k] > times_[k - 1]))) {
        throw std::invalid_argument("TabulatedInput: row " + std::to_string(k) + ": the times must be finite and strictly increasing");
      }
      if (!values_[k].allFinite()) throw std::invalid_argument("TabulatedInput: row " + std::to_string(k) + ": a value is not finite");
    }
  }
  typename P::Input operator()(double t, const typename P::State& /*x*/) const {
    const auto it = std::upper_bound(times_.begin(), times_.end(), t);  // the first row after t
    if (it == times_.begin()) return values_.front();
    const auto k = static_cast<std::size_t>(it - times_.begin()) - 1;  // times_[k] <= t
    if (hold_ == Hold::zoh || k + 1 == times_.size()) return values_[k];
    const double w = (t - times_[k]) / (times_[k + 1] - times_[k]);
    return (1.0 - w) * values_[k] + w * values_[k + 1];
  }
  const std::vector<double>& breakpoints() const { return times_; }

 private:
  std::vector<double> times_;
  std::vector<typename P::Input> values_;
  Hold hold_;
};

/// u = before for t < t_step, after from t_step on (right-continuous), with its breakpoint.
template <Plant P>
PiecewiseConstantInput<P> step_input(double t_step, const typename P::Input& before, const typename P::Input& after) {
  return PiecewiseConstantInput<P>({t_step}, {before, after});
}

/// An input that is the same at every time and state. Its value is checked finite once, when a
/// run starts, instead of at every evaluation of f (as for an input known at compile time).
template <Plant P>
struct ConstantInput {
  typename P::Input value;
  typename P::Input operator()(double, const typename P::State&) const { return value; }
};

/// A constant input.
template <Plant P>
ConstantInput<P> constant_input(const typename P::Input& u) {
  return {u};
}

namespace detail {
template <class InputFn>
inline constexpr bool is_constant_input = false;
template <Plant P>
inline constexpr bool is_constant_input<ConstantInput<P>> = true;
}  // namespace detail

/// An input that declares its Jacobian du/dx (StateFeedback does): simulate() then gives BDF the
/// exact closed-loop Jacobian df/dx + df/du du/dx instead of df/dx.
template <class InputFn, class P>
concept HasStateJacobian = requires(const InputFn& k, double t, const typename P::State& x) {
  { k.state_jacobian(t, x) } -> std::convertible_to<Eigen::Matrix<double, P::nu, P::nx>>;
};

namespace detail {

// The glue: plain functions that CVODE's callbacks reach through OdeSystem.
template <DoublePlant P, class InputFn>
struct PlantSystem {
  using State = typename P::State;
  using Input = typename P::Input;
  using InputType = InputFn;
  const P* plant;
  const InputFn* input;
  const std::vector<Event<P>>* events;

  PLANTKIT_ALWAYS_INLINE static Input input_at(const PlantSystem& s, double t, const State& x) {
    if constexpr (std::is_convertible_v<std::invoke_result_t<const InputFn&, double, const State&>, double> && P::nu == 1) {
      return Input::Constant(static_cast<double>((*s.input)(t, x)));
    } else {
      return (*s.input)(t, x);
    }
  }
  static void input_fn(void* c, double t, const double* x, double* u) {
    const auto& s = *static_cast<const PlantSystem*>(c);
    Eigen::Map<Input> out(u);
    out = input_at(s, t, Eigen::Map<const State>(x));
  }
  static void rhs(void* c, const double* x, const double* u, double* xdot) {
    const auto& s = *static_cast<const PlantSystem*>(c);
    Eigen::Map<State> out(xdot);
    out = s.plant->f(State(Eigen::Map<const State>(x)), Input(Eigen::Map<const Input>(u)));
  }
  static void jac(void* c, double t, const double* x, const double* u, double* J) {
    const auto& s = *static_cast<const PlantSystem*>(c);
    Eigen::Map<Eigen::Matrix<double, P::nx, P::nx>> out(J);  // column-major, as CVODE's dense matrix
    const State xs = Eigen::Map<const State>(x);
    const Input us = Eigen::Map<const Input>(u);
    if constexpr (HasStateJacobian<InputFn, P>) {
      // The closed loop x' = f(x, k(t, x)): df/dx + df/du dk/dx.
      out = s.plant->dfdx(xs, us) + s.plant->dfdu(xs, us) * s.input->state_jacobian(t, xs);
    } else {
      (void)t;
      out = s.plant->dfdx(xs, us);
    }
  }
  static void events_fn(void* c, double t, const double* x, double* g) {
    const auto& s = *static_cast<const PlantSystem*>(c);
    const State xs = Eigen::Map<const State>(x);
    for (std::size_t i = 0; i < s.events->size(); ++i) g[i] = (*s.events)[i].g(t, xs);
  }
};

}  // namespace detail

/// Simulates one plant many times, keeping its CVODE memory: each run re-initialises it
/// (CVodeReInit) instead of allocating again, and gives the same result as a fresh simulate().
template <DoublePlant P>
  requires ContinuousPlant<P>
class Simulator {
 public:
  using State = typename P::State;

  explicit Simulator(P plant, SimulationOptions options = {}) : plant_(std::move(plant)), options_(std::move(options)) {}

  const P& plant() const { return plant_; }
  /// Another plant (other parameters) for the next runs, keeping the CVODE memory.
  void reset_plant(P plant) { plant_ = std::move(plant); }
  const SimulationOptions& options() const { return options_; }
  SimulationOptions& options() { return options_; }

  /// Integrates x' = f(x, input(t, x)) from x0 at times[0] and reports x and u at every time.
  /// @param x0 initial state, finite.
  /// @param input callable (double t, const State& x) -> Input (or -> double when nu = 1): an
  ///        open-loop signal and a state-feedback controller alike. If it has breakpoints() (as
  ///        PiecewiseConstantInput), the integration stops and restarts at each of them.
  /// @param times output times, strictly increasing; times[0] is the start time.
  /// @param events zero crossings to record or to stop at.
  /// @throws std::invalid_argument for non-finite x0, times not increasing, tolerances <= 0 and
  ///         other bad options (the message names the argument);
  ///         SimulationError (a flag, the time reached, the partial trajectory) if the method
  ///         fails, a whole-run limit of the options is spent, or the state, the input or an event
  ///         function is not finite: every run returns, and a returned trajectory is finite;
  ///         whatever `input`, the plant or an event function throws, unchanged.
  template <class InputFn>
  Trajectory run(const State& x0, const InputFn& input, const std::vector<double>& times,
                 const std::vector<Event<P>>& events = {}) {
    using Glue = detail::PlantSystem<P, InputFn>;
    static_assert(std::is_invocable_v<const InputFn&, double, const State&>,
                  "input must be callable as input(double t, const State& x)");
    detail::require_finite(x0, P::states, "simulate: x0");
    Glue glue{&plant_, &input, &events};
    detail::OdeSystem sys;
    sys.nx = P::nx;
    sys.nu = P::nu;
    sys.context = &glue;
    sys.rhs = &Glue::rhs;
    sys.jac = &Glue::jac;
    sys.input = &Glue::input_fn;
    if (!events.empty()) sys.events = &Glue::events_fn;
    for (const auto& e : events) {
      if (!e.g) throw std::invalid_argument("simulate: event '" + e.name + "' has no function");
      sys.event_directions.push_back(e.direction);
      sys.event_actions.push_back(e.action);
      sys.event_names.push_back(e.name);
    }
    if constexpr (requires { input.breakpoints(); }) {
      SimulationOptions opt = options_;
      for (double b : input.breakpoints()) opt.breakpoints.push_back(b);
      return dispatch(glue, x0, times, events, opt, sys);
    } else {
      return dispatch(glue, x0, times, events, options_, sys);
    }
  }

 private:
  template <class Glue>
  Trajectory dispatch(const Glue& glue, const State& x0, const std::vector<double>& times,
                      const std::vector<Event<P>>& events, const SimulationOptions& opt,
                      const detail::OdeSystem& sys) {
    if (opt.method != Method::dopri5) return integrator_.run(sys, x0.data(), times, opt);
#if PLANTKIT_HAS_ODEINT
    const auto input = [&glue](double t, const State& x) PLANTKIT_ALWAYS_INLINE_LAMBDA { return Glue::input_at(glue, t, x); };
    const auto rhs = [&glue](const State& x, const typename P::Input& u) PLANTKIT_ALWAYS_INLINE_LAMBDA {
      return glue.plant->f(x, u);
    };
    return detail::run_dopri5<State, typename P::Input, detail::is_constant_input<typename Glue::InputType>>(rhs, input, x0, times,
                                                                                                          opt, events.size());
#else
    (void)glue;
    detail::validate_simulation(P::nx, x0.data(), times, opt, events.size());  // refuses dopri5
    throw std::logic_error("simulate: dopri5 is not built in");
#endif
  }

  P plant_;
  SimulationOptions options_;
  detail::Integrator integrator_;
};

/// Simulates `plant` once: Simulator(plant, options).run(x0, input, times, events).
template <DoublePlant P, class InputFn>
  requires ContinuousPlant<P>
Trajectory simulate(const P& plant, const typename P::State& x0, const InputFn& input,
                    const std::vector<double>& times, const SimulationOptions& options = {},
                    const std::vector<Event<P>>& events = {}) {
  return Simulator<P>(plant, options).run(x0, input, times, events);
}

}  // namespace plantkit
