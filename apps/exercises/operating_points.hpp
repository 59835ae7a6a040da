#pragma once
// The exercises' operating points, shared by the per-plant programs and plantkit-exercises.

#include <numbers>
#include <string>

#include "plantkit/plants/cart_pendulum.hpp"
#include "plantkit/plants/dc_motor.hpp"
#include "plantkit/plants/manipulator.hpp"
#include "plantkit/trim.hpp"

namespace plantkit::apps {

template <Plant P>
struct OperatingPoint {
  typename P::State x0;
  typename P::Input u0;
  std::string how;  ///< one line: where the point comes from
};

/// Exercise 1.1: the motor at rest at theta = 0 with no voltage.
inline OperatingPoint<DcMotor<>> exercise_point(const DcMotor<>&) {
  return {DcMotor<>::State::Zero(), DcMotor<>::Input::Zero(), "at rest at theta = 0, V = 0 (exercise 1.1)"};
}

/// Exercise 1.4: the pendulum upright at rest, cart at x = 0, no force.
inline OperatingPoint<CartPendulum<>> exercise_point(const CartPendulum<>&) {
  return {CartPendulum<>::State::Zero(), CartPendulum<>::Input::Zero(),
          "upright at rest, x = 0, u = 0 (exercise 1.4)"};
}

/// The link at rest at theta_bar, with the holding torque u0 found by trim.
inline OperatingPoint<Manipulator<>> manipulator_at_rest(const Manipulator<>& plant, double theta_bar) {
  Manipulator<>::State x;
  x << theta_bar, 0.0;
  const auto t = trim(plant, TrimSpec<Manipulator<>>::hold_state(x));
  return {t.x, t.u, "at rest at theta_bar, u0 from trim (" + std::to_string(t.iterations) + " Newton steps)"};
}

/// Exercise 1.5: theta_bar = pi/4.
inline OperatingPoint<Manipulator<>> exercise_point(const Manipulator<>& plant) {
  auto op = manipulator_at_rest(plant, std::numbers::pi / 4);
  op.how = "at rest at theta_bar = pi/4, u0 from trim (exercise 1.5)";
  return op;
}

}  // namespace plantkit::apps
