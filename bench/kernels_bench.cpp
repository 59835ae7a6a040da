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
using Motor = plantkit::DcMotor<>;
using Arm = plantkit::Manipulator<>;

// A state that the optimiser cannot see through, changed a little every iteration.
template <class V>
void perturb(V& x) {
  x(0) += 1e-9;
  benchmark::DoNotOptimize(x.data());
}

template <class Body>
void with_allocation_counter(benchmark::State& state, Body body) {
  const std::size_t before = bench::allocations();
  for (auto _ : state) body();
  state.counters["allocs_per_call"] =
      benchmark::Counter(static_cast<double>(bench::allocations() - before), benchmark::Counter::kAvgIterations);
}

// --- f ---------------------------------------------------------------------------------------
void plantkit_cart_f(benchmark::State& st) {
  const Cart plant;
  Cart::State x(0.3, -1.0, 0.2, 0.5);
  const Cart::Input u(1.5);
  with_allocation_counter(st, [&] {
    perturb(x);
    benchmark::DoNotOptimize(plant.f(x, u));
  });
}
void baseline_cart_f(benchmark::State& st) {
  Eigen::Vector4d x(0.3, -1.0, 0.2, 0.5), xd;
  for (auto _ : st) {
    perturb(x);
    baseline::Cart::f(x.data(), 1.5, xd.data());
    benchmark::DoNotOptimize(xd);
  }
}
void plantkit_cart_dfdx(benchmark::State& st) {
  const Cart plant;
  Cart::State x(0.3, -1.0, 0.2, 0.5);
  const Cart::Input u(1.5);
  with_allocation_counter(st, [&] {
    perturb(x);
    benchmark::DoNotOptimize(plant.dfdx(x, u));
  });
}
void baseline_cart_dfdx(benchmark::State& st) {
  Eigen::Vector4d x(0.3, -1.0, 0.2, 0.5);
  Eigen::Matrix4d J;
  for (auto _ : st) {
    perturb(x);
    baseline::Cart::jac(x.data(), 1.5, J.data());
    benchmark::DoNotOptimize(J);
  }
}
void plantkit_cart_dfdu(benchmark::State& st) {
  const Cart plant;
  Cart::State x(0.3, -1.0, 0.2, 0.5);
  const Cart::Input u(1.5);
  with_allocation_counter(st, [&] {
    perturb(x);
    benchmark::DoNotOptimize(plant.dfdu(x, u));
  });
}
void baseline_cart_dfdu(benchmark::State& st) {
  Eigen::Vector4d x(0.3, -1.0, 0.2, 0.5);
  for (auto _ : st) {
    perturb(x);
    const double s = std::sin(x(0)), c = std::cos(x(0)), D = baseline::Cart::M + baseline::Cart::m * s * s;
    Eigen::Vector4d B(0.0, -c / (baseline::Cart::l * D), 0.0, 1.0 / D);
    benchmark::DoNotOptimize(B);
  }
}
void plantkit_cart_h(benchmark::State& st) {
  const Cart plant;
  Cart::State x(0.3, -1.0, 0.2, 0.5);
  const Cart::Input u(1.5);
  with_allocation_counter(st, [&] {
    perturb(x);
    benchmark::DoNotOptimize(plant.h(x, u));
  });
}
void baseline_cart_h(benchmark::State& st) {
  Eigen::Vector4d x(0.3, -1.0, 0.2, 0.5);
  for (auto _ : st) {
    perturb(x);
    Eigen::Vector2d y(x(0), x(2));
    benchmark::DoNotOptimize(y);
  }
}
void plantkit_motor_f(benchmark::State& st) {
  const Motor plant;
  Motor::State x(0.3, -1.0, 0.2);
  const Motor::Input u(1.5);
  with_allocation_counter(st, [&] {
    perturb(x);
    benchmark::DoNotOptimize(plant.f(x, u));
  });
}
void baseline_motor_f(benchmark::State& st) {
  Eigen::Vector3d x(0.3, -1.0, 0.2), xd;
  for (auto _ : st) {
    perturb(x);
    baseline::Motor::f(x.data(), 1.5, xd.data());
    benchmark::DoNotOptimize(xd);
  }
}
void plantkit_motor_dfdx(benchmark::State& st) {
  const Motor plant;
  Motor::State x(0.3, -1.0, 0.2);
  const Motor::Input u(1.5);
  with_allocation_counter(st, [&] {
    perturb(x);
    benchmark::DoNotOptimize(plant.dfdx(x, u));
  });
}
void baseline_motor_dfdx(benchmark::State& st) {
  Eigen::Vector3d x(0.3, -1.0, 0.2);
  Eigen::Matrix3d J;
  for (auto _ : st) {
    perturb(x);
    baseline::Motor::jac(x.data(), 1.5, J.data());
    benchmark::DoNotOptimize(J);
  }
}
void plantkit_arm_f(benchmark::State& st) {
  const Arm plant;
  Arm::State x(0.3, -1.0);
  const Arm::Input u(1.5);
  with_allocation_counter(st, [&] {
    perturb(x);
    benchmark::DoNotOptimize(plant.f(x, u));
  });
}
void baseline_arm_f(benchmark::State& st) {
  Eigen::Vector2d x(0.3, -1.0), xd;
  for (auto _ : st) {
    perturb(x);
    baseline::Arm::f(x.data(), 1.5, xd.data());
    benchmark::DoNotOptimize(xd);
  }
}
void plantkit_arm_dfdx(benchmark::State& st) {
  const Arm plant;
  Arm::State x(0.3, -1.0);
  const Arm::Input u(1.5);
  with_allocation_counter(st, [&] {
    perturb(x);
    benchmark::DoNotOptimize(plant.dfdx(x, u));
  });
}
void baseline_arm_dfdx(benchmark::State& st) {
  Eigen::Vector2d x(0.3, -1.0);
  Eigen::Matrix2d J;
  for (auto _ : st) {
    perturb(x);
    baseline::Arm::jac(x.data(), 1.5, J.data());
    benchmark::DoNotOptimize(J);
  }
}

