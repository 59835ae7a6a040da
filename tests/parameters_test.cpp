#include "plantkit/parameters.hpp"

#include <cmath>
#include <limits>
#include <string>

#include <catch2/catch.hpp>

#include "plantkit/plants/cart_pendulum.hpp"
#include "plantkit/plants/dc_motor.hpp"
#include "plantkit/plants/manipulator.hpp"

using namespace plantkit;

namespace {

// Every field of every plant: a value out of range, and NaN, throw a message naming it.
template <class Plant>
void check_each_field_is_validated() {
  using Params = typename Plant::Params;
  for (const auto& info : Params::info()) {
    const double bad = info.bound == Bound::positive ? 0.0 : -1.0;
    for (double v : {bad, std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity()}) {
      Params p;
      p.*info.member = v;
      INFO(std::string(Plant::name) << "." << std::string(info.name) << " = " << v);
      CHECK_THROWS_AS(Plant(p), std::invalid_argument);
      CHECK_THROWS_WITH(Plant(p), Catch::Contains(std::string("parameter ") + std::string(info.name) + " (") &&
                                      Catch::Contains(std::string(to_string(info.bound))) &&
                                      Catch::Contains("[" + std::string(info.unit) + "]"));
    }
  }
  CHECK_NOTHROW(Plant(Params{}));
}

}  // namespace

TEST_CASE("parameters: every non-finite or non-physical value is refused, naming it", "[parameters]") {
  check_each_field_is_validated<DcMotor<>>();
  check_each_field_is_validated<CartPendulum<>>();
  check_each_field_is_validated<Manipulator<>>();
}

TEST_CASE("parameters: the message gives the value and what is allowed", "[parameters]") {
  CartPendulumParams p;
  p.m = -0.3;
  CHECK_THROWS_WITH(CartPendulum<>(p),
                    "cart_pendulum parameter m (pendulum point mass) = -0.3 is not allowed: it must be finite "
                    "and > 0 [kg]");
}

TEST_CASE("parameters: set by name, and an unknown name lists the known ones", "[parameters]") {
  ManipulatorParams p;
  set_parameter(p, "lc", 0.7, "manipulator");
  CHECK(p.lc == 0.7);
  CHECK_THROWS_WITH(set_parameter(p, "mass", 1.0, "manipulator"),
                    "unknown parameter 'mass' for manipulator; known parameters: M, m, l, lc, B, g");
  CHECK(parameter_names<DcMotorParams>() == "J, b, K, R, L");
}

TEST_CASE("parameters: the defaults are the exercises' values", "[parameters]") {
  const DcMotorParams d;
  CHECK((d.J == 0.02 && d.b == 0.05 && d.K == 0.02 && d.R == 1.0 && d.L == 0.03));
  const CartPendulumParams c;
  CHECK((c.M == 1.0 && c.m == 0.3 && c.l == 0.3 && c.g == 9.81));
  const ManipulatorParams m;
  CHECK((m.M == 3.52 && m.m == 0.66 && m.l == 1.4 && m.lc == 0.5 && m.B == 0.01 && m.g == 9.81));
}
