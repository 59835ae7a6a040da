// Sampled-data simulation: against continuous runs, against the discrete model's recursion, the
// delay, measurements, Simulator reuse, and the cart pendulum held by a dlqr controller.
#include "plantkit/sampled.hpp"

#include <cmath>
#include <stdexcept>
#include <vector>

#include <catch2/catch.hpp>

#include "plantkit/control_design.hpp"
#include "plantkit/discrete.hpp"
#include "plantkit/linearize.hpp"
#include "plantkit/plants/cart_pendulum.hpp"
#include "plantkit/plants/dc_motor.hpp"

using namespace plantkit;
using Eigen::MatrixXd;
using Eigen::VectorXd;
using Motor = DcMotor<>;
using Cart = CartPendulum<>;

namespace {

SimulationOptions tight() {
  SimulationOptions o;
  o.rtol = 1e-11;
  o.atol = 1e-13;
  return o;
}

StateSpace motor_model() { return linearize(Motor{}, Motor::State::Zero(), Motor::Input::Zero()); }

}  // namespace

TEST_CASE("simulate_sampled: a zero controller gives the continuous run", "[sampled]") {
  const Motor motor;
  const Motor::State x0(0.2, 1.0, -0.5);
  const auto times = output_times(0.0, 2.0, 0.05);
  auto zero = [](std::size_t, const VectorXd&) { return Motor::Input::Zero().eval(); };
  const SampledTrajectory s = simulate_sampled(motor, x0, zero, times, {0.1}, tight());
  const Trajectory c = simulate(motor, x0, constant_input<Motor>(Motor::Input::Zero()), times, tight());
  REQUIRE(s.trajectory.t == c.t);
  CHECK((s.trajectory.x - c.x).cwiseAbs().maxCoeff() <= 1e-8);
  CHECK(s.sample_times.size() == 20);
  CHECK(s.sample_times.back() == Approx(1.9));
  CHECK(s.trajectory.stats.restarts == 19);
}

TEST_CASE("simulate_sampled: a constant gain on a linear plant is the discrete model's recursion", "[sampled]") {
  const Motor motor;
  const double Ts = 0.05;
  const StateSpace d = c2d(motor_model(), Ts);
  const MatrixXd K = (MatrixXd(1, 3) << 2.0, 0.5, 0.1).finished();
  auto feedback = [&](std::size_t, const VectorXd& x) { return Motor::Input(-(K * x)(0)); };
  const Motor::State x0(0.3, -0.2, 0.1);
  for (bool delay : {false, true}) {
    INFO("delay " << delay);
    const auto times = output_times(0.0, 1.0, Ts);
    const SampledTrajectory s = simulate_sampled(motor, x0, feedback, times, {Ts, delay}, tight(), Motor::Input(0.25));
    VectorXd x = x0;
    double held = 0.25, pending = 0.25;
    for (std::size_t k = 0; k + 1 < times.size(); ++k) {
      CHECK((s.trajectory.x.col(static_cast<Eigen::Index>(k)) - x).norm() <= 1e-8 * (1.0 + x.norm()));
      const double u = -(K * x)(0);
      if (delay) {
        held = pending;
        pending = u;
      } else {
        held = u;
      }
      CHECK(s.applied(0, static_cast<Eigen::Index>(k)) == Approx(held).epsilon(1e-7).margin(1e-9));
      x = d.A() * x + d.B() * held;
    }
    if (delay) {
      CHECK(s.applied(0, 0) == 0.25);
      for (Eigen::Index k = 1; k < s.samples.cols(); ++k) CHECK(s.applied(0, k) == s.samples(0, k - 1));
    } else {
      CHECK(s.applied == s.samples);
    }
  }
}

TEST_CASE("simulate_sampled: output measurements, output times between samples, Simulator reuse", "[sampled]") {
  const Motor motor;
  const Motor::State x0(0.3, -0.2, 0.1);
  std::vector<double> seen;
  auto ctrl = [&](std::size_t k, const VectorXd& y) {
    CHECK(y.size() == Motor::ny);
    seen.push_back(static_cast<double>(k));
    return Motor::Input(-1.0 * y(0));
  };
  SampledOptions so{0.1};
  so.measure = Measurement::output;
  const std::vector<double> times{0.0, 0.03, 0.1, 0.17, 0.25, 0.31};
  Simulator<Motor> sim(motor, tight());
  const SampledTrajectory a = simulate_sampled(sim, x0, ctrl, times, so);
  const SampledTrajectory b = simulate_sampled(sim, x0, ctrl, times, so);
  const SampledTrajectory fresh = simulate_sampled(motor, x0, ctrl, times, so, tight());
  CHECK(a.trajectory.x == b.trajectory.x);
  CHECK(a.trajectory.x == fresh.trajectory.x);
  CHECK(a.sample_times == std::vector<double>{0.0, 0.1, 0.2, 0.30000000000000004});
  CHECK(a.measurements(0, 0) == 0.3);  // y = theta
  CHECK(seen.size() == 12);            // four samples in each of three runs
  // The input is right-continuous at a sample and held between samples.
  CHECK(a.trajectory.u(0, 1) == a.samples(0, 0));
  CHECK(a.trajectory.u(0, 2) == a.samples(0, 1));
  CHECK(a.trajectory.u(0, 3) == a.samples(0, 1));
  CHECK(a.trajectory.u(0, 5) == a.samples(0, 3));
}

