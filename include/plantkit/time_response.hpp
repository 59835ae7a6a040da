#pragma once
/// @file
/// Exact time responses of linear models: the step, impulse and initial-condition responses at
/// given times, by the matrix exponential (exact for piecewise-constant input: no integration
/// error), and the step-response characteristics of a stable channel (rise time, settling time,
/// overshoot, steady state). A discrete model is advanced by its own recursion at its samples.
/// Compiled (src/time_response.cpp); docs/frequency.md has the conventions.

#include <optional>
#include <vector>

#include <Eigen/Core>

#include "plantkit/linear_model.hpp"

namespace plantkit {

/// Responses at the times t, one per input (or one for an initial-condition response).
struct TimeResponse {
  std::vector<double> t;
  std::vector<Eigen::MatrixXd> y;  ///< y[j]: ny x t.size(), the outputs for input j
  std::vector<Eigen::MatrixXd> x;  ///< x[j]: nx x t.size(), the states for input j
};

/// The response to a unit step on each input at t = 0, from rest: x(t) = int_0^t e^{A s} ds B,
/// y = C x + D. Times: finite, >= 0, ascending; for a discrete model whole multiples of Ts
/// (x[k+1] = A x[k] + B). Each interval costs one exponential of [A B; 0 0] (h), reused while
/// the step h repeats. @throws std::invalid_argument naming a bad time.
TimeResponse step_response(const StateSpace& sys, const std::vector<double>& t);

/// The response to a unit impulse on each input: x(t) = e^{A t} B, y = C x (the D delta(t) term
/// left out); for a discrete model the unit pulse u[0] = 1 (x[1] = B, y[0] = D).
/// @throws as step_response.
TimeResponse impulse_response(const StateSpace& sys, const std::vector<double>& t);

/// The free response from x0: x(t) = e^{A t} x0, y = C x (one entry in y and x).
/// @throws as step_response, and if x0 has the wrong size or is not finite.
TimeResponse initial_response(const StateSpace& sys, const Eigen::VectorXd& x0, const std::vector<double>& t);

/// Times from 0 that show a response settle: `points` equally spaced to about 7 time constants
/// of the slowest stable pole and 5 periods of the slowest oscillation, to 10 s (of the model's
/// time unit) with no poles; for a discrete model, whole samples.
/// @throws std::invalid_argument if points < 2.
std::vector<double> response_times(const StateSpace& sys, int points = 500);

/// The characteristics of one channel's unit-step response.
struct StepInfo {
  double steady_state = 0.0;                 ///< the DC gain G(0) (G(1) for a discrete model)
  std::optional<double> rise_time;           ///< from 10 % to 90 % of the steady state [s]
  std::optional<double> settling_time;       ///< after which |y - y_ss| stays within 2 % of |y_ss| [s]
  double overshoot_percent = 0.0;            ///< (peak - y_ss) / |y_ss| * 100, >= 0
  double undershoot_percent = 0.0;           ///< the largest excursion opposite to y_ss, % of |y_ss|, >= 0
  double peak = 0.0;                         ///< max |y| over the response, signed as y
  double peak_time = 0.0;                    ///< [s]
};

/// step_info of a single-input single-output model whose transfer function is stable (the poles
/// of its minimal realisation: a hidden mode does not count), with the settling band `settling`
/// (default 2 %) and the rise between `rise_low` and `rise_high` of the steady state. Crossing
/// times are refined on the exact response, not read off a grid.
/// @throws std::invalid_argument if not single-input single-output or an option is out of
///         range; ControlError not_stable if the transfer function is not stable;
///         std::domain_error if the steady state is 0 (no rise or settling to measure).
StepInfo step_info(const StateSpace& sys, double settling = 0.02, double rise_low = 0.1, double rise_high = 0.9);

}  // namespace plantkit
