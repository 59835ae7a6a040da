// The linear model beside the nonlinear plant (include/plantkit/compare.hpp): exact agreement on
// a linear plant, and the growth of the deviation with the perturbation's amplitude: as a^2 at
// an equilibrium with a quadratic nonlinearity (the manipulator held at 45 degrees), as a^3 at
// the upright cart pendulum, whose nonlinearity is odd.
#include "plantkit/compare.hpp"

#include <cmath>
#include <numbers>
#include <vector>

#include <catch2/catch.hpp>

#include "plantkit/plants/cart_pendulum.hpp"
#include "plantkit/plants/dc_motor.hpp"
#include "plantkit/plants/manipulator.hpp"

using namespace plantkit;

namespace {

std::vector<double> linspace(double a, double b, int n) {
  std::vector<double> t;
  for (int k = 0; k < n; ++k) t.push_back(a + (b - a) * k / (n - 1));
  return t;
}

SimulationOptions tight() {
  SimulationOptions o;
  o.rtol = 1e-12;
  o.atol = 1e-14;
  return o;
}

}  // namespace

TEST_CASE("compare: a linear plant's linear model is exact at any amplitude", "[compare]") {
  using Motor = DcMotor<>;
  const auto m = linearize(Motor{}, Motor::State::Zero(), Motor::Input::Zero());
  const LinearComparison c = compare_linear(Motor{}, m, Motor::State(0.5, -2.0, 1.0), Motor::Input(12.0), linspace(0, 2, 41), tight());
  CHECK(c.max_state_deviation.maxCoeff() <= 1e-8 * c.nonlinear_x.cwiseAbs().maxCoeff());
  CHECK(c.max_output_deviation.maxCoeff() <= 1e-8 * c.nonlinear_y.cwiseAbs().maxCoeff());
}

TEST_CASE("compare: off an equilibrium the residual is kept (the affine model)", "[compare]") {
  using Motor = DcMotor<>;
  // The motor is linear, so even its affine model about a moving point is exact.
  const auto m = linearize(Motor{}, Motor::State(0.0, 3.0, 0.5), Motor::Input(2.0));
  REQUIRE_FALSE(m.is_equilibrium());
  const LinearComparison c = compare_linear(Motor{}, m, Motor::State::Zero(), Motor::Input::Zero(), linspace(0, 1, 21), tight());
  CHECK(c.max_state_deviation.maxCoeff() <= 1e-8 * c.nonlinear_x.cwiseAbs().maxCoeff());
}

TEST_CASE("compare: the deviation grows as the square of the amplitude at a generic equilibrium", "[compare]") {
  using Arm = Manipulator<>;
  const Arm arm;
  const Arm::State x0(std::numbers::pi / 4, 0.0);
  const double u0 = -arm.f(x0, Arm::Input::Zero())(1) / arm.dfdu(x0, Arm::Input::Zero())(1);
  const auto m = linearize(arm, x0, Arm::Input(u0));
  REQUIRE(m.is_equilibrium(1e-12));
  const std::vector<double> e = compare_sweep(arm, m, Arm::State(0.1, 0.0), Arm::Input::Zero(), {0.01, 0.02, 0.04}, linspace(0, 1, 51), tight());
  CHECK(e[1] / e[0] == Approx(4.0).epsilon(0.05));
  CHECK(e[2] / e[1] == Approx(4.0).epsilon(0.05));
}

TEST_CASE("compare: at the upright cart the nonlinearity is odd, and the deviation grows as the cube", "[compare]") {
  using Cart = CartPendulum<>;
  const auto m = linearize(Cart{}, Cart::State::Zero(), Cart::Input::Zero());
  const std::vector<double> e =
      compare_sweep(Cart{}, m, Cart::State(0.002, 0.0, 0.0, 0.0), Cart::Input::Zero(), {1.0, 2.0, 4.0}, linspace(0, 0.5, 26), tight());
  CHECK(e[1] / e[0] == Approx(8.0).epsilon(0.05));
  CHECK(e[2] / e[1] == Approx(8.0).epsilon(0.05));
}
