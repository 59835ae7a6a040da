#include "plantkit/linearize.hpp"

#include <cmath>
#include <limits>

#include <catch2/catch.hpp>

#include "plantkit/plants/cart_pendulum.hpp"
#include "plantkit/plants/manipulator.hpp"
#include "test_utils.hpp"

using namespace plantkit;
using namespace plantkit::test;
using CState = CartPendulum<>::State;
using CInput = CartPendulum<>::Input;

TEST_CASE("linearize: off an equilibrium the residual is kept and the point is not called an equilibrium", "[linearize]") {
  const CartPendulum<> plant;
  const CState x0(0.4, 1.0, 0.0, -0.5);
  const CInput u0(2.0);
  const auto m = linearize(plant, x0, u0);
  PLANTKIT_CHECK_CLOSE(m.residual, plant.f(x0, u0), 0.0);
  CHECK(m.residual.norm() > 1.0);
  CHECK_FALSE(m.is_equilibrium());
  PLANTKIT_CHECK_CLOSE(m.x0, x0, 0.0);
  PLANTKIT_CHECK_CLOSE(m.u0, u0, 0.0);
  PLANTKIT_CHECK_CLOSE(m.y0, plant.h(x0, u0), 0.0);
  // The affine model reproduces f at the operating point itself.
  PLANTKIT_CHECK_CLOSE(m.xdot(x0, u0), plant.f(x0, u0), 0.0);
}

TEST_CASE("linearize: the affine model predicts f to first order, the error shrinking as |d|^2", "[linearize]") {
  const CartPendulum<> plant;
  Random rng(8);
  for (int k = 0; k < 50; ++k) {
    const CState x0(rng.uniform(-3, 3), rng.uniform(-5, 5), rng.uniform(-1, 1), rng.uniform(-5, 5));
    const CInput u0(rng.uniform(-10, 10));
    const auto m = linearize(plant, x0, u0);
    const CState dx(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1));
    const CInput du(rng.uniform(-1, 1));
    double previous = 0.0;
    for (int halving = 0; halving < 4; ++halving) {
      const double eps = 1e-2 / std::pow(2.0, halving);
      const double err = (plant.f(x0 + eps * dx, u0 + eps * du) - m.xdot(x0 + eps * dx, u0 + eps * du)).norm();
      if (halving > 0) {
        INFO("eps = " << eps << ": error " << err << ", previous " << previous);
        CHECK(err / previous == Approx(0.25).margin(0.03));  // second order remainder
      }
      previous = err;
    }
  }
}

TEST_CASE("linearize: a non-finite operating point is refused with the entry named", "[linearize]") {
  const Manipulator<> plant;
  Manipulator<>::State x0(0.1, std::numeric_limits<double>::infinity());
  CHECK_THROWS_WITH(linearize(plant, x0, Manipulator<>::Input::Zero()),
                    Catch::Contains("x0[1] (theta_dot) = inf is not finite"));
  CHECK_THROWS_WITH(linearize(plant, Manipulator<>::State::Zero(),
                              Manipulator<>::Input(std::numeric_limits<double>::quiet_NaN())),
                    Catch::Contains("u0[0] (u) = nan is not finite"));
}
