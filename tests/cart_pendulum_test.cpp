#include "plantkit/plants/cart_pendulum.hpp"

#include <array>
#include <cmath>
#include <numbers>

#include <catch2/catch.hpp>

#include "lagrange.hpp"
#include "plantkit/linearize.hpp"
#include "test_utils.hpp"

using plantkit::CartPendulum;
using plantkit::CartPendulumParams;
using State = CartPendulum<>::State;
using Input = CartPendulum<>::Input;
using namespace plantkit::test;

namespace {

State random_state(Random& rng) {
  State x;
  x << rng.uniform(-two_pi, two_pi), rng.uniform(-20, 20), rng.uniform(-10, 10), rng.uniform(-20, 20);
  return x;
}

const std::array<CartPendulumParams, 4> parameter_sets{{
    {},                      // the notes' M = 1, m = 0.3, l = 0.3
    {2.0, 0.5, 0.8, 9.81},   //
    {0.4, 1.7, 0.25, 1.62},  // heavier bob than cart, lunar gravity
    {5.0, 0.05, 2.0, 9.81},
}};

}  // namespace

TEST_CASE("cart pendulum: Lagrange's equations from the mass positions give the same f", "[cart_pendulum][physics]") {
  Random rng(12345);
  for (const auto& p : parameter_sets) {
    const CartPendulum<> plant(p);
    // q = [theta, x]: cart at (x, 0), point mass at (x + l sin(theta), l cos(theta)).
    const auto positions = [&p](const auto& q) {
      using V = Eigen::Matrix<typename std::decay_t<decltype(q)>::Scalar, 2, 1>;
      using std::cos;
      using std::sin;
      return std::array<V, 2>{V(q(1), 0.0 * q(1)), V(q(1) + p.l * sin(q(0)), p.l * cos(q(0)))};
    };
    for (int k = 0; k < 200; ++k) {
      const State x = random_state(rng);
      Input u;
      u << rng.uniform(-50, 50);
      const Eigen::Vector2d q(x(0), x(2)), qd(x(1), x(3)), Q(0.0, u(0));  // u does work on x only
      const Eigen::Vector2d qdd = lagrange_qdd<2, 2>(positions, std::array<double, 2>{p.M, p.m}, p.g, q, qd, Q);
      const State f = plant.f(x, u);
      INFO("x = " << x.transpose() << ", u = " << u(0));
      CHECK(std::abs(f(1) - qdd(0)) <= 1e-6 * std::max(1.0, std::abs(qdd(0))));
      CHECK(std::abs(f(3) - qdd(1)) <= 1e-6 * std::max(1.0, std::abs(qdd(1))));
      CHECK(f(0) == x(1));
      CHECK(f(2) == x(3));
    }
  }
}

TEST_CASE("cart pendulum: Newton's free bodies balance under f (rod force along the rod)", "[cart_pendulum][physics]") {
  Random rng(777);
  for (const auto& p : parameter_sets) {
    const CartPendulum<> plant(p);
    for (int k = 0; k < 200; ++k) {
      const State x = random_state(rng);
      Input u;
      u << rng.uniform(-50, 50);
      const State f = plant.f(x, u);
      const double th = x(0), w = x(1), thdd = f(1), xdd = f(3);
      // Acceleration of the point mass from the kinematics of (x + l sin th, l cos th).
      const Eigen::Vector2d a_bob(xdd + p.l * (std::cos(th) * thdd - std::sin(th) * w * w),
                                  -p.l * (std::sin(th) * thdd + std::cos(th) * w * w));
      // Force of the rod on the mass: m a = F + m g_vec.
      const Eigen::Vector2d F = p.m * a_bob - p.m * Eigen::Vector2d(0.0, -p.g);
      const Eigen::Vector2d rod(std::sin(th), std::cos(th));  // pivot to mass
      const double scale = p.m * (p.g + p.l * w * w + std::abs(thdd) * p.l + std::abs(xdd)) + 1.0;
      INFO("x = " << x.transpose() << ", u = " << u(0));
      // A massless, freely hinged rod can only push or pull along itself.
      CHECK(std::abs(F(0) * rod(1) - F(1) * rod(0)) <= 1e-12 * scale);
      // The cart: M x'' = u - (horizontal force of the rod on the mass).
      CHECK(std::abs(p.M * xdd - (u(0) - F(0))) <= 1e-12 * (scale + std::abs(u(0))));
    }
  }
}

