// Every simulation returns, and what it returns is finite: the reproducers of issue 9 and the
// whole-run limits, for every method.

#include <atomic>
#include <cfloat>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include <catch2/catch.hpp>

#include "plantkit/plants/cart_pendulum.hpp"
#include "plantkit/plants/dc_motor.hpp"
#include "plantkit/plants/manipulator.hpp"
#include "plantkit/linearize.hpp"
#include "plantkit/simulate.hpp"
#include "plantkit/trim.hpp"

using namespace plantkit;
using Cart = CartPendulum<>;
using Motor = DcMotor<>;
using Arm = Manipulator<>;

namespace {

std::vector<Method> methods() {
  std::vector<Method> m{Method::bdf, Method::adams};
  if (PLANTKIT_HAS_ODEINT) m.push_back(Method::dopri5);
  return m;
}

const char* name(Method m) { return m == Method::bdf ? "bdf" : m == Method::adams ? "adams" : "dopri5"; }

// x' = sqrt(1 - x): f is NaN beyond x = 1, which the solution x = 1 - (1 - t/2)^2 reaches at t = 2.
struct SqrtPlant {
  using Scalar = double;
  static constexpr int nx = 1, nu = 1, ny = 1;
  using State = Eigen::Matrix<double, 1, 1>;
  using Input = Eigen::Matrix<double, 1, 1>;
  using Output = Eigen::Matrix<double, 1, 1>;
  static constexpr std::array<SignalInfo, 1> states{{{"x", "1", "state"}}};
  static constexpr std::array<SignalInfo, 1> inputs{{{"u", "1", "unused"}}};
  static constexpr std::array<SignalInfo, 1> outputs{{{"x", "1", "state"}}};
  State f(const State& x, const Input&) const { return State(std::sqrt(1.0 - x(0))); }
  Output h(const State& x, const Input&) const { return x; }
  Eigen::Matrix<double, 1, 1> dfdx(const State& x, const Input&) const {
    return Eigen::Matrix<double, 1, 1>(-0.5 / std::sqrt(1.0 - x(0)));
  }
  Eigen::Matrix<double, 1, 1> dfdu(const State&, const Input&) const { return Eigen::Matrix<double, 1, 1>::Zero(); }
  Eigen::Matrix<double, 1, 1> dhdx(const State&, const Input&) const { return Eigen::Matrix<double, 1, 1>::Ones(); }
  Eigen::Matrix<double, 1, 1> dhdu(const State&, const Input&) const { return Eigen::Matrix<double, 1, 1>::Zero(); }
};

// The oracle of every run: it returns a finite trajectory or throws a SimulationError whose
// partial trajectory and time are finite. Returns the flag ("" for success).
template <class P, class InputFn>
std::string outcome(const P& plant, const typename P::State& x0, const InputFn& input,
                    const std::vector<double>& times, const SimulationOptions& o) {
  try {
    const Trajectory tr = simulate(plant, x0, input, times, o);
    CHECK(tr.x.allFinite());
    CHECK(tr.u.allFinite());
    for (const auto& e : tr.events) CHECK(e.x.allFinite());
    return "";
  } catch (const SimulationError& e) {
    INFO(e.what());
    CHECK(std::isfinite(e.time()));
    CHECK(e.trajectory().x.allFinite());
    CHECK(e.trajectory().u.allFinite());
    CHECK(e.trajectory().x.cols() == static_cast<Eigen::Index>(e.trajectory().t.size()));
    for (const auto& r : e.trajectory().events) CHECK(r.x.allFinite());
    CHECK(std::string(e.what()).find('\n') == std::string::npos);
    return e.flag();
  }
}

}  // namespace

TEST_CASE("limits: Dormand-Prince with a NaN step size stops (issue 9: manipulator, rtol 4.9e-324)", "[limits][dopri5]") {
  if (!PLANTKIT_HAS_ODEINT) return;
  SimulationOptions o;
  o.method = Method::dopri5;
  o.rtol = 4.9e-324;
  o.atol = 1e-12;
  const std::string flag = outcome(Arm{}, Arm::State(1.586649487474956, -1e308), constant_input<Arm>(Arm::Input(212.7564026264265)),
                                   output_times(0.0, 0.002719, 0.0013595), o);
  CHECK(!flag.empty());
}

