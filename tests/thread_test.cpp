// Separate Simulator objects on separate threads are safe and give the results of a serial run,
// bit for bit (run under ThreadSanitizer by scripts/test --tsan).

#include <thread>
#include <vector>

#include <catch2/catch.hpp>

#include "plantkit/analysis.hpp"
#include "plantkit/linearize.hpp"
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
