// Ensembles (include/plantkit/ensemble.hpp): the same slots, bit for bit, for 1, 2, 3 and 8
// threads and against a serial loop of simulate(); failures kept in their slots; cancellation by
// progress, by a flag and by the time limit; and a fold over 10^5 runs in bounded memory. The
// ones tagged [tsan] also run under ThreadSanitizer (scripts/test --tsan).
#include "plantkit/ensemble.hpp"

#include <atomic>
#include <cmath>
#include <limits>
#include <thread>
#include <vector>

#include <catch2/catch.hpp>

#include "plantkit/plants/cart_pendulum.hpp"
#include "plantkit/plants/dc_motor.hpp"

using namespace plantkit;
using Cart = CartPendulum<>;
using Motor = DcMotor<>;
using Catch::Matchers::Contains;

namespace {

// A constant force, or NaN for a poisoned run (its simulation fails with INPUT_NOT_FINITE).
struct Force {
  double value = 0.0;
  bool poison = false;
  Cart::Input operator()(double, const Cart::State&) const {
    return Cart::Input(poison ? std::numeric_limits<double>::quiet_NaN() : value);
  }
};

// Case k: its own cart mass, initial angle and force; every 7th is poisoned, every 11th starts
// from a state that is not finite (simulate refuses it with invalid_argument).
EnsembleCase<Cart, Force> cart_case(std::size_t k) {
  CartPendulumParams p;
  p.M = 1.0 + 0.05 * static_cast<double>(k % 13);
  Cart::State x0(0.0, 0.02 * static_cast<double>(k % 17), 0.0, 0.0);
  if (k % 11 == 5) x0(0) = std::numeric_limits<double>::infinity();
  return {Cart(p), x0, Force{0.01 * static_cast<double>(k % 5), k % 7 == 3}};
}

const std::vector<double>& cart_times() {
  static const std::vector<double> t = output_times(0.0, 1.0, 0.05);
  return t;
}

// The serial reference: simulate() run by run.
struct Reference {
  std::vector<Eigen::MatrixXd> x;
  std::vector<int> failed;  // 0 done, 1 SimulationError, 2 other exception
};
Reference serial(std::size_t n) {
  Reference r;
  for (std::size_t k = 0; k < n; ++k) {
    const auto c = cart_case(k);
    try {
      r.x.push_back(simulate(c.plant, c.x0, c.input, cart_times()).x);
      r.failed.push_back(0);
    } catch (const SimulationError&) {
      r.x.emplace_back();
      r.failed.push_back(1);
    } catch (const std::invalid_argument&) {
      r.x.emplace_back();
      r.failed.push_back(2);
    }
  }
  return r;
}

}  // namespace

TEST_CASE("ensemble: the same slots for 1, 2, 3 and 8 threads as a serial loop, failures in theirs", "[ensemble][tsan]") {
  constexpr std::size_t n = 60;
  const Reference ref = serial(n);
  for (const unsigned threads : {1u, 2u, 3u, 8u}) {
    INFO(threads << " threads");
    EnsembleOptions opt;
    opt.threads = threads;
    const EnsembleResult<Trajectory> r = simulate_ensemble(n, cart_case, cart_times(), {}, opt);
    REQUIRE(r.runs.size() == n);
    CHECK_FALSE(r.cancelled);
    CHECK(r.not_run == 0);
    std::size_t failed = 0;
    for (std::size_t k = 0; k < n; ++k) {
      INFO("run " << k);
      const EnsembleRun<Trajectory>& run = r.runs[k];
      switch (ref.failed[k]) {
        case 0:
          REQUIRE(run.status == RunStatus::done);
          CHECK(run.value->x == ref.x[k]);  // bit for bit
          CHECK(run.message.empty());
          break;
        case 1:
          ++failed;
          REQUIRE(run.status == RunStatus::failed);
          REQUIRE(run.error);
          CHECK(run.error->flag() == "INPUT_NOT_FINITE");
          CHECK_FALSE(run.value);
          break;
        default:
          ++failed;
          REQUIRE(run.status == RunStatus::failed);
          CHECK_FALSE(run.error);
          CHECK(run.exception);
          CHECK_THAT(run.message, Contains("x0"));
          CHECK_THROWS_AS(std::rethrow_exception(run.exception), std::invalid_argument);
      }
    }
    CHECK(r.failed == failed);
    CHECK(r.done == n - failed);
  }
}

