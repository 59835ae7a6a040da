#pragma once
// The per-plant program: `plantkit-<plant> linearize ...`, the same for every plant.

#include <cmath>
#include <iostream>
#include <limits>
#include <optional>
#include <string>
#include <tuple>
#include <vector>

#include "common/cli.hpp"
#include "common/control_options.hpp"
#include "common/frequency_report.hpp"
#include "common/time_report.hpp"
#include "common/input_file.hpp"
#include "common/operating_points.hpp"
#include "common/report.hpp"
#include "plantkit/analysis.hpp"
#include "plantkit/control_design.hpp"
#include "plantkit/controllers.hpp"
#include "plantkit/discrete.hpp"
#include "plantkit/region_of_attraction.hpp"
#include "plantkit/sampled.hpp"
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

/// The operating-point options as typed: --param, --x0/--u0 (or --x-op/--u-op for simulate,
/// whose --x0 is the initial state) and --theta-bar.
struct OperatingPointArgs {
  std::vector<std::string> params;
  std::string x0, u0, theta_bar;
  CLI::Option *x0_opt = nullptr, *u0_opt = nullptr, *theta_opt = nullptr;
};

template <ParametrizedPlant P>
void add_operating_point_options(CLI::App& sub, OperatingPointArgs& a, const PlantAppSpec& spec, bool with_params = true,
                                 const std::string& x_flag = "--x0", const std::string& u_flag = "--u0") {
  if (with_params) {
    sub.add_option("--param", a.params, "set a parameter, NAME=VALUE (repeatable); names: " + parameter_names<typename P::Params>());
  }
  a.x0_opt = sub.add_option(x_flag, a.x0, "operating state, comma-separated: " + join(names(P::states)) + " (default: the exercise's)");
  a.u0_opt = sub.add_option(u_flag, a.u0, "operating input, comma-separated: " + join(names(P::inputs)) + " (default 0 with " + x_flag + ")");
  if (spec.theta_bar) {
    a.theta_opt = sub.add_option("--theta-bar", a.theta_bar, "the operating point at rest at this angle [rad]; u0 is found by trim")
                      ->excludes(a.x0_opt)
                      ->excludes(a.u0_opt);
  }
}

/// The operating point of the typed options: as given, or the exercise's (whose trim runs only
/// when it is used).
template <ParametrizedPlant P>
OperatingPoint<P> operating_point(const P& plant, const OperatingPointArgs& a, const std::string& x_flag = "--x0",
                                  const std::string& u_flag = "--u0") {
  OperatingPoint<P> op;
  const bool x0_given = a.x0_opt && a.x0_opt->count() > 0, u0_given = a.u0_opt && a.u0_opt->count() > 0;
  if (x0_given || u0_given) {
    op.x0 = x0_given ? typename P::State(parse_vector(a.x0, x_flag, P::nx, names(P::states))) : P::State::Zero();
    op.u0 = u0_given ? typename P::Input(parse_vector(a.u0, u_flag, P::nu, names(P::inputs))) : P::Input::Zero();
    op.how = "as given by " + x_flag + "/" + u_flag;
    return op;
  }
  if constexpr (requires { manipulator_at_rest(plant, 0.0); }) {
    if (a.theta_opt && a.theta_opt->count() > 0) return manipulator_at_rest(plant, parse_number(a.theta_bar, "--theta-bar"));
  }
  return exercise_point(plant);
}

/// What every model-based subcommand starts from: the parameters, the plant, the operating point
/// and the linear model there (a warning on stderr if it is not an equilibrium).
template <ParametrizedPlant P>
struct ModelSetup {
  typename P::Params parameters;
  P plant;
  OperatingPoint<P> op;
  LinearModelOf<P> model;
};

