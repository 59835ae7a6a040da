// The exact discretisation of the nonlinear plants: the identity with c2d(linearize) at
// equilibria of all three plants, sensitivities against central differences of the map, their
// convergence as the tolerance tightens, the linear DC motor's map in closed form, agreement
// with simulate(), and the refusals.
#include "plantkit/discretized_plant.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <vector>

#include <catch2/catch.hpp>

#include "plantkit/discrete.hpp"
#include "plantkit/linearize.hpp"
#include "plantkit/plants/cart_pendulum.hpp"
#include "plantkit/plants/dc_motor.hpp"
#include "plantkit/plants/manipulator.hpp"
#include "plantkit/simulate.hpp"
#include "plantkit/trim.hpp"

using namespace plantkit;
using Eigen::MatrixXd;
using Cart = CartPendulum<>;
using Motor = DcMotor<>;
using Arm = Manipulator<>;

static_assert(DiscretePlant<DiscretizedPlant<Cart>>);
static_assert(!ContinuousPlant<DiscretizedPlant<Cart>>);
static_assert(ContinuousPlant<Cart> && ContinuousPlant<Motor> && ContinuousPlant<Arm>);

namespace {

double rel(const MatrixXd& a, const MatrixXd& b) { return (a - b).norm() / std::max(b.norm(), 1e-300); }

SimulationOptions tolerance(double rtol) {
  SimulationOptions o;
  o.rtol = rtol;
  o.atol = rtol * 1e-2;
  return o;
}

// linearize(discretize(plant, Ts)) against c2d(linearize(plant), Ts, zoh) at an equilibrium.
template <class P>
void check_identity(const P& plant, const typename P::State& x0, const typename P::Input& u0, double Ts) {
  const auto continuous = linearize(plant, x0, u0);
  REQUIRE(continuous.is_equilibrium(1e-9));
  const StateSpace expected = c2d(StateSpace(continuous), Ts, Discretization::zoh);
  const auto d = discretize(plant, Ts, tolerance(1e-11));
  const auto m = linearize(d, x0, u0);
  CHECK(m.sample_time == Ts);
  CHECK(m.is_equilibrium(1e-9));  // x0 is a fixed point of the map
  const StateSpace got(m);
  CHECK(got.sample_time() == Ts);
  INFO("Ts = " << Ts);
  CHECK(rel(got.A(), expected.A()) <= 1e-8);
  CHECK(rel(got.B(), expected.B()) <= 1e-8);
  CHECK(got.C() == expected.C());
  CHECK(got.D() == expected.D());
}

// Central differences of the map, column by column, with steps scaled to each variable.
template <class D>
MatrixXd central_differences(const D& d, const typename D::State& x, const typename D::Input& u) {
  MatrixXd J(D::nx, D::nx + D::nu);
  for (int j = 0; j < D::nx + D::nu; ++j) {
    typename D::State xp = x, xm = x;
    typename D::Input up = u, um = u;
    const double v = j < D::nx ? x(j) : u(j - D::nx);
    const double h = 1e-4 * std::max(1.0, std::abs(v));
    if (j < D::nx) xp(j) += h, xm(j) -= h;
    else up(j - D::nx) += h, um(j - D::nx) -= h;
    J.col(j) = (d.f(xp, up) - d.f(xm, um)) / (2 * h);
  }
  return J;
}

// The cart in other units: z = T x (theta in mrad, theta_dot in mrad/s, x in mm, x_dot in km/s),
// u in kN: z' = T f(T^-1 z, s u), with the Jacobians transformed alike.
struct CartInOtherUnits {
  using Scalar = double;
  static constexpr int nx = 4, nu = 1, ny = 2;
  using State = Cart::State;
  using Input = Cart::Input;
  using Output = Cart::Output;
  static constexpr auto states = Cart::states;
  static constexpr auto inputs = Cart::inputs;
  static constexpr auto outputs = Cart::outputs;
  static inline const Eigen::Vector4d t{1e3, 1e3, 1e3, 1e-3};  // z = diag(t) x
  static constexpr double s = 1e3;                              // u [N] = s * v [kN]
  Cart cart = Cart();
  State x_of(const State& z) const { return z.cwiseQuotient(t); }
  State f(const State& z, const Input& v) const { return t.cwiseProduct(cart.f(x_of(z), s * v)); }
  Output h(const State& z, const Input& v) const { return cart.h(x_of(z), s * v); }
  Eigen::Matrix4d dfdx(const State& z, const Input& v) const {
    return t.asDiagonal() * cart.dfdx(x_of(z), s * v) * t.cwiseInverse().asDiagonal();
  }
  Eigen::Matrix<double, 4, 1> dfdu(const State& z, const Input& v) const { return s * t.cwiseProduct(cart.dfdu(x_of(z), s * v)); }
  Eigen::Matrix<double, 2, 4> dhdx(const State& z, const Input& v) const { return cart.dhdx(x_of(z), s * v) * t.cwiseInverse().asDiagonal(); }
  Eigen::Matrix<double, 2, 1> dhdu(const State& z, const Input& v) const { return s * cart.dhdu(x_of(z), s * v); }
};
static_assert(ContinuousPlant<CartInOtherUnits>);

}  // namespace

