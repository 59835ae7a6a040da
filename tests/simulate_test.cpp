#include "plantkit/simulate.hpp"

#include <cmath>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

#include <catch2/catch.hpp>
#include <unsupported/Eigen/MatrixFunctions>

#include "plantkit/linearize.hpp"
#include "plantkit/plants/cart_pendulum.hpp"
#include "plantkit/plants/dc_motor.hpp"
#include "plantkit/plants/manipulator.hpp"
#include "plantkit/trim.hpp"

using namespace plantkit;

namespace {

using Motor = DcMotor<>;
using Cart = CartPendulum<>;
using Arm = Manipulator<>;

// Every method of this build: BDF, Adams, and Dormand-Prince when Boost.Odeint is present.
std::vector<Method> built_methods() {
  std::vector<Method> m{Method::bdf, Method::adams};
  if (PLANTKIT_HAS_ODEINT) m.push_back(Method::dopri5);
  return m;
}

SimulationOptions tight(Method method = Method::bdf) {
  SimulationOptions o;
  o.method = method;
  o.rtol = 1e-12;
  o.atol = 1e-14;
  return o;
}

// x(t) of x' = A x + B u for constant u, from the matrix exponential of [A B u; 0 0].
Eigen::Vector3d motor_exact(const Motor& motor, const Eigen::Vector3d& x0, double V, double t) {
  const auto m = linearize(motor, Motor::State::Zero(), Motor::Input::Zero());
  Eigen::Matrix4d aug = Eigen::Matrix4d::Zero();
  aug.topLeftCorner<3, 3>() = m.A;
  aug.topRightCorner<3, 1>() = m.B * V;
  const Eigen::Matrix4d E = (aug * t).exp();
  return E.topLeftCorner<3, 3>() * x0 + E.topRightCorner<3, 1>();
}

double cart_energy(const CartPendulumParams& p, const Cart::State& x) {
  const double c = std::cos(x(0)), w = x(1), v = x(3);
  return 0.5 * (p.M + p.m) * v * v + p.m * p.l * c * v * w + 0.5 * p.m * p.l * p.l * w * w + p.m * p.g * p.l * c;
}

double cart_momentum(const CartPendulumParams& p, const Cart::State& x) {
  return (p.M + p.m) * x(3) + p.m * p.l * std::cos(x(0)) * x(1);
}

// Largest max-norm error of a trajectory against exact(t) at its output times; relative to
// max(1, |exact(t)|) if asked.
template <class Exact>
double worst_error(const Trajectory& tr, const Exact& exact, bool relative = false) {
  double worst = 0.0;
  for (std::size_t k = 0; k < tr.t.size(); ++k) {
    const Eigen::VectorXd e = exact(tr.t[k]);
    const double err = (tr.x.col(static_cast<Eigen::Index>(k)) - e).cwiseAbs().maxCoeff();
    worst = std::max(worst, relative ? err / std::max(1.0, e.norm()) : err);
  }
  return worst;
}

// Error of a DC motor trajectory from rest under a 2 V step at t = 1, against the exact
// piecewise solution (0 before the step, the matrix exponential after it).
double step_response_error(const Motor& motor, const Trajectory& tr) {
  return worst_error(tr, [&](double t) -> Eigen::Vector3d {
    return t < 1.0 ? Eigen::Vector3d::Zero() : motor_exact(motor, Eigen::Vector3d::Zero(), 2.0, t - 1.0);
  });
}

}  // namespace

TEST_CASE("simulate: the DC motor's step response equals the matrix-exponential solution", "[simulate][dc_motor]") {
  const Motor motor;
  for (const Method method : {Method::bdf, Method::adams}) {
    const Eigen::Vector3d x0(0.3, -1.0, 0.5);
    const auto tr = simulate(motor, x0, constant_input<Motor>(Motor::Input(1.0)), output_times(0.0, 5.0, 0.05), tight(method));
    REQUIRE(tr.t.size() == 101);
    const double worst = worst_error(tr, [&](double t) { return motor_exact(motor, x0, 1.0, t); }, /*relative=*/true);
    INFO("method " << (method == Method::bdf ? "bdf" : "adams") << ": worst relative error " << worst);
    CHECK(worst <= 1e-9);  // rtol 1e-12: global error a small multiple of it
    CHECK(tr.u.row(0).isConstant(1.0));
  }
}

