// Ensembles (issue 13): the cart's LQR closed loop from N initial angles, 2 s each, on 1 and 2
// threads, against a single Simulator looping over the same cases on one thread (the baseline a
// user would write). Wall-clock time (UseRealTime): the work is on several threads.
#include <benchmark/benchmark.h>

#include <cstddef>
#include <vector>

#include "plantkit/controllers.hpp"
#include "plantkit/ensemble.hpp"
#include "plantkit/linearize.hpp"
#include "plantkit/plants/cart_pendulum.hpp"

namespace {

using Cart = plantkit::CartPendulum<>;
using Feedback = plantkit::StateFeedback<Cart>;

const Feedback& lqr() {
  static const Feedback k(Eigen::RowVector4d(-54.6334, -9.40141, -10.0, -9.76643),  // docs/control.md's gain
                          plantkit::linearize(Cart{}, Cart::State::Zero(), Cart::Input::Zero()));
  return k;
}

const std::vector<double>& times() {
  static const std::vector<double> t = plantkit::output_times(0.0, 2.0, 0.05);
  return t;
}

// Case k of n: an initial angle in [-0.6, 0.6] rad.
Cart::State start(std::size_t k, std::size_t n) {
  return {0.0, -0.6 + 1.2 * static_cast<double>(k) / static_cast<double>(n), 0.0, 0.0};
}

void baseline_ensemble_cart(benchmark::State& st) {
  const auto n = static_cast<std::size_t>(st.range(0));
  for (auto _ : st) {
    plantkit::Simulator<Cart> sim(Cart{});
    double sum = 0.0;
    for (std::size_t k = 0; k < n; ++k) sum += sim.run(start(k, n), lqr(), times()).x(1, 40);
    benchmark::DoNotOptimize(sum);
  }
  st.counters["runs_per_s"] = benchmark::Counter(static_cast<double>(n), benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(baseline_ensemble_cart)->Arg(1000)->Unit(benchmark::kMillisecond)->UseRealTime();

void plantkit_ensemble_cart(benchmark::State& st) {
  const auto n = static_cast<std::size_t>(st.range(0));
  plantkit::EnsembleOptions opt;
  opt.threads = static_cast<unsigned>(st.range(1));
  const auto case_of = [n](std::size_t k) { return plantkit::EnsembleCase<Cart, Feedback>{Cart{}, start(k, n), lqr()}; };
  for (auto _ : st) {
    const auto r = plantkit::simulate_ensemble(n, case_of, times(), plantkit::FinalState{}, {}, opt);
    benchmark::DoNotOptimize(r.runs.data());
  }
  st.counters["runs_per_s"] = benchmark::Counter(static_cast<double>(n), benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(plantkit_ensemble_cart)->Args({1000, 1})->Args({1000, 2})->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(plantkit_ensemble_cart)->Args({100000, 1})->Args({100000, 2})->Iterations(1)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
