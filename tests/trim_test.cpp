#include "plantkit/trim.hpp"

#include <cmath>
#include <numbers>

#include <catch2/catch.hpp>

#include "plantkit/plants/cart_pendulum.hpp"
#include "plantkit/plants/dc_motor.hpp"
#include "plantkit/plants/manipulator.hpp"

using namespace plantkit;

namespace {

template <class F>
TrimFailure failure_of(F&& call) {
  try {
    call();
  } catch (const TrimError& e) {
    return e.reason();
  }
  FAIL("no TrimError thrown");
  return TrimFailure::not_converged;
}

}  // namespace

TEST_CASE("trim: the torque that holds the manipulator at rest at theta_bar is (M lc + m l) g cos(theta_bar)", "[trim][manipulator]") {
  for (const ManipulatorParams& p : {ManipulatorParams{}, ManipulatorParams{3.5, 0.6, 1.4, 0.5, 0.01, 9.81}}) {
    const Manipulator<> plant(p);
    for (double th : {-1.0, 0.0, std::numbers::pi / 4, 1.5}) {
      const auto r = trim(plant, TrimSpec<Manipulator<>>::hold_state(Manipulator<>::State(th, 0.0)));
      CHECK(r.u(0) == Approx((p.M * p.lc + p.m * p.l) * p.g * std::cos(th)).epsilon(1e-13));
      CHECK(r.x(0) == th);  // fixed entries are untouched
      CHECK(r.residual_norm <= 1e-10);
      CHECK(r.iterations <= 2);
    }
  }
  // The notes' u0 = 17.9661 comes from M = 3.5, m = 0.6.
  const auto notes = trim(Manipulator<>(ManipulatorParams{3.5, 0.6, 1.4, 0.5, 0.01, 9.81}),
                          TrimSpec<Manipulator<>>::hold_state(Manipulator<>::State(std::numbers::pi / 4, 0.0)));
  CHECK(notes.u(0) == Approx(17.9661).margin(5e-5));
}

TEST_CASE("trim: the angle at which a given torque holds the link, from a reasonable guess", "[trim][manipulator]") {
  const Manipulator<> plant;
  const auto& p = plant.params();
  const double u = 10.0;
  TrimSpec<Manipulator<>> spec;
  spec.x << 0.3, 0.0;  // guess theta, hold theta_dot = 0
  spec.x_fixed = {false, true};
  spec.u << u;
  spec.u_fixed = {true};
  const auto r = trim(plant, spec);
  CHECK(r.x(0) == Approx(std::acos(u / ((p.M * p.lc + p.m * p.l) * p.g))).epsilon(1e-12));
  // From a guess far on the other side, it finds the mirror solution.
  spec.x(0) = -2.0;
  CHECK(trim(plant, spec).x(0) == Approx(-std::acos(u / ((p.M * p.lc + p.m * p.l) * p.g))).epsilon(1e-12));
}

TEST_CASE("trim: the cart pendulum's upright and hanging rests from guesses on either side", "[trim][cart_pendulum]") {
  const CartPendulum<> plant;
  TrimSpec<CartPendulum<>> spec;
  spec.x_fixed = {false, true, true, true};
  spec.u_fixed = {true};
  spec.x << 0.5, 0.0, 1.0, 0.0;
  CHECK(std::abs(trim(plant, spec).x(0)) <= 1e-12);
  spec.x(0) = 2.6;
  CHECK(trim(plant, spec).x(0) == Approx(std::numbers::pi).epsilon(1e-13));
}

TEST_CASE("trim: an over-determined problem without exact solution says so", "[trim][dc_motor]") {
  // A constant voltage can never leave the motor at rest: 3 equations, 2 unknowns (omega, i).
  const DcMotor<> plant;
  TrimSpec<DcMotor<>> spec;
  spec.x_fixed = {true, false, false};
  spec.u << 1.0;
  spec.u_fixed = {true};
  CHECK(failure_of([&] { trim(plant, spec); }) == TrimFailure::overdetermined);
  CHECK_THROWS_WITH(trim(plant, spec), Catch::Contains("over-determined") && Catch::Contains("(omega, i)"));
}

TEST_CASE("trim: an under-determined problem says so, by count and by rank", "[trim][dc_motor]") {
  const DcMotor<> plant;
  TrimSpec<DcMotor<>> spec;  // nothing fixed: 4 unknowns, 3 equations
  CHECK(failure_of([&] { trim(plant, spec); }) == TrimFailure::underdetermined);
  CHECK_THROWS_WITH(trim(plant, spec), Catch::Contains("4 free unknowns") && Catch::Contains("only 3 equations"));
  // V = 0 fixed: square, but the motor rests at every theta, so theta is not determined.
  spec.u_fixed = {true};
  CHECK(failure_of([&] { trim(plant, spec); }) == TrimFailure::underdetermined);
  CHECK_THROWS_WITH(trim(plant, spec), Catch::Contains("not isolated") && Catch::Contains("rank 2 < 3"));
}

TEST_CASE("trim: a torque larger than gravity can hold has no equilibrium", "[trim][manipulator]") {
  const Manipulator<> plant;
  TrimSpec<Manipulator<>> spec;
  spec.x << 0.2, 0.0;
  spec.u << 100.0;  // > (M lc + m l) g = 26.3 N m
  spec.u_fixed = {true};
  CHECK(failure_of([&] { trim(plant, spec); }) == TrimFailure::no_solution);
  CHECK_THROWS_WITH(trim(plant, spec), Catch::Contains("no solution"));
}

TEST_CASE("trim: running out of iterations is reported as such", "[trim]") {
  const CartPendulum<> plant;
  TrimSpec<CartPendulum<>> spec;
  spec.x << 0.5, 0.0, 0.0, 0.0;
  spec.x_fixed = {false, true, true, true};
  spec.u_fixed = {true};
  TrimOptions opt;
  opt.max_iterations = 1;
  CHECK(failure_of([&] { trim(plant, spec, opt); }) == TrimFailure::not_converged);
  CHECK_THROWS_WITH(trim(plant, spec, opt), Catch::Contains("did not converge in 1 iteration "));
}

TEST_CASE("trim: a non-finite guess is refused", "[trim]") {
  TrimSpec<Manipulator<>> spec;
  spec.x(0) = std::nan("");
  CHECK_THROWS_AS(trim(Manipulator<>{}, spec), std::invalid_argument);
}