TEST_CASE("simulate: the frictionless cart pendulum conserves energy and horizontal momentum", "[simulate][cart_pendulum][physics]") {
  const Cart cart;
  const auto& p = cart.params();
  // Adams is the method for this non-stiff conservative problem; BDF's numerical damping lets the
  // energy drift by about 2e-9 over the same 20 s at rtol 1e-12 (held to 1e-8 below).
  for (const auto& [method, bound] : {std::pair{Method::adams, 1e-9}, std::pair{Method::bdf, 1e-8}})
  for (const double theta0 : {0.1, std::numbers::pi - 0.3}) {  // released near upright and near hanging
    const Cart::State x0(theta0, 0.0, 0.0, 0.5);
    const auto tr = simulate(cart, x0, constant_input<Cart>(Cart::Input::Zero()), output_times(0.0, 20.0, 0.1), tight(method));
    const double E0 = cart_energy(p, x0), P0 = cart_momentum(p, x0);
    double dE = 0.0, dP = 0.0;
    for (Eigen::Index k = 0; k < tr.x.cols(); ++k) {
      dE = std::max(dE, std::abs(cart_energy(p, tr.x.col(k)) - E0) / std::abs(E0));
      dP = std::max(dP, std::abs(cart_momentum(p, tr.x.col(k)) - P0) / std::abs(P0));
    }
    INFO("theta0 = " << theta0 << ": energy drift " << dE << ", momentum drift " << dP << ", steps " << tr.stats.steps);
    CHECK(dE < bound);
    CHECK(dP < bound);
  }
}

TEST_CASE("simulate: the manipulator without friction conserves its energy", "[simulate][manipulator][physics]") {
  ManipulatorParams p;
  p.B = 0.0;
  const Arm arm(p);
  const Arm::State x0(std::numbers::pi - 0.5, 0.0);
  const auto tr = simulate(arm, x0, constant_input<Arm>(Arm::Input::Zero()), output_times(0.0, 10.0, 0.1), tight());
  const auto energy = [&](const Arm::State& x) {
    return 0.5 * p.inertia() * x(1) * x(1) + p.first_moment() * p.g * std::sin(x(0));
  };
  double drift = 0.0;
  for (Eigen::Index k = 0; k < tr.x.cols(); ++k) drift = std::max(drift, std::abs(energy(tr.x.col(k)) - energy(x0)));
  INFO("energy drift " << drift << " of scale " << p.first_moment() * p.g);
  CHECK(drift / (p.first_moment() * p.g) < 1e-9);
}

TEST_CASE("simulate: near an equilibrium the nonlinear response follows the linear one to second order", "[simulate][linearize]") {
  // The manipulator at rest at pi/4: cos(theta) has a quadratic term there, so the gap between the
  // nonlinear and the linear response shrinks exactly as the square of the initial deviation.
  // (The cart pendulum's f is odd about the upright: there the gap is cubic.)
  const Arm arm;
  const auto eq = trim(arm, TrimSpec<Arm>::hold_state({std::numbers::pi / 4, 0.0}));
  const auto lin = linearize(arm, eq.x, eq.u);
  const Arm::State d(0.5, -1.0);
  const double T = 0.5;
  const auto gap = [&](double eps) {
    const auto tr = simulate(arm, Arm::State(eq.x + eps * d), constant_input<Arm>(eq.u), {0.0, T}, tight());
    const Arm::State linear = eq.x + (lin.A * T).exp() * (eps * d);
    return (tr.x.col(1) - linear).norm();
  };
  const double g1 = gap(1e-2), g2 = gap(5e-3), g3 = gap(2.5e-3);
  INFO("gaps " << g1 << " " << g2 << " " << g3);
  CHECK(g1 / g2 == Approx(4.0).margin(0.3));
  CHECK(g2 / g3 == Approx(4.0).margin(0.3));
}

TEST_CASE("simulate: an equilibrium found by trim stays put", "[simulate][trim]") {
  const Arm arm;
  for (const double theta_bar : {std::numbers::pi / 4, -std::numbers::pi / 2}) {
    const auto eq = trim(arm, TrimSpec<Arm>::hold_state({theta_bar, 0.0}));
    // Above the horizontal the rest is unstable (growth e^(2.9 t)): 3 s keeps rounding visible but small.
    const double T = theta_bar > 0 ? 3.0 : 20.0;
    const auto tr = simulate(arm, eq.x, constant_input<Arm>(eq.u), output_times(0.0, T, 0.5), tight());
    const double dev = (tr.x.colwise() - eq.x).cwiseAbs().maxCoeff();
    INFO("theta_bar = " << theta_bar << ": largest deviation " << dev);
    CHECK(dev <= 1e-9);
  }
}