TEST_CASE("discretize: units do not change the map or its Jacobians", "[discretize][units]") {
  const Cart::State x(0.4, -0.8, 0.2, 0.5);
  const Cart::Input u(1.5);
  const auto& t = CartInOtherUnits::t;
  const double s = CartInOtherUnits::s;
  for (const bool at_rest : {false, true}) {
    const Cart::State x0 = at_rest ? Cart::State::Zero() : x;
    const Cart::Input u0 = at_rest ? Cart::Input::Zero() : u;
    SimulationOptions o = tolerance(1e-10), os = o;
    o.atol_per_state = {1e-12, 1e-12, 1e-12, 1e-12};
    for (int i = 0; i < 4; ++i) os.atol_per_state.push_back(1e-12 * t(i));  // the same tolerance in the new units
    const auto a = discretize(Cart{}, 0.05, o).step(x0, u0);
    const auto b = discretize(CartInOtherUnits(), 0.05, os).step(t.cwiseProduct(x0), u0 / s);
    INFO("at rest: " << at_rest);
    CHECK(rel(b.f.cwiseQuotient(t), a.f) <= 1e-9);
    const MatrixXd A = t.cwiseInverse().asDiagonal() * b.dfdx * t.asDiagonal();
    const MatrixXd B = t.cwiseInverse().asDiagonal() * b.dfdu / s;
    CHECK(rel(A, a.dfdx) <= 1e-8);
    CHECK(rel(B, a.dfdu) <= 1e-8);
  }
}

TEST_CASE("discretize: at equilibria its Jacobians are c2d(linearize, zoh) for all three plants", "[discretize]") {
  for (const double Ts : {0.001, 0.02, 0.1}) {
    check_identity(Cart{}, Cart::State::Zero(), Cart::Input::Zero(), Ts);
    check_identity(Motor{}, Motor::State(0.7, 0.0, 0.0), Motor::Input::Zero(), Ts);
    const Arm arm;
    const auto t = trim(arm, TrimSpec<Arm>::hold_state({std::numbers::pi / 4, 0.0}));
    check_identity(arm, t.x, t.u, Ts);
  }
}

TEST_CASE("discretize: the sensitivities agree with central differences of the map away from equilibrium", "[discretize]") {
  const auto d = discretize(Cart{}, 0.05, tolerance(1e-12));
  const Cart::State x(0.4, -0.8, 0.2, 0.5);
  const Cart::Input u(1.5);
  const auto s = d.step(x, u);
  MatrixXd S(4, 5);
  S << s.dfdx, s.dfdu;
  CHECK(rel(S, central_differences(d, x, u)) <= 1e-6);
  // The map alone and the map with sensitivities are the same integration to the tolerance.
  CHECK(rel(s.f, d.f(x, u)) <= 1e-10);
  CHECK(d.dfdx(x, u) == s.dfdx);
  CHECK(d.dfdu(x, u) == s.dfdu);
  CHECK(s.stats.steps > 0);

  const Arm arm;
  const auto da = discretize(arm, 0.1, tolerance(1e-12));
  const Arm::State xa(1.0, 2.0);
  const Arm::Input ua(0.3);
  const auto sa = da.step(xa, ua);
  MatrixXd Sa(2, 3);
  Sa << sa.dfdx, sa.dfdu;
  CHECK(rel(Sa, central_differences(da, xa, ua)) <= 1e-6);
}

TEST_CASE("discretize: the sensitivities converge as the tolerance tightens", "[discretize]") {
  const Cart::State x(0.4, -0.8, 0.2, 0.5);
  const Cart::Input u(1.5);
  const auto reference = discretize(Cart{}, 0.1, tolerance(1e-13)).step(x, u);
  double previous = HUGE_VAL;
  for (const double rtol : {1e-5, 1e-7, 1e-9, 1e-11}) {
    const auto s = discretize(Cart{}, 0.1, tolerance(rtol)).step(x, u);
    const double err = std::max(rel(s.dfdx, reference.dfdx), rel(s.dfdu, reference.dfdu));
    INFO("rtol " << rtol << ": error " << err);
    CHECK(err <= 200 * rtol);
    CHECK(err < previous);
    previous = err;
  }
}

