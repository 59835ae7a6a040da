#include "plantkit/plants/dc_motor.hpp"

#include <array>
#include <cmath>

#include <catch2/catch.hpp>

#include "plantkit/linearize.hpp"
#include "test_utils.hpp"

using plantkit::DcMotor;
using plantkit::DcMotorParams;
using State = DcMotor<>::State;
using Input = DcMotor<>::Input;
using namespace plantkit::test;

namespace {

const std::array<DcMotorParams, 3> parameter_sets{{
    {},                             // exercise 1.1
    {0.01, 0.1, 0.01, 1.0, 0.5},    // the classic textbook speed-control motor
    {1e-4, 0.0, 0.5, 2.0, 1e-3},    // frictionless, strong coupling
}};

}  // namespace

TEST_CASE("dc motor: the power into the back-emf equals the mechanical power K i omega", "[dc_motor][physics]") {
  Random rng(11);
  for (const auto& p : parameter_sets) {
    const DcMotor<> plant(p);
    for (int k = 0; k < 500; ++k) {
      const State x(rng.uniform(-two_pi, two_pi), rng.uniform(-20, 20), rng.uniform(-20, 20));
      const Input u(rng.uniform(-50, 50));
      const State f = plant.f(x, u);
      const double w = x(1), i = x(2), V = u(0);
      // Electrical side: e = V - R i - L di/dt is the back-emf; e i is the power it absorbs.
      const double e = V - p.R * i - p.L * f(2);
      const double P_electrical = e * i;
      const double P_mechanical = p.K * i * w;  // torque K i times speed
      CHECK(std::abs(P_electrical - P_mechanical) <= 1e-10 * (1.0 + std::abs(V * i)));
      // Whole motor: d/dt (J w^2/2 + L i^2/2) = V i - R i^2 - b w^2.
      const double dEdt = p.J * w * f(1) + p.L * i * f(2);
      CHECK(std::abs(dEdt - (V * i - p.R * i * i - p.b * w * w)) <= 1e-10 * (1.0 + std::abs(V * i) + p.R * i * i));
      CHECK(f(0) == w);
    }
  }
}

TEST_CASE("dc motor: at rest with no voltage at any angle is an equilibrium", "[dc_motor][equilibrium]") {
  const DcMotor<> plant;
  for (double th : {0.0, 1.0, -7.5}) CHECK(plant.f(State(th, 0, 0), Input::Zero()).isZero(0.0));
  // A voltage drives a current: not at rest.
  CHECK(plant.f(State::Zero(), Input(1.0))(2) == Approx(1.0 / plant.params().L));
}

TEST_CASE("dc motor: the model is linear with the textbook A and B", "[dc_motor][linearize]") {
  Random rng(3);
  for (const auto& p : parameter_sets) {
    const DcMotor<> plant(p);
    Eigen::Matrix3d A;
    A << 0, 1, 0, 0, -p.b / p.J, p.K / p.J, 0, -p.K / p.L, -p.R / p.L;
    const Eigen::Vector3d B(0, 0, 1 / p.L);
    const State x(rng.uniform(-5, 5), rng.uniform(-5, 5), rng.uniform(-5, 5));
    const Input u(rng.uniform(-5, 5));
    const auto m = plantkit::linearize(plant, x, u);
    PLANTKIT_CHECK_CLOSE(m.A, A, 1e-15);
    PLANTKIT_CHECK_CLOSE(m.B, B, 1e-15);
    // Linear: f is exactly A x + B u.
    PLANTKIT_CHECK_CLOSE(plant.f(x, u), (A * x + B * u).eval(), 1e-14);
    Eigen::Matrix<double, 2, 3> C;
    C << 1, 0, 0, 0, 1, 0;
    PLANTKIT_CHECK_CLOSE(m.C, C, 0.0);
    CHECK(m.D.isZero(0.0));
  }
}
