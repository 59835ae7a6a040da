// Simulations: plantkit's CVODE path against the same problem written directly on the CVODE C
// API (BDF, dense solver, analytic Jacobian), one at a time and in batches of 1000.

#include <benchmark/benchmark.h>

#include <numbers>
#include <vector>

#include "baselines.hpp"
#if PLANTKIT_HAS_ODEINT
#include <boost/numeric/odeint.hpp>
#include <boost/numeric/odeint/external/eigen/eigen.hpp>
#endif
#include "plantkit/plantkit.hpp"

namespace {

using Cart = plantkit::CartPendulum<>;
using Motor = plantkit::DcMotor<>;
using Arm = plantkit::Manipulator<>;

constexpr double rtol = 1e-8, atol = 1e-10;

plantkit::SimulationOptions options(plantkit::Method method = plantkit::Method::bdf) {
  plantkit::SimulationOptions o;
  o.method = method;
  o.rtol = rtol;
  o.atol = atol;
  return o;
}

void report(benchmark::State& st, const plantkit::SimulationStats& s) {
  st.counters["steps"] = static_cast<double>(s.steps);
  st.counters["rhs_evals"] = static_cast<double>(s.rhs_evals);
  st.counters["jac_evals"] = static_cast<double>(s.jac_evals);
}
void report(benchmark::State& st, const baseline::RawStats& s) {
  st.counters["steps"] = static_cast<double>(s.steps);
  st.counters["rhs_evals"] = static_cast<double>(s.rhs);
  st.counters["jac_evals"] = static_cast<double>(s.jac);
}

template <class Plant>
void plantkit_case(benchmark::State& st, const typename Plant::State& x0, double u, double t_end,
                   plantkit::Method method = plantkit::Method::bdf) {
  const Plant plant;
  const auto times = plantkit::output_times(0.0, t_end, 0.01);
  const auto input = plantkit::constant_input<Plant>(typename Plant::Input(u));
  plantkit::SimulationStats s;
  for (auto _ : st) {
    const auto tr = plantkit::simulate(plant, x0, input, times, options(method));
    s = tr.stats;
    benchmark::DoNotOptimize(tr.x.data());
  }
  report(st, s);
}

template <class Model>
void baseline_case(benchmark::State& st, const std::vector<double>& x0, double u, double t_end) {
  const auto times = plantkit::output_times(0.0, t_end, 0.01);
  std::vector<double> out;
  baseline::RawStats s;
  for (auto _ : st) {
    baseline::RawCvode<Model> raw(rtol, atol);  // fresh, as simulate() is
    s = raw.run(x0.data(), u, times, out);
    benchmark::DoNotOptimize(out.data());
  }
  report(st, s);
}

void plantkit_sim_cart_near_upright(benchmark::State& st) { plantkit_case<Cart>(st, {0.1, 0, 0, 0}, 0.0, 10.0); }
void baseline_sim_cart_near_upright(benchmark::State& st) { baseline_case<baseline::Cart>(st, {0.1, 0, 0, 0}, 0.0, 10.0); }
void plantkit_sim_cart_swing(benchmark::State& st) {
  plantkit_case<Cart>(st, {std::numbers::pi - 0.5, 0, 0, 0}, 0.0, 10.0);
}
void baseline_sim_cart_swing(benchmark::State& st) {
  baseline_case<baseline::Cart>(st, {std::numbers::pi - 0.5, 0, 0, 0}, 0.0, 10.0);
}
void plantkit_sim_motor_step(benchmark::State& st) { plantkit_case<Motor>(st, {0, 0, 0}, 1.0, 5.0); }
void baseline_sim_motor_step(benchmark::State& st) { baseline_case<baseline::Motor>(st, {0, 0, 0}, 1.0, 5.0); }
void plantkit_sim_arm_swing(benchmark::State& st) { plantkit_case<Arm>(st, {std::numbers::pi - 0.5, 0}, 0.0, 10.0); }
void baseline_sim_arm_swing(benchmark::State& st) {
  baseline_case<baseline::Arm>(st, {std::numbers::pi - 0.5, 0}, 0.0, 10.0);
}

// --- batches of 1000 runs from theta0 spread over [-0.5, 0.5] ----------------------------------
std::vector<double> spread() {
  std::vector<double> th(1000);
  for (int k = 0; k < 1000; ++k) th[static_cast<std::size_t>(k)] = -0.5 + k / 999.0;
  return th;
}

void plantkit_batch_fresh(benchmark::State& st) {
  const double T = static_cast<double>(st.range(0)) / 1000.0;
  const Cart plant;
  const auto input = plantkit::constant_input<Cart>(Cart::Input::Zero());
  const std::vector<double> times{0.0, T};
  const auto th = spread();
  for (auto _ : st) {
    for (double t0 : th) benchmark::DoNotOptimize(plantkit::simulate(plant, Cart::State(t0, 0, 0, 0), input, times, options()).x.data());
  }
}
void plantkit_batch_reinit(benchmark::State& st) {
  const double T = static_cast<double>(st.range(0)) / 1000.0;
  plantkit::Simulator<Cart> sim(Cart{}, options());
  const auto input = plantkit::constant_input<Cart>(Cart::Input::Zero());
  const std::vector<double> times{0.0, T};
  const auto th = spread();
  for (auto _ : st) {
    for (double t0 : th) benchmark::DoNotOptimize(sim.run(Cart::State(t0, 0, 0, 0), input, times).x.data());
  }
}
void baseline_batch_reinit(benchmark::State& st) {
  const double T = static_cast<double>(st.range(0)) / 1000.0;
  baseline::RawCvode<baseline::Cart> raw(rtol, atol);
  const std::vector<double> times{0.0, T};
  std::vector<double> out;
  const auto th = spread();
  for (auto _ : st) {
    for (double t0 : th) {
      const double x0[4] = {t0, 0, 0, 0};
      raw.run(x0, 0.0, times, out);
      benchmark::DoNotOptimize(out.data());
    }
  }
}

#if PLANTKIT_HAS_ODEINT
// --- explicit Dormand-Prince: plantkit's against Boost.Odeint's own dense-output driver ----------
template <class Model, class Vec>
void odeint_case(benchmark::State& st, const Vec& x0, double u, double t_end) {
  namespace odeint = boost::numeric::odeint;
  using Stepper = odeint::runge_kutta_dopri5<Vec, double, Vec, double, odeint::vector_space_algebra>;
  const auto times = plantkit::output_times(0.0, t_end, 0.01);
  std::vector<Vec> out;
  out.reserve(times.size());
  long rhs = 0, steps = 0;
  for (auto _ : st) {
    out.clear();
    rhs = 0;
    Vec x = x0;
    const auto sys = [&](const Vec& y, Vec& dydt, double) {
      ++rhs;
      Model::f(y.data(), u, dydt.data());
    };
    steps = static_cast<long>(odeint::integrate_times(odeint::make_dense_output(atol, rtol, Stepper()), sys, x,
                                                      times.begin(), times.end(), 1e-3,
                                                      [&](const Vec& y, double) { out.push_back(y); }));
    benchmark::DoNotOptimize(out.data());
  }
  st.counters["steps"] = static_cast<double>(steps);
  st.counters["rhs_evals"] = static_cast<double>(rhs);
}

void plantkit_dopri5_cart_near_upright(benchmark::State& st) {
  plantkit_case<Cart>(st, {0.1, 0, 0, 0}, 0.0, 10.0, plantkit::Method::dopri5);
}
void baseline_dopri5_cart_near_upright(benchmark::State& st) {
  odeint_case<baseline::Cart>(st, Eigen::Vector4d(0.1, 0, 0, 0), 0.0, 10.0);
}
void plantkit_dopri5_cart_swing(benchmark::State& st) {
  plantkit_case<Cart>(st, {std::numbers::pi - 0.5, 0, 0, 0}, 0.0, 10.0, plantkit::Method::dopri5);
}
void baseline_dopri5_cart_swing(benchmark::State& st) {
  odeint_case<baseline::Cart>(st, Eigen::Vector4d(std::numbers::pi - 0.5, 0, 0, 0), 0.0, 10.0);
}
void plantkit_dopri5_motor_step(benchmark::State& st) { plantkit_case<Motor>(st, {0, 0, 0}, 1.0, 5.0, plantkit::Method::dopri5); }
void baseline_dopri5_motor_step(benchmark::State& st) { odeint_case<baseline::Motor>(st, Eigen::Vector3d(0, 0, 0), 1.0, 5.0); }
void plantkit_dopri5_arm_swing(benchmark::State& st) {
  plantkit_case<Arm>(st, {std::numbers::pi - 0.5, 0}, 0.0, 10.0, plantkit::Method::dopri5);
}
void baseline_dopri5_arm_swing(benchmark::State& st) {
  odeint_case<baseline::Arm>(st, Eigen::Vector2d(std::numbers::pi - 0.5, 0), 0.0, 10.0);
}
#endif

}  // namespace

