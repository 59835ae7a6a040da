// Discretisation: c2d of the 4x4 cart pendulum at 10 ms (goal <= 5 us; python-control's
// sample_system and scipy's cont2discrete take tens of microseconds to milliseconds on this machine,
// bench/peers/measure.py), and d2c back.
//
// The exact discretisation of the nonlinear cart (discretize, Ts = 10 ms, from a swinging state):
// the map alone, the map with its nx + nu = 5 sensitivities (goal <= (1 + nx + nu) = 6 times the
// map alone; the sensitivities are in the error test, so they may take more steps than the map),
// and the same Jacobians by central differences of the map, whose evaluations are
// run at a tolerance 1000 times tighter so that they reach the sensitivities' accuracy: the
// counter "error" is each Jacobian's relative distance from a reference at rtol 1e-13.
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

// ---- discretize(plant, Ts): the map, its sensitivities, central differences -------------------

const Cart::State kSwing(0.4, -0.8, 0.2, 0.5);
const Cart::Input kPush(1.5);

plantkit::SimulationOptions tolerance(double rtol) {
  plantkit::SimulationOptions o;
  o.rtol = rtol;
  o.atol = rtol * 1e-2;
  return o;
}

Eigen::Matrix<double, 4, 5> reference_jacobian() {
  const auto s = plantkit::discretize(Cart{}, 0.01, tolerance(1e-13)).step(kSwing, kPush);
  Eigen::Matrix<double, 4, 5> J;
  J << s.dfdx, s.dfdu;
  return J;
}

double error_of(const Eigen::Matrix<double, 4, 5>& J) {
  static const Eigen::Matrix<double, 4, 5> ref = reference_jacobian();
  return (J - ref).norm() / ref.norm();
}

void plantkit_discretized_cart_map(benchmark::State& st) {
  const auto d = plantkit::discretize(Cart{}, 0.01);
  for (auto _ : st) benchmark::DoNotOptimize(d.f(kSwing, kPush));
  // The map's own accuracy, for comparison with its sensitivities'.
  const Cart::State ref = plantkit::discretize(Cart{}, 0.01, tolerance(1e-13)).f(kSwing, kPush);
  st.counters["error"] = (d.f(kSwing, kPush) - ref).norm() / ref.norm();
  // The map integrates without sensitivities, as simulate() over one sample does.
  const auto push = [](double, const Cart::State&) { return kPush; };
  st.counters["steps"] = static_cast<double>(plantkit::simulate(Cart{}, kSwing, push, std::vector<double>{0.0, 0.01}, d.options()).stats.steps);
}
BENCHMARK(plantkit_discretized_cart_map);

void plantkit_discretized_cart_sensitivities(benchmark::State& st) {
  const auto d = plantkit::discretize(Cart{}, 0.01);
  plantkit::DiscretizedPlant<Cart>::Step s;
  for (auto _ : st) {
    s = d.step(kSwing, kPush);
    benchmark::DoNotOptimize(s);
  }
  Eigen::Matrix<double, 4, 5> J;
  J << s.dfdx, s.dfdu;
  st.counters["error"] = error_of(J);
  st.counters["steps"] = static_cast<double>(s.stats.steps);
}
BENCHMARK(plantkit_discretized_cart_sensitivities);

// Central differences of the map at rtol 1e-13 (default 1e-10 / 1000), steps 1e-4 per variable.
void fd_discretized_cart_jacobian(benchmark::State& st) {
  const auto d = plantkit::discretize(Cart{}, 0.01, tolerance(1e-13));
  Eigen::Matrix<double, 4, 5> J;
  const auto jacobian = [&] {
    for (int j = 0; j < 5; ++j) {
      Cart::State xp = kSwing, xm = kSwing;
      Cart::Input up = kPush, um = kPush;
      const double h = 1e-4;
      if (j < 4) xp(j) += h, xm(j) -= h;
      else up(0) += h, um(0) -= h;
      J.col(j) = (d.f(xp, up) - d.f(xm, um)) / (2 * h);
    }
  };
  for (auto _ : st) {
    jacobian();
    benchmark::DoNotOptimize(J);
  }
  st.counters["error"] = error_of(J);
}
BENCHMARK(fd_discretized_cart_jacobian);

}  // namespace
