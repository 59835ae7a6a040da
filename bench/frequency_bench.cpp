// Frequency response and margins of the cart pendulum (issue 12): a 200-point Bode diagram of
// both channels with their margins, against a baseline in the same run that solves the complex
// system (jwI - A) X = B by dense LU at each frequency.
#include <benchmark/benchmark.h>

#include <complex>
#include <vector>

#include <Eigen/LU>

#include "alloc_counter.hpp"
#include "plantkit/plantkit.hpp"

namespace {

using Cart = plantkit::CartPendulum<>;

const plantkit::StateSpace& cart() {
  static const plantkit::StateSpace s(plantkit::linearize(Cart{}, Cart::State::Zero(), Cart::Input::Zero()));
  return s;
}

// The LQR gain of the cart with Q = diag(10, 1, 1, 1), R = 0.1, as in tests/frequency_test.cpp.
const Eigen::MatrixXd& cart_lqr_gain() {
  static const Eigen::MatrixXd K = [] {
    Eigen::MatrixXd Q = Eigen::MatrixXd::Identity(4, 4);
    Q(0, 0) = 10.0;
    return plantkit::lqr(cart(), Q, Eigen::MatrixXd::Constant(1, 1, 0.1)).K;
  }();
  return K;
}

// The whole Bode: the grid, the response of every channel, magnitude and unwrapped phase, and
// the margins of each channel as a loop.
void plantkit_bode_cart_200(benchmark::State& st) {
  const plantkit::StateSpace& s = cart();
  std::size_t points = 0;
  bench::with_allocation_counter(st, [&] {
    const std::vector<double> w = plantkit::frequency_grid(s, 200);
    const plantkit::FrequencyResponse r = plantkit::frequency_response(s, w);
    for (Eigen::Index i = 0; i < s.ny(); ++i) {
      benchmark::DoNotOptimize(r.magnitude_db(i, 0));
      benchmark::DoNotOptimize(r.phase_deg(i, 0));
      benchmark::DoNotOptimize(plantkit::margins(s.channel(i, 0)));
    }
    points = w.size();
  });
  st.counters["points"] = static_cast<double>(points);
}
BENCHMARK(plantkit_bode_cart_200);

// The same through bode(): one balancing and one Hessenberg reduction for the response of both
// channels, whose values are also the margins' phase-crossover grid.
void plantkit_bode_diagram_cart_200(benchmark::State& st) {
  const plantkit::StateSpace& s = cart();
  std::size_t points = 0;
  bench::with_allocation_counter(st, [&] {
    const plantkit::BodeDiagram d = plantkit::bode(s, 200);
    for (Eigen::Index i = 0; i < s.ny(); ++i) {
      benchmark::DoNotOptimize(d.response.magnitude_db(i, 0));
      benchmark::DoNotOptimize(d.response.phase_deg(i, 0));
    }
    benchmark::DoNotOptimize(d.margins);
    points = d.response.frequencies.size();
  });
  st.counters["points"] = static_cast<double>(points);
}
BENCHMARK(plantkit_bode_diagram_cart_200);

// The response alone at 200 given frequencies: one Hessenberg reduction, then 200 solves.
void plantkit_frequency_response_cart_200(benchmark::State& st) {
  const plantkit::StateSpace& s = cart();
  std::vector<double> w(200);
  for (int k = 0; k < 200; ++k) w[static_cast<std::size_t>(k)] = std::pow(10.0, -2.0 + 4.0 * k / 199.0);
  bench::with_allocation_counter(st, [&] { benchmark::DoNotOptimize(plantkit::frequency_response(s, w)); });
}
BENCHMARK(plantkit_frequency_response_cart_200);

// Baseline: a dense complex LU of jwI - A at each of the 200 frequencies.
void baseline_dense_lu_cart_200(benchmark::State& st) {
  const plantkit::StateSpace& s = cart();
  const Eigen::MatrixXcd A = s.A().cast<std::complex<double>>(), B = s.B().cast<std::complex<double>>(),
                         C = s.C().cast<std::complex<double>>();
  std::vector<double> w(200);
  for (int k = 0; k < 200; ++k) w[static_cast<std::size_t>(k)] = std::pow(10.0, -2.0 + 4.0 * k / 199.0);
  Eigen::MatrixXcd out(s.ny() * s.nu(), 200);
  for (auto _ : st) {
    for (int k = 0; k < 200; ++k) {
      const Eigen::MatrixXcd M = std::complex<double>(0.0, w[static_cast<std::size_t>(k)]) *
                                     Eigen::MatrixXcd::Identity(A.rows(), A.rows()) - A;
      out.col(k) = (C * M.partialPivLu().solve(B)).reshaped();
    }
    benchmark::DoNotOptimize(out);
  }
}
BENCHMARK(baseline_dense_lu_cart_200);

void plantkit_margins_cart_lqr_loop(benchmark::State& st) {
  const plantkit::StateSpace& s = cart();
  const Eigen::MatrixXd& K = cart_lqr_gain();
  const plantkit::StateSpace L(s.A(), s.B(), K, Eigen::MatrixXd::Zero(1, 1));
  for (auto _ : st) benchmark::DoNotOptimize(plantkit::margins(L));
}
BENCHMARK(plantkit_margins_cart_lqr_loop);

void plantkit_hinf_norm_cart_closed_loop(benchmark::State& st) {
  const plantkit::StateSpace& s = cart();
  const Eigen::MatrixXd& K = cart_lqr_gain();
  const plantkit::StateSpace cl(s.A() - s.B() * K, s.B(), s.C(), s.D());
  for (auto _ : st) benchmark::DoNotOptimize(plantkit::hinf_norm(cl));
}
BENCHMARK(plantkit_hinf_norm_cart_closed_loop);

}  // namespace
