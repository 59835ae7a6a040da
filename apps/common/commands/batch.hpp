#pragma once
// `plantkit-<plant> batch [FILE] [--shard I/N] [--threads N]`: one simulation per line of JSON
// Lines, run as an ensemble on a pool of threads, one result line per case in the order of the
// cases. Every line is read and checked before anything runs, so a malformed line (exit 2, named
// by its line number) leaves stdout empty; a case whose design or integration fails gets an
// "error" line in its slot and the others run on. With --shard I/N only the cases i with
// i mod N = I run: the shards' outputs concatenated and sorted by index are the unsharded output.

#include <optional>

#include "common/batch.hpp"
#include "common/commands/simulate.hpp"
#include "plantkit/ensemble.hpp"

namespace plantkit::apps {

/// A case's controller as its line gives it: {"type": "lqr", "q", "r"[, "n"]}, {"type": "place",
/// "poles"} or {"type": "k", "k"}, about "x_op"/"u_op" (or, for the manipulator, at rest at
/// "theta_bar"; by default the exercise's point), with optional "u_min"/"u_max" limits. The
/// design runs on the case's own plant, in the worker that runs the case.
template <ParametrizedPlant P>
struct BatchController {
  std::string type;
  Eigen::MatrixXd Q, R, N, K;
  std::vector<std::complex<double>> poles;
  std::optional<typename P::State> x_op;
  std::optional<typename P::Input> u_op;
  std::optional<double> theta_bar;
  typename P::Input u_min = P::Input::Constant(-std::numeric_limits<double>::infinity());
  typename P::Input u_max = P::Input::Constant(std::numeric_limits<double>::infinity());
};

/// One line: the plant's parameters, x0, a constant input or a controller, and the output times.
template <ParametrizedPlant P>
struct BatchCase {
  std::size_t index = 0;
  typename P::Params parameters;
  typename P::State x0;
  typename P::Input u = P::Input::Zero();
  std::optional<BatchController<P>> controller;
  double t_end = 0.0, dt = 0.0;
};

/// The input of a case: its constant u, or its state feedback.
template <ParametrizedPlant P>
struct BatchInput {
  std::optional<StateFeedback<P>> feedback;
  typename P::Input u = P::Input::Zero();
  typename P::Input operator()(double t, const typename P::State& x) const { return feedback ? (*feedback)(t, x) : u; }
  /// du/dx, so that BDF has the closed loop's exact Jacobian (as simulate gives it for a feedback).
  Eigen::Matrix<double, P::nu, P::nx> state_jacobian(double t, const typename P::State& x) const {
    return feedback ? feedback->state_jacobian(t, x) : Eigen::Matrix<double, P::nu, P::nx>::Zero();
  }
};

/// Reads one line's object into a case. @throws UsageError naming the field.
template <ParametrizedPlant P>
BatchCase<P> read_batch_case(const nlohmann::json& j, std::size_t index) {
  field::check_known(j, {"parameters", "x0", "u", "controller", "t_end", "dt"}, "");
  BatchCase<P> c;
  c.index = index;
  if (j.contains("parameters")) {
    const auto& p = j["parameters"];
    if (!p.is_object()) throw UsageError("parameters: expected an object {\"NAME\": value, ...}");
    for (const auto& [name, value] : p.items()) {
      bool known = false;
      for (const auto& info : P::Params::info()) known = known || info.name == name;
      if (!known) {
        throw UsageError("parameters: unknown parameter " + quote_text(name) + " for " + std::string(P::name) +
                         "; known parameters: " + parameter_names<typename P::Params>());
      }
      set_parameter(c.parameters, name, field::number(value, "parameters." + name), P::name);
    }
    (void)P(c.parameters);  // the plant checks the set as a whole
  }
  if (!j.contains("x0")) throw UsageError("x0 is missing: the initial state, " + join(names(P::states)));
  c.x0 = field::vector(j["x0"], "x0", P::nx, names(P::states));
  if (j.contains("u") && j.contains("controller")) throw UsageError("give u (a constant input) or controller, not both");
  if (j.contains("u")) c.u = field::vector(j["u"], "u", P::nu, names(P::inputs));
  if (j.contains("controller")) {
    const auto& k = j["controller"];
    if (!k.is_object()) throw UsageError("controller: expected an object {\"type\": \"lqr\" | \"place\" | \"k\", ...}");
    BatchController<P> d;
    if (!k.contains("type") || !k["type"].is_string()) throw UsageError("controller.type: expected \"lqr\", \"place\" or \"k\"");
    d.type = k["type"].get<std::string>();
    if (d.type == "lqr") {
      field::check_known(k, {"type", "x_op", "u_op", "theta_bar", "u_min", "u_max", "q", "r", "n"}, "controller: ");
      if (!k.contains("q") || !k.contains("r")) throw UsageError("controller: lqr needs q and r (diagonals or matrices)");
      d.Q = field::weight(k["q"], "controller.q", P::nx);
      d.R = field::weight(k["r"], "controller.r", P::nu);
      d.N = k.contains("n") ? field::matrix(k["n"], "controller.n", P::nx, P::nu) : Eigen::MatrixXd::Zero(P::nx, P::nu);
    } else if (d.type == "place") {
      field::check_known(k, {"type", "x_op", "u_op", "theta_bar", "u_min", "u_max", "poles"}, "controller: ");
      if (!k.contains("poles")) throw UsageError("controller: place needs poles");
      d.poles = field::poles(k["poles"], "controller.poles");
    } else if (d.type == "k") {
      field::check_known(k, {"type", "x_op", "u_op", "theta_bar", "u_min", "u_max", "k"}, "controller: ");
      if (!k.contains("k")) throw UsageError("controller: type k needs k (inputs x states)");
      d.K = field::matrix(k["k"], "controller.k", P::nu, P::nx);
    } else {
      throw UsageError("controller.type: " + quote_text(d.type) + " is not lqr, place or k");
    }
    if (k.contains("x_op")) d.x_op = typename P::State(field::vector(k["x_op"], "controller.x_op", P::nx, names(P::states)));
    if (k.contains("u_op")) d.u_op = typename P::Input(field::vector(k["u_op"], "controller.u_op", P::nu, names(P::inputs)));
    if (k.contains("theta_bar")) {
      if constexpr (!requires(const P& plant) { manipulator_at_rest(plant, 0.0); }) {
        throw UsageError("controller.theta_bar: only the manipulator has it; give x_op and u_op");
      }
      if (d.x_op || d.u_op) throw UsageError("controller: give theta_bar or x_op/u_op, not both");
      d.theta_bar = field::number(k["theta_bar"], "controller.theta_bar");
    }
    if (k.contains("u_min")) d.u_min = field::vector(k["u_min"], "controller.u_min", P::nu, names(P::inputs));
    if (k.contains("u_max")) d.u_max = field::vector(k["u_max"], "controller.u_max", P::nu, names(P::inputs));
    if (!(d.u_min.array() <= d.u_max.array()).all()) throw UsageError("controller: u_min must not exceed u_max");
    c.controller = std::move(d);
  }
  if (!j.contains("t_end")) throw UsageError("t_end is missing: the end time [s] (the start time is 0)");
  c.t_end = field::number(j["t_end"], "t_end");
  if (!(c.t_end > 0.0)) throw UsageError("t_end: " + format_double(c.t_end) + " must be > 0");
  c.dt = j.contains("dt") ? field::number(j["dt"], "dt") : c.t_end / 100.0;
  if (!(c.dt > 0.0)) throw UsageError("dt: " + format_double(c.dt) + " must be > 0");
  if (c.t_end / c.dt > 1e6) throw UsageError("dt: " + format_double(c.dt) + " gives more than 10^6 output times up to t_end");
  return c;
}

/// The run of a case: its plant, x0, input (the controller designed on its own plant) and times.
template <ParametrizedPlant P>
EnsembleCase<P, BatchInput<P>> batch_run(const BatchCase<P>& c) {
  P plant(c.parameters);
  BatchInput<P> input{std::nullopt, c.u};
  if (c.controller) {
    const BatchController<P>& d = *c.controller;
    const OperatingPoint<P> op = [&]() -> OperatingPoint<P> {
      if (d.x_op || d.u_op) return {d.x_op.value_or(P::State::Zero()), d.u_op.value_or(P::Input::Zero()), ""};
      if constexpr (requires { manipulator_at_rest(plant, 0.0); }) {
        if (d.theta_bar) return manipulator_at_rest(plant, *d.theta_bar);
      }
      return exercise_point(plant);
    }();
    const auto model = linearize(plant, op.x0, op.u0);
    Eigen::MatrixXd K = d.K;
    if (d.type == "lqr") K = lqr(StateSpace(model), d.Q, d.R, d.N).K;
    if (d.type == "place") K = place(StateSpace(model), d.poles).K;
    input.feedback.emplace(K, model);
    input.feedback->with_limits(d.u_min, d.u_max);
  }
  return {std::move(plant), c.x0, std::move(input), {}, output_times(0.0, c.t_end, c.dt)};
}

/// One output line of a case that ran: index, status, x_final, stats (and t, x, u).
inline std::string batch_result_line(std::size_t index, const Trajectory& tr, bool trajectories) {
  if (!tr.x.allFinite() || !tr.u.allFinite()) throw std::runtime_error("the trajectory is not finite");
  Json j;
  j["index"] = index;
  j["status"] = "ok";
  j["x_final"] = json_vector(tr.x.col(tr.x.cols() - 1));
  j["stats"] = stats_json(tr.stats);
  if (trajectories) {
    j["t"] = tr.t;
    j["x"] = json_matrix(tr.x.transpose());
    j["u"] = json_matrix(tr.u.transpose());
  }
  return j.dump() + "\n";
}

template <ParametrizedPlant P>
class BatchCommand final : public Command {
 public:
  BatchCommand(CLI::App& app, const PlantAppSpec& spec) : spec_(spec) {
    cmd_ = app.add_subcommand("batch", "one simulation per line of JSON Lines (a file or stdin), one result line per case, on a pool of threads");
    cmd_->add_option("file", file_, "the cases, one JSON object per line (default: stdin; - is stdin too)");
    cmd_->add_option("--shard", shard_, "run only the cases i with i mod N = I (I/N, 0 <= I < N)");
    cmd_->add_option("--threads", threads_, "worker threads, 0 = one per core")->capture_default_str();
    cmd_->add_flag("--trajectories", trajectories_, "also print each run's t, x and u");
    add_integrator_options(*cmd_, args_);
  }

