#include "plantkit/detail/integrator.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>

#include <catch2/catch.hpp>

#include "plantkit/plants/cart_pendulum.hpp"
#include "plantkit/plants/dc_motor.hpp"
#include "plantkit/simulate.hpp"

using namespace plantkit;
using Cart = CartPendulum<>;
using Motor = DcMotor<>;

namespace {

struct UserError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

const auto zero_input = constant_input<Cart>(Cart::Input::Zero());

}  // namespace

TEST_CASE("integrator: too much work is a SimulationError with the flag, the time and the partial trajectory", "[integrator][errors]") {
  SimulationOptions o;
  o.max_steps = 20;
  try {
    simulate(Cart{}, Cart::State(0.1, 0, 0, 0), zero_input, output_times(0.0, 10.0, 1.0), o);
    FAIL("no SimulationError");
  } catch (const SimulationError& e) {
    CHECK(e.flag() == "CV_TOO_MUCH_WORK");
    CHECK_THAT(e.what(), Catch::Contains("CV_TOO_MUCH_WORK") && Catch::Contains("at t = "));
    CHECK(e.time() > 0.0);
    const Trajectory& partial = e.trajectory();
    REQUIRE(!partial.t.empty());
    CHECK(partial.t.front() == 0.0);
    CHECK(partial.t.back() <= e.time());
    CHECK(partial.x.cols() == static_cast<Eigen::Index>(partial.t.size()));
    CHECK(partial.x.allFinite());
    CHECK(partial.stats.steps > 0);
  }
}

TEST_CASE("integrator: a tolerance that cannot be met is a SimulationError naming CVODE's flag", "[integrator][errors]") {
  SimulationOptions o;
  o.rtol = 1e-30;
  o.atol = 1e-300;
  CHECK_THROWS_MATCHES(simulate(Cart{}, Cart::State(0.1, 0, 0, 0), zero_input, {0.0, 1.0}, o), SimulationError,
                       Catch::Matchers::Predicate<SimulationError>([](const SimulationError& e) {
                         return e.flag() == "CV_TOO_MUCH_ACC";
                       }, "flag CV_TOO_MUCH_ACC"));
}

TEST_CASE("integrator: an exception from the user's input is rethrown unchanged after CVODE returns", "[integrator][errors]") {
  const auto throwing = [](double t, const Cart::State&) -> Cart::Input {
    if (t > 0.5) throw UserError("controller lost its sensor");
    return Cart::Input::Zero();
  };
  for (const Method m : {Method::bdf, Method::adams}) {
    SimulationOptions o;
    o.method = m;
    CHECK_THROWS_AS(simulate(Cart{}, Cart::State(0.1, 0, 0, 0), throwing, output_times(0.0, 1.0, 0.1), o), UserError);
    CHECK_THROWS_WITH(simulate(Cart{}, Cart::State(0.1, 0, 0, 0), throwing, output_times(0.0, 1.0, 0.1), o),
                      "controller lost its sensor");
  }
  std::vector<Event<Cart>> events{{[](double t, const Cart::State&) -> double {
                                     if (t > 0.2) throw UserError("event");
                                     return 1.0;
                                   }, Direction::both, EventAction::stop, "bad"}};
  CHECK_THROWS_AS(simulate(Cart{}, Cart::State(0.1, 0, 0, 0), zero_input, output_times(0.0, 1.0, 0.1), {}, events), UserError);
  // The simulator is usable again after a failure.
  Simulator<Cart> sim(Cart{});
  CHECK_THROWS_AS(sim.run(Cart::State(0.1, 0, 0, 0), throwing, {0.0, 1.0}), UserError);
  CHECK(sim.run(Cart::State(0.1, 0, 0, 0), zero_input, {0.0, 1.0}).t.size() == 2);
}

TEST_CASE("integrator: a NaN input stops the run at once, named, and never reaches the result", "[integrator][errors]") {
  // The input is NaN from t = 0.5 on: no smaller step can mend that.
  long calls = 0;
  const auto poisoned = [&calls](double t, const Cart::State&) {
    ++calls;
    return Cart::Input(t < 0.5 ? 0.0 : std::numeric_limits<double>::quiet_NaN());
  };
  try {
    simulate(Cart{}, Cart::State(0.1, 0, 0, 0), poisoned, output_times(0.0, 1.0, 0.1));
    FAIL("no SimulationError");
  } catch (const SimulationError& e) {
    INFO(e.what());
    CHECK(e.flag() == "INPUT_NOT_FINITE");
    CHECK_THAT(e.what(), Catch::Contains("the input is not finite") && Catch::Contains("u = [nan]"));
    CHECK(calls < 2000);  // was about 150,000 before CVODE gave up with CV_TOO_MUCH_WORK
    CHECK(e.time() <= 0.5);
    CHECK(e.trajectory().x.allFinite());
    CHECK(e.trajectory().t.size() == 5);  // 0, 0.1, ..., 0.4: the NaN starts at 0.5
  }
}

