#pragma once
// What every model-based subcommand shares: the operating-point options, the plant and its
// linearisation there (refused when double precision cannot hold it), the controller options'
// gain, and the analyse-and-report pattern (ModelCommand) that the subcommands follow.

#include <cmath>
#include <iostream>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "common/cli.hpp"
#include "common/control_options.hpp"
#include "exercises/operating_points.hpp"
#include "common/plot.hpp"
#include "common/report.hpp"
#include "plantkit/control_design.hpp"
#include "plantkit/discrete.hpp"
#include "plantkit/linearize.hpp"

namespace plantkit::apps {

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

/// A value that must be > 0, parsed from an option's text. @throws UsageError naming the option.
double positive_value(const std::string& text, const std::string& option);

/// A whole number of points in [2, 10^6]. @throws UsageError naming the option.
int point_count(const std::string& text, const std::string& option);

/// The frequencies of `bode` and `nyquist` as typed: --w LIST, or --w-min/--w-max with --points
/// (log-spaced), or the automatic grid of --points.
struct FrequencyGridArgs {
  std::string w, w_min, w_max, points = "200";
  CLI::Option *w_opt = nullptr, *w_min_opt = nullptr, *w_max_opt = nullptr;
};
void add_frequency_grid_options(CLI::App& cmd, FrequencyGridArgs& a);
/// Checks the typed frequencies (before the model exists). @throws UsageError naming a bad one.
void check_frequency_grid(const FrequencyGridArgs& a);
/// The frequencies for `sys` (a discrete model's above pi / Ts are refused by frequency_response).
std::vector<double> frequency_grid(const StateSpace& sys, const FrequencyGridArgs& a);

/// One subcommand of a program: its options, bound to the object's members (so the object must
/// not move: programs hold commands by unique_ptr), and what it prints when it was chosen.
class Command {
 public:
  virtual ~Command() = default;
  bool parsed() const { return cmd_ != nullptr && cmd_->parsed(); }
  /// Reads and checks every option, computes, and returns the whole of stdout.
  virtual std::string run() = 0;

 protected:
  CLI::App* cmd_ = nullptr;
};

/// The analyse-and-report pattern: options checked first (check), then the plant's model at the
/// operating point (or its zoh discretisation with --sample-time), then one report in the chosen
/// format, and a figure with --plot. Written once here; each subcommand adds its options and its
/// report.
template <ParametrizedPlant P>
class ModelCommand : public Command {
 public:
  std::string run() final {
    check();
    check_plot(plot_);
    const ModelSetup<P> ms = model_setup<P>(op_.params, op_, spec_.program);
    return report(ms);
  }

 protected:
  struct Features {
    std::vector<std::string> formats;  ///< the first is the default
    bool sample_time = false;          ///< offers --sample-time (the zoh model)
    bool plot = false;                 ///< offers --plot
  };
  ModelCommand(CLI::App& app, const PlantAppSpec& spec, const std::string& name, const std::string& description,
               const Features& f)
      : spec_(spec) {
    cmd_ = app.add_subcommand(name, description);
    add_operating_point_options<P>(*cmd_, op_, spec);
    if (f.sample_time) ts_opt_ = cmd_->add_option("--sample-time", ts_text_, "the zoh discretisation at Ts [s] instead");
    format_ = f.formats.front();
    add_format_option(*cmd_, format_, f.formats);
    if (f.plot) add_plot_options(*cmd_, plot_, name == "margin" ? "loops' Bode diagram with their margins" : name + " figure");
  }

  /// Parses and checks the subcommand's own options, before anything is computed.
  virtual void check() {}
  virtual std::string report(const ModelSetup<P>& ms) = 0;

  /// Ts of --sample-time, 0 when not given.
  double sample_time() const { return ts_opt_ && ts_opt_->count() > 0 ? positive_value(ts_text_, "--sample-time") : 0.0; }
  /// The model analysed: the linearisation, or its zoh discretisation at Ts > 0.
  StateSpace analysed(const ModelSetup<P>& ms, double ts) const {
    return ts > 0.0 ? c2d(StateSpace(ms.model), ts) : StateSpace(ms.model);
  }
  /// {"plant", "parameters", "x0", "u0"}: the head of every JSON report of the model.
  Json head(const ModelSetup<P>& ms) const {
    return Json{{"plant", std::string(P::name)}, {"parameters", parameters_json<P>(ms.parameters)},
                {"x0", json_vector(ms.model.x0)}, {"u0", json_vector(ms.model.u0)}};
  }
  /// "cart_pendulum: <what> of the [zoh discretisation (Ts = 0.01 s) of the ]linearisation <how>".
  std::string title(const ModelSetup<P>& ms, const std::string& what, double ts) const {
    return std::string(P::name) + ": " + what + " of the " +
           (ts > 0.0 ? "zoh discretisation (Ts = " + format_short(ts) + " s) of the " : std::string()) + "linearisation " + ms.op.how;
  }

  const PlantAppSpec& spec_;
  OperatingPointArgs op_;
  std::string format_, ts_text_;
  PlotTarget plot_;
  CLI::Option* ts_opt_ = nullptr;
};

}  // namespace plantkit::apps
