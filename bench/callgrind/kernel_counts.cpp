// Instruction counts for issue 13's ratios (run under callgrind by bench/callgrind_ratios): each
// case runs plantkit's call and the hand-written or Boost.Odeint baseline of bench/ on the same
// problem, `reps` times, in functions of their own (count_<case>_plantkit, count_<case>_baseline;
// the hand-written baselines in kernel_counts_baseline.cpp), so that callgrind's inclusive counts
// per function divided by reps are the instructions per call.
//   plantkit_callgrind CASE REPS     CASE: linearize, linearize_call, analyze, analyze_no_evidence, analyze_hanging, dopri5_motor, dopri5_arm, dopri5_cart, dopri5_swing
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <numbers>
#include <vector>

#include "plantkit/plantkit.hpp"

// The baselines, in a file of their own (bench/callgrind/kernel_counts_baseline.cpp).
namespace kernel_baseline {
void count_linearize_baseline(long reps);
void count_linearize_call_baseline(long reps);
double count_dopri5_motor_baseline(long n, const std::vector<double>& times);
double count_dopri5_arm_baseline(long n, const std::vector<double>& times);
double count_dopri5_cart_baseline(long n, const std::vector<double>& times);
double count_dopri5_swing_baseline(long n, const std::vector<double>& times);
}  // namespace kernel_baseline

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
// --- linearize_call: the same as a call the compiler cannot look into, on both sides (as
// bench/kernels_bench.cpp's *_cart_linearize_call): nothing of it is hoisted out of the loop.
[[gnu::noipa]] plantkit::LinearModelOf<Cart> linearize_call(const Cart& plant, const Cart::State& x, const Cart::Input& u) {
  return plantkit::linearize(plant, x, u);
}
[[gnu::noinline]] void count_linearize_call_plantkit(long reps) {
  const Cart plant;
  Cart::State x(0.3, -1.0, 0.2, 0.5);
  const Cart::Input u(1.5);
  for (long i = 0; i < reps; ++i) {
    x(0) += 1e-9;
    asm volatile("" : : "r"(x.data()) : "memory");
    sink(linearize_call(plant, x, u));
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
// --- analyze_no_evidence: analyze without the Kalman and PBH figures (AnalysisOptions::evidence
// = false); the baseline is still the separate calls, which compute them
[[gnu::noinline]] void count_analyze_no_evidence_plantkit(long reps) {
  const plantkit::StateSpace sys(plantkit::linearize(Cart{}, Cart::State::Zero(), Cart::Input::Zero()));
  for (long i = 0; i < reps; ++i) sink(plantkit::analyze(sys, {}, {.evidence = false}));
}
// --- analyze_hanging: the same at the hanging equilibrium, whose modes are a complex pair on the
// axis and a double zero (the PBH pencils at the pair are complex)
plantkit::StateSpace hanging_cart() {
  return plantkit::StateSpace(plantkit::linearize(Cart{}, Cart::State(std::numbers::pi, 0, 0, 0), Cart::Input::Zero()));
}
[[gnu::noinline]] void count_analyze_hanging_plantkit(long reps) {
  const plantkit::StateSpace sys = hanging_cart();
  for (long i = 0; i < reps; ++i) sink(plantkit::analyze(sys));
}
[[gnu::noinline]] void count_analyze_hanging_baseline(long reps) {
  const plantkit::StateSpace sys = hanging_cart();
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
double dopri5_plantkit(const typename Plant::State& x0, double u, const std::vector<double>& times, long reps) {
  const Plant plant;
  const auto input = plantkit::constant_input<Plant>(typename Plant::Input(u));
  plantkit::SimulationOptions o;
  o.method = plantkit::Method::dopri5;
  o.rtol = rtol;
  o.atol = abs_tol;
  double s = 0;
  for (long r = 0; r < reps; ++r) s += plantkit::simulate(plant, x0, input, times, o).x(0, 100);
  return s;
}
// The output times are made outside the counted functions, as for the baselines.
[[gnu::noinline]] double count_dopri5_motor_plantkit(long n, const std::vector<double>& times) {
  return dopri5_plantkit<Motor>({0, 0, 0}, 1.0, times, n);
}
[[gnu::noinline]] double count_dopri5_arm_plantkit(long n, const std::vector<double>& times) {
  return dopri5_plantkit<Arm>({std::numbers::pi - 0.5, 0}, 0.0, times, n);
}
[[gnu::noinline]] double count_dopri5_cart_plantkit(long n, const std::vector<double>& times) {
  return dopri5_plantkit<Cart>({0.1, 0, 0, 0}, 0.0, times, n);
}
[[gnu::noinline]] double count_dopri5_swing_plantkit(long n, const std::vector<double>& times) {
  return dopri5_plantkit<Cart>({std::numbers::pi - 0.5, 0, 0, 0}, 0.0, times, n);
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
    kernel_baseline::count_linearize_baseline(reps);
  } else if (c == "linearize_call") {
    count_linearize_call_plantkit(reps);
    kernel_baseline::count_linearize_call_baseline(reps);
  } else if (c == "analyze") {
    count_analyze_plantkit(reps);
    count_analyze_baseline(reps);
  } else if (c == "analyze_no_evidence") {
    count_analyze_no_evidence_plantkit(reps);
    count_analyze_baseline(reps);
  } else if (c == "analyze_hanging") {
    count_analyze_hanging_plantkit(reps);
    count_analyze_hanging_baseline(reps);
#if PLANTKIT_HAS_ODEINT
  } else if (c == "dopri5_motor") {
    const auto times = plantkit::output_times(0.0, 5.0, 0.01);
    s = count_dopri5_motor_plantkit(reps, times) - kernel_baseline::count_dopri5_motor_baseline(reps, times);
  } else if (c == "dopri5_arm") {
    const auto times = plantkit::output_times(0.0, 10.0, 0.01);
    s = count_dopri5_arm_plantkit(reps, times) - kernel_baseline::count_dopri5_arm_baseline(reps, times);
  } else if (c == "dopri5_cart") {
    const auto times = plantkit::output_times(0.0, 10.0, 0.01);
    s = count_dopri5_cart_plantkit(reps, times) - kernel_baseline::count_dopri5_cart_baseline(reps, times);
  } else if (c == "dopri5_swing") {
    const auto times = plantkit::output_times(0.0, 10.0, 0.01);
    s = count_dopri5_swing_plantkit(reps, times) - kernel_baseline::count_dopri5_swing_baseline(reps, times);
#endif
  } else {
    std::fprintf(stderr, "unknown case %s\n", c.c_str());
    return 2;
  }
  std::printf("%g\n", s);  // the two runs' difference at one output: about 0 (they agree to the tolerances)
  return 0;
}