#if PLANTKIT_HAS_ODEINT
BENCHMARK(plantkit_dopri5_cart_near_upright)->Unit(benchmark::kMillisecond);
BENCHMARK(baseline_dopri5_cart_near_upright)->Unit(benchmark::kMillisecond);
BENCHMARK(plantkit_dopri5_cart_swing)->Unit(benchmark::kMillisecond);
BENCHMARK(baseline_dopri5_cart_swing)->Unit(benchmark::kMillisecond);
BENCHMARK(plantkit_dopri5_motor_step)->Unit(benchmark::kMillisecond);
BENCHMARK(baseline_dopri5_motor_step)->Unit(benchmark::kMillisecond);
BENCHMARK(plantkit_dopri5_arm_swing)->Unit(benchmark::kMillisecond);
BENCHMARK(baseline_dopri5_arm_swing)->Unit(benchmark::kMillisecond);
#endif
BENCHMARK(plantkit_sim_cart_near_upright)->Unit(benchmark::kMillisecond);
BENCHMARK(baseline_sim_cart_near_upright)->Unit(benchmark::kMillisecond);
BENCHMARK(plantkit_sim_cart_swing)->Unit(benchmark::kMillisecond);
BENCHMARK(baseline_sim_cart_swing)->Unit(benchmark::kMillisecond);
BENCHMARK(plantkit_sim_motor_step)->Unit(benchmark::kMillisecond);
BENCHMARK(baseline_sim_motor_step)->Unit(benchmark::kMillisecond);
BENCHMARK(plantkit_sim_arm_swing)->Unit(benchmark::kMillisecond);
BENCHMARK(baseline_sim_arm_swing)->Unit(benchmark::kMillisecond);
// Argument: run length in ms (1000 = 1 s, 10 = 10 ms).
BENCHMARK(plantkit_batch_fresh)->Arg(1000)->Arg(10)->Unit(benchmark::kMillisecond);
BENCHMARK(plantkit_batch_reinit)->Arg(1000)->Arg(10)->Unit(benchmark::kMillisecond);
BENCHMARK(baseline_batch_reinit)->Arg(1000)->Arg(10)->Unit(benchmark::kMillisecond);
