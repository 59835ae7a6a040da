#include "plantkit/plants/manipulator.hpp"

#include <array>
#include <cmath>
#include <numbers>

#include <catch2/catch.hpp>

#include "lagrange.hpp"
#include "plantkit/linearize.hpp"
#include "test_utils.hpp"

using plantkit::Manipulator;
using plantkit::ManipulatorParams;
using State = Manipulator<>::State;
using Input = Manipulator<>::Input;
using namespace plantkit::test;

namespace {

const std::array<ManipulatorParams, 4> parameter_sets{{
    {},                                 // stated: M = 3.52, m = 0.66
    {3.5, 0.6, 1.4, 0.5, 0.01, 9.81},   // the values the notes' numbers follow from
    {1.0, 0.0, 0.8, 0.4, 0.2, 9.81},    // no load
    {10.0, 2.5, 0.6, 0.6, 0.0, 1.62},   // cg at the tip, no friction
}};

}  // namespace

TEST_CASE("manipulator: Lagrange's equation from the mass positions gives the same f", "[manipulator][physics]") {
  Random rng(2024);
  for (const auto& p : parameter_sets) {
    const Manipulator<> plant(p);
    // The link as a point mass M at lc, the load m at l, both at angle theta from the horizontal.
    const auto positions = [&p](const auto& q) {
      using V = Eigen::Matrix<typename std::decay_t<decltype(q)>::Scalar, 2, 1>;
      using std::cos;
      using std::sin;
      return std::array<V, 2>{V(p.lc * cos(q(0)), p.lc * sin(q(0))), V(p.l * cos(q(0)), p.l * sin(q(0)))};
    };
    for (int k = 0; k < 300; ++k) {
      const State x(rng.uniform(-two_pi, two_pi), rng.uniform(-20, 20));
      const Input u(rng.uniform(-50, 50));
      const Eigen::Matrix<double, 1, 1> q(x(0)), qd(x(1)), Q(u(0) - p.B * x(1));  // torque minus friction
      const auto qdd = lagrange_qdd<1, 2>(positions, std::array<double, 2>{p.M, p.m}, p.g, q, qd, Q);
      const State f = plant.f(x, u);
      INFO("x = " << x.transpose() << ", u = " << u(0));
      CHECK(std::abs(f(1) - qdd(0)) <= 1e-7 * std::max(1.0, std::abs(qdd(0))));
      CHECK(f(0) == x(1));
    }
  }
}

TEST_CASE("manipulator: energy changes by the input's work less friction, dE/dt = u w - B w^2", "[manipulator][physics]") {
  Random rng(5);
  for (const auto& p : parameter_sets) {
    const Manipulator<> plant(p);
    for (int k = 0; k < 300; ++k) {
      const State x(rng.uniform(-two_pi, two_pi), rng.uniform(-20, 20));
      const Input u(rng.uniform(-50, 50));
      const double I = p.M * p.lc * p.lc + p.m * p.l * p.l;
      const Eigen::Vector2d dE((p.M * p.lc + p.m * p.l) * p.g * std::cos(x(0)), I * x(1));
      const double dEdt = dE.dot(plant.f(x, u));
      const double expected = u(0) * x(1) - p.B * x(1) * x(1);
      CHECK(std::abs(dEdt - expected) <= 1e-12 * (1.0 + std::abs(u(0) * x(1)) + dE.norm()));
    }
  }
}

TEST_CASE("manipulator: the holding torque (M lc + m l) g cos(theta) keeps the link at rest", "[manipulator][equilibrium]") {
  for (const auto& p : parameter_sets) {
    const Manipulator<> plant(p);
    for (double th : {-1.2, 0.0, std::numbers::pi / 4, 1.0, std::numbers::pi / 2}) {
      const Input u0((p.M * p.lc + p.m * p.l) * p.g * std::cos(th));
      const State f = plant.f(State(th, 0.0), u0);
      CHECK(f.cwiseAbs().maxCoeff() <= 1e-13 * (1.0 + std::abs(u0(0))));
    }
    // Straight up and straight down need no torque.
    CHECK(std::abs(plant.f(State(std::numbers::pi / 2, 0.0), Input::Zero())(1)) <= 1e-14 * p.g * 10);
    CHECK(std::abs(plant.f(State(-std::numbers::pi / 2, 0.0), Input::Zero())(1)) <= 1e-14 * p.g * 10);
  }
}

TEST_CASE("manipulator: linearisation at rest at theta_bar matches the closed forms", "[manipulator][linearize]") {
  for (const auto& p : parameter_sets) {
    const Manipulator<> plant(p);
    const double I = p.M * p.lc * p.lc + p.m * p.l * p.l;
    for (double th : {-0.7, std::numbers::pi / 4, 2.0}) {
      const Input u0((p.M * p.lc + p.m * p.l) * p.g * std::cos(th));
      const auto m = plantkit::linearize(plant, State(th, 0.0), u0);
      Eigen::Matrix2d A;
      A << 0, 1, (p.M * p.lc + p.m * p.l) * p.g * std::sin(th) / I, -p.B / I;
      PLANTKIT_CHECK_CLOSE(m.A, A, 1e-13);
      PLANTKIT_CHECK_CLOSE(m.B, Eigen::Vector2d(0, 1 / I), 1e-15);
      PLANTKIT_CHECK_CLOSE(m.C, Eigen::RowVector2d(1, 0), 0.0);
      CHECK(m.D(0, 0) == 0.0);
      CHECK(m.is_equilibrium(1e-12));
    }
  }
}

TEST_CASE("manipulator: a centre of gravity beyond the link's end is refused", "[manipulator][parameters]") {
  ManipulatorParams p;
  p.lc = 2.0;
  CHECK_THROWS_WITH(Manipulator<>(p), Catch::Contains("lc = 2") && Catch::Contains("lc <= l = 1.4"));
}