template <ParametrizedPlant P>
ModelSetup<P> model_setup(const std::vector<std::string>& params, const OperatingPointArgs& a, const std::string& program,
                          const std::string& x_flag = "--x0", const std::string& u_flag = "--u0") {
  const typename P::Params parameters = parse_parameters<typename P::Params>(params, P::name);
  const P plant(parameters);
  OperatingPoint<P> op = operating_point(plant, a, x_flag, u_flag);
  const auto model = representable_linearization<P>(parameters, op.x0, op.u0, params);
  if (!model.is_equilibrium()) {
    std::cerr << program << ": warning: the operating point is not an equilibrium: max |f(x0, u0)| = "
              << format_short(model.residual.cwiseAbs().maxCoeff()) << "; A, B describe an affine model\n";
  }
  return {parameters, plant, std::move(op), model};
}

/// The gain of the typed controller (lqr, place or k) for the model. With a sample time Ts > 0
/// the design is discrete, on the zero-order-hold model c2d(model, Ts): dlqr for lqr, the poles
/// exp(p Ts) for place; a --k gain is used as given.
template <ParametrizedPlant P>
Eigen::MatrixXd controller_gain(const DesignArgs& d, const LinearModelOf<P>& model, double sample_time = 0.0) {
  if (d.controller == "k") {
    if (!d.k_opt || d.k_opt->count() == 0) throw UsageError("--controller k needs --k (inputs x states)");
    return parse_matrix(d.k, "--k", P::nu, P::nx);
  }
  const StateSpace sys = sample_time > 0.0 ? c2d(model, sample_time) : StateSpace(model);
  if (d.controller == "place") {
    if (!d.poles_opt || d.poles_opt->count() == 0) throw UsageError("--controller place needs --poles");
    auto poles = parse_poles(d.poles, "--poles");
    if (sample_time > 0.0)
      for (auto& p : poles) p = std::exp(p * sample_time);
    return design([&] { return place(sys, poles).K; });
  }
  const Weights w = parse_weights(d, P::nx, P::nu);
  return design([&] { return sample_time > 0.0 ? dlqr(sys, w.Q, w.R, w.N).K : lqr(sys, w.Q, w.R, w.N).K; });
}

/// The header of every design report: plant, parameters, operating point.
template <ParametrizedPlant P>
Json design_json_head(const ModelSetup<P>& s) {
  Json j;
  j["plant"] = std::string(P::name);
  j["parameters"] = parameters_json<P>(s.plant.params());
  j["states"] = json_names(names(P::states));
  j["inputs"] = json_names(names(P::inputs));
  j["x0"] = json_vector(s.model.x0);
  j["u0"] = json_vector(s.model.u0);
  j["equilibrium"] = s.model.is_equilibrium();
  return j;
}

template <ParametrizedPlant P>
std::string design_text_head(const ModelSetup<P>& s, const std::string& what) {
  std::string out = std::string(P::name) + ": " + what + " about the operating point " + s.op.how + "\n";
  out += "  x0 = [" + text_values(s.model.x0, infos(P::states)) + "]\n";
  out += "  u0 = [" + text_values(s.model.u0, infos(P::inputs)) + "]\n";
  return out;
}

template <ParametrizedPlant P>
std::string gain_text(const Eigen::MatrixXd& K) {
  return text_matrix("K (u = u0 - K (x - x0))", K, labels(P::inputs), labels(P::states));
}

/// `lqr`: K, S, the closed loop and the Riccati residual.
template <ParametrizedPlant P>
std::string lqr_report(const ModelSetup<P>& s, const Weights& w, bool json) {
  const LqrResult r = design([&] { return lqr(s.model, w.Q, w.R, w.N); });
  const StabilityReport cl = stability(Eigen::MatrixXd(s.model.A - s.model.B * r.K));
  if (json) {
    Json j = design_json_head(s);
    j["Q"] = json_matrix(w.Q);
    j["R"] = json_matrix(w.R);
    j["N"] = json_matrix(w.N);
    j["K"] = json_matrix(r.K);
    j["S"] = json_matrix(r.S);
    j["closed_loop_eigenvalues"] = json_complex(cl.eigenvalues);
    j["closed_loop_stability"] = std::string(to_string(cl.verdict));
    j["residual"] = r.residual;
    require_finite(j);
    return j.dump(2) + "\n";
  }
  std::string out = design_text_head(s, "LQR");
  out += text_matrix("Q", w.Q, labels(P::states), labels(P::states));
  out += text_matrix("R", w.R, labels(P::inputs), labels(P::inputs));
  if (!w.N.isZero()) out += text_matrix("N", w.N, labels(P::states), labels(P::inputs));
  out += gain_text<P>(r.K);
  out += text_matrix("S (cost dx' S dx)", r.S, labels(P::states), labels(P::states));
  out += text_stability(cl, "A - B K");
  out += "Riccati residual (relative): " + format_short(r.residual, 3) + "\n";
  return out;
}

