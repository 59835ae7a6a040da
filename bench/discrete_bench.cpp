// Discretisation: c2d of the 4x4 cart pendulum at 10 ms (goal <= 5 us; python-control's
// sample_system and scipy's cont2discrete take tens of microseconds to milliseconds on this machine,
// bench/peers/measure.py), and d2c back.
//
// Baseline in the same run: baseline_c2d_zoh_cart is the textbook zoh written on Eigen, the
// matrix exponential of the augmented matrix [A B; 0 0] Ts with fixed-size matrices (no
// balancing, no checks, no model object).

#include <benchmark/benchmark.h>

#include <unsupported/Eigen/MatrixFunctions>

#include "alloc_counter.hpp"
#include "plantkit/plantkit.hpp"

namespace {

using Cart = plantkit::CartPendulum<>;

const plantkit::StateSpace& cart_model() {
  static const plantkit::StateSpace m = plantkit::linearize(Cart{}, Cart::State::Zero(), Cart::Input::Zero());
  return m;
}

void plantkit_c2d_zoh_cart(benchmark::State& st) {
  const plantkit::StateSpace& sys = cart_model();
  bench::with_allocation_counter(st, [&] { benchmark::DoNotOptimize(plantkit::c2d(sys, 0.01)); });
}
BENCHMARK(plantkit_c2d_zoh_cart);

void baseline_c2d_zoh_cart(benchmark::State& st) {
  const plantkit::StateSpace& sys = cart_model();
  Eigen::Matrix<double, 5, 5> M = Eigen::Matrix<double, 5, 5>::Zero();
  M.topLeftCorner<4, 4>() = sys.A() * 0.01;
  M.topRightCorner<4, 1>() = sys.B() * 0.01;
  for (auto _ : st) {
    benchmark::DoNotOptimize(M.data());
    const Eigen::Matrix<double, 5, 5> E = M.exp();
    benchmark::DoNotOptimize(E);
  }
}
BENCHMARK(baseline_c2d_zoh_cart);

void plantkit_c2d_tustin_cart(benchmark::State& st) {
  const plantkit::StateSpace& sys = cart_model();
  bench::with_allocation_counter(st, [&] { benchmark::DoNotOptimize(plantkit::c2d(sys, 0.01, plantkit::Discretization::tustin)); });
}
BENCHMARK(plantkit_c2d_tustin_cart);

void plantkit_c2d_foh_cart(benchmark::State& st) {
  const plantkit::StateSpace& sys = cart_model();
  bench::with_allocation_counter(st, [&] { benchmark::DoNotOptimize(plantkit::c2d(sys, 0.01, plantkit::Discretization::foh)); });
}
BENCHMARK(plantkit_c2d_foh_cart);

void plantkit_d2c_zoh_cart(benchmark::State& st) {
  const plantkit::StateSpace d = plantkit::c2d(cart_model(), 0.01);
  bench::with_allocation_counter(st, [&] { benchmark::DoNotOptimize(plantkit::d2c(d)); });
}
BENCHMARK(plantkit_d2c_zoh_cart);

}  // namespace