TEST_CASE("simulate_sampled: refusals", "[sampled][errors]") {
  const Motor motor;
  auto zero = [](std::size_t, const VectorXd&) { return 0.0; };
  const auto times = output_times(0.0, 1.0, 0.1);
  CHECK_THROWS_AS(simulate_sampled(motor, Motor::State::Zero(), zero, times, {0.0}), std::invalid_argument);
  CHECK_THROWS_AS(simulate_sampled(motor, Motor::State::Zero(), zero, times, {-0.1}), std::invalid_argument);
  CHECK_THROWS_AS(simulate_sampled(motor, Motor::State::Zero(), zero, times, {NAN}), std::invalid_argument);
  CHECK_THROWS_AS(simulate_sampled(motor, Motor::State::Zero(), zero, std::vector<double>{0.0}, {0.1}), std::invalid_argument);
  auto bad = [](std::size_t k, const VectorXd&) { return k == 3 ? NAN : 0.0; };
  CHECK_THROWS_WITH(simulate_sampled(motor, Motor::State::Zero(), bad, times, {0.1}), Catch::Contains("sample 3"));
}

TEST_CASE("simulate_sampled: dlqr on the zoh model holds the cart pendulum at 100 Hz, and a slow clock loses it", "[sampled][cart]") {
  const Cart cart;
  const StateSpace lin = linearize(cart, Cart::State::Zero(), Cart::Input::Zero());
  const MatrixXd Q = VectorXd((VectorXd(4) << 10, 1, 10, 1).finished()).asDiagonal(), R = MatrixXd::Constant(1, 1, 0.1);
  const auto caught = [&](double Ts) {
    const MatrixXd K = dlqr(c2d(lin, Ts), Q, R).K;
    auto ctrl = [&](std::size_t, const VectorXd& x) { return -(K * x)(0); };
    const Cart::State x0(0.3, 0.0, 0.0, 0.0);
    try {
      const SampledTrajectory s = simulate_sampled(cart, x0, ctrl, output_times(0.0, 10.0, 0.5), {Ts});
      return s.trajectory.x.col(s.trajectory.x.cols() - 1).cwiseAbs().maxCoeff() < 1e-2;
    } catch (const SimulationError&) {
      return false;
    }
  };
  CHECK(caught(0.01));
  CHECK(caught(0.05));
  CHECK_FALSE(caught(0.5));
}

TEST_CASE("TabulatedInput: zoh is the piecewise-constant input, linear interpolates, both restart at every row", "[simulate][input]") {
  const Motor motor;
  const std::vector<double> t{0.0, 0.3, 0.7};
  const std::vector<Motor::Input> v{Motor::Input(1.0), Motor::Input(-0.5), Motor::Input(2.0)};
  const TabulatedInput<Motor> zoh(t, v);
  const PiecewiseConstantInput<Motor> pwc({0.3, 0.7}, v);
  const auto times = output_times(0.0, 1.0, 0.1);
  const Trajectory a = simulate(motor, Motor::State::Zero(), zoh, times);
  const Trajectory b = simulate(motor, Motor::State::Zero(), pwc, times);
  CHECK((a.x - b.x).cwiseAbs().maxCoeff() <= 1e-12);
  CHECK(a.u == b.u);
  // The row at 0.3 is within rounding of the output time 3 * 0.1 = 0.30000000000000004: both
  // methods restart there without a segment too short to integrate (CVODE's CV_TOO_CLOSE).
  SimulationOptions dp;
  dp.method = Method::dopri5;
  if (PLANTKIT_HAS_ODEINT) CHECK((simulate(motor, Motor::State::Zero(), zoh, times, dp).x - a.x).cwiseAbs().maxCoeff() <= 1e-6);
  const TabulatedInput<Motor> lin(t, v, Hold::linear);
  CHECK(lin(0.15, Motor::State::Zero())(0) == Approx(0.25));
  CHECK(lin(0.5, Motor::State::Zero())(0) == Approx(0.75));
  CHECK(lin(-1.0, Motor::State::Zero())(0) == 1.0);  // before the first row: the first value
  CHECK(lin(5.0, Motor::State::Zero())(0) == 2.0);   // after the last: the last
  CHECK(simulate(motor, Motor::State::Zero(), lin, times).stats.restarts >= 2);
  CHECK_THROWS_AS(TabulatedInput<Motor>({0.0, 0.0}, {Motor::Input(1.0), Motor::Input(1.0)}), std::invalid_argument);
  CHECK_THROWS_AS(TabulatedInput<Motor>({0.0}, {Motor::Input(NAN)}), std::invalid_argument);
  CHECK_THROWS_AS(TabulatedInput<Motor>({}, {}), std::invalid_argument);
}

TEST_CASE("simulate_sampled: output times within rounding of a sample", "[sampled]") {
  // The sample 7 * 0.1 = 0.7000000000000001, and output times one ulp below it (0.7) and one
  // above it: CVODE cannot start a segment towards a target within rounding of its start.
  const Motor motor;
  auto ctrl = [](std::size_t, const VectorXd& x) { return -x(0); };
  const double t7 = 7 * 0.1;
  const std::vector<double> times{0.0, 0.35, std::nextafter(t7, 0.0), std::nextafter(t7, 1.0), 1.0};
  const SampledTrajectory s = simulate_sampled(motor, Motor::State(0.1, 0.0, 0.0), ctrl, times, {0.1});
  CHECK(s.trajectory.x.cols() == 5);
  CHECK(s.trajectory.x.allFinite());
}
