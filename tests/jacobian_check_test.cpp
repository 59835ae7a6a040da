#include "plantkit/jacobian_check.hpp"

#include <array>
#include <cmath>
#include <limits>
#include <string_view>

#include <catch2/catch.hpp>

#include "plantkit/plants/cart_pendulum.hpp"
#include "plantkit/plants/dc_motor.hpp"
#include "plantkit/plants/manipulator.hpp"
#include "test_utils.hpp"

using namespace plantkit;
using namespace plantkit::test;

namespace {

// Angles in [-2 pi, 2 pi], rates up to +-20, other states up to +-20, inputs up to +-50.
template <Plant P>
void check_at_random_points(const P& plant, const std::array<bool, P::nx>& is_angle, unsigned seed) {
  Random rng(seed);
  double worst_ad = 0.0, worst_fd = 0.0;
  for (int k = 0; k < 1000; ++k) {
    typename P::State x;
    typename P::Input u;
    for (int i = 0; i < P::nx; ++i) x(i) = is_angle[i] ? rng.uniform(-two_pi, two_pi) : rng.uniform(-20, 20);
    for (int j = 0; j < P::nu; ++j) u(j) = rng.uniform(-50, 50);
    const JacobianCheck r = check_jacobians(plant, x, u);
    INFO("x = " << x.transpose() << ", u = " << u.transpose());
    INFO("autodiff worst " << r.autodiff.rel_error << " in " << r.autodiff.matrix << "(" << r.autodiff.row << ","
                           << r.autodiff.col << "): " << r.autodiff.analytic << " vs " << r.autodiff.reference);
    INFO("central differences worst " << r.finite_diff.rel_error << " in " << r.finite_diff.matrix << "("
                                      << r.finite_diff.row << "," << r.finite_diff.col << ")");
    REQUIRE(r.autodiff_checked);
    REQUIRE(r.autodiff.rel_error <= 1e-12);
    REQUIRE(r.finite_diff.rel_error <= 1e-6);
    REQUIRE(r.passed());
    worst_ad = std::max(worst_ad, r.autodiff.rel_error);
    worst_fd = std::max(worst_fd, r.finite_diff.rel_error);
  }
  // The check is not vacuous: central differences never agree to the last bit.
  CHECK(worst_fd > 0.0);
  CHECK(worst_ad <= 1e-12);
}

// A user's plant whose dfdx has a sign error in one entry; not rebindable (double only).
struct BrokenPendulum {
  using Scalar = double;
  static constexpr int nx = 2, nu = 1, ny = 1;
  using State = Eigen::Vector2d;
  using Input = Eigen::Matrix<double, 1, 1>;
  using Output = Eigen::Matrix<double, 1, 1>;
  static constexpr std::array<SignalInfo, 2> states{{{"q", "rad", ""}, {"w", "rad/s", ""}}};
  static constexpr std::array<SignalInfo, 1> inputs{{{"tau", "N m", ""}}};
  static constexpr std::array<SignalInfo, 1> outputs{{{"q", "rad", ""}}};
  State f(const State& x, const Input& u) const { return {x(1), -9.81 * std::sin(x(0)) + u(0)}; }
  Output h(const State& x, const Input&) const { return Output(x(0)); }
  Eigen::Matrix2d dfdx(const State& x, const Input&) const {
    Eigen::Matrix2d A;
    A << 0, 1, +9.81 * std::cos(x(0)), 0;  // wrong sign
    return A;
  }
  Eigen::Vector2d dfdu(const State&, const Input&) const { return {0, 1}; }
  Eigen::RowVector2d dhdx(const State&, const Input&) const { return {1, 0}; }
  Eigen::Matrix<double, 1, 1> dhdu(const State&, const Input&) const { return Eigen::Matrix<double, 1, 1>::Zero(); }
};

}  // namespace

TEST_CASE("jacobian check: the DC motor's Jacobians agree with autodiff and central differences at 1000 points", "[jacobian_check][dc_motor]") {
  check_at_random_points(DcMotor<>{}, {true, false, false}, 1);
}

TEST_CASE("jacobian check: the cart pendulum's Jacobians agree with autodiff and central differences at 1000 points", "[jacobian_check][cart_pendulum]") {
  check_at_random_points(CartPendulum<>{}, {true, false, false, false}, 2);
  check_at_random_points(CartPendulum<>(CartPendulumParams{0.4, 1.7, 0.25, 1.62}), {true, false, false, false}, 3);
}

TEST_CASE("jacobian check: the manipulator's Jacobians agree with autodiff and central differences at 1000 points", "[jacobian_check][manipulator]") {
  check_at_random_points(Manipulator<>{}, {true, false}, 4);
  check_at_random_points(Manipulator<>(ManipulatorParams{10.0, 2.5, 0.6, 0.6, 0.0, 1.62}), {true, false}, 5);
}

TEST_CASE("jacobian check: a wrong entry in a user's plant is found and located", "[jacobian_check]") {
  static_assert(Plant<BrokenPendulum> && !RebindablePlant<BrokenPendulum>);
  const BrokenPendulum plant;
  const JacobianCheck r = check_jacobians(plant, Eigen::Vector2d(0.3, -1.0), Eigen::Matrix<double, 1, 1>(0.5));
  CHECK_FALSE(r.autodiff_checked);  // double-only plant: central differences only
  CHECK_FALSE(r.passed());
  CHECK(r.finite_diff.matrix == std::string_view("dfdx"));
  CHECK(r.finite_diff.row == 1);
  CHECK(r.finite_diff.col == 0);
  CHECK(r.finite_diff.analytic == Approx(9.81 * std::cos(0.3)));
  CHECK(r.finite_diff.reference == Approx(-9.81 * std::cos(0.3)).epsilon(1e-8));
  CHECK(r.finite_diff.abs_error == Approx(2 * 9.81 * std::cos(0.3)).epsilon(1e-8));
}

TEST_CASE("jacobian check: a non-finite point is refused with the entry named", "[jacobian_check]") {
  const CartPendulum<> plant;
  CartPendulum<>::State x = CartPendulum<>::State::Zero();
  x(1) = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_AS(check_jacobians(plant, x, CartPendulum<>::Input::Zero()), std::invalid_argument);
  CHECK_THROWS_WITH(check_jacobians(plant, x, CartPendulum<>::Input::Zero()),
                    Catch::Contains("x[1] (theta_dot) = nan is not finite"));
}
