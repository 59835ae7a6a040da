// Control design: lqr and place of the cart pendulum (goals: <= 20 us and <= 10 us; python-control
// takes about 0.55 ms and 0.33 ms on this machine, bench/peers/), the Riccati and Lyapunov solvers,
// and the closed-loop simulation with and without the exact closed-loop Jacobian (steps, Newton
// iterations and convergence failures as counters).
//
// Baselines in the same run: baseline_lqr_cart is the textbook Hamiltonian eigenvector method
// written on Eigen (the stable eigenvectors of [A -B R^-1 B'; -Q -A'], X = U2 U1^-1: no
// balancing, no refinement, no checks); baseline_place_cart is Ackermann's formula on Eigen.

#include <benchmark/benchmark.h>

#include <complex>
#include <vector>

#include <Eigen/Eigenvalues>
#include <Eigen/LU>

#include "alloc_counter.hpp"
#include "plantkit/plantkit.hpp"

namespace {

using Cart = plantkit::CartPendulum<>;
using Eigen::MatrixXd;

const auto& cart_model() {
  static const auto m = plantkit::linearize(Cart{}, Cart::State::Zero(), Cart::Input::Zero());
  return m;
}
MatrixXd cart_q() { return Eigen::Vector4d(10, 1, 10, 1).asDiagonal(); }
const std::vector<std::complex<double>> cart_poles{-2.0, -3.0, {-1.0, 2.0}, {-1.0, -2.0}};

void plantkit_lqr_cart(benchmark::State& st) {
  const plantkit::StateSpace sys(cart_model());
  const MatrixXd Q = cart_q(), R = MatrixXd::Constant(1, 1, 0.1);
  bench::with_allocation_counter(st, [&] { benchmark::DoNotOptimize(plantkit::lqr(sys, Q, R)); });
}
BENCHMARK(plantkit_lqr_cart);

void baseline_lqr_cart(benchmark::State& st) {
  const MatrixXd A = cart_model().A, B = cart_model().B, Q = cart_q(), R = MatrixXd::Constant(1, 1, 0.1);
  for (auto _ : st) {
    const Eigen::Index n = A.rows();
    MatrixXd H(2 * n, 2 * n);
    H << A, -B * R.inverse() * B.transpose(), -Q, -A.transpose();
    const Eigen::EigenSolver<MatrixXd> es(H);
    Eigen::MatrixXcd U(2 * n, n);
    for (Eigen::Index i = 0, k = 0; i < 2 * n; ++i)
      if (es.eigenvalues()(i).real() < 0) U.col(k++) = es.eigenvectors().col(i);
    const MatrixXd X = (U.bottomRows(n) * U.topRows(n).inverse()).real();
    benchmark::DoNotOptimize(MatrixXd(R.inverse() * B.transpose() * X));
  }
}
BENCHMARK(baseline_lqr_cart);

void plantkit_place_cart(benchmark::State& st) {
  const plantkit::StateSpace sys(cart_model());
  bench::with_allocation_counter(st, [&] { benchmark::DoNotOptimize(plantkit::place(sys, cart_poles)); });
}
BENCHMARK(plantkit_place_cart);

void baseline_place_cart(benchmark::State& st) {
  // Ackermann: K = [0 ... 0 1] C^-1 p(A), C the controllability matrix, p the desired polynomial.
  const MatrixXd A = cart_model().A, B = cart_model().B;
  for (auto _ : st) {
    const Eigen::Index n = A.rows();
    MatrixXd C(n, n);
    C.col(0) = B;
    for (Eigen::Index k = 1; k < n; ++k) C.col(k) = A * C.col(k - 1);
    Eigen::VectorXcd p = Eigen::VectorXcd::Zero(n + 1);
    p(0) = 1.0;
    for (const auto& z : cart_poles)
      for (Eigen::Index k = n; k >= 1; --k) p(k) -= z * p(k - 1);
    MatrixXd pA = MatrixXd::Zero(n, n), Ak = MatrixXd::Identity(n, n);
    for (Eigen::Index k = n; k >= 0; --k) {
      pA += p(k).real() * Ak;
      Ak = Ak * A;
    }
    const Eigen::RowVectorXd e = Eigen::RowVectorXd::Unit(n, n - 1);
    benchmark::DoNotOptimize(MatrixXd(e * C.inverse() * pA));
  }
}
BENCHMARK(baseline_place_cart);

void plantkit_place_random_5x2(benchmark::State& st) {
  // Several inputs: the robust (KNV) sweeps.
  MatrixXd A(5, 5), B(5, 2);
  A << 0.5, 1, 0, 0.2, 0, -1, 0.3, 2, 0, 0.1, 0, 0.4, -0.2, 1, 0, 1, 0, 0, 0.3, 1, 0.2, 0.1, 0, -1, 0.6;
  B << 1, 0, 0, 1, 0.5, 0.5, 0, 1, 1, 0;
  const plantkit::StateSpace sys(A, B, MatrixXd::Zero(0, 5), MatrixXd::Zero(0, 2));
  const std::vector<std::complex<double>> poles{-1.0, -2.0, -3.0, {-1.0, 1.0}, {-1.0, -1.0}};
  bench::with_allocation_counter(st, [&] { benchmark::DoNotOptimize(plantkit::place(sys, poles)); });
}
BENCHMARK(plantkit_place_random_5x2);

void plantkit_dlqr_cart(benchmark::State& st) {
  // The cart sampled at 10 ms (Euler: only the solver's cost matters here).
  const MatrixXd A = MatrixXd::Identity(4, 4) + 0.01 * cart_model().A, B = 0.01 * cart_model().B;
  const MatrixXd Q = cart_q(), R = MatrixXd::Constant(1, 1, 0.1);
  bench::with_allocation_counter(st, [&] { benchmark::DoNotOptimize(plantkit::dlqr(A, B, Q, R)); });
}
BENCHMARK(plantkit_dlqr_cart);

void plantkit_lyap_cart_closed_loop(benchmark::State& st) {
  const MatrixXd Acl = cart_model().A - cart_model().B * plantkit::lqr(cart_model(), cart_q(), MatrixXd::Constant(1, 1, 0.1)).K;
  const MatrixXd Q = MatrixXd::Identity(4, 4);
  bench::with_allocation_counter(st, [&] { benchmark::DoNotOptimize(plantkit::lyap(Acl, Q)); });
}
BENCHMARK(plantkit_lyap_cart_closed_loop);

// The nonlinear closed loop from 0.5 rad over 10 s with BDF: with the exact closed-loop Jacobian
// (StateFeedback declares du/dx) and without it (the same feedback behind a lambda: BDF's Newton
// iteration then uses df/dx only).
template <bool WithJacobian>
void closed_loop_cart(benchmark::State& st) {
  const auto& m = cart_model();
  const plantkit::StateFeedback<Cart> k(plantkit::lqr(m, cart_q(), MatrixXd::Constant(1, 1, 0.1)).K, m);
  const auto hidden = [&k](double t, const Cart::State& x) { return k(t, x); };
  plantkit::Simulator<Cart> sim(Cart{});
  const std::vector<double> times = plantkit::output_times(0, 10, 0.1);
  const Cart::State x0(0.5, 0, 0, 0);
  plantkit::SimulationStats s;
  for (auto _ : st) {
    const plantkit::Trajectory tr = WithJacobian ? sim.run(x0, k, times) : sim.run(x0, hidden, times);
    s = tr.stats;
    benchmark::DoNotOptimize(tr.x.data());
  }
  st.counters["steps"] = static_cast<double>(s.steps);
  st.counters["rhs_evals"] = static_cast<double>(s.rhs_evals);
  st.counters["jac_evals"] = static_cast<double>(s.jac_evals);
  st.counters["newton_iters"] = static_cast<double>(s.nonlinear_iterations);
  st.counters["newton_fails"] = static_cast<double>(s.nonlinear_convergence_failures);
}
void plantkit_closed_loop_cart_exact_jacobian(benchmark::State& st) { closed_loop_cart<true>(st); }
void plantkit_closed_loop_cart_open_loop_jacobian(benchmark::State& st) { closed_loop_cart<false>(st); }
BENCHMARK(plantkit_closed_loop_cart_exact_jacobian);
BENCHMARK(plantkit_closed_loop_cart_open_loop_jacobian);

}  // namespace