// --- linearize, analysis, Jacobian check ------------------------------------------------------
void plantkit_cart_linearize(benchmark::State& st) {
  const Cart plant;
  Cart::State x(0.3, -1.0, 0.2, 0.5);
  const Cart::Input u(1.5);
  with_allocation_counter(st, [&] {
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
void plantkit_cart_analysis(benchmark::State& st) {  // stability, structure, every transfer function
  const plantkit::StateSpace sys(plantkit::linearize(Cart{}, Cart::State::Zero(), Cart::Input::Zero()));
  for (auto _ : st) benchmark::DoNotOptimize(plantkit::analyze(sys));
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

BENCHMARK(plantkit_cart_f);
BENCHMARK(baseline_cart_f);
BENCHMARK(plantkit_cart_h);
BENCHMARK(baseline_cart_h);
BENCHMARK(plantkit_cart_dfdx);
BENCHMARK(baseline_cart_dfdx);
BENCHMARK(plantkit_cart_dfdu);
BENCHMARK(baseline_cart_dfdu);
BENCHMARK(plantkit_motor_f);
BENCHMARK(baseline_motor_f);
BENCHMARK(plantkit_motor_dfdx);
BENCHMARK(baseline_motor_dfdx);
BENCHMARK(plantkit_arm_f);
BENCHMARK(baseline_arm_f);
BENCHMARK(plantkit_arm_dfdx);
BENCHMARK(baseline_arm_dfdx);
BENCHMARK(plantkit_cart_linearize);
BENCHMARK(baseline_cart_linearize);
BENCHMARK(plantkit_cart_eigenvalues);
BENCHMARK(baseline_cart_eigenvalues);
BENCHMARK(plantkit_cart_analysis);
BENCHMARK(plantkit_cart_check_jacobians);