  std::string run() override {
    const Shard shard = shard_.empty() ? Shard{} : parse_shard(shard_);
    const double threads = parse_number(threads_, "--threads");
    if (!(threads >= 0.0 && threads <= 1024.0 && threads == std::floor(threads))) {
      throw UsageError("--threads: " + threads_ + " must be a whole number in [0, 1024]");
    }
    SimulationOptions sim = integrator_options(args_);
    // Every line is read and checked (the other shards' too, so that every shard refuses the same
    // input) before the first run.
    std::vector<BatchCase<P>> cases;
    read_json_lines(file_, [&](std::size_t, std::size_t index, const nlohmann::json& j) {
      BatchCase<P> c = read_batch_case<P>(j, index);
      if (shard.takes(index)) cases.push_back(std::move(c));
    });
    if (cases.empty()) return "";
    EnsembleOptions opt;
    opt.threads = static_cast<unsigned>(threads);
    opt.progress = terminal_count_progress(spec_.program + " batch");
    const bool keep = trajectories_;
    const auto result = simulate_ensemble(
        cases.size(), [&](std::size_t k) { return batch_run(cases[k]); }, {},
        [&](std::size_t k, const Trajectory& tr) { return batch_result_line(cases[k].index, tr, keep); }, sim, opt);
    std::string out;
    for (std::size_t k = 0; k < cases.size(); ++k) {
      const auto& r = result.runs[k];
      if (r.status == RunStatus::done) {
        out += *r.value;
        continue;
      }
      Json j;
      j["index"] = cases[k].index;
      j["status"] = "error";
      j["error"] = r.status == RunStatus::failed ? r.message : std::string("not run: the batch was cancelled");
      out += j.dump() + "\n";
    }
    return out;
  }

 private:
  const PlantAppSpec& spec_;
  SimulateArgs args_;
  std::string file_, shard_, threads_ = "0";
  bool trajectories_ = false;
};

}  // namespace plantkit::apps
