#pragma once
// `plantkit-<plant> simulate`: the nonlinear model integrated from --x0 under a constant input,
// an input table, or a state feedback (continuous or sampled), and its figure.

#include <limits>

#include "common/figures.hpp"
#include "common/input_file.hpp"
#include "common/model_setup.hpp"
#include "plantkit/controllers.hpp"
#include "plantkit/sampled.hpp"
#include "plantkit/simulate.hpp"

namespace plantkit::apps {

/// The options of `simulate`, as typed.
struct SimulateArgs {
  std::vector<std::string> params;
  std::string x0, u, t_end, dt, rtol = "1e-8", atol = "1e-10", method = "bdf", format = "csv";
  std::string max_steps = "10000000", time_limit = "0";
  CLI::Option* u_option = nullptr;   ///< given or not: an empty value is an error, not "not given"
  CLI::Option* dt_option = nullptr;
};

/// Adds the `simulate` subcommand to `app`, its options bound to `args`.
CLI::App* add_simulate_command(CLI::App& app, SimulateArgs& args, const std::vector<std::string_view>& states,
                               const std::vector<std::string_view>& inputs, const std::string& parameters);

/// --rtol, --atol, --method, --max-steps and --time-limit (of each run) on `app`.
void add_integrator_options(CLI::App& app, SimulateArgs& args);
/// The SimulationOptions of those options. @throws UsageError naming a bad one.
SimulationOptions integrator_options(const SimulateArgs& args);

/// Output times and options from the typed arguments. @throws UsageError naming a bad one.
struct SimulationSetup {
  std::vector<double> times;
  SimulationOptions options;
  bool csv = true;
};
SimulationSetup simulation_setup(const SimulateArgs& args);

/// "t,<states>,<inputs>" and one row per output time, numbers in shortest round-trip form.
std::string trajectory_csv(const Trajectory& tr, const std::vector<std::string_view>& states,
                           const std::vector<std::string_view>& inputs);
/// {"t": [...], "x": [[...]...], "u": [[...]...], "stats": {...}}: one row of x and u per time.
Json trajectory_json(const Trajectory& tr);
/// {"steps", "rhs_evals", "jac_evals", "error_test_failures", "nonlinear_iterations", ...}.
Json stats_json(const SimulationStats& s);

template <ParametrizedPlant P>
class SimulateCommand final : public Command {
 public:
  SimulateCommand(CLI::App& app, const PlantAppSpec& spec) : spec_(spec) {
    const std::string state_names = join(names(P::states)), input_names = join(names(P::inputs));
    cmd_ = add_simulate_command(app, args_, names(P::states), names(P::inputs), parameter_names<typename P::Params>());
    CLI::App& sim = *cmd_;
    add_operating_point_options<P>(sim, op_, spec, false, "--x-op", "--u-op");
    add_controller_options(sim, design_, state_names, input_names);
    design_.controller_opt->excludes(args_.u_option);
    u_min_opt_ = sim.add_option("--u-min", u_min_, "lower input limits of the controller, comma-separated: " + input_names)
                     ->needs(design_.controller_opt);
    u_max_opt_ = sim.add_option("--u-max", u_max_, "upper input limits of the controller, comma-separated: " + input_names)
                     ->needs(design_.controller_opt);
    input_opt_ = sim.add_option("--input", input_,
                                "an input signal from a CSV file: a header t," + input_names +
                                    ", then one row per time (held after the last row)")
                     ->excludes(args_.u_option)
                     ->excludes(design_.controller_opt);
    sim.add_option("--hold", hold_, "how --input is read between rows: zoh (each row holds until the next) or linear")
        ->check(CLI::IsMember({"zoh", "linear"}))
        ->needs(input_opt_);
    ts_opt_ = sim.add_option("--sample-time", ts_,
                             "run the controller sampled every TS [s] with zero-order hold (lqr becomes dlqr and the poles of place "
                             "exp(p TS), on the zoh model)")
                  ->needs(design_.controller_opt);
    sim.add_flag("--delay", delay_, "with --sample-time: apply each input one sample after it is computed")->needs(ts_opt_);
    add_plot_options(sim, plot_, "states and inputs against time");
  }

