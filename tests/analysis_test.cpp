#include "plantkit/analysis.hpp"

#include <cmath>
#include <limits>
#include <numbers>

#include <catch2/catch.hpp>

#include "plantkit/linearize.hpp"
#include "plantkit/plants/cart_pendulum.hpp"
#include "plantkit/plants/dc_motor.hpp"
#include "plantkit/plants/manipulator.hpp"
#include "plantkit/trim.hpp"
#include "test_utils.hpp"

using namespace plantkit;

TEST_CASE("analysis: eigenvalues are sorted by decreasing real part, pairs by imaginary part", "[analysis]") {
  Eigen::Matrix3d A;
  A << -1, 2, 0,  //
      -2, -1, 0,  //
      0, 0, 3;
  const Eigen::VectorXcd ev = eigenvalues(A);
  REQUIRE(ev.size() == 3);
  CHECK(ev(0).real() == Approx(3));
  CHECK(ev(1).real() == Approx(-1));
  CHECK(ev(1).imag() == Approx(-2));
  CHECK(ev(2).imag() == Approx(2));
  CHECK(eigenvalues(Eigen::MatrixXd(0, 0)).size() == 0);
}

TEST_CASE("analysis: the characteristic polynomial of a companion matrix is its polynomial", "[analysis]") {
  // s^3 + 6 s^2 + 11 s + 6 = (s + 1)(s + 2)(s + 3)
  Eigen::Matrix3d A;
  A << 0, 1, 0, 0, 0, 1, -6, -11, -6;
  const Eigen::VectorXd c = characteristic_polynomial(A);
  REQUIRE(c.size() == 4);
  CHECK(c(0) == 1.0);
  CHECK(c(1) == Approx(6).epsilon(1e-12));
  CHECK(c(2) == Approx(11).epsilon(1e-12));
  CHECK(c(3) == Approx(6).epsilon(1e-12));
}

TEST_CASE("analysis: the three verdicts on small matrices", "[analysis][stability]") {
  SECTION("all eigenvalues in the open left half-plane") {
    const auto r = stability(Eigen::Matrix2d(Eigen::Vector2d(-1.0, -0.5).asDiagonal()));
    CHECK(r.verdict == Stability::asymptotically_stable);
    CHECK(r.imaginary_axis.empty());
  }
  SECTION("an undamped oscillator: simple eigenvalues +-2i") {
    Eigen::Matrix2d A;
    A << 0, 1, -4, 0;
    const auto r = stability(A);
    CHECK(r.verdict == Stability::marginally_stable);
    CHECK(r.imaginary_axis.size() == 2);
  }
  SECTION("a double eigenvalue 0 that is semisimple (two decoupled integrators) is marginally stable") {
    const auto r = stability(Eigen::Matrix2d::Zero());
    CHECK(r.verdict == Stability::marginally_stable);
    REQUIRE(r.imaginary_axis.size() == 1);
    CHECK(r.imaginary_axis[0].algebraic == 2);
    CHECK(r.imaginary_axis[0].geometric == 2);
  }
  SECTION("a double integrator (a 2x2 Jordan block at 0) is unstable") {
    Eigen::Matrix2d A;
    A << 0, 1, 0, 0;
    const auto r = stability(A);
    CHECK(r.verdict == Stability::unstable);
    REQUIRE(r.imaginary_axis.size() == 1);
    CHECK(r.imaginary_axis[0].algebraic == 2);
    CHECK(r.imaginary_axis[0].geometric == 1);
    CHECK_THAT(r.reason, Catch::Contains("Jordan block"));
  }
  SECTION("a repeated oscillation +-i that is a Jordan block (resonance) is unstable") {
    Eigen::Matrix4d A = Eigen::Matrix4d::Zero();
    A.block<2, 2>(0, 0) << 0, 1, -1, 0;
    A.block<2, 2>(2, 2) << 0, 1, -1, 0;
    A.block<2, 2>(0, 2) = Eigen::Matrix2d::Identity();  // couples the two oscillators
    CHECK(stability(A).verdict == Stability::unstable);
    A.block<2, 2>(0, 2).setZero();  // decoupled: semisimple
    CHECK(stability(A).verdict == Stability::marginally_stable);
  }
  SECTION("an eigenvalue in the right half-plane") {
    const auto r = stability(Eigen::Matrix2d(Eigen::Vector2d(-1.0, 0.1).asDiagonal()));
    CHECK(r.verdict == Stability::unstable);
    CHECK(r.right_half_plane.size() == 1);
    CHECK_THAT(r.reason, Catch::Contains("positive real part"));
  }
}