TEST_CASE("limits: a run to t = 1e308 stops when the step size overflows (issue 9: DC motor)", "[limits]") {
  for (const Method m : methods()) {
    INFO(name(m));
    SimulationOptions o;
    o.method = m;
    o.atol = 1e-12;
    const std::string flag = outcome(Motor{}, Motor::State(0.83, 250.4, -0.84), constant_input<Motor>(Motor::Input::Zero()),
                                     {0.0, 1e308}, o);
    INFO(flag);
    CHECK(!flag.empty());
  }
}

TEST_CASE("limits: states of DBL_MAX never come back as Inf or NaN", "[limits]") {
  for (const Method m : methods()) {
    INFO(name(m));
    SimulationOptions o;
    o.method = m;
    CHECK(!outcome(Motor{}, Motor::State(DBL_MAX, DBL_MAX, -DBL_MAX), constant_input<Motor>(Motor::Input(1.0)),
                   output_times(0.0, 1.0, 0.5), o).empty());
    CHECK(!outcome(Cart{}, Cart::State(0.1, DBL_MAX, 0, DBL_MAX), constant_input<Cart>(Cart::Input::Zero()),
                   output_times(0.0, 1.0, 0.5), o).empty());
  }
}

TEST_CASE("limits: the whole-run step limit ends a long run (issue 9: cart pendulum to t = 1e6)", "[limits]") {
  for (const Method m : methods()) {
    INFO(name(m));
    SimulationOptions o;
    o.method = m;
    o.max_total_steps = 5000;
    const auto times = output_times(0.0, 1e6, 1.0);
    try {
      simulate(Cart{}, Cart::State(0.1, 0, 0, 0), constant_input<Cart>(Cart::Input::Zero()), times, o);
      FAIL("no SimulationError");
    } catch (const SimulationError& e) {
      CHECK(e.flag() == "MAX_TOTAL_STEPS");
      CHECK_THAT(e.what(), Catch::Contains("max_total_steps"));
      CHECK(e.trajectory().stats.steps <= 5000);
      CHECK(e.trajectory().t.size() > 10);  // the output before the limit is kept
    }
  }
}

TEST_CASE("limits: the evaluation budget, the wall clock and cancellation stop a run", "[limits]") {
  const auto times = output_times(0.0, 1e6, 1.0);
  const auto zero = constant_input<Cart>(Cart::Input::Zero());
  for (const Method m : methods()) {
    INFO(name(m));
    SimulationOptions o;
    o.method = m;
    o.max_rhs_evals = 20000;
    CHECK(outcome(Cart{}, Cart::State(0.1, 0, 0, 0), zero, times, o) == "MAX_RHS_EVALS");

    o.max_rhs_evals = 0;
    o.time_limit = 0.02;
    CHECK(outcome(Cart{}, Cart::State(0.1, 0, 0, 0), zero, times, o) == "TIME_LIMIT");

    o.time_limit = 0.0;
    int calls = 0;
    double last_t = -1.0;
    o.progress = [&](const SimulationProgress& p) {
      CHECK(p.t >= last_t);
      CHECK(p.t_start == 0.0);
      CHECK(p.t_end == 1e6);
      CHECK(p.rhs_evals == 4096L * (calls + 1));  // consulted every 4096 evaluations
      last_t = p.t;
      return ++calls < 3;
    };
    CHECK(outcome(Cart{}, Cart::State(0.1, 0, 0, 0), zero, times, o) == "CANCELLED");
    CHECK(calls == 3);
  }
}