TEST_CASE("simulate: the error shrinks with the tolerance, for BDF and for Adams", "[simulate][convergence]") {
  const Arm arm;
  const Arm::State x0(std::numbers::pi - 0.5, 0.0);
  const std::vector<double> times{0.0, 5.0};
  SimulationOptions ref = tight();
  ref.rtol = 1e-13;
  ref.atol = 1e-15;
  const Arm::State exact = simulate(arm, x0, constant_input<Arm>(Arm::Input::Zero()), times, ref).x.col(1);
  for (const Method method : {Method::bdf, Method::adams}) {
    double previous = HUGE_VAL;
    for (const double rtol : {1e-4, 1e-7, 1e-10}) {  // Adams is not monotone over smaller ratios
      SimulationOptions o;
      o.method = method;
      o.rtol = rtol;
      o.atol = rtol * 1e-2;
      const double err = (simulate(arm, x0, constant_input<Arm>(Arm::Input::Zero()), times, o).x.col(1) - exact).norm();
      INFO((method == Method::bdf ? "bdf" : "adams") << " rtol " << rtol << ": error " << err);
      CHECK(err < previous);
      CHECK(err < 1e4 * rtol);
      previous = err;
    }
  }
}

TEST_CASE("simulate: a step at t = 1 with its breakpoint gives the exact piecewise solution", "[simulate][breakpoints]") {
  const Motor motor;
  const auto step = step_input<Motor>(1.0, Motor::Input(0.0), Motor::Input(2.0));
  const auto tr = simulate(motor, Motor::State::Zero(), step, output_times(0.0, 4.0, 0.25), tight());
  CHECK(tr.stats.restarts == 1);
  for (std::size_t k = 0; k < tr.t.size(); ++k) {
    CHECK(tr.u(0, static_cast<Eigen::Index>(k)) == (tr.t[k] < 1.0 ? 0.0 : 2.0));  // right-continuous
  }
  const double worst = step_response_error(motor, tr);
  INFO("worst error " << worst);
  CHECK(worst <= 1e-9);
}

TEST_CASE("simulate: an event fires at the analytic crossing time", "[simulate][events]") {
  const Motor motor;
  // theta(t) under V = 1 from rest crosses 0.1 rad once; find it by bisection on the exact solution.
  double lo = 0.0, hi = 5.0;
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    (motor_exact(motor, Eigen::Vector3d::Zero(), 1.0, mid)(0) < 0.1 ? lo : hi) = mid;
  }
  std::vector<Event<Motor>> events{
      {[](double, const Motor::State& x) { return x(0) - 0.1; }, Direction::rising, EventAction::record, "theta = 0.1"},
      {[](double, const Motor::State& x) { return x(0) - 0.2; }, Direction::rising, EventAction::stop, "theta = 0.2"}};
  const auto tr = simulate(motor, Motor::State::Zero(), constant_input<Motor>(Motor::Input(1.0)),
                           output_times(0.0, 10.0, 0.1), tight(), events);
  REQUIRE(tr.events.size() == 2);
  CHECK(tr.events[0].index == 0);
  CHECK(tr.events[0].direction == 1);
  CHECK(tr.events[0].t == Approx(lo).epsilon(1e-9));
  CHECK(tr.events[0].x(0) == Approx(0.1).epsilon(1e-9));
  CHECK(tr.events[1].index == 1);
  CHECK(tr.stopped_by_event);
  CHECK(tr.t.back() < tr.events[1].t);  // output stops at the event
  CHECK(tr.t.size() < 101);
}

TEST_CASE("simulate: a reused simulator gives bit-identical results to fresh runs", "[simulate][reuse]") {
  const Cart cart;
  SimulationOptions o;
  Simulator<Cart> sim(cart, o);
  const auto times = output_times(0.0, 2.0, 0.1);
  for (const double theta0 : {0.3, -0.2, 0.1, 0.3}) {
    const Cart::State x0(theta0, 0.0, 0.0, 0.0);
    const auto reused = sim.run(x0, constant_input<Cart>(Cart::Input::Zero()), times);
    const auto fresh = simulate(cart, x0, constant_input<Cart>(Cart::Input::Zero()), times, o);
    CHECK(reused.x == fresh.x);  // exactly
    CHECK(reused.stats.steps == fresh.stats.steps);
    CHECK(reused.stats.rhs_evals == fresh.stats.rhs_evals);
    CHECK(reused.stats.jac_evals == fresh.stats.jac_evals);
  }
  // Also across a method change, and with events and breakpoints.
  sim.options().method = Method::adams;
  const auto a = sim.run(Cart::State(0.2, 0, 0, 0), step_input<Cart>(0.5, Cart::Input(0.0), Cart::Input(1.0)), times);
  SimulationOptions oa = o;
  oa.method = Method::adams;
  const auto b = simulate(cart, Cart::State(0.2, 0, 0, 0), step_input<Cart>(0.5, Cart::Input(0.0), Cart::Input(1.0)), times, oa);
  CHECK(a.x == b.x);
}