TEST_CASE("cart pendulum: energy changes only by the work of the force, dE/dt = u x_dot", "[cart_pendulum][physics]") {
  Random rng(99);
  const CartPendulumParams p{1.3, 0.4, 0.7, 9.81};
  const CartPendulum<> plant(p);
  for (int k = 0; k < 500; ++k) {
    const State x = random_state(rng);
    Input u;
    u << rng.uniform(-50, 50);
    const double th = x(0), w = x(1), v = x(3);
    // E = T + V and its gradient with respect to [theta, theta_dot, x, x_dot].
    const double c = std::cos(th), s = std::sin(th);
    const Eigen::Vector4d dE(-p.m * p.l * s * v * w - p.m * p.g * p.l * s,
                             p.m * p.l * c * v + p.m * p.l * p.l * w, 0.0,
                             (p.M + p.m) * v + p.m * p.l * c * w);
    const double dEdt = dE.dot(plant.f(x, u));
    CHECK(std::abs(dEdt - u(0) * v) <= 1e-10 * (1.0 + std::abs(u(0) * v) + dE.norm()));
  }
}

TEST_CASE("cart pendulum: upright and hanging at rest are equilibria at any cart position", "[cart_pendulum][equilibrium]") {
  for (const auto& p : parameter_sets) {
    const CartPendulum<> plant(p);
    for (double th : {0.0, std::numbers::pi, -std::numbers::pi}) {
      for (double pos : {0.0, -3.0, 12.5}) {
        const State x(th, 0.0, pos, 0.0);
        const State f = plant.f(x, Input::Zero());
        INFO("theta = " << th << ", x = " << pos << ", f = " << f.transpose());
        CHECK(f.cwiseAbs().maxCoeff() <= 1e-14 * p.g * (p.M + p.m) / (p.M * p.l));
      }
    }
    // Tilted, the point mass is pulled down: not an equilibrium.
    CHECK(std::abs(plant.f(State(0.2, 0.0, 0.0, 0.0), Input::Zero())(1)) > 0.1);
  }
}

TEST_CASE("cart pendulum: linearisation upright and hanging matches the closed forms", "[cart_pendulum][linearize]") {
  for (const auto& p : parameter_sets) {
    const CartPendulum<> plant(p);
    for (double sign : {1.0, -1.0}) {  // +1 upright (theta = 0), -1 hanging (theta = pi)
      const State x0(sign > 0 ? 0.0 : std::numbers::pi, 0.0, 0.0, 0.0);
      const auto m = plantkit::linearize(plant, x0, Input::Zero());
      Eigen::Matrix4d A;
      A << 0, 1, 0, 0,                                  //
          sign * (p.M + p.m) * p.g / (p.M * p.l), 0, 0, 0,  //
          0, 0, 0, 1,                                  //
          -p.m * p.g / p.M, 0, 0, 0;
      const Eigen::Vector4d B(0, -sign / (p.M * p.l), 0, 1 / p.M);
      Eigen::Matrix<double, 2, 4> C;
      C << 1, 0, 0, 0, 0, 0, 1, 0;
      PLANTKIT_CHECK_CLOSE(m.A, A, 1e-12);
      PLANTKIT_CHECK_CLOSE(m.B, B, 1e-12);
      PLANTKIT_CHECK_CLOSE(m.C, C, 0.0);
      CHECK(m.D.isZero(0.0));
      CHECK(m.is_equilibrium(1e-12));
    }
  }
}
