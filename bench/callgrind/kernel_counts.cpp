// Instruction counts for issue 13's ratios (run under callgrind by bench/callgrind_ratios): each
// case runs plantkit's call and the hand-written or Boost.Odeint baseline of bench/ on the same
// problem, `reps` times, in functions of their own (count_<case>_plantkit, count_<case>_baseline),
// so that callgrind's inclusive counts per function divided by reps are the instructions per call.
//   plantkit_callgrind CASE REPS     CASE: linearize, analyze, dopri5_motor, dopri5_arm, dopri5_cart, dopri5_swing
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <numbers>
#include <vector>

#include "../baselines.hpp"
#include "plantkit/plantkit.hpp"
#if PLANTKIT_HAS_ODEINT
#include <boost/numeric/odeint.hpp>
#include <boost/numeric/odeint/external/eigen/eigen.hpp>
#endif

namespace {

using Cart = plantkit::CartPendulum<>;
using Motor = plantkit::DcMotor<>;
using Arm = plantkit::Manipulator<>;
constexpr double rtol = 1e-8, abs_tol = 1e-10;

template <class T>
[[gnu::noinline]] void sink(const T& v) {
  asm volatile("" : : "r"(&v) : "memory");
}

// --- linearize: as bench/kernels_bench.cpp's plantkit_cart_linearize and its baseline ---------
[[gnu::noinline]] void count_linearize_plantkit(long reps) {
  const Cart plant;
  Cart::State x(0.3, -1.0, 0.2, 0.5);
  const Cart::Input u(1.5);
  for (long i = 0; i < reps; ++i) {
    x(0) += 1e-9;
    asm volatile("" : : "r"(x.data()) : "memory");
    const auto m = plantkit::linearize(plant, x, u);
    sink(m);
  }
}
[[gnu::noinline]] void count_linearize_baseline(long reps) {
  Eigen::Vector4d x(0.3, -1.0, 0.2, 0.5), xd;
  Eigen::Matrix4d A;
  for (long i = 0; i < reps; ++i) {
    x(0) += 1e-9;
    asm volatile("" : : "r"(x.data()) : "memory");
    baseline::Cart::jac(x.data(), 1.5, A.data());
    baseline::Cart::f(x.data(), 1.5, xd.data());
    const double s = std::sin(x(0)), c = std::cos(x(0)), D = baseline::Cart::M + baseline::Cart::m * s * s;
    const Eigen::Vector4d B(0.0, -c / (baseline::Cart::l * D), 0.0, 1.0 / D);
    Eigen::Matrix<double, 2, 4> C = Eigen::Matrix<double, 2, 4>::Zero();
    C(0, 0) = C(1, 2) = 1.0;
    const Eigen::Vector2d y(x(0), x(2)), Dm = Eigen::Vector2d::Zero();
    sink(A), sink(B), sink(C), sink(y), sink(Dm), sink(xd);
  }
}

// --- analyze: as bench/kernels_bench.cpp's plantkit_cart_analysis; the baseline is the separate calls
[[gnu::noinline]] void count_analyze_plantkit(long reps) {
  const plantkit::StateSpace sys(plantkit::linearize(Cart{}, Cart::State::Zero(), Cart::Input::Zero()));
  for (long i = 0; i < reps; ++i) sink(plantkit::analyze(sys));
}
[[gnu::noinline]] void count_analyze_baseline(long reps) {
  const plantkit::StateSpace sys(plantkit::linearize(Cart{}, Cart::State::Zero(), Cart::Input::Zero()));
  for (long i = 0; i < reps; ++i) {
    const plantkit::Analysis a{plantkit::stability(sys),       plantkit::controllability(sys), plantkit::observability(sys),
                               plantkit::stabilizability(sys), plantkit::detectability(sys),   plantkit::transfer_functions(sys),
                               plantkit::balance(sys).scaling};
    sink(a);
  }
}

#if PLANTKIT_HAS_ODEINT
// --- Dormand-Prince: as bench/simulate_bench.cpp's plantkit_dopri5_* and baseline_dopri5_* ----
template <class Plant>
double dopri5_plantkit(const typename Plant::State& x0, double u, double t_end, long reps) {
  const Plant plant;
  const auto times = plantkit::output_times(0.0, t_end, 0.01);
  const auto input = plantkit::constant_input<Plant>(typename Plant::Input(u));
  plantkit::SimulationOptions o;
  o.method = plantkit::Method::dopri5;
  o.rtol = rtol;
  o.atol = abs_tol;
  double s = 0;
  for (long r = 0; r < reps; ++r) s += plantkit::simulate(plant, x0, input, times, o).x(0, 100);
  return s;
}
template <class Model, class Vec>
double dopri5_odeint(const Vec& x0, double u, double t_end, long reps) {
  namespace odeint = boost::numeric::odeint;
  using Stepper = odeint::runge_kutta_dopri5<Vec, double, Vec, double, odeint::vector_space_algebra>;
  const auto times = plantkit::output_times(0.0, t_end, 0.01);
  std::vector<Vec> out;
  out.reserve(times.size());
  double s = 0;
  for (long r = 0; r < reps; ++r) {
    out.clear();
    Vec x = x0;
    const auto sys = [&](const Vec& y, Vec& dydt, double) { Model::f(y.data(), u, dydt.data()); };
    odeint::integrate_times(odeint::make_dense_output(abs_tol, rtol, Stepper()), sys, x, times.begin(), times.end(), 1e-3,
                            [&](const Vec& y, double) { out.push_back(y); });
    s += out[100](0);
  }
  return s;
}
[[gnu::noinline]] double count_dopri5_motor_plantkit(long n) { return dopri5_plantkit<Motor>({0, 0, 0}, 1.0, 5.0, n); }
[[gnu::noinline]] double count_dopri5_motor_baseline(long n) {
  return dopri5_odeint<baseline::Motor>(Eigen::Vector3d(0, 0, 0), 1.0, 5.0, n);
}
[[gnu::noinline]] double count_dopri5_arm_plantkit(long n) { return dopri5_plantkit<Arm>({std::numbers::pi - 0.5, 0}, 0.0, 10.0, n); }
[[gnu::noinline]] double count_dopri5_arm_baseline(long n) {
  return dopri5_odeint<baseline::Arm>(Eigen::Vector2d(std::numbers::pi - 0.5, 0), 0.0, 10.0, n);
}
[[gnu::noinline]] double count_dopri5_cart_plantkit(long n) { return dopri5_plantkit<Cart>({0.1, 0, 0, 0}, 0.0, 10.0, n); }
[[gnu::noinline]] double count_dopri5_cart_baseline(long n) {
  return dopri5_odeint<baseline::Cart>(Eigen::Vector4d(0.1, 0, 0, 0), 0.0, 10.0, n);
}
[[gnu::noinline]] double count_dopri5_swing_plantkit(long n) {
  return dopri5_plantkit<Cart>({std::numbers::pi - 0.5, 0, 0, 0}, 0.0, 10.0, n);
}
[[gnu::noinline]] double count_dopri5_swing_baseline(long n) {
  return dopri5_odeint<baseline::Cart>(Eigen::Vector4d(std::numbers::pi - 0.5, 0, 0, 0), 0.0, 10.0, n);
}
#endif

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: %s CASE REPS\n", argv[0]);
    return 2;
  }
  const long reps = std::atol(argv[2]);
  const std::string c = argv[1];
  double s = 0;
  if (c == "linearize") {
    count_linearize_plantkit(reps);
    count_linearize_baseline(reps);
  } else if (c == "analyze") {
    count_analyze_plantkit(reps);
    count_analyze_baseline(reps);
#if PLANTKIT_HAS_ODEINT
  } else if (c == "dopri5_motor") {
    s = count_dopri5_motor_plantkit(reps) - count_dopri5_motor_baseline(reps);
  } else if (c == "dopri5_arm") {
    s = count_dopri5_arm_plantkit(reps) - count_dopri5_arm_baseline(reps);
  } else if (c == "dopri5_cart") {
    s = count_dopri5_cart_plantkit(reps) - count_dopri5_cart_baseline(reps);
  } else if (c == "dopri5_swing") {
    s = count_dopri5_swing_plantkit(reps) - count_dopri5_swing_baseline(reps);
#endif
  } else {
    std::fprintf(stderr, "unknown case %s\n", c.c_str());
    return 2;
  }
  std::printf("%g\n", s);  // the two runs' difference at one output: about 0 (they agree to the tolerances)
  return 0;
}