TEST_CASE("discretize: the linear DC motor's map is c2d's at any point; the map is one sample of simulate()", "[discretize]") {
  const Motor motor;
  const double Ts = 0.01;
  const StateSpace zoh = c2d(StateSpace(linearize(motor, Motor::State::Zero(), Motor::Input::Zero())), Ts, Discretization::zoh);
  const auto d = discretize(motor, Ts, tolerance(1e-12));
  const Motor::State x(0.3, -1.0, 0.5);
  const Motor::Input u(2.0);
  const auto s = d.step(x, u);
  CHECK(rel(s.dfdx, zoh.A()) <= 1e-9);
  CHECK(rel(s.dfdu, zoh.B()) <= 1e-9);
  CHECK(rel(s.f, zoh.A() * x + zoh.B() * u) <= 1e-9);

  const Cart cart;
  const Cart::State xc(0.4, -0.8, 0.2, 0.5);
  const Cart::Input uc(1.5);
  SimulationOptions o = tolerance(1e-12);
  const Trajectory tr = simulate(cart, xc, constant_input<Cart>(uc), {0.0, 0.05}, o);
  CHECK(rel(discretize(cart, 0.05, o).f(xc, uc), tr.x.col(1)) <= 1e-9);
}

TEST_CASE("discretize: a copy has its own memory and gives the same results", "[discretize]") {
  const auto d = discretize(Cart{}, 0.05);
  const Cart::State x(0.1, 0.0, 0.0, 0.0);
  const Cart::Input u(0.2);
  const auto a = d.step(x, u);
  auto copy = d;
  const auto b = copy.step(x, u);
  CHECK(a.f == b.f);
  CHECK(a.dfdx == b.dfdx);
  CHECK(a.dfdu == b.dfdu);
  // Many calls reuse the memory, with the same result each time.
  for (int k = 0; k < 3; ++k) CHECK(d.step(x, u).dfdx == a.dfdx);
  CHECK(d.f(x, u) == d.f(x, u));
}

TEST_CASE("discretize: refusals name what is wrong", "[discretize][errors]") {
  const Cart cart;
  CHECK_THROWS_WITH(discretize(cart, 0.0), Catch::Contains("sample time"));
  CHECK_THROWS_WITH(discretize(cart, -0.1), Catch::Contains("sample time"));
  CHECK_THROWS_WITH(discretize(cart, NAN), Catch::Contains("sample time"));
  CHECK_THROWS_WITH(discretize(cart, HUGE_VAL), Catch::Contains("sample time"));
  SimulationOptions adams;
  adams.method = Method::adams;
  CHECK_THROWS_WITH(discretize(cart, 0.1, adams), Catch::Contains("bdf"));
  SimulationOptions bad;
  bad.rtol = -1;
  CHECK_THROWS_WITH(discretize(cart, 0.1, bad), Catch::Contains("rtol"));
  const auto d = discretize(cart, 0.1);
  CHECK_THROWS_WITH(d.f(Cart::State(0.0, NAN, 0.0, 0.0), Cart::Input::Zero()), Catch::Contains("x[1]"));
  CHECK_THROWS_WITH(d.step(Cart::State::Zero(), Cart::Input(HUGE_VAL)), Catch::Contains("u[0]"));
  // Tolerances so far apart that a sensitivity's scale (atol / rtol at a zero state) underflows:
  // an answer or a SimulationError, never a CVODES setup failure (found by fuzz_simulate).
  SimulationOptions apart;
  apart.rtol = 1e20;
  apart.atol = 1e-310;
  try {
    const auto s = discretize(cart, 0.1, apart).step(Cart::State::Zero(), Cart::Input::Zero());
    CHECK(s.dfdx.allFinite());
  } catch (const SimulationError&) {
  }
  // A sample too long for the step limit: a SimulationError with CVODE's flag, not a hang.
  SimulationOptions few;
  few.max_steps = 3;
  const auto short_budget = discretize(cart, 10.0, few);
  try {
    short_budget.step(Cart::State(1.0, 0.0, 0.0, 0.0), Cart::Input::Zero());
    FAIL("no SimulationError");
  } catch (const SimulationError& e) {
    CHECK(e.flag() == "CV_TOO_MUCH_WORK");
    CHECK(std::isfinite(e.time()));
  }
}