/// `place`: K, the poles achieved and their conditioning.
template <ParametrizedPlant P>
std::string place_report(const ModelSetup<P>& s, const std::vector<std::complex<double>>& poles, bool json) {
  const PlacementResult r = design([&] { return place(s.model, poles); });
  const StabilityReport cl = stability(Eigen::MatrixXd(s.model.A - s.model.B * r.K));
  if (json) {
    Json j = design_json_head(s);
    j["requested_poles"] = json_complex(r.requested);
    j["K"] = json_matrix(r.K);
    j["achieved_poles"] = json_complex(r.achieved);
    j["max_pole_error"] = r.max_error;
    j["eigenvector_condition"] = r.eigenvector_condition;
    j["closed_loop_stability"] = std::string(to_string(cl.verdict));
    require_finite(j);
    return j.dump(2) + "\n";
  }
  std::string out = design_text_head(s, "pole placement");
  out += gain_text<P>(r.K);
  out += "poles requested: ";
  for (Eigen::Index i = 0; i < r.requested.size(); ++i) out += (i ? ", " : "") + format_short(r.requested(i));
  out += "\npoles achieved:  ";
  for (Eigen::Index i = 0; i < r.achieved.size(); ++i) out += (i ? ", " : "") + format_short(r.achieved(i), 10);
  out += "\nmax |achieved - requested| = " + format_short(r.max_error, 3) + ", eigenvector condition number " +
         format_short(r.eigenvector_condition, 4) + "\n";
  out += "closed-loop stability: " + std::string(to_string(cl.verdict)) + "\n";
  return out;
}

/// `roa`: one CSV row (or JSON object) per initial state, and the counts.
template <ParametrizedPlant P>
std::string roa_report(const ModelSetup<P>& s, const RegionOfAttraction<P::nx>& r, const RoaOptions& o, bool json) {
  const auto summary = [&] {
    Json j;
    j["points"] = r.points.size();
    j["converged"] = r.converged;
    j["escaped"] = r.escaped;
    j["undecided"] = r.undecided;
    j["fraction_converged"] = r.fraction();
    j["stopped_by_time_limit"] = r.cancelled;
    return j;
  };
  if (json) {
    Json j = design_json_head(s);
    j["t_end"] = o.t_end;
    j["tolerance"] = o.tolerance;
    Json bounds = Json::array();
    for (double b : o.bounds) bounds.push_back(std::isfinite(b) ? Json(b) : Json(nullptr));
    j["bounds"] = bounds;
    Json pts = Json::array();
    for (const auto& p : r.points) {
      pts.push_back(Json{{"x0", json_vector(p.x0)}, {"outcome", std::string(to_string(p.outcome))}, {"time", p.time}});
    }
    j["runs"] = pts;
    j["summary"] = summary();
    require_finite(j);
    return j.dump(2) + "\n";
  }
  std::string out = join(names(P::states)) + ",outcome,time\n";
  for (const auto& p : r.points) {
    for (int i = 0; i < P::nx; ++i) out += format_double(p.x0(i) + 0.0) + ",";
    out += std::string(to_string(p.outcome)) + "," + format_double(p.time) + "\n";
  }
  out += "# " + std::to_string(r.converged) + " of " + std::to_string(r.points.size()) + " converged (" +
         format_short(100.0 * r.fraction(), 4) + " %), " + std::to_string(r.escaped) + " escaped, " +
         std::to_string(r.undecided) + " undecided" + (r.cancelled ? " (the sweep stopped at --time-limit)" : "") + "\n";
  return out;
}