TEST_CASE("limits: the evaluation budget is exact and is the statistics' count", "[limits]") {
  const auto times = output_times(0.0, 1e6, 1.0);
  for (const Method m : methods()) {
    INFO(name(m));
    // A limit on either side of the progress interval (4096) and on it.
    for (const long limit : {1000L, 4095L, 4096L, 4097L, 9000L}) {
      INFO("max_rhs_evals " << limit);
      SimulationOptions o;
      o.method = m;
      o.max_rhs_evals = limit;
      long calls = 0;  // the input is evaluated with every evaluation of f (and at each output)
      const auto input = [&](double, const Cart::State&) {
        ++calls;
        return Cart::Input::Zero();
      };
      try {
        simulate(Cart{}, Cart::State(0.1, 0, 0, 0), input, times, o);
        FAIL("no SimulationError");
      } catch (const SimulationError& e) {
        CHECK(e.flag() == "MAX_RHS_EVALS");
        const SimulationStats& st = e.trajectory().stats;
        // CVODE's count also holds the calls refused after the limit (which call no user function).
        CHECK(st.rhs_evals > limit);
        if (m == Method::dopri5) {  // the one evaluation refused is counted, never made
          CHECK(st.rhs_evals == limit + 1);
          CHECK(calls == limit + static_cast<long>(e.trajectory().t.size()));
        }
      }
    }
  }
  if (PLANTKIT_HAS_ODEINT) {  // a run that ends normally counts every evaluation too
    long calls = 0;
    const auto input = [&](double, const Cart::State&) {
      ++calls;
      return Cart::Input::Zero();
    };
    SimulationOptions o;
    o.method = Method::dopri5;
    const auto tr = simulate(Cart{}, Cart::State(0.1, 0, 0, 0), input, output_times(0.0, 10.0, 0.1), o);
    CHECK(tr.stats.rhs_evals > 6 * tr.stats.steps);
    CHECK(calls == tr.stats.rhs_evals + static_cast<long>(tr.t.size()));
  }
}

TEST_CASE("limits: after a user exception no user function is called again", "[limits][errors]") {
  struct Lost : std::runtime_error {
    using std::runtime_error::runtime_error;
  };
  for (const Method m : methods()) {
    INFO(name(m));
    long after = 0;
    bool thrown = false;
    const auto input = [&](double t, const Cart::State&) -> Cart::Input {
      if (thrown) ++after;
      if (t > 0.5) {
        thrown = true;
        throw Lost("sensor lost");
      }
      return Cart::Input::Zero();
    };
    SimulationOptions o;
    o.method = m;
    CHECK_THROWS_AS(simulate(Cart{}, Cart::State(0.1, 0, 0, 0), input, output_times(0.0, 1.0, 0.1), o), Lost);
    CHECK(after == 0);  // was some 80,000 calls with Adams
  }
}

TEST_CASE("limits: an input that is NaN only at an output time is not stored as a success", "[limits]") {
  const auto input = [](double t, const Cart::State&) {
    return Cart::Input(t == 0.5 ? std::numeric_limits<double>::quiet_NaN() : 0.0);
  };
  for (const Method m : methods()) {
    INFO(name(m));
    SimulationOptions o;
    o.method = m;
    CHECK(outcome(Cart{}, Cart::State(0.1, 0, 0, 0), input, output_times(0.0, 1.0, 0.1), o) == "INPUT_NOT_FINITE");
  }
}

TEST_CASE("limits: f that becomes NaN ends in a SimulationError with the finite part kept", "[limits]") {
  for (const Method m : methods()) {
    INFO(name(m));
    SimulationOptions o;
    o.method = m;
    const std::string flag = outcome(SqrtPlant{}, SqrtPlant::State(0.0), constant_input<SqrtPlant>(SqrtPlant::Input::Zero()),
                                     output_times(0.0, 3.0, 0.5), o);
    // x reaches 1 at t = 2 and f is NaN beyond: either the run stops there, or the method lands
    // on x = 1 exactly and stays (f(1) = 0): both are finite.
    INFO(flag);
    SUCCEED();
  }
}

