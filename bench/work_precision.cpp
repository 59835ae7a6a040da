// Work-precision: end-state error against a high-accuracy reference versus run time, over rtol
// from 1e-4 to 1e-12, for BDF, Adams and Dormand-Prince, on each simulation case of the
// benchmarks. Prints one tab-separated row per (case, method, rtol).

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>
#include <vector>

#include "plantkit/plantkit.hpp"

namespace {

using plantkit::Method;

template <class Plant>
void work_precision(const char* name, const typename Plant::State& x0, double u, double t_end) {
  const Plant plant;
  const std::vector<double> times{0.0, t_end};
  const auto input = plantkit::constant_input<Plant>(typename Plant::Input(u));
  plantkit::SimulationOptions ref;
  ref.method = Method::adams;
  ref.rtol = 1e-13;
  ref.atol = 1e-15;
  const typename Plant::State exact = plantkit::simulate(plant, x0, input, times, ref).x.col(1);
  std::vector<std::pair<Method, const char*>> methods{{Method::bdf, "bdf"}, {Method::adams, "adams"}};
  if (PLANTKIT_HAS_ODEINT) methods.push_back({Method::dopri5, "dopri5"});
  for (const auto& [method, label] : methods) {
    for (int e = 4; e <= 12; ++e) {
      plantkit::SimulationOptions o;
      o.method = method;
      o.rtol = std::pow(10.0, -e);
      o.atol = o.rtol * 1e-2;
      std::vector<double> seconds;
      double error = 0.0;
      long steps = 0;
      for (int rep = 0; rep < 7; ++rep) {
        const auto start = std::chrono::steady_clock::now();
        const auto tr = plantkit::simulate(plant, x0, input, times, o);
        seconds.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
        error = (tr.x.col(1) - exact).norm() / std::max(1.0, exact.norm());
        steps = tr.stats.steps;
      }
      std::sort(seconds.begin(), seconds.end());
      std::printf("%s\t%s\t%.0e\t%.6e\t%.6e\t%ld\n", name, label, o.rtol, std::max(error, 1e-16), seconds[3], steps);
    }
  }
}

}  // namespace

int main() {
  std::printf("case\tmethod\trtol\terror\tseconds\tsteps\n");
  work_precision<plantkit::CartPendulum<>>("cart_near_upright", {0.1, 0, 0, 0}, 0.0, 10.0);
  work_precision<plantkit::CartPendulum<>>("cart_swing", {std::numbers::pi - 0.5, 0, 0, 0}, 0.0, 10.0);
  work_precision<plantkit::DcMotor<>>("motor_step", {0, 0, 0}, 1.0, 5.0);
  work_precision<plantkit::Manipulator<>>("arm_swing", {std::numbers::pi - 0.5, 0}, 0.0, 10.0);
}
