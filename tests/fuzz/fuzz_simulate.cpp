// Short simulations of every plant with every method, under constant, switched, state-feedback
// and poisoned inputs, with events; and each plant discretised over one sample, with sensitivities. The runs are bounded by the options' whole-run limits.
// Oracle: a finite trajectory, or a SimulationError with a finite partial one; documented
// exceptions only; every run returns (libFuzzer's -timeout catches a hang).

#include <cstddef>
#include <cstdint>
#include <limits>

#include "fuzz_common.hpp"
#include "plantkit/discretized_plant.hpp"
#include "plantkit/plants/cart_pendulum.hpp"
#include "plantkit/plants/dc_motor.hpp"
#include "plantkit/plants/manipulator.hpp"
#include "plantkit/simulate.hpp"

namespace {

template <class P>
void run(fuzz::Reader& in) {
  using State = typename P::State;
  using Input = typename P::Input;
  typename P::Params params;
  for (const auto& info : P::Params::info()) {
    if (in.byte() % 3 == 0) params.*info.member = in.parameter();
  }
  State x0;
  for (int i = 0; i < P::nx; ++i) x0(i) = in.byte() % 2 ? in.number() : 0.1 * in.integer(-20, 20);
  Input u;
  for (int i = 0; i < P::nu; ++i) u(i) = in.byte() % 2 ? in.number() : 0.1 * in.integer(-20, 20);
  Eigen::Matrix<double, P::nu, P::nx> K;
  for (Eigen::Index i = 0; i < K.size(); ++i) K(i) = in.byte() % 2 ? in.number() : 0.5 * in.integer(-20, 20);
  const double t0 = in.byte() % 4 == 0 ? in.number() : 0.0;
  const double t_end = in.byte() % 2 ? in.number() : 0.1 * in.integer(1, 100);
  const int outputs = in.integer(1, 50);
  plantkit::SimulationOptions o;
  const int method = in.integer(0, PLANTKIT_HAS_ODEINT ? 2 : 1);
  o.method = method == 0 ? plantkit::Method::bdf : method == 1 ? plantkit::Method::adams : plantkit::Method::dopri5;
  if (in.byte() % 2) o.rtol = in.number();
  if (in.byte() % 2) o.atol = in.number();
  if (in.byte() % 4 == 0) o.max_step = in.number();
  if (in.byte() % 4 == 0) o.initial_step = in.number();
  // Small budgets: every input runs in milliseconds.
  o.max_total_steps = 20000;
  o.max_rhs_evals = 200000;
  o.time_limit = 5.0;
  const int kind = in.integer(0, 3);
  const double t_switch = in.number();
  const bool with_event = o.method != plantkit::Method::dopri5 && in.byte() % 2;
  std::vector<plantkit::Event<P>> events;
  if (with_event) {
    const double level = in.number();
    events.push_back({[level](double, const State& x) { return x(0) - level; }, plantkit::Direction::both,
                      in.byte() % 2 ? plantkit::EventAction::stop : plantkit::EventAction::record, "x0"});
  }
  fuzz::documented_errors_only([&] {
    const P p(params);
    std::vector<double> times;
    const double dt = (t_end - t0) / outputs;
    times = plantkit::output_times(t0, t_end, dt);
    plantkit::Trajectory tr;
    switch (kind) {
      case 0:
        tr = plantkit::simulate(p, x0, plantkit::constant_input<P>(u), times, o, events);
        break;
      case 1:
        tr = plantkit::simulate(p, x0, plantkit::step_input<P>(t_switch, u, -u), times, o, events);
        break;
      case 2:
        tr = plantkit::simulate(p, x0, [&](double, const State& x) -> Input { return u - K * x; }, times, o, events);
        break;
      default:
        tr = plantkit::simulate(p, x0, [&](double t, const State&) -> Input {
          return t < t_switch ? u : Input::Constant(std::numeric_limits<double>::quiet_NaN());
        }, times, o, events);
        break;
    }
    fuzz::check(tr);
  });
  // The same plant discretised with t_end as the sample time: the map and its sensitivities.
  fuzz::documented_errors_only([&] {
    plantkit::SimulationOptions d = o;
    d.method = plantkit::Method::bdf;
    const auto s = plantkit::discretize(P(params), t_end, d).step(x0, u);
    fuzz::require_finite(s.f, "discretized f");
    fuzz::require_finite(s.dfdx, "discretized dfdx");
    fuzz::require_finite(s.dfdu, "discretized dfdu");
  });
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  fuzz::Reader in(data, size);
  switch (in.byte() % 3) {
    case 0: run<plantkit::DcMotor<>>(in); break;
    case 1: run<plantkit::CartPendulum<>>(in); break;
    default: run<plantkit::Manipulator<>>(in); break;
  }
  return 0;
}