TEST_CASE("ensemble: a reduction keeps only what it returns, and may classify the failures too", "[ensemble][tsan]") {
  constexpr std::size_t n = 40;
  const Reference ref = serial(n);
  const auto reduce = detail::Overloaded{
      [](std::size_t, const Trajectory& tr) { return FinalState{}(0, tr); },
      [](std::size_t, const SimulationError& e) { return Eigen::VectorXd::Constant(1, e.time()); }};
  EnsembleOptions opt;
  opt.threads = 2;
  const auto r = simulate_ensemble(n, cart_case, cart_times(), reduce, {}, opt);
  for (std::size_t k = 0; k < n; ++k) {
    INFO("run " << k);
    if (ref.failed[k] == 0) {
      CHECK(*r.runs[k].value == Eigen::VectorXd(ref.x[k].rightCols(1)));
    } else if (ref.failed[k] == 1) {
      REQUIRE(r.runs[k].value);  // the failure's own reduction
      CHECK(r.runs[k].value->size() == 1);
      CHECK(r.runs[k].error->trajectory().t.empty());  // not kept under a reduction
    } else {
      CHECK_FALSE(r.runs[k].value);
    }
  }
}

TEST_CASE("ensemble: lists of plants and initial states, one of each or one per run", "[ensemble]") {
  std::vector<Motor> motors;
  for (int k = 0; k < 5; ++k) {
    DcMotorParams p;
    p.R = 1.0 + 0.5 * k;
    motors.emplace_back(p);
  }
  const std::vector<Motor::State> x0{Motor::State::Zero()};
  const auto volts = constant_input<Motor>(Motor::Input(1.0));
  const std::vector<double> t = output_times(0.0, 0.5, 0.1);
  const auto r = simulate_ensemble(motors, x0, volts, t);
  REQUIRE(r.runs.size() == 5);
  for (std::size_t k = 0; k < 5; ++k) CHECK(r.runs[k].value->x == simulate(motors[k], x0[0], volts, t).x);
  // More resistance, less speed at 0.5 s.
  CHECK(r.runs[4].value->x(1, 5) < r.runs[0].value->x(1, 5));
  CHECK_THROWS_WITH(simulate_ensemble(motors, std::vector<Motor::State>(2, Motor::State::Zero()), volts, t),
                    Contains("5 plants and 2 initial states"));
  CHECK_THROWS_AS(simulate_ensemble(std::vector<Motor>{}, x0, volts, t), std::invalid_argument);
}

TEST_CASE("ensemble: a case may bring its own output times", "[ensemble]") {
  // Case k runs to 0.1 (k + 1) s in steps of 0.05 s; the shared times serve the others.
  const auto case_of = [](std::size_t k) {
    constexpr std::size_t healthy[] = {0, 1, 2, 4, 6, 8};  // none poisoned, every x0 finite
    auto c = cart_case(healthy[k]);
    if (k % 2 == 0) c.times = output_times(0.0, 0.1 * static_cast<double>(k + 1), 0.05);
    return c;
  };
  const std::size_t n = 6;
  const auto r = simulate_ensemble(n, case_of, cart_times());
  REQUIRE(r.done == n);
  for (std::size_t k = 0; k < n; ++k) {
    const auto c = case_of(k);
    const auto& t = c.times.empty() ? cart_times() : c.times;
    CHECK(r.runs[k].value->t == t);
    CHECK(r.runs[k].value->x == simulate(c.plant, c.x0, c.input, t).x);
  }
}

TEST_CASE("ensemble: cancelled by progress, by a flag and by the time limit", "[ensemble][tsan]") {
  constexpr std::size_t n = 400;
  const auto check_cancelled = [&](const EnsembleResult<Eigen::VectorXd>& r) {
    CHECK(r.cancelled);
    CHECK(r.not_run > 0);
    CHECK(r.done + r.failed + r.not_run == n);
    for (std::size_t k = 0; k < n; ++k) {
      if (r.runs[k].status == RunStatus::not_run) CHECK_FALSE(r.runs[k].value);
      if (r.runs[k].status == RunStatus::failed && r.runs[k].error && r.runs[k].error->flag() == "CANCELLED") {
        CHECK(r.runs[k].message.find("CANCELLED") != std::string::npos);
      }
    }
    // What was done is what a run alone gives.
    for (std::size_t k = 0; k < n; ++k) {
      if (r.runs[k].status != RunStatus::done) continue;
      const auto c = cart_case(k);
      CHECK(*r.runs[k].value == FinalState{}(k, simulate(c.plant, c.x0, c.input, cart_times())));
      break;
    }
  };
  SECTION("progress returns false") {
    EnsembleOptions opt;
    opt.threads = 2;
    std::atomic<int> calls{0};
    std::size_t last_done = 0;
    opt.progress = [&](std::size_t done, std::size_t total) {
      CHECK(total == n);
      CHECK(done > last_done);  // one call at a time, counts increasing
      last_done = done;
      return ++calls < 3;
    };
    check_cancelled(simulate_ensemble(n, cart_case, cart_times(), FinalState{}, {}, opt));
    CHECK(calls == 3);
  }
  SECTION("a flag set from another thread") {
    std::atomic<bool> cancel{false};
    EnsembleOptions opt;
    opt.threads = 2;
    opt.cancel = &cancel;
    std::atomic<std::size_t> seen{0};
    const auto slow_case = [&](std::size_t k) {
      if (seen.fetch_add(1) == 20) cancel = true;
      return cart_case(k);
    };
    check_cancelled(simulate_ensemble(n, slow_case, cart_times(), FinalState{}, {}, opt));
  }
  SECTION("the time limit") {
    EnsembleOptions opt;
    opt.threads = 2;
    opt.time_limit = 0.02;
    // Long runs: 50 s of simulated time each, so that 0.02 s of wall clock cannot finish them all.
    const std::vector<double> t = output_times(0.0, 50.0, 0.5);
    const auto r = simulate_ensemble(n, cart_case, t, FinalState{}, {}, opt);
    CHECK(r.cancelled);
    CHECK(r.not_run > 0);
    CHECK(r.done + r.failed + r.not_run == n);
  }
  SECTION("bad options and times are refused once, before any run") {
    EnsembleOptions opt;
    opt.time_limit = -1.0;
    CHECK_THROWS_WITH(simulate_ensemble(n, cart_case, cart_times(), FinalState{}, {}, opt), Contains("time_limit"));
    CHECK_THROWS_WITH(simulate_ensemble(n, cart_case, {0.0, 1.0, 1.0}), Contains("times[2]"));
    CHECK_THROWS_WITH(simulate_ensemble(n, cart_case, {0.0, std::nan("")}), Contains("times[1]"));
    // No shared times and none of the case's own: every slot fails, saying why.
    const auto untimed = simulate_ensemble(3, cart_case, std::vector<double>{}, FinalState{});
    CHECK(untimed.failed == 3);
    CHECK_THAT(untimed.runs[2].message, Contains("start time"));
    // No cases: no runs, nothing to refuse.
    const auto none = simulate_ensemble(0, cart_case, cart_times());
    CHECK(none.runs.empty());
    CHECK(none.done + none.failed + none.not_run == 0);
  }
}