  std::string run() override {
    // Every option is read and checked before anything is computed.
    const typename P::Params parameters = parse_parameters<typename P::Params>(args_.params, P::name);
    const P plant(parameters);
    const typename P::State x0 = parse_vector(args_.x0, "--x0", P::nx, names(P::states));
    SimulationSetup setup = simulation_setup(args_);
    check_plot(plot_);
    setup.options.progress = terminal_progress(spec_.program + " simulate");
    const auto draw = [&](const Trajectory& tr) {
      if (!plot_) return;
      write_plot(trajectory_figure(std::string(P::name) + ": simulation from x0 = [" + text_values(x0, infos(P::states)) + "]", tr,
                                   infos(P::states), infos(P::inputs)),
                 plot_);
    };
    const auto output = [&](const Trajectory& tr) {
      draw(tr);
      return setup.csv ? trajectory_csv(tr, names(P::states), names(P::inputs)) : trajectory_json(tr).dump(2) + "\n";
    };
    if (design_.controller_opt->count() > 0) {
      const double ts = ts_opt_->count() > 0 ? positive_value(ts_, "--sample-time") : 0.0;
      const ModelSetup<P> ms = model_setup<P>(args_.params, op_, spec_.program, "--x-op", "--u-op");
      StateFeedback<P> feedback(controller_gain<P>(design_, ms.model, ts), ms.model);
      if (u_min_opt_->count() > 0 || u_max_opt_->count() > 0) {
        typename P::Input lo = P::Input::Constant(-std::numeric_limits<double>::infinity());
        typename P::Input hi = P::Input::Constant(std::numeric_limits<double>::infinity());
        if (u_min_opt_->count() > 0) lo = parse_vector(u_min_, "--u-min", P::nu, names(P::inputs));
        if (u_max_opt_->count() > 0) hi = parse_vector(u_max_, "--u-max", P::nu, names(P::inputs));
        if (!(lo.array() <= hi.array()).all()) throw UsageError("--u-min must not exceed --u-max");
        feedback.with_limits(lo, hi);
      }
      if (ts > 0.0) {
        // The same law, evaluated at the samples only and held in between.
        auto law = [&feedback](std::size_t k, const Eigen::VectorXd& x) { return feedback(static_cast<double>(k), typename P::State(x)); };
        SampledOptions so;
        so.sample_time = ts;
        so.delay = delay_;
        const SampledTrajectory s = simulate_sampled(plant, x0, law, setup.times, so, setup.options, ms.model.u0);
        if (setup.csv) return output(s.trajectory);
        draw(s.trajectory);
        Json j = trajectory_json(s.trajectory);
        j["samples"] = Json{{"t", s.sample_times}, {"u", json_matrix(s.applied.transpose())}};
        require_finite(j);
        return j.dump(2) + "\n";
      }
      return output(simulate(plant, x0, feedback, setup.times, setup.options));
    }
    if (input_opt_->count() > 0) {
      const InputTable table = read_input_csv(input_, names(P::inputs), setup.times.front());
      std::vector<typename P::Input> values;
      for (const auto& v : table.u) values.emplace_back(v);
      const TabulatedInput<P> signal(table.t, std::move(values), hold_ == "linear" ? Hold::linear : Hold::zoh);
      return output(simulate(plant, x0, signal, setup.times, setup.options));
    }
    typename P::Input u = P::Input::Zero();
    if (args_.u_option->count() > 0) u = parse_vector(args_.u, "--u", P::nu, names(P::inputs));
    return output(simulate(plant, x0, constant_input<P>(u), setup.times, setup.options));
  }

 private:
  const PlantAppSpec& spec_;
  SimulateArgs args_;
  OperatingPointArgs op_;
  DesignArgs design_;
  std::string u_min_, u_max_, input_, hold_ = "zoh", ts_;
  PlotTarget plot_;
  bool delay_ = false;
  CLI::Option *u_min_opt_ = nullptr, *u_max_opt_ = nullptr, *input_opt_ = nullptr, *ts_opt_ = nullptr;
};

}  // namespace plantkit::apps