TEST_CASE("analysis: a slow mode next to a fast one is judged on its own, not against |A|", "[analysis][stability]") {
  // The old rule (|Re| <= 1e-6 max(1, |A|_F)) called both of these marginally stable.
  for (const double fast : {-1.0, -1e10}) {
    const Eigen::Matrix2d A = Eigen::Vector2d(fast, -1e-8).asDiagonal();
    const auto r = stability(A);
    INFO("fast mode " << fast);
    CHECK(r.verdict == Stability::asymptotically_stable);
    CHECK(r.imaginary_axis.empty());
    CHECK(r.eigenvalues(0) == std::complex<double>(-1e-8, 0.0));  // a 1x1 block: exact
  }
  Tolerances bad;
  bad.rank = 0.0;
  CHECK_THROWS_WITH(stability(Eigen::Matrix2d::Identity(), bad), Catch::Contains("rank = 0 must be in (0, 1)"));
  bad = {};
  bad.eigenvalue_margin = 0.5;
  CHECK_THROWS_WITH(stability(Eigen::Matrix2d::Identity(), bad), Catch::Contains("eigenvalue_margin"));
}

TEST_CASE("analysis: the exercises' verdicts: the DC motor marginally stable, the others unstable", "[analysis][stability]") {
  const DcMotor<> motor;
  const auto rm = stability(linearize(motor, DcMotor<>::State::Zero(), DcMotor<>::Input::Zero()));
  CHECK(rm.verdict == Stability::marginally_stable);

  const CartPendulum<> cart;
  const auto rc = stability(linearize(cart, CartPendulum<>::State::Zero(), CartPendulum<>::Input::Zero()));
  CHECK(rc.verdict == Stability::unstable);
  // sqrt((M + m) g / (M l)) and the cart's Jordan block at 0.
  const auto& p = cart.params();
  CHECK(rc.eigenvalues(0).real() == Approx(std::sqrt((p.M + p.m) * p.g / (p.M * p.l))).epsilon(1e-12));
  REQUIRE(rc.imaginary_axis.size() == 1);
  CHECK(rc.imaginary_axis[0].algebraic == 2);
  CHECK(rc.imaginary_axis[0].geometric == 1);

  const Manipulator<> arm;
  const auto t = trim(arm, TrimSpec<Manipulator<>>::hold_state(Manipulator<>::State(std::numbers::pi / 4, 0.0)));
  const auto model = linearize(arm, t.x, t.u);
  CHECK(stability(model).verdict == Stability::unstable);
  // The constant term of s^2 + (B/I) s - a21 is negative: one positive real root.
  CHECK(characteristic_polynomial(model.A)(2) == Approx(-model.A(1, 0)));
  CHECK(characteristic_polynomial(model.A)(2) < 0);
}

TEST_CASE("analysis: a matrix that is not square or not finite is refused", "[analysis]") {
  CHECK_THROWS_WITH(eigenvalues(Eigen::MatrixXd::Zero(2, 3)), Catch::Contains("must be square, got 2x3"));
  Eigen::Matrix2d A = Eigen::Matrix2d::Zero();
  A(1, 0) = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_WITH(stability(A), Catch::Contains("non-finite"));
}
