#pragma once
// The per-plant program: `plantkit-<plant> linearize ...`, the same for every plant.

#include <cmath>
#include <iostream>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "common/cli.hpp"
#include "common/operating_points.hpp"
#include "common/report.hpp"
#include "plantkit/analysis.hpp"
#include "plantkit/linearize.hpp"
#include "plantkit/simulate.hpp"
#include "plantkit/version.hpp"

namespace plantkit::apps {

/// What differs between the per-plant programs.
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

/// The first entry of a linear model that is not a normal double (infinite, NaN, or subnormal),
/// as "A(1,0) = inf"; empty if there is none.
template <int NX, int NU, int NY>
std::string unrepresentable_entry(const LinearModel<NX, NU, NY>& m) {
  const auto check = [](const auto& M, const char* name) -> std::string {
    for (Eigen::Index i = 0; i < M.rows(); ++i)
      for (Eigen::Index j = 0; j < M.cols(); ++j) {
        const double v = M(i, j);
        if (!std::isfinite(v) || (v != 0.0 && std::abs(v) < std::numeric_limits<double>::min())) {
          return std::string(name) + (M.cols() == 1 ? "[" + std::to_string(i) + "]"
                                                    : "(" + std::to_string(i) + "," + std::to_string(j) + ")") +
                 " = " + format_double(v);
        }
      }
    return "";
  };
  for (const std::string& s : {check(m.A, "A"), check(m.B, "B"), check(m.C, "C"), check(m.D, "D"),
                               check(m.residual, "f(x0, u0)"), check(m.y0, "h(x0, u0)")}) {
    if (!s.empty()) return s;
  }
  return "";
}

/// The linear model of `plant` at (x0, u0), or a UsageError (exit 2) if double precision cannot
/// hold it (an entry overflows, or is subnormal): the message names the --param settings without
/// which it would be representable (or all of them, or the operating point).
template <ParametrizedPlant P>
LinearModelOf<P> representable_linearization(const typename P::Params& given, const typename P::State& x0,
                                             const typename P::Input& u0, const std::vector<std::string>& settings) {
  // The first entry that is not a normal double, from the plant's own values (linearize refuses
  // a non-finite model before returning it).
  const auto bad_entry = [&](const typename P::Params& params) -> std::string {
    try {
      const P plant(params);
      const LinearModelOf<P> raw{plant.dfdx(x0, u0), plant.dfdu(x0, u0), plant.dhdx(x0, u0), plant.dhdu(x0, u0),
                                 x0, u0, plant.h(x0, u0), plant.f(x0, u0)};
      return unrepresentable_entry(raw);
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
  };
  const std::string bad = bad_entry(given);
  if (bad.empty()) return linearize(P(given), x0, u0);
  const bool subnormal = bad.find("inf") == std::string::npos && bad.find("nan") == std::string::npos;
  const std::string what = subnormal ? "is subnormal (underflows)" : "overflows";
  std::string culprits;
  for (const auto& info : P::Params::info()) {
    typename P::Params trial = given;
    trial.*info.member = typename P::Params{}.*info.member;
    if (trial.*info.member == given.*info.member) continue;
    if (bad_entry(trial).empty()) {
      culprits += (culprits.empty() ? "" : ", ") + std::string(info.name) + " = " + format_double(given.*info.member);
    }
  }
  std::string hint = culprits.empty() ? (settings.empty() ? std::string("the operating point (--x0/--u0)")
                                                          : "the parameters and the operating point together")
                                      : "parameter " + culprits;
  throw UsageError("the linear model is not representable in double precision: " + bad + " " + what +
                   "; caused by " + hint);
}

struct PlantAppSpec {
  std::string program;      ///< "plantkit-cart-pendulum"
  std::string description;  ///< one line for --help
  bool theta_bar = false;   ///< offers --theta-bar (trim at rest at that angle)
};

template <ParametrizedPlant P>
int plant_main(int argc, char** argv, const PlantAppSpec& spec) {
  CLI::App app{spec.description, spec.program};
  app.set_version_flag("--version", version_line());
  app.require_subcommand(1);

  std::vector<std::string> params;
  std::string x0_text, u0_text, theta_bar_text, format = "text";
  CLI::App* lin = app.add_subcommand("linearize", "linearise at an operating point and analyse A");
  lin->add_option("--param", params, "set a parameter, NAME=VALUE (repeatable); names: " +
                                         parameter_names<typename P::Params>());
  CLI::Option* ox = lin->add_option("--x0", x0_text, "operating state, comma-separated: " +
                                                         join(names(P::states)));
  CLI::Option* ou = lin->add_option("--u0", u0_text, "operating input, comma-separated: " +
                                                         join(names(P::inputs)) + " (default 0 with --x0)");
  CLI::Option* otheta = nullptr;
  if (spec.theta_bar) {
    otheta = lin->add_option("--theta-bar", theta_bar_text,
                    "linearise at rest at this angle [rad]; u0 is found by trim")
        ->excludes(ox)
        ->excludes(ou);
  }
  add_format_option(*lin, format, {"text", "json"});

  SimulateArgs sim_args;
  CLI::App* sim = add_simulate_command(app, sim_args, names(P::states), names(P::inputs),
                                       parameter_names<typename P::Params>());

  return run_program(app, argc, argv, [&]() -> std::string {
    if (sim->parsed()) {
      // Every option is read and checked before anything is computed.
      const P plant(parse_parameters<typename P::Params>(sim_args.params, P::name));
      const typename P::State x0 = parse_vector(sim_args.x0, "--x0", P::nx, names(P::states));
      typename P::Input u = P::Input::Zero();
      if (sim_args.u_option->count() > 0) u = parse_vector(sim_args.u, "--u", P::nu, names(P::inputs));
      SimulationSetup setup = simulation_setup(sim_args);
      setup.options.progress = terminal_progress(spec.program + " simulate");
      const Trajectory tr = simulate(plant, x0, constant_input<P>(u), setup.times, setup.options);
      return setup.csv ? trajectory_csv(tr, names(P::states), names(P::inputs)) : trajectory_json(tr).dump(2) + "\n";
    }
    const typename P::Params parameters = parse_parameters<typename P::Params>(params, P::name);
    const P plant(parameters);
    // The operating point: as given, or the exercise's (whose trim runs only when it is used).
    OperatingPoint<P> op;
    const bool x0_given = ox->count() > 0, u0_given = ou->count() > 0;
    if (x0_given || u0_given) {
      op.x0 = x0_given ? typename P::State(parse_vector(x0_text, "--x0", P::nx, names(P::states))) : P::State::Zero();
      op.u0 = u0_given ? typename P::Input(parse_vector(u0_text, "--u0", P::nu, names(P::inputs))) : P::Input::Zero();
      op.how = "as given by --x0/--u0";
    } else if constexpr (requires { manipulator_at_rest(plant, 0.0); }) {
      if (otheta && otheta->count() > 0) {
        const double theta_bar = parse_number(theta_bar_text, "--theta-bar");
        op = manipulator_at_rest(plant, theta_bar);
      } else {
        op = exercise_point(plant);
      }
    } else {
      op = exercise_point(plant);
    }
    const auto model = representable_linearization<P>(parameters, op.x0, op.u0, params);
    const Analysis analysis = analyze(model);
    const std::string out = format == "json" ? linearization_json(plant, model, analysis).dump(2) + "\n"
                                             : std::string(P::name) + ": linearisation " + op.how + "\n" +
                                                   linearization_text(plant, model, analysis);
    if (!model.is_equilibrium()) {
      std::cerr << spec.program << ": warning: the operating point is not an equilibrium: max |f(x0, u0)| = "
                << format_short(model.residual.cwiseAbs().maxCoeff()) << "; A, B describe an affine model\n";
    }
    return out;
  });
}

}  // namespace plantkit::apps