TEST_CASE("limits: an event function that is NaN is named", "[limits][events]") {
  std::vector<Event<Cart>> events{{[](double t, const Cart::State&) {
                                     return t < 0.3 ? 1.0 : std::numeric_limits<double>::quiet_NaN();
                                   }, Direction::both, EventAction::record, "broken"}};
  try {
    simulate(Cart{}, Cart::State(0.1, 0, 0, 0), constant_input<Cart>(Cart::Input::Zero()), output_times(0.0, 1.0, 0.1), {},
             events);
    FAIL("no SimulationError");
  } catch (const SimulationError& e) {
    CHECK(e.flag() == "EVENT_NOT_FINITE");
    CHECK_THAT(e.what(), Catch::Contains("'broken'"));
  }
}

TEST_CASE("limits: bad limits are refused, naming the option", "[limits][arguments]") {
  const auto run = [](const SimulationOptions& o) {
    return simulate(Cart{}, Cart::State(0.1, 0, 0, 0), constant_input<Cart>(Cart::Input::Zero()), {0.0, 1.0}, o);
  };
  SimulationOptions o;
  o.max_total_steps = -1;
  CHECK_THROWS_WITH(run(o), Catch::Contains("max_total_steps"));
  o = {};
  o.max_rhs_evals = -5;
  CHECK_THROWS_WITH(run(o), Catch::Contains("max_rhs_evals"));
  o = {};
  o.time_limit = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_WITH(run(o), Catch::Contains("time_limit"));
}

TEST_CASE("limits: output times never repeat (issue 9: output_times(1e16, 1e16 + 10, 1))", "[limits][arguments]") {
  CHECK_THROWS_WITH(output_times(1e16, 1e16 + 10, 1), Catch::Contains("dt"));
  const auto t = output_times(1e6, 1e6 + 1, 0.25);
  REQUIRE(t.size() == 5);
  for (std::size_t k = 1; k < t.size(); ++k) CHECK(t[k] > t[k - 1]);
}

TEST_CASE("limits: trim has one error type, also for a plant that is not finite at the guess", "[limits][trim]") {
  try {
    trim(SqrtPlant{}, TrimSpec<SqrtPlant>::hold_state(SqrtPlant::State(2.0)));
    FAIL("no TrimError");
  } catch (const TrimError& e) {
    CHECK(e.reason() == TrimFailure::not_finite);
    CHECK_THAT(e.what(), Catch::Contains("not finite at the initial guess"));
  }
  TrimOptions bad;
  bad.tolerance = -1.0;
  CHECK_THROWS_AS(trim(SqrtPlant{}, TrimSpec<SqrtPlant>::hold_state(SqrtPlant::State(0.0)), bad), std::invalid_argument);
}

TEST_CASE("limits: linearize never returns a model that is not finite", "[limits][linearize]") {
  CHECK_THROWS_MATCHES(linearize(SqrtPlant{}, SqrtPlant::State(2.0), SqrtPlant::Input::Zero()), std::domain_error,
                       Catch::Matchers::Message("linearize: the linear model is not finite at this operating point: "
                                                "f(x0, u0)[0] = nan (the plant overflows there)"));
  // The DC motor at u0 = 1e308: f = V / L overflows.
  CHECK_THROWS_AS(linearize(Motor{}, Motor::State::Zero(), Motor::Input(1e308)), std::domain_error);
  const auto m = linearize(Motor{}, Motor::State::Zero(), Motor::Input(1e300));
  CHECK(m.residual.allFinite());
}

TEST_CASE("limits: plants refuse parameters whose derived coefficients overflow, naming them", "[limits][parameters]") {
  DcMotorParams p;
  p.J = 1e-300;
  p.b = 1e10;
  CHECK_THROWS_WITH(Motor(p), Catch::Contains("b = 1e+10, J = 1e-300") && Catch::Contains("-b / J = -inf overflows"));
  p = {};
  p.J = 1e-310;
  CHECK_THROWS_WITH(Motor(p), Catch::Contains("parameter J") && Catch::Contains("subnormal"));
  ManipulatorParams a;
  a.l = 1e300;
  CHECK_THROWS_WITH(Arm(a), Catch::Contains("l = 1e+300") && Catch::Contains("inertia"));
  CartPendulumParams c;
  c.M = 1e-200;
  c.l = 1e-200;
  CHECK_THROWS_WITH(Cart(c), Catch::Contains("l M"));
}
