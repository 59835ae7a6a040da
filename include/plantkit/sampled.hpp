#pragma once
/// @file
/// Sampled-data simulation: a discrete controller against the continuous plant, as the hardware
/// runs it. Every Ts the controller reads the measurement (the state, or the output y = h(x, u)
/// with the input held at that instant), computes an input, and the input is held (zero-order
/// hold) until the next sample, optionally after one sample of computation delay. The integrator
/// restarts exactly at each sample, so no step crosses one.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "plantkit/simulate.hpp"

namespace plantkit {

/// What the controller reads at each sample.
enum class Measurement {
  state,   ///< the plant's state x(t_k)
  output,  ///< y(t_k) = h(x(t_k), u(t_k^-)): the output with the input held before the sample
};

/// How a sampled run is clocked.
struct SampledOptions {
  double sample_time = 0.0;  ///< Ts [s], finite and > 0
  bool delay = false;        ///< the input computed at t_k is applied from t_(k+1) (one sample of delay)
  Measurement measure = Measurement::state;
};

/// A sampled run: the continuous states (and the held inputs) at the output times, and what the
/// controller did at each sample.
struct SampledTrajectory {
  Trajectory trajectory;             ///< x and u at the output times (u right-continuous at the samples)
  std::vector<double> sample_times;  ///< t_k = t0 + k Ts, every sample before the last output time
  Eigen::MatrixXd measurements;      ///< ny (or nx) x samples: what the controller read at t_k
  Eigen::MatrixXd samples;           ///< nu x samples: the controller's output at t_k
  Eigen::MatrixXd applied;           ///< nu x samples: the input held over [t_k, t_(k+1)) (samples shifted by one with delay)
};

/// Runs `controller` against the plant of `sim` (its options, its CVODE memory: a Simulator is
/// reused across sampled runs as across continuous ones).
/// @param controller called once per sample, in order, as controller(k, measurement) with k the
///        sample index (std::size_t) and the measurement an Eigen vector (State or Output); it
///        returns the Input (or a double when nu = 1). Its own state lives in the callable (a
///        mutable lambda or an object), which is why it is taken by reference.
/// @param u_initial the input held before the first computed one takes effect (the first sample
///        with delay, and the measurement's u(t_0^-)).
/// @param times output times, strictly increasing; times[0] is t_0, the first sample.
/// @throws std::invalid_argument for a sample time that is not finite and > 0, a non-finite
///         u_initial or controller output, or what Simulator::run refuses; SimulationError as
///         Simulator::run (the whole-run limits of the options apply to each sample interval),
///         with the trajectory up to the last sample reached.
template <DoublePlant P, class Controller>
  requires ContinuousPlant<P>
SampledTrajectory simulate_sampled(Simulator<P>& sim, const typename P::State& x0, Controller& controller,
                                   const std::vector<double>& times, const SampledOptions& so,
                                   const typename P::Input& u_initial = P::Input::Zero()) {
  using State = typename P::State;
  using Input = typename P::Input;
  const double Ts = so.sample_time;
  if (!(Ts > 0.0) || !std::isfinite(Ts)) {
    throw std::invalid_argument("simulate_sampled: the sample time " + std::to_string(Ts) + " is not a finite number > 0");
  }
  if (times.size() < 2) throw std::invalid_argument("simulate_sampled: need at least two output times");
  for (std::size_t i = 0; i < times.size(); ++i) {
    if (!std::isfinite(times[i]) || (i > 0 && !(times[i] > times[i - 1]))) {
      throw std::invalid_argument("simulate_sampled: output times must be finite and strictly increasing");
    }
  }
  detail::require_finite(u_initial, P::inputs, "simulate_sampled: u_initial");
  const double t0 = times.front(), t_end = times.back();
  const double count = std::ceil((t_end - t0) / Ts);
  if (!(count < 1e8)) throw std::invalid_argument("simulate_sampled: more than 1e8 samples; give a longer sample time");
  std::vector<double> samples;
  for (std::size_t k = 0;; ++k) {
    const double tk = t0 + static_cast<double>(k) * Ts;
    if (!(tk < t_end)) break;
    samples.push_back(tk);
  }
  const auto K = static_cast<Eigen::Index>(samples.size());
  SampledTrajectory out;
  out.sample_times = samples;
  out.measurements.resize(so.measure == Measurement::state ? P::nx : P::ny, K);
  out.samples.resize(P::nu, K);
  out.applied.resize(P::nu, K);
  Trajectory& tr = out.trajectory;
  tr.x.resize(P::nx, static_cast<Eigen::Index>(times.size()));
  tr.u.resize(P::nu, static_cast<Eigen::Index>(times.size()));
  std::size_t next_out = 0;  // the next output time to record
  State x = x0;
  Input held = u_initial, pending = u_initial;
  const auto keep = [&](Eigen::Index cols) {
    tr.x.conservativeResize(Eigen::NoChange, cols);
    tr.u.conservativeResize(Eigen::NoChange, cols);
  };
  for (Eigen::Index k = 0; k < K; ++k) {
    const double tk = samples[static_cast<std::size_t>(k)];
    const double tnext = k + 1 < K ? samples[static_cast<std::size_t>(k + 1)] : t_end;
    // The controller at t_k: it reads the state (or the output with the input held until now).
    Eigen::VectorXd m;
    if (so.measure == Measurement::state) m = x;
    else m = sim.plant().h(x, held);
    out.measurements.col(k) = m;
    Input u;
    if constexpr (std::is_convertible_v<std::invoke_result_t<Controller&, std::size_t, const Eigen::VectorXd&>, double> &&
                  P::nu == 1) {
      u = Input::Constant(static_cast<double>(controller(static_cast<std::size_t>(k), std::as_const(m))));
    } else {
      u = controller(static_cast<std::size_t>(k), std::as_const(m));
    }
    if (!u.allFinite()) {
      throw std::invalid_argument("simulate_sampled: the controller's output at sample " + std::to_string(k) + " (t = " +
                                  std::to_string(tk) + ") is not finite");
    }
    out.samples.col(k) = u;
    if (so.delay) {
      held = pending;
      pending = u;
    } else {
      held = u;
    }
    out.applied.col(k) = held;
    // Integrate over [t_k, t_next] with the input held: the output times in [t_k, t_next), and
    // t_end itself on the last interval.
    // An output time within rounding of a sample is taken at the sample (no segment shorter
    // than the integrator can resolve).
    const auto close = [](double a, double b) {
      return std::abs(a - b) <= 8.0 * std::numeric_limits<double>::epsilon() * std::max(std::abs(a), std::abs(b));
    };
    std::vector<double> local{tk};
    std::vector<std::size_t> slots;  // local index -> output index
    std::vector<Eigen::Index> local_of;
    while (next_out < times.size() &&
           ((times[next_out] < tnext && !close(times[next_out], tnext)) || (k + 1 == K && times[next_out] <= tnext))) {
      if (times[next_out] > tk && !close(times[next_out], tk)) local.push_back(times[next_out]);
      local_of.push_back(static_cast<Eigen::Index>(local.size() - 1));
      slots.push_back(next_out++);
    }
    if (local.back() < tnext) local.push_back(tnext);
    Trajectory piece;
    try {
      piece = sim.run(x, constant_input<P>(held), local);
    } catch (const SimulationError& e) {
      keep(static_cast<Eigen::Index>(slots.empty() ? next_out : slots.front()));
      tr.t.assign(times.begin(), times.begin() + tr.x.cols());
      throw SimulationError("simulate_sampled: in the sample interval from t = " + std::to_string(tk) + ": " + e.what(),
                            e.flag(), e.time(), tr);
    }
    for (std::size_t i = 0; i < slots.size(); ++i) {
      tr.x.col(static_cast<Eigen::Index>(slots[i])) = piece.x.col(local_of[i]);
      tr.u.col(static_cast<Eigen::Index>(slots[i])) = held;
    }
    const SimulationStats& s = piece.stats;
    tr.stats.steps += s.steps;
    tr.stats.rhs_evals += s.rhs_evals;
    tr.stats.jac_evals += s.jac_evals;
    tr.stats.error_test_failures += s.error_test_failures;
    tr.stats.nonlinear_iterations += s.nonlinear_iterations;
    tr.stats.nonlinear_convergence_failures += s.nonlinear_convergence_failures;
    tr.stats.root_evals += s.root_evals;
    tr.stats.restarts += s.restarts + (k > 0 ? 1 : 0);
    x = piece.x.col(piece.x.cols() - 1);
  }
  tr.t = times;
  return out;
}

/// simulate_sampled on a fresh Simulator(plant, options).
template <DoublePlant P, class Controller>
  requires ContinuousPlant<P>
SampledTrajectory simulate_sampled(const P& plant, const typename P::State& x0, Controller& controller,
                                   const std::vector<double>& times, const SampledOptions& so,
                                   const SimulationOptions& options = {},
                                   const typename P::Input& u_initial = P::Input::Zero()) {
  Simulator<P> sim(plant, options);
  return simulate_sampled(sim, x0, controller, times, so, u_initial);
}

}  // namespace plantkit
