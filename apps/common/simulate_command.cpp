#include <cmath>

#include "common/commands/simulate.hpp"
#include "plantkit/format.hpp"

namespace plantkit::apps {

CLI::App* add_simulate_command(CLI::App& app, SimulateArgs& args, const std::vector<std::string_view>& states,
                               const std::vector<std::string_view>& inputs, const std::string& parameters) {
  CLI::App* sim = app.add_subcommand("simulate", "integrate the nonlinear model from --x0 under a constant input (--u) or a feedback (--controller)");
  sim->add_option("--param", args.params, "set a parameter, NAME=VALUE (repeatable); names: " + parameters);
  sim->add_option("--x0", args.x0, "initial state, comma-separated: " + join(states))->required();
  args.u_option = sim->add_option("--u", args.u, "constant input, comma-separated: " + join(inputs) + " (default 0)");
  sim->add_option("--t-end", args.t_end, "end time [s], > 0; the start time is 0")->required();
  args.dt_option = sim->add_option("--dt", args.dt, "output interval [s] (default t_end / 100)");
  add_integrator_options(*sim, args);
  add_format_option(*sim, args.format, {"csv", "json"});
  return sim;
}

void add_integrator_options(CLI::App& app, SimulateArgs& args) {
  app.add_option("--rtol", args.rtol, "relative tolerance")->capture_default_str();
  app.add_option("--atol", args.atol, "absolute tolerance")->capture_default_str();
  std::vector<std::string> methods{"bdf", "adams"};
  if (PLANTKIT_HAS_ODEINT) methods.push_back("dopri5");
  app.add_option("--method", args.method,
                 "integration method: bdf (stiff or not), adams (non-stiff)" +
                     std::string(PLANTKIT_HAS_ODEINT ? ", dopri5 (explicit Dormand-Prince, small non-stiff plants)" : ""))
      ->check(CLI::IsMember(methods))
      ->capture_default_str();
  app.add_option("--max-steps", args.max_steps, "steps allowed over the whole run (bounds the work)")->capture_default_str();
  app.add_option("--time-limit", args.time_limit, "wall-clock limit of the run [s], 0 = none")->capture_default_str();
}

SimulationOptions integrator_options(const SimulateArgs& args) {
  SimulationOptions o;
  o.rtol = parse_number(args.rtol, "--rtol");
  o.atol = parse_number(args.atol, "--atol");
  if (!(o.rtol > 0.0)) throw UsageError("--rtol: " + args.rtol + " must be > 0");
  if (!(o.atol > 0.0)) throw UsageError("--atol: " + args.atol + " must be > 0");
  const double max_steps = parse_number(args.max_steps, "--max-steps");
  if (!(max_steps >= 1.0 && max_steps <= 1e15 && max_steps == std::floor(max_steps))) {
    throw UsageError("--max-steps: " + args.max_steps + " must be a whole number in [1, 1e15]");
  }
  o.max_total_steps = static_cast<long>(max_steps);
  o.time_limit = parse_number(args.time_limit, "--time-limit");
  if (!(o.time_limit >= 0.0)) throw UsageError("--time-limit: " + args.time_limit + " must be >= 0");
  o.method = args.method == "adams" ? Method::adams : args.method == "dopri5" ? Method::dopri5 : Method::bdf;
  return o;
}

SimulationSetup simulation_setup(const SimulateArgs& args) {
  SimulationSetup s;
  const double t_end = parse_number(args.t_end, "--t-end");
  if (!(t_end > 0.0)) throw UsageError("--t-end: " + args.t_end + " must be > 0");
  const bool dt_given = args.dt_option && args.dt_option->count() > 0;
  const double dt = dt_given ? parse_number(args.dt, "--dt") : t_end / 100.0;
  if (!(dt > 0.0)) throw UsageError("--dt: " + args.dt + " must be > 0");
  if (t_end / dt > 1e6) throw UsageError("--dt: " + args.dt + " gives more than 10^6 output times up to --t-end");
  try {
    s.times = output_times(0.0, t_end, dt);
  } catch (const std::invalid_argument& e) {
    throw UsageError(std::string("--dt: ") + e.what());
  }
  s.options = integrator_options(args);
  s.csv = args.format == "csv";
  return s;
}

std::string trajectory_csv(const Trajectory& tr, const std::vector<std::string_view>& states,
                           const std::vector<std::string_view>& inputs) {
  if (!tr.x.allFinite() || !tr.u.allFinite()) throw std::runtime_error("the trajectory is not finite");
  std::string out = "t," + join(states) + "," + join(inputs) + "\n";
  for (std::size_t k = 0; k < tr.t.size(); ++k) {
    const auto c = static_cast<Eigen::Index>(k);
    out += format_double(tr.t[k]);
    for (Eigen::Index i = 0; i < tr.x.rows(); ++i) out += "," + format_double(tr.x(i, c) + 0.0);
    for (Eigen::Index i = 0; i < tr.u.rows(); ++i) out += "," + format_double(tr.u(i, c) + 0.0);
    out += "\n";
  }
  return out;
}

Json trajectory_json(const Trajectory& tr) {
  Json j;
  j["t"] = tr.t;
  j["x"] = json_matrix(tr.x.transpose());
  j["u"] = json_matrix(tr.u.transpose());
  j["stats"] = stats_json(tr.stats);
  require_finite(j);
  return j;
}

Json stats_json(const SimulationStats& s) {
  return Json{{"steps", s.steps},
              {"rhs_evals", s.rhs_evals},
              {"jac_evals", s.jac_evals},
              {"error_test_failures", s.error_test_failures},
              {"nonlinear_iterations", s.nonlinear_iterations},
              {"nonlinear_convergence_failures", s.nonlinear_convergence_failures}};
}

}  // namespace plantkit::apps
