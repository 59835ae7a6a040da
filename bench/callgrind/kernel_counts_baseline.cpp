// The baselines of bench/callgrind/kernel_counts.cpp, in a translation unit of their own: how GCC
// inlines a function depends on what else its file holds (its unit-growth limits, and the
// template instances, such as Boost.Odeint's, that a baseline shares with plantkit's calls), and
// with them in one file the baselines' counts moved by up to 4 % whenever plantkit's code changed.
// Nothing from plantkit is included here.
#include <numbers>
#include <vector>

#include "../baselines.hpp"
#include "plantkit/config.hpp"  // PLANTKIT_HAS_ODEINT only
#if PLANTKIT_HAS_ODEINT
#include <boost/numeric/odeint.hpp>
#include <boost/numeric/odeint/external/eigen/eigen.hpp>
#endif

namespace kernel_baseline {

namespace {

constexpr double rtol = 1e-8, abs_tol = 1e-10;

template <class T>
[[gnu::noinline]] void sink(const T& v) {
  asm volatile("" : : "r"(&v) : "memory");
}

#if PLANTKIT_HAS_ODEINT
template <class Model, class Vec>
double dopri5_odeint(const Vec& x0, double u, const std::vector<double>& times, long reps) {
  namespace odeint = boost::numeric::odeint;
  using Stepper = odeint::runge_kutta_dopri5<Vec, double, Vec, double, odeint::vector_space_algebra>;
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
#endif

}  // namespace

// linearize's baseline: the hand-written f and Jacobians of the cart and its C, D.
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

// linearize_call's baseline: the same by hand as a call the compiler cannot look into.
[[gnu::noinline]] void count_linearize_call_baseline(long reps) {
  Eigen::Vector4d x(0.3, -1.0, 0.2, 0.5);
  baseline::HandModel m;
  for (long i = 0; i < reps; ++i) {
    x(0) += 1e-9;
    asm volatile("" : : "r"(x.data()) : "memory");
    baseline::hand_linearize_call(x, 1.5, m);
    sink(m);
  }
}

#if PLANTKIT_HAS_ODEINT
// Dormand-Prince's baselines: Boost.Odeint's dense-output stepper on the hand-written models.
[[gnu::noinline]] double count_dopri5_motor_baseline(long n, const std::vector<double>& times) {
  return dopri5_odeint<baseline::Motor>(Eigen::Vector3d(0, 0, 0), 1.0, times, n);
}
[[gnu::noinline]] double count_dopri5_arm_baseline(long n, const std::vector<double>& times) {
  return dopri5_odeint<baseline::Arm>(Eigen::Vector2d(std::numbers::pi - 0.5, 0), 0.0, times, n);
}
[[gnu::noinline]] double count_dopri5_cart_baseline(long n, const std::vector<double>& times) {
  return dopri5_odeint<baseline::Cart>(Eigen::Vector4d(0.1, 0, 0, 0), 0.0, times, n);
}
[[gnu::noinline]] double count_dopri5_swing_baseline(long n, const std::vector<double>& times) {
  return dopri5_odeint<baseline::Cart>(Eigen::Vector4d(std::numbers::pi - 0.5, 0, 0, 0), 0.0, times, n);
}
#endif

}  // namespace kernel_baseline