template <ParametrizedPlant P>
int plant_main(int argc, char** argv, const PlantAppSpec& spec) {
  CLI::App app{spec.description, spec.program};
  app.set_version_flag("--version", version_line());
  app.require_subcommand(1);
  const std::string state_names = join(names(P::states)), input_names = join(names(P::inputs));

  OperatingPointArgs lin_args;
  std::string format = "text";
  CLI::App* lin = app.add_subcommand("linearize", "linearise at an operating point and analyse A");
  add_operating_point_options<P>(*lin, lin_args, spec);
  add_format_option(*lin, format, {"text", "json"});

  OperatingPointArgs lqr_args;
  DesignArgs lqr_design;
  std::string lqr_format = "text";
  CLI::App* lqr_cmd = app.add_subcommand("lqr", "linear-quadratic regulator about an operating point: K, S, the closed loop");
  add_operating_point_options<P>(*lqr_cmd, lqr_args, spec);
  add_lqr_options(*lqr_cmd, lqr_design, state_names, input_names);
  add_format_option(*lqr_cmd, lqr_format, {"text", "json"});

  OperatingPointArgs place_args;
  DesignArgs place_design;
  std::string place_format = "text";
  CLI::App* place_cmd = app.add_subcommand("place", "pole placement about an operating point: K and the poles achieved");
  add_operating_point_options<P>(*place_cmd, place_args, spec);
  add_place_options(*place_cmd, place_design);
  place_design.poles_opt->required();
  add_format_option(*place_cmd, place_format, {"text", "json"});

  SimulateArgs sim_args;
  CLI::App* sim = add_simulate_command(app, sim_args, names(P::states), names(P::inputs), parameter_names<typename P::Params>());
  OperatingPointArgs sim_op;
  DesignArgs sim_design;
  add_operating_point_options<P>(*sim, sim_op, spec, false, "--x-op", "--u-op");
  add_controller_options(*sim, sim_design, state_names, input_names);
  sim_design.controller_opt->excludes(sim_args.u_option);
  std::string u_min, u_max;
  CLI::Option* u_min_opt = sim->add_option("--u-min", u_min, "lower input limits of the controller, comma-separated: " + input_names)
                               ->needs(sim_design.controller_opt);
  CLI::Option* u_max_opt = sim->add_option("--u-max", u_max, "upper input limits of the controller, comma-separated: " + input_names)
                               ->needs(sim_design.controller_opt);
  std::string sim_input, sim_hold = "zoh";
  CLI::Option* sim_input_opt = sim->add_option("--input", sim_input,
                                               "an input signal from a CSV file: a header t," + input_names +
                                                   ", then one row per time (held after the last row)")
                                   ->excludes(sim_args.u_option)
                                   ->excludes(sim_design.controller_opt);
  sim->add_option("--hold", sim_hold, "how --input is read between rows: zoh (each row holds until the next) or linear")
      ->check(CLI::IsMember({"zoh", "linear"}))
      ->needs(sim_input_opt);
  std::string sim_ts;
  bool sim_delay = false;
  CLI::Option* sim_ts_opt =
      sim->add_option("--sample-time", sim_ts,
                      "run the controller sampled every TS [s] with zero-order hold (lqr becomes dlqr and the poles of place "
                      "exp(p TS), on the zoh model)")
          ->needs(sim_design.controller_opt);
  sim->add_flag("--delay", sim_delay, "with --sample-time: apply each input one sample after it is computed")->needs(sim_ts_opt);

  OperatingPointArgs disc_args;
  std::string disc_ts, disc_method = "zoh", disc_prewarp, disc_format = "text";
  CLI::App* disc_cmd = app.add_subcommand("discretize", "the discrete-time model of the linearisation at a sample time, analysed");
  add_operating_point_options<P>(*disc_cmd, disc_args, spec);
  disc_cmd->add_option("--sample-time", disc_ts, "sample time Ts [s], > 0")->required();
  disc_cmd->add_option("--method", disc_method, "zoh (default), foh, tustin, matched (one output and one input) or impulse")
      ->check(CLI::IsMember({"zoh", "foh", "tustin", "matched", "impulse"}));
  CLI::Option* prewarp_opt = disc_cmd->add_option("--prewarp", disc_prewarp, "tustin only: the frequency [rad/s] matched exactly, below pi / Ts");
  add_format_option(*disc_cmd, disc_format, {"text", "json"});

  // bode and margin: the linearisation (or its zoh discretisation) in the frequency domain.
  OperatingPointArgs bode_args, margin_args;
  std::string bode_ts, bode_points = "200", bode_format = "text", margin_ts, margin_format = "text";
  CLI::App* bode_cmd = app.add_subcommand("bode", "frequency response of every channel of the linearisation: magnitude [dB], phase [deg]");
  add_operating_point_options<P>(*bode_cmd, bode_args, spec);
  bode_cmd->add_option("--sample-time", bode_ts, "the zoh discretisation at Ts [s] instead (frequencies up to pi / Ts)");
  bode_cmd->add_option("--points", bode_points, "frequencies on the automatic grid, >= 2 (resonances add points)");
  add_format_option(*bode_cmd, bode_format, {"text", "json", "csv"});
  CLI::App* margin_cmd = app.add_subcommand("margin", "gain, phase and delay margins of each channel as a loop u = -y, and Ms");
  add_operating_point_options<P>(*margin_cmd, margin_args, spec);
  margin_cmd->add_option("--sample-time", margin_ts, "the zoh discretisation at Ts [s] instead");
  add_format_option(*margin_cmd, margin_format, {"text", "json"});

  // step and impulse: exact responses of the linearisation; compare: beside the nonlinear plant.
  OperatingPointArgs step_args, impulse_args, compare_args;
  struct TimeArgs {
    std::string ts, t_end, points = "500", format = "text";
    CLI::Option* t_end_opt = nullptr;
  } step_t, impulse_t, compare_t;
  compare_t.points = "101";
  CLI::App* step_cmd = app.add_subcommand("step", "exact unit-step response of every channel of the linearisation, and its characteristics");
  CLI::App* impulse_cmd = app.add_subcommand("impulse", "exact unit-impulse response of every channel of the linearisation");
  CLI::App* compare_cmd = app.add_subcommand("compare", "the nonlinear plant beside its linear model, from a perturbation of the operating point");
  for (auto [cmd, op, ta] : {std::tuple{step_cmd, &step_args, &step_t}, std::tuple{impulse_cmd, &impulse_args, &impulse_t},
                             std::tuple{compare_cmd, &compare_args, &compare_t}}) {
    add_operating_point_options<P>(*cmd, *op, spec);
    if (cmd != compare_cmd) cmd->add_option("--sample-time", ta->ts, "the zoh discretisation at Ts [s] instead (times in whole samples)");
    ta->t_end_opt = cmd->add_option("--t-end", ta->t_end, cmd == compare_cmd ? "final time [s] (default 2)" : "final time [s] (default: long enough to settle)");
    cmd->add_option("--points", ta->points, "output times from 0 to --t-end, >= 2");
    add_format_option(*cmd, ta->format, {"text", "json", "csv"});
  }
  std::string compare_dx0, compare_du, compare_amplitudes;
  compare_cmd->add_option("--dx0", compare_dx0, "state perturbation at t = 0, comma-separated: " + state_names + " (default 0)");
  compare_cmd->add_option("--du", compare_du, "input perturbation held from t = 0, comma-separated: " + input_names + " (default 0)");
  compare_cmd->add_option("--amplitudes", compare_amplitudes,
                          "also sweep the perturbation times each of these factors, comma-separated (the largest deviation of each)");

  OperatingPointArgs roa_op;
  DesignArgs roa_design;
  RoaArgs roa_args;
  CLI::App* roa_cmd = app.add_subcommand("roa", "region of attraction of the nonlinear closed loop over a grid of initial states");
  add_operating_point_options<P>(*roa_cmd, roa_op, spec);
  add_controller_options(*roa_cmd, roa_design, state_names, input_names);
  add_roa_options(*roa_cmd, roa_args, state_names);
  add_format_option(*roa_cmd, roa_args.format, {"csv", "json"});

  return run_program(app, argc, argv, [&]() -> std::string {
    if (sim->parsed()) {
      // Every option is read and checked before anything is computed.
      const typename P::Params parameters = parse_parameters<typename P::Params>(sim_args.params, P::name);
      const P plant(parameters);
      const typename P::State x0 = parse_vector(sim_args.x0, "--x0", P::nx, names(P::states));
      SimulationSetup setup = simulation_setup(sim_args);
      setup.options.progress = terminal_progress(spec.program + " simulate");
      const auto output = [&](const Trajectory& tr) {
        return setup.csv ? trajectory_csv(tr, names(P::states), names(P::inputs)) : trajectory_json(tr).dump(2) + "\n";
      };
      if (sim_design.controller_opt->count() > 0) {
        double ts = 0.0;
        if (sim_ts_opt->count() > 0) {
          ts = parse_number(sim_ts, "--sample-time");
          if (!(ts > 0.0)) throw UsageError("--sample-time must be > 0, not " + sim_ts);
        }
        const ModelSetup<P> ms = model_setup<P>(sim_args.params, sim_op, spec.program, "--x-op", "--u-op");
        StateFeedback<P> feedback(controller_gain<P>(sim_design, ms.model, ts), ms.model);
        if (u_min_opt->count() > 0 || u_max_opt->count() > 0) {
          typename P::Input lo = P::Input::Constant(-std::numeric_limits<double>::infinity());
          typename P::Input hi = P::Input::Constant(std::numeric_limits<double>::infinity());
          if (u_min_opt->count() > 0) lo = parse_vector(u_min, "--u-min", P::nu, names(P::inputs));
          if (u_max_opt->count() > 0) hi = parse_vector(u_max, "--u-max", P::nu, names(P::inputs));
          if (!(lo.array() <= hi.array()).all()) throw UsageError("--u-min must not exceed --u-max");
          feedback.with_limits(lo, hi);
        }
        if (ts > 0.0) {
          // The same law, evaluated at the samples only and held in between.
          auto law = [&feedback](std::size_t k, const Eigen::VectorXd& x) {
            return feedback(static_cast<double>(k), typename P::State(x));
          };
          SampledOptions so;
          so.sample_time = ts;
          so.delay = sim_delay;
          const SampledTrajectory s = simulate_sampled(plant, x0, law, setup.times, so, setup.options, ms.model.u0);
          if (setup.csv) return trajectory_csv(s.trajectory, names(P::states), names(P::inputs));
          Json j = trajectory_json(s.trajectory);
          j["samples"] = Json{{"t", s.sample_times}, {"u", json_matrix(s.applied.transpose())}};
          require_finite(j);
          return j.dump(2) + "\n";
        }
        return output(simulate(plant, x0, feedback, setup.times, setup.options));
      }
      if (sim_input_opt->count() > 0) {
        const InputTable table = read_input_csv(sim_input, names(P::inputs), setup.times.front());
        std::vector<typename P::Input> values;
        for (const auto& v : table.u) values.emplace_back(v);
        const TabulatedInput<P> signal(table.t, std::move(values), sim_hold == "linear" ? Hold::linear : Hold::zoh);
        return output(simulate(plant, x0, signal, setup.times, setup.options));
      }
      typename P::Input u = P::Input::Zero();
      if (sim_args.u_option->count() > 0) u = parse_vector(sim_args.u, "--u", P::nu, names(P::inputs));
      return output(simulate(plant, x0, constant_input<P>(u), setup.times, setup.options));
    }
    if (lqr_cmd->parsed()) {
      const ModelSetup<P> ms = model_setup<P>(lqr_args.params, lqr_args, spec.program);
      return lqr_report(ms, parse_weights(lqr_design, P::nx, P::nu), lqr_format == "json");
    }
    if (place_cmd->parsed()) {
      const ModelSetup<P> ms = model_setup<P>(place_args.params, place_args, spec.program);
      return place_report(ms, parse_poles(place_design.poles, "--poles"), place_format == "json");
    }
    if (disc_cmd->parsed()) {
      const double ts = parse_number(disc_ts, "--sample-time");
      if (!(ts > 0.0)) throw UsageError("--sample-time must be > 0, not " + disc_ts);
      const Discretization method = discretization_from_string(disc_method);
      double prewarp = 0.0;
      if (prewarp_opt->count() > 0) {
        if (method != Discretization::tustin) throw UsageError("--prewarp is for --method tustin only");
        prewarp = parse_number(disc_prewarp, "--prewarp");
      }
      const ModelSetup<P> ms = model_setup<P>(disc_args.params, disc_args, spec.program);
      const StateSpace d = c2d(ms.model, ts, method, prewarp);
      const Analysis analysis = analyze(d);
      const bool plant_states = method != Discretization::matched;
      return disc_format == "json" ? discretization_json(ms.plant, ms.model, d, disc_method, plant_states, analysis).dump(2) + "\n"
                                   : std::string(P::name) + ": discretisation of the linearisation " + ms.op.how + "\n" +
                                         discretization_text(ms.plant, ms.model, d, disc_method, plant_states, analysis);
    }
    if (bode_cmd->parsed() || margin_cmd->parsed()) {
      const bool bode = bode_cmd->parsed();
      const std::string& ts_text = bode ? bode_ts : margin_ts;
      double ts = 0.0;
      if (!ts_text.empty()) {
        ts = parse_number(ts_text, "--sample-time");
        if (!(ts > 0.0)) throw UsageError("--sample-time must be > 0, not " + ts_text);
      }
      int points = 200;
      if (bode) {
        const double p = parse_number(bode_points, "--points");
        if (!(p >= 2.0 && p <= 1e6) || p != std::floor(p)) throw UsageError("--points must be a whole number from 2 to 1000000, not " + bode_points);
        points = static_cast<int>(p);
      }
      const ModelSetup<P> ms = model_setup<P>(bode ? bode_args.params : margin_args.params, bode ? bode_args : margin_args, spec.program);
      const StateSpace sys = ts > 0.0 ? c2d(StateSpace(ms.model), ts) : StateSpace(ms.model);
      Json head{{"plant", std::string(P::name)}, {"parameters", parameters_json<P>(ms.parameters)},
                {"x0", json_vector(ms.model.x0)}, {"u0", json_vector(ms.model.u0)}};
      const std::string title = std::string(P::name) + ": " + (bode ? "frequency response" : "loop margins") + " of the " +
                                (ts > 0.0 ? "zoh discretisation (Ts = " + format_short(ts) + " s) of the " : std::string()) +
                                "linearisation " + ms.op.how;
      if (bode) return bode_report(sys, channel_names<P>(), frequency_grid(sys, points), bode_format, head, title);
      return margin_report(sys, channel_names<P>(), margin_format, head, title);
    }
    if (step_cmd->parsed() || impulse_cmd->parsed() || compare_cmd->parsed()) {
      const bool is_compare = compare_cmd->parsed(), is_impulse = impulse_cmd->parsed();
      const OperatingPointArgs& op = is_compare ? compare_args : is_impulse ? impulse_args : step_args;
      const TimeArgs& ta = is_compare ? compare_t : is_impulse ? impulse_t : step_t;
      const double pts = parse_number(ta.points, "--points");
      if (!(pts >= 2.0 && pts <= 1e6) || pts != std::floor(pts)) throw UsageError("--points must be a whole number from 2 to 1000000, not " + ta.points);
      const int points = static_cast<int>(pts);
      double ts = 0.0, t_end = 0.0;
      if (!ta.ts.empty()) {
        ts = parse_number(ta.ts, "--sample-time");
        if (!(ts > 0.0)) throw UsageError("--sample-time must be > 0, not " + ta.ts);
      }
      if (ta.t_end_opt->count() > 0) {
        t_end = parse_number(ta.t_end, "--t-end");
        if (!(t_end > 0.0)) throw UsageError("--t-end must be > 0, not " + ta.t_end);
      }
      typename P::State dx0 = P::State::Zero();
      typename P::Input du = P::Input::Zero();
      std::vector<double> amplitudes;
      if (is_compare) {
        if (!compare_dx0.empty()) dx0 = parse_vector(compare_dx0, "--dx0", P::nx, names(P::states));
        if (!compare_du.empty()) du = parse_vector(compare_du, "--du", P::nu, names(P::inputs));
        if (!compare_amplitudes.empty()) {
          const Eigen::VectorXd a = parse_vector(compare_amplitudes, "--amplitudes", -1, {});
          amplitudes.assign(a.data(), a.data() + a.size());
        }
      }
      const ModelSetup<P> ms = model_setup<P>(op.params, op, spec.program);
      Json head{{"plant", std::string(P::name)}, {"parameters", parameters_json<P>(ms.parameters)},
                {"x0", json_vector(ms.model.x0)}, {"u0", json_vector(ms.model.u0)}};
      if (is_compare) {
        if (t_end == 0.0) t_end = 2.0;
        std::vector<double> t;
        for (int k = 0; k < points; ++k) t.push_back(t_end * k / (points - 1));
        SimulationOptions o;
        o.rtol = 1e-10;
        o.atol = 1e-12;
        const LinearComparison c = compare_linear(ms.plant, ms.model, dx0, du, t, o);
        const std::vector<double> sweep = amplitudes.empty() ? std::vector<double>{} : compare_sweep(ms.plant, ms.model, dx0, du, amplitudes, t, o);
        head["dx0"] = json_vector(dx0);
        head["du"] = json_vector(du);
        return compare_report(c, names(P::states), names(P::outputs), amplitudes, sweep, ta.format, head,
                              std::string(P::name) + ": the nonlinear plant beside its linearisation " + ms.op.how);
      }
      const StateSpace sys = ts > 0.0 ? c2d(StateSpace(ms.model), ts) : StateSpace(ms.model);
      std::vector<double> t;
      if (t_end > 0.0) {
        if (ts > 0.0) {
          const long n = static_cast<long>(std::floor(t_end / ts + 1e-9));
          const long stride = std::max(1L, (n + points - 2) / (points - 1));
          for (long k = 0; k <= n; k += stride) t.push_back(static_cast<double>(k) * ts);
        } else {
          for (int k = 0; k < points; ++k) t.push_back(t_end * k / (points - 1));
        }
      } else {
        t = response_times(sys, points);
      }
      const std::string title = std::string(P::name) + ": " + (is_impulse ? "impulse" : "step") + " response of the " +
                                (ts > 0.0 ? "zoh discretisation (Ts = " + format_short(ts) + " s) of the " : std::string()) +
                                "linearisation " + ms.op.how;
      return time_response_report(sys, channel_names<P>(), t, is_impulse, ta.format, head, title);
    }
    if (roa_cmd->parsed()) {
      const ModelSetup<P> ms = model_setup<P>(roa_op.params, roa_op, spec.program);
      RoaOptions o = parse_roa(roa_args, names(P::states), ms.model.x0);
      const StateFeedback<P> feedback(controller_gain<P>(roa_design, ms.model), ms.model);
      o.progress = terminal_count_progress(spec.program + " roa");
      RegionOfAttraction<P::nx> r = [&] {
        try {
          return region_of_attraction(ms.plant, ms.model.x0, feedback, o);
        } catch (const std::invalid_argument& e) {
          throw UsageError(e.what());
        }
      }();
      return roa_report(ms, r, o, roa_args.format == "json");
    }
    const ModelSetup<P> ms = model_setup<P>(lin_args.params, lin_args, spec.program);
    const Analysis analysis = analyze(ms.model);
    return format == "json" ? linearization_json(ms.plant, ms.model, analysis).dump(2) + "\n"
                            : std::string(P::name) + ": linearisation " + ms.op.how + "\n" +
                                  linearization_text(ms.plant, ms.model, analysis);
  });
}

}  // namespace plantkit::apps