namespace {

// Mean and variance by Welford's update: its result depends on the order of the additions.
struct Moments {
  std::size_t count = 0;
  Eigen::VectorXd mean, m2;
  void add(const Eigen::VectorXd& x) {
    if (count == 0) mean = Eigen::VectorXd::Zero(x.size()), m2 = Eigen::VectorXd::Zero(x.size());
    ++count;
    const Eigen::VectorXd d = x - mean;
    mean += d / static_cast<double>(count);
    m2 += d.cwiseProduct(x - mean);
  }
};

EnsembleCase<Motor, Motor::Input (*)(double, const Motor::State&)> motor_case(std::size_t k) {
  DcMotorParams p;
  p.R = 1.0 + 1e-5 * static_cast<double>(k % 1000);
  p.J = 0.02 * (1.0 + 1e-5 * static_cast<double>(k / 1000));
  return {Motor(p), Motor::State::Zero(), [](double, const Motor::State&) { return Motor::Input(1.0); }};
}

void check_fold(std::size_t n, unsigned threads) {
  const std::vector<double> t{0.0, 0.05};
  Moments serial;
  {
    Simulator<Motor> sim(Motor{});
    for (std::size_t k = 0; k < n; ++k) {
      const auto c = motor_case(k);
      sim.reset_plant(c.plant);
      serial.add(FinalState{}(k, sim.run(c.x0, c.input, t)));
    }
  }
  Moments folded;
  std::size_t expected = 0;
  EnsembleOptions opt;
  opt.threads = threads;
  const EnsembleSummary s = fold_ensemble(
      n, motor_case, t, FinalState{},
      [&](std::size_t k, EnsembleRun<Eigen::VectorXd>&& run) {
        CHECK(k == expected++);  // in the order of the cases
        folded.add(*run.value);
      },
      {}, opt, 16);
  CHECK(s.done == n);
  CHECK(s.failed == 0);
  CHECK(s.peak_pending <= 16);  // memory bounded by the window, not by n
  CHECK(folded.count == n);
  CHECK(folded.mean == serial.mean);  // the same additions in the same order: bit for bit
  CHECK(folded.m2 == serial.m2);
}

}  // namespace

TEST_CASE("ensemble: a fold in the order of the cases, within its window", "[ensemble][tsan]") {
  for (const unsigned threads : {1u, 2u, 3u}) {
    INFO(threads << " threads");
    check_fold(2000, threads);
  }
}

TEST_CASE("ensemble: a fold over 10^5 runs in bounded memory, the same as a serial loop", "[ensemble][large]") {
  check_fold(100'000, 2);
}

TEST_CASE("ensemble: an exception from the fold stops the ensemble and reaches the caller", "[ensemble]") {
  std::size_t calls = 0;
  CHECK_THROWS_WITH(fold_ensemble(
                        200, motor_case, {0.0, 0.01}, FinalState{},
                        [&](std::size_t k, EnsembleRun<Eigen::VectorXd>&&) {
                          ++calls;
                          if (k == 10) throw std::runtime_error("fold refused run 10");
                        }),
                    "fold refused run 10");
  CHECK(calls == 11);  // no fold after the one that threw
}