TEST_CASE("integrator: invalid arguments are refused, naming the argument", "[integrator][arguments]") {
  const Cart cart;
  const Cart::State x0(0.1, 0, 0, 0);
  Cart::State nan_x0 = x0;
  nan_x0(2) = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_WITH(simulate(cart, nan_x0, zero_input, {0.0, 1.0}), Catch::Contains("x0[2] (x) = nan"));
  CHECK_THROWS_WITH(simulate(cart, x0, zero_input, {}), Catch::Contains("at least the start time"));
  CHECK_THROWS_WITH(simulate(cart, x0, zero_input, {0.0, 1.0, 1.0}), Catch::Contains("increase strictly"));
  CHECK_THROWS_WITH(simulate(cart, x0, zero_input, {0.0, std::numeric_limits<double>::infinity()}),
                    Catch::Contains("times[1] = inf is not finite"));
  const auto with = [](auto change) {
    SimulationOptions o;
    change(o);
    return o;
  };
  CHECK_THROWS_WITH(simulate(cart, x0, zero_input, {0.0, 1.0}, with([](auto& o) { o.rtol = 0.0; })),
                    Catch::Contains("rtol = 0 must be finite and > 0"));
  CHECK_THROWS_WITH(simulate(cart, x0, zero_input, {0.0, 1.0}, with([](auto& o) { o.atol = -1e-9; })),
                    Catch::Contains("atol = -1e-09"));
  CHECK_THROWS_WITH(simulate(cart, x0, zero_input, {0.0, 1.0}, with([](auto& o) { o.atol_per_state = {1e-9, 1e-9}; })),
                    Catch::Contains("atol_per_state has 2 entries for 4 states"));
  CHECK_THROWS_WITH(simulate(cart, x0, zero_input, {0.0, 1.0}, with([](auto& o) { o.max_order = 7; })),
                    Catch::Contains("max_order = 7"));
  CHECK_THROWS_WITH(simulate(cart, x0, zero_input, {0.0, 1.0}, with([](auto& o) { o.stop_time = 0.5; })),
                    Catch::Contains("stop_time = 0.5"));
  // A subnormal step bound: CVODE's 1 / max_step overflowed, the step became 0 and CVODE reported
  // the output time reached from the initial state (found by fuzz_simulate through discretize).
  for (const auto method : {Method::bdf, Method::adams}) {
    CHECK_THROWS_WITH(simulate(cart, x0, zero_input, {0.0, 1.0}, with([&](auto& o) { o.method = method, o.max_step = 1.4e-309; })),
                      Catch::Contains("max_step = 1.4e-309 is too small"));
    CHECK_THROWS_WITH(simulate(cart, x0, zero_input, {0.0, 0.0027}, with([&](auto& o) { o.method = method, o.max_step = 8e-227; })),
                      Catch::Contains("max_step = 8e-227 is too small"));
    CHECK_THROWS_WITH(simulate(cart, x0, zero_input, {0.0, 1.0}, with([&](auto& o) { o.method = method, o.initial_step = 1e-310; })),
                      Catch::Contains("initial_step = 1e-310 is too small"));
  }
  CHECK_THROWS_WITH(output_times(0.0, 1.0, 0.0), Catch::Contains("dt = 0"));
  CHECK_THROWS_AS(PiecewiseConstantInput<Cart>({1.0, 0.5}, {Cart::Input(0), Cart::Input(1), Cart::Input(2)}),
                  std::invalid_argument);
}

TEST_CASE("integrator: options are honoured: per-state tolerances, maximum step, stop time, statistics", "[integrator][options]") {
  const Motor motor;
  SimulationOptions o;
  o.atol_per_state = {1e-10, 1e-10, 1e-12};
  o.max_step = 0.01;
  o.stop_time = 1.0;
  const auto tr = simulate(motor, Motor::State::Zero(), constant_input<Motor>(Motor::Input(1.0)), output_times(0.0, 1.0, 0.5), o);
  CHECK(tr.t == std::vector<double>{0.0, 0.5, 1.0});
  CHECK(tr.stats.steps >= 100);  // at most 0.01 per step
  CHECK(tr.stats.jac_evals > 0);
  CHECK(tr.stats.rhs_evals > tr.stats.steps);
  SimulationOptions a;
  a.method = Method::adams;
  const auto ta = simulate(motor, Motor::State::Zero(), constant_input<Motor>(Motor::Input(1.0)), {0.0, 1.0}, a);
  CHECK(ta.stats.jac_evals == 0);  // fixed-point iteration needs no Jacobian
  CHECK((ta.x.col(1) - tr.x.col(2)).norm() < 1e-6);
}

TEST_CASE("integrator: output times are t0, t0 + dt, ..., t_end", "[integrator]") {
  CHECK(output_times(0.0, 1.0, 0.25) == std::vector<double>{0.0, 0.25, 0.5, 0.75, 1.0});
  const auto t = output_times(0.0, 1.0, 0.3);
  CHECK(t == std::vector<double>{0.0, 0.3, 0.6, 0.8999999999999999, 1.0});
  CHECK(output_times(0.0, 1.0, 0.1).back() == 1.0);
  CHECK(output_times(0.0, 1.0, 0.1).size() == 11);
}