TEST_CASE("simulate: a state-feedback controller stabilises the upright pendulum", "[simulate][feedback]") {
  const Cart cart;
  // u = -K x with gains placing the closed-loop poles in the left half-plane (checked below).
  const Eigen::RowVector4d K(-40.0, -7.0, -3.0, -5.0);
  const auto lin = linearize(cart, Cart::State::Zero(), Cart::Input::Zero());
  const Eigen::Matrix4d closed = lin.A - lin.B * K;
  REQUIRE((closed.eigenvalues().real().array() < 0).all());
  const auto controller = [&](double, const Cart::State& x) { return Cart::Input(-K.dot(x)); };
  const auto tr = simulate(cart, Cart::State(0.1, 0, 0, 0), controller, output_times(0.0, 15.0, 0.5));
  CHECK(tr.x.col(tr.x.cols() - 1).norm() < 1e-3);
  CHECK(tr.u(0, 0) == Approx(-K.dot(Cart::State(0.1, 0, 0, 0))));
}

#if PLANTKIT_HAS_ODEINT
TEST_CASE("simulate: Dormand-Prince matches the exact DC motor and CVODE to the tolerance asked", "[simulate][dopri5]") {
  const Motor motor;
  SimulationOptions o;
  o.method = Method::dopri5;
  o.rtol = 1e-10;
  o.atol = 1e-12;
  const Eigen::Vector3d x0(0.3, -1.0, 0.5);
  const auto tr = simulate(motor, x0, constant_input<Motor>(Motor::Input(1.0)), output_times(0.0, 5.0, 0.05), o);
  REQUIRE(tr.t.size() == 101);
  const double worst = worst_error(tr, [&](double t) { return motor_exact(motor, x0, 1.0, t); });
  INFO("worst error " << worst << ", steps " << tr.stats.steps);
  CHECK(worst <= 1e-7);
  CHECK(tr.stats.steps > 0);
  CHECK(tr.stats.rhs_evals >= 6 * tr.stats.steps);  // six stages per step with FSAL
  CHECK(tr.stats.jac_evals == 0);

  // The cart pendulum swinging about the hanging rest, against CVODE BDF at a tight tolerance.
  const Cart cart;
  const Cart::State c0(std::numbers::pi - 0.5, 0.0, 0.0, 0.2);
  const auto times = output_times(0.0, 10.0, 0.1);
  const auto reference = simulate(cart, c0, constant_input<Cart>(Cart::Input::Zero()), times, tight());
  for (const double rtol : {1e-6, 1e-9}) {
    SimulationOptions d;
    d.method = Method::dopri5;
    d.rtol = rtol;
    d.atol = rtol * 1e-2;
    const auto dp = simulate(cart, c0, constant_input<Cart>(Cart::Input::Zero()), times, d);
    const double err = (dp.x - reference.x).cwiseAbs().maxCoeff();
    INFO("rtol " << rtol << ": largest difference from CVODE " << err);
    CHECK(err <= 1e3 * rtol);
  }
}

TEST_CASE("simulate: Dormand-Prince honours breakpoints and refuses events", "[simulate][dopri5]") {
  const Motor motor;
  SimulationOptions o;
  o.method = Method::dopri5;
  o.rtol = 1e-11;
  o.atol = 1e-13;
  const auto tr = simulate(motor, Motor::State::Zero(), step_input<Motor>(1.0, Motor::Input(0.0), Motor::Input(2.0)),
                           output_times(0.0, 4.0, 0.25), o);
  CHECK(tr.stats.restarts == 1);
  const double worst = step_response_error(motor, tr);
  INFO("worst error " << worst);
  CHECK(worst <= 1e-8);
  std::vector<Event<Motor>> events{{[](double, const Motor::State& x) { return x(0) - 0.1; }, Direction::rising,
                                    EventAction::stop, "theta"}};
  CHECK_THROWS_WITH(simulate(motor, Motor::State::Zero(), constant_input<Motor>(Motor::Input(1.0)), {0.0, 1.0}, o, events),
                    Catch::Contains("events need a CVODE method"));
  o.atol_per_state = {1e-9, 1e-9, 1e-9};
  CHECK_THROWS_WITH(simulate(motor, Motor::State::Zero(), constant_input<Motor>(Motor::Input(1.0)), {0.0, 1.0}, o),
                    Catch::Contains("per-state absolute tolerances"));
}

