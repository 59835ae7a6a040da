// Kernels: f, h and the Jacobians of each plant, linearize, the analysis of the cart pendulum,
// each beside hand-written fixed-size Eigen code; heap allocations per call as a counter.

#include <benchmark/benchmark.h>

#include <numbers>

#include <Eigen/Eigenvalues>

#include "alloc_counter.hpp"
#include "baselines.hpp"
#include "plantkit/plantkit.hpp"

namespace {

using Cart = plantkit::CartPendulum<>;
using Motor_ = plantkit::DcMotor<>;
using Arm_ = plantkit::Manipulator<>;

// A state that the optimiser cannot see through, changed a little every iteration.
template <class V>
void perturb(V& x) {
  x(0) += 1e-9;
  benchmark::DoNotOptimize(x.data());
}

// plantkit's kernel `call(plant, x, u)` with the allocations it makes per call, and the
// hand-written one `call(x)`, both on a state the optimiser cannot see through.
template <class Plant, class Call>
void plantkit_kernel(benchmark::State& st, typename Plant::State x, Call call) {
  const Plant plant;
  const typename Plant::Input u(1.5);
  bench::with_allocation_counter(st, [&] {
    perturb(x);
    benchmark::DoNotOptimize(call(plant, x, u));
  });
}
template <class Vec, class Call>
void baseline_kernel(benchmark::State& st, Vec x, Call call) {
  for (auto _ : st) {
    perturb(x);
    benchmark::DoNotOptimize(call(x));
  }
}

const auto f = [](const auto& p, const auto& x, const auto& u) { return p.f(x, u); };
const auto h = [](const auto& p, const auto& x, const auto& u) { return p.h(x, u); };
const auto dfdx = [](const auto& p, const auto& x, const auto& u) { return p.dfdx(x, u); };
const auto dfdu = [](const auto& p, const auto& x, const auto& u) { return p.dfdu(x, u); };

// Calls a baseline model's f or jac (pointer interface) and returns the result by value.
template <class Model, int Rows, int Cols, void (*Fn)(const double*, double, double*)>
Eigen::Matrix<double, Rows, Cols> by_value(const Eigen::Matrix<double, Model::nx, 1>& x) {
  Eigen::Matrix<double, Rows, Cols> out;
  Fn(x.data(), 1.5, out.data());
  return out;
}

const Eigen::Vector4d cart_x(0.3, -1.0, 0.2, 0.5);
const Eigen::Vector3d motor_x(0.3, -1.0, 0.2);
const Eigen::Vector2d arm_x(0.3, -1.0);

[[maybe_unused]] const bool kernels_registered = [] {
  using benchmark::RegisterBenchmark;
  using baseline::Arm;
  using baseline::Motor;
  RegisterBenchmark("plantkit_cart_f", [](benchmark::State& st) { plantkit_kernel<Cart>(st, cart_x, f); });
  RegisterBenchmark("baseline_cart_f", [](benchmark::State& st) {
    baseline_kernel(st, cart_x, by_value<baseline::Cart, 4, 1, &baseline::Cart::f>);
  });
  RegisterBenchmark("plantkit_cart_h", [](benchmark::State& st) { plantkit_kernel<Cart>(st, cart_x, h); });
  RegisterBenchmark("baseline_cart_h", [](benchmark::State& st) {
    baseline_kernel(st, cart_x, [](const Eigen::Vector4d& x) { return Eigen::Vector2d(x(0), x(2)); });
  });
  RegisterBenchmark("plantkit_cart_dfdx", [](benchmark::State& st) { plantkit_kernel<Cart>(st, cart_x, dfdx); });
  RegisterBenchmark("baseline_cart_dfdx", [](benchmark::State& st) {
    baseline_kernel(st, cart_x, by_value<baseline::Cart, 4, 4, &baseline::Cart::jac>);
  });
  RegisterBenchmark("plantkit_cart_dfdu", [](benchmark::State& st) { plantkit_kernel<Cart>(st, cart_x, dfdu); });
  RegisterBenchmark("baseline_cart_dfdu", [](benchmark::State& st) {
    baseline_kernel(st, cart_x, [](const Eigen::Vector4d& x) {
      const double s = std::sin(x(0)), c = std::cos(x(0)), D = baseline::Cart::M + baseline::Cart::m * s * s;
      return Eigen::Vector4d(0.0, -c / (baseline::Cart::l * D), 0.0, 1.0 / D);
    });
  });
  RegisterBenchmark("plantkit_motor_f", [](benchmark::State& st) { plantkit_kernel<Motor_>(st, motor_x, f); });
  RegisterBenchmark("baseline_motor_f", [](benchmark::State& st) {
    baseline_kernel(st, motor_x, by_value<Motor, 3, 1, &Motor::f>);
  });
  RegisterBenchmark("plantkit_motor_dfdx", [](benchmark::State& st) { plantkit_kernel<Motor_>(st, motor_x, dfdx); });
  RegisterBenchmark("baseline_motor_dfdx", [](benchmark::State& st) {
    baseline_kernel(st, motor_x, by_value<Motor, 3, 3, &Motor::jac>);
  });
  RegisterBenchmark("plantkit_arm_f", [](benchmark::State& st) { plantkit_kernel<Arm_>(st, arm_x, f); });
  RegisterBenchmark("baseline_arm_f", [](benchmark::State& st) { baseline_kernel(st, arm_x, by_value<Arm, 2, 1, &Arm::f>); });
  RegisterBenchmark("plantkit_arm_dfdx", [](benchmark::State& st) { plantkit_kernel<Arm_>(st, arm_x, dfdx); });
  RegisterBenchmark("baseline_arm_dfdx", [](benchmark::State& st) {
    baseline_kernel(st, arm_x, by_value<Arm, 2, 2, &Arm::jac>);
  });
  return true;
}();

// --- linearize, analysis, Jacobian check ------------------------------------------------------
void plantkit_cart_linearize(benchmark::State& st) {
  const Cart plant;
  Cart::State x(0.3, -1.0, 0.2, 0.5);
  const Cart::Input u(1.5);
  bench::with_allocation_counter(st, [&] {
    perturb(x);
    benchmark::DoNotOptimize(plantkit::linearize(plant, x, u));
  });
}
void baseline_cart_linearize(benchmark::State& st) {  // the four Jacobians, f and h by hand
  Eigen::Vector4d x(0.3, -1.0, 0.2, 0.5), xd;
  Eigen::Matrix4d A;
  for (auto _ : st) {
    perturb(x);
    baseline::Cart::jac(x.data(), 1.5, A.data());
    baseline::Cart::f(x.data(), 1.5, xd.data());
    const double s = std::sin(x(0)), c = std::cos(x(0)), D = baseline::Cart::M + baseline::Cart::m * s * s;
    Eigen::Vector4d B(0.0, -c / (baseline::Cart::l * D), 0.0, 1.0 / D);
    Eigen::Matrix<double, 2, 4> C = Eigen::Matrix<double, 2, 4>::Zero();
    C(0, 0) = C(1, 2) = 1.0;
    Eigen::Vector2d y(x(0), x(2)), Dm = Eigen::Vector2d::Zero();
    benchmark::DoNotOptimize(A);
    benchmark::DoNotOptimize(B);
    benchmark::DoNotOptimize(C);
    benchmark::DoNotOptimize(y);
    benchmark::DoNotOptimize(Dm);
    benchmark::DoNotOptimize(xd);
  }
}
// The same two as calls the compiler may not look into (noipa: no inlining, no cloning for the
// constant input). Inlined into the loops above, the hand-written code's loop-invariant parts (its
// compile-time parameters, C, D and the terms of u = 1.5) can be hoisted and successive iterations
// overlapped, and how much the processor overlaps differs between machines; call for call, both
// compute everything.
[[gnu::noipa]] plantkit::LinearModelOf<Cart> linearize_call(const Cart& plant, const Cart::State& x, const Cart::Input& u) {
  return plantkit::linearize(plant, x, u);
}
void plantkit_cart_linearize_call(benchmark::State& st) {
  const Cart plant;
  Cart::State x(0.3, -1.0, 0.2, 0.5);
  const Cart::Input u(1.5);
  for (auto _ : st) {
    perturb(x);
    benchmark::DoNotOptimize(linearize_call(plant, x, u));
  }
}
void baseline_cart_linearize_call(benchmark::State& st) {
  Eigen::Vector4d x(0.3, -1.0, 0.2, 0.5);
  baseline::HandModel m;
  for (auto _ : st) {
    perturb(x);
    baseline::hand_linearize_call(x, 1.5, m);
    benchmark::DoNotOptimize(m);
  }
}
void plantkit_cart_eigenvalues(benchmark::State& st) {
  const auto m = plantkit::linearize(Cart{}, Cart::State::Zero(), Cart::Input::Zero());
  for (auto _ : st) benchmark::DoNotOptimize(plantkit::eigenvalues(m.A));
}
void baseline_cart_eigenvalues(benchmark::State& st) {
  const auto m = plantkit::linearize(Cart{}, Cart::State::Zero(), Cart::Input::Zero());
  const Eigen::Matrix4d A = m.A;
  for (auto _ : st) {
    Eigen::EigenSolver<Eigen::Matrix4d> es(A, false);
    benchmark::DoNotOptimize(es.eigenvalues());
  }
}
// The whole analysis (issue 13's goal: <= 10 us), with its heap allocations per call; the
// baseline is the same results from the separate calls, each balancing and solving the
// eigenvalue problem on its own (what analyze did before it shared them).
void plantkit_cart_analysis(benchmark::State& st) {  // stability, structure, every transfer function
  const plantkit::StateSpace sys(plantkit::linearize(Cart{}, Cart::State::Zero(), Cart::Input::Zero()));
  bench::with_allocation_counter(st, [&] { benchmark::DoNotOptimize(plantkit::analyze(sys)); });
}
// The same without the Kalman and PBH evidence (AnalysisOptions::evidence = false): the verdicts,
// the reasons and the transfer functions, as a tuning loop or a parameter sweep needs them.
void plantkit_cart_analysis_no_evidence(benchmark::State& st) {
  const plantkit::StateSpace sys(plantkit::linearize(Cart{}, Cart::State::Zero(), Cart::Input::Zero()));
  bench::with_allocation_counter(st, [&] { benchmark::DoNotOptimize(plantkit::analyze(sys, {}, {.evidence = false})); });
}
void baseline_cart_analysis(benchmark::State& st) {
  const plantkit::StateSpace sys(plantkit::linearize(Cart{}, Cart::State::Zero(), Cart::Input::Zero()));
  bench::with_allocation_counter(st, [&] {
    plantkit::Analysis a{plantkit::stability(sys),       plantkit::controllability(sys), plantkit::observability(sys),
                         plantkit::stabilizability(sys), plantkit::detectability(sys),   plantkit::transfer_functions(sys),
                         plantkit::balance(sys).scaling};
    benchmark::DoNotOptimize(a);
  });
}
// The same at the hanging equilibrium: a complex pair of modes on the axis and a double zero.
plantkit::StateSpace hanging_cart() {
  return plantkit::StateSpace(plantkit::linearize(Cart{}, Cart::State(std::numbers::pi, 0, 0, 0), Cart::Input::Zero()));
}
void plantkit_hanging_cart_analysis(benchmark::State& st) {
  const plantkit::StateSpace sys = hanging_cart();
  bench::with_allocation_counter(st, [&] { benchmark::DoNotOptimize(plantkit::analyze(sys)); });
}
void baseline_hanging_cart_analysis(benchmark::State& st) {
  const plantkit::StateSpace sys = hanging_cart();
  bench::with_allocation_counter(st, [&] {
    plantkit::Analysis a{plantkit::stability(sys),       plantkit::controllability(sys), plantkit::observability(sys),
                         plantkit::stabilizability(sys), plantkit::detectability(sys),   plantkit::transfer_functions(sys),
                         plantkit::balance(sys).scaling};
    benchmark::DoNotOptimize(a);
  });
}
void plantkit_cart_check_jacobians(benchmark::State& st) {
  const Cart plant;
  Cart::State x(0.3, -1.0, 0.2, 0.5);
  const Cart::Input u(1.5);
  for (auto _ : st) {
    perturb(x);
    benchmark::DoNotOptimize(plantkit::check_jacobians(plant, x, u));
  }
}

}  // namespace

BENCHMARK(plantkit_cart_linearize);
BENCHMARK(baseline_cart_linearize);
BENCHMARK(plantkit_cart_linearize_call);
BENCHMARK(baseline_cart_linearize_call);
BENCHMARK(plantkit_cart_eigenvalues);
BENCHMARK(baseline_cart_eigenvalues);
BENCHMARK(plantkit_cart_analysis);
BENCHMARK(baseline_cart_analysis);
BENCHMARK(plantkit_cart_analysis_no_evidence);
BENCHMARK(plantkit_hanging_cart_analysis);
BENCHMARK(baseline_hanging_cart_analysis);
BENCHMARK(plantkit_cart_check_jacobians);
