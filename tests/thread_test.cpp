// Separate Simulator objects on separate threads are safe and give the results of a serial run,
// bit for bit, and so is the region-of-attraction pool (run under ThreadSanitizer by scripts/test --tsan).

#include <thread>
#include <vector>

#include <catch2/catch.hpp>

#include "plantkit/analysis.hpp"
#include "plantkit/controllers.hpp"
#include "plantkit/linearize.hpp"
#include "plantkit/region_of_attraction.hpp"
#include "plantkit/plants/cart_pendulum.hpp"
#include "plantkit/plants/manipulator.hpp"
#include "plantkit/simulate.hpp"

using namespace plantkit;
using Cart = CartPendulum<>;

namespace {

// Run k of a batch: a swing from its own initial angle, under its own constant force.
Trajectory run_case(Simulator<Cart>& sim, int k) {
  const Cart::State x0(0.05 + 0.1 * k, 0.0, 0.0, 0.0);
  return sim.run(x0, constant_input<Cart>(Cart::Input(0.01 * k)), output_times(0.0, 2.0, 0.05));
}

}  // namespace

TEST_CASE("threads: one Simulator per thread gives the serial results bit for bit", "[threads][simulate]") {
  constexpr int threads = 4, per_thread = 6;
  std::vector<Eigen::MatrixXd> serial(threads * per_thread);
  {
    Simulator<Cart> sim(Cart{});
    for (int k = 0; k < threads * per_thread; ++k) serial[static_cast<std::size_t>(k)] = run_case(sim, k).x;
  }
  std::vector<Eigen::MatrixXd> parallel(threads * per_thread);
  std::vector<std::thread> pool;
  for (int t = 0; t < threads; ++t) {
    pool.emplace_back([t, &parallel] {
      Simulator<Cart> sim(Cart{});  // its own CVODE memory and SUNDIALS context
      for (int j = 0; j < per_thread; ++j) {
        const int k = t * per_thread + j;
        parallel[static_cast<std::size_t>(k)] = run_case(sim, k).x;
      }
    });
  }
  for (auto& th : pool) th.join();
  for (std::size_t k = 0; k < serial.size(); ++k) {
    INFO("run " << k);
    CHECK(parallel[k] == serial[k]);
  }
}

TEST_CASE("threads: linearize and analyze may run on many threads at once", "[threads][analysis]") {
  const Manipulator<> arm;
  const auto reference = analyze(linearize(arm, Manipulator<>::State(0.7, 0.0), Manipulator<>::Input(10.0)));
  std::vector<int> same(4, 0);
  std::vector<std::thread> pool;
  for (int t = 0; t < 4; ++t) {
    pool.emplace_back([&, t] {
      for (int j = 0; j < 20; ++j) {
        const auto a = analyze(linearize(arm, Manipulator<>::State(0.7, 0.0), Manipulator<>::Input(10.0)));
        same[static_cast<std::size_t>(t)] += a.stability.verdict == reference.stability.verdict &&
                                             a.transfer_functions[0].den == reference.transfer_functions[0].den;
      }
    });
  }
  for (auto& th : pool) th.join();
  for (int s : same) CHECK(s == 20);
}

TEST_CASE("threads: the region-of-attraction pool is race-free and independent of the thread count", "[threads][roa]") {
  const Cart plant;
  const auto model = linearize(plant, Cart::State::Zero(), Cart::Input::Zero());
  const Eigen::RowVector4d K(-54.6334, -9.40141, -10.0, -9.76643);  // the LQR gain of docs/control.md
  const StateFeedback<Cart> k(K, model);
  RoaOptions opt;
  opt.ranges = {{"theta", -1.2, 1.2, 4}, {"theta_dot", -3.0, 3.0, 3}};
  opt.t_end = 3.0;
  opt.dt = 0.05;
  opt.dwell = 0.5;
  opt.tolerance = {0.05};
  opt.bounds = {1.6, 100.0, 100.0, 100.0};
  std::size_t calls = 0;
  opt.progress = [&calls](std::size_t, std::size_t) {
    ++calls;  // serialised by region_of_attraction: no race on calls
    return true;
  };
  opt.threads = 1;
  const auto one = region_of_attraction(plant, Cart::State::Zero(), k, opt);
  opt.threads = 4;
  const auto four = region_of_attraction(plant, Cart::State::Zero(), k, opt);
  REQUIRE(one.points.size() == 12);
  for (std::size_t i = 0; i < 12; ++i) {
    CHECK(one.points[i].outcome == four.points[i].outcome);
    CHECK(one.points[i].time == four.points[i].time);
  }
  CHECK(calls >= 2);
}