TEST_CASE("simulate: Dormand-Prince reports NaN and too much work as SimulationError", "[simulate][dopri5]") {
  SimulationOptions o;
  o.method = Method::dopri5;
  const auto poisoned = [](double t, const Cart::State&) {
    return Cart::Input(t < 0.5 ? 0.0 : std::numeric_limits<double>::quiet_NaN());
  };
  try {
    simulate(Cart{}, Cart::State(0.1, 0, 0, 0), poisoned, output_times(0.0, 1.0, 0.1), o);
    FAIL("no SimulationError");
  } catch (const SimulationError& e) {
    CHECK(e.flag() == "INPUT_NOT_FINITE");
    CHECK(e.trajectory().x.allFinite());
    CHECK(e.trajectory().t.size() == 5);  // 0 .. 0.4: reaching 0.5 needs f at 0.5, which is NaN
  }
  o.max_steps = 3;
  CHECK_THROWS_AS(simulate(Cart{}, Cart::State(0.1, 0, 0, 0), constant_input<Cart>(Cart::Input::Zero()), {0.0, 10.0}, o),
                  SimulationError);
}
#endif

TEST_CASE("simulate: a constant input gives what the same value through a lambda gives, results and errors",
          "[simulate][input]") {
  // constant_input's value is screened once, when the run starts, instead of at every evaluation.
  const auto times = output_times(0.0, 2.0, 0.05);
  for (const Method m : built_methods()) {
    INFO("method " << static_cast<int>(m));
    SimulationOptions o;
    o.method = m;
    for (const double u : {0.0, 1.5, -3.0}) {
      const Trajectory a = simulate(Cart{}, Cart::State(0.1, 0, 0, 0), constant_input<Cart>(Cart::Input(u)), times, o);
      const Trajectory b = simulate(
          Cart{}, Cart::State(0.1, 0, 0, 0), [u](double, const Cart::State&) { return Cart::Input(u); }, times, o);
      CHECK(a.t == b.t);
      CHECK(a.x == b.x);
      CHECK(a.u == b.u);
      CHECK(a.stats.steps == b.stats.steps);
      CHECK(a.stats.rhs_evals == b.stats.rhs_evals);
    }
    for (const double bad : {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity()}) {
      const auto outcome = [&](const auto& input) {
        try {
          simulate(Cart{}, Cart::State(0.1, 0, 0, 0), input, times, o);
        } catch (const SimulationError& e) {
          return std::string(e.what()) + " | " + e.flag() + " | " + std::to_string(e.time()) + " | " +
                 std::to_string(e.trajectory().t.size()) + " | " + std::to_string(e.trajectory().stats.rhs_evals);
        }
        return std::string("no SimulationError");
      };
      const std::string constant = outcome(constant_input<Cart>(Cart::Input(bad)));
      INFO(constant);
      CHECK_THAT(constant, Catch::Contains("INPUT_NOT_FINITE") && Catch::Contains("t = 0"));
      CHECK(constant == outcome([bad](double, const Cart::State&) { return Cart::Input(bad); }));
    }
  }
}

TEST_CASE("simulate: a run that stops keeps the output times it reached, the first of the given times",
          "[simulate][errors]") {
  // The recorder copies the times once, when the run ends; the partial trajectory of a failure
  // must still hold exactly the output times before the failure, with their states and inputs.
  const std::vector<double> times{0.0, 0.05, 0.125, 0.3, 0.31, 0.45, 0.7, 0.9, 1.0};
  for (const Method m : built_methods()) {
    INFO("method " << static_cast<int>(m));
    SimulationOptions o;
    o.method = m;
    const auto poisoned = [](double t, const Cart::State&) {
      return Cart::Input(t < 0.5 ? 0.25 : std::numeric_limits<double>::quiet_NaN());
    };
    try {
      simulate(Cart{}, Cart::State(0.1, 0, 0, 0), poisoned, times, o);
      FAIL("no SimulationError");
    } catch (const SimulationError& e) {
      const Trajectory& tr = e.trajectory();
      REQUIRE(tr.t.size() == 6);  // 0 .. 0.45: the input is NaN from 0.5 on
      CHECK(std::vector<double>(times.begin(), times.begin() + 6) == tr.t);
      CHECK(tr.x.cols() == 6);
      CHECK(tr.u.cols() == 6);
      CHECK(tr.x.allFinite());
      CHECK((tr.u.array() == 0.25).all());
      CHECK(e.time() >= 0.45);
      CHECK(e.time() <= 0.5);
    }
    const Trajectory full = simulate(Cart{}, Cart::State(0.1, 0, 0, 0), constant_input<Cart>(Cart::Input(0.25)), times, o);
    CHECK(full.t == times);
  }
}
