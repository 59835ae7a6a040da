#pragma once
// Text and JSON renderings of plants and linear models, shared by the programs.

#include <complex>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "common/signals.hpp"
#include "plantkit/analysis.hpp"
#include "plantkit/format.hpp"
#include "plantkit/linearize.hpp"
#include "plantkit/plant.hpp"

namespace plantkit::apps {

using Json = nlohmann::ordered_json;  // keeps the key order of DESIGN.md

Json json_vector(const Eigen::Ref<const Eigen::VectorXd>& v);
Json json_matrix(const Eigen::Ref<const Eigen::MatrixXd>& M);  // row-major: [[row 0], [row 1], ...]
Json json_complex(const Eigen::Ref<const Eigen::VectorXcd>& v);
Json json_names(const std::vector<std::string_view>& names);

/// Throws std::runtime_error naming the first non-finite number in `j` (so that no NaN or
/// Inf is ever printed as a result).
void require_finite(const Json& j, const std::string& path = "");

/// "name = value unit, ..." for a vector with signal descriptions.
std::string text_values(const Eigen::Ref<const Eigen::VectorXd>& v, const std::vector<SignalInfo>& info);

/// A labelled matrix: title line, a header of column labels, one line per row.
std::string text_matrix(std::string_view title, const Eigen::Ref<const Eigen::MatrixXd>& M,
                        const std::vector<std::string>& row_labels,
                        const std::vector<std::string>& col_labels);

/// The eigenvalues and the stability verdict with its reason, as text.
std::string text_stability(const StabilityReport& s, std::string_view matrix = "A");

/// Names of one channel for reports: "theta/u", and an optional exercise name ("F1").
struct ChannelNames {
  std::string output, input, name;
  std::string output_unit = "", input_unit = "";  ///< SI units, for axis labels: "rad", "N"
};

/// "theta/u = -3.33333 / (s^2 - 42.51)" with its zeros, poles (natural frequency, damping),
/// gain, DC gain and cancelled modes, as text.
std::string text_transfer_function(const TransferFunction& tf, const ChannelNames& names);
/// The DESIGN.md transfer-function object (plus relative_degree, dc_gain, poles' damping, name).
Json json_transfer_function(const TransferFunction& tf, const ChannelNames& names);
/// "controllable: yes (PBH ..., Kalman ...)" lines for the four properties.
std::string text_structure(const Analysis& a);
/// Details of the rank tests behind controllable/observable/stabilizable/detectable.
Json json_structure_tests(const Analysis& a);

template <ParametrizedPlant P>
Json parameters_json(const typename P::Params& p) {
  Json j = Json::object();
  for (const auto& info : P::Params::info()) j[std::string(info.name)] = p.*info.member;
  return j;
}

template <ParametrizedPlant P>
std::string parameters_text(const typename P::Params& p) {
  std::string out = "parameters:\n";
  for (const auto& info : P::Params::info()) {
    std::string v = std::string(info.name) + " = " + format_short(p.*info.member) + " " + std::string(info.unit);
    v.resize(std::max<std::size_t>(v.size() + 2, 22), ' ');
    out += "  " + v + std::string(info.description) + "\n";
  }
  return out;
}

/// Names of every channel of P, output-major, with optional exercise names ("" for none).
template <Plant P>
std::vector<ChannelNames> channel_names(const std::vector<std::string>& exercise_names = {}) {
  std::vector<ChannelNames> out;
  for (const auto& y : P::outputs)
    for (const auto& u : P::inputs) {
      const std::size_t k = out.size();
      out.push_back({std::string(y.name), std::string(u.name), k < exercise_names.size() ? exercise_names[k] : "",
                     std::string(y.unit), std::string(u.unit)});
    }
  return out;
}

/// The fields every model report ends with, in DESIGN.md's order: eigenvalues, stability,
/// controllable, observable, transfer_functions, stabilizable, detectable, structure_tests.
void add_analysis_json(Json& j, const Analysis& a, const std::vector<ChannelNames>& channels);

/// The analysis as text: eigenvalues and verdict, the structure tests, every transfer function.
std::string analysis_text(const Analysis& a, const std::vector<ChannelNames>& channels, std::string_view matrix = "A");

/// The plant, its parameters, signal names and operating point: the head of a model report.
template <ParametrizedPlant P>
Json model_json_head(const P& plant, const LinearModelOf<P>& m) {
  Json j;
  j["plant"] = std::string(P::name);
  j["parameters"] = parameters_json<P>(plant.params());
  j["states"] = json_names(names(P::states));
  j["inputs"] = json_names(names(P::inputs));
  j["outputs"] = json_names(names(P::outputs));
  j["x0"] = json_vector(m.x0);
  j["u0"] = json_vector(m.u0);
  j["y0"] = json_vector(m.y0);
  j["residual"] = json_vector(m.residual);
  j["equilibrium"] = m.is_equilibrium();
  return j;
}

/// The DESIGN.md linearisation object.
template <ParametrizedPlant P>
Json linearization_json(const P& plant, const LinearModelOf<P>& m, const Analysis& a,
                        const std::vector<std::string>& tf_names = {}) {
  Json j = model_json_head(plant, m);
  j["A"] = json_matrix(m.A);
  j["B"] = json_matrix(m.B);
  j["C"] = json_matrix(m.C);
  j["D"] = json_matrix(m.D);
  add_analysis_json(j, a, channel_names<P>(tf_names));
  require_finite(j);
  return j;
}

/// The operating point as text (the head of a model report).
template <ParametrizedPlant P>
std::string operating_point_text(const P& plant, const LinearModelOf<P>& m) {
  std::string out = parameters_text<P>(plant.params());
  out += "operating point:\n";
  out += "  x0 = [" + text_values(m.x0, infos(P::states)) + "]\n";
  out += "  u0 = [" + text_values(m.u0, infos(P::inputs)) + "]\n";
  out += "  y0 = [" + text_values(m.y0, infos(P::outputs)) + "]\n";
  out += "  f(x0, u0) = [";
  for (Eigen::Index i = 0; i < m.residual.size(); ++i) out += (i ? ", " : "") + format_short(m.residual(i));
  out += m.is_equilibrium() ? "]  (an equilibrium)\n"
                            : "]  (NOT an equilibrium: the model below is affine, x' ~ f(x0,u0) + A dx + B du)\n";
  return out;
}

/// The linearisation as a student would want to read it.
template <ParametrizedPlant P>
std::string linearization_text(const P& plant, const LinearModelOf<P>& m, const Analysis& a,
                               const std::vector<std::string>& tf_names = {}) {
  std::string out = operating_point_text(plant, m);
  out += "linearised model: dx' = A dx + B du, dy = C dx + D du  (dx = x - x0, du = u - u0, dy = y - y0)\n";
  const auto xdot = labels(P::states, "'");
  out += text_matrix("A = df/dx", m.A, xdot, labels(P::states));
  out += text_matrix("B = df/du", m.B, xdot, labels(P::inputs));
  out += text_matrix("C = dh/dx", m.C, labels(P::outputs), labels(P::states));
  out += text_matrix("D = dh/du", m.D, labels(P::outputs), labels(P::inputs));
  return out + analysis_text(a, channel_names<P>(tf_names));
}

/// The state labels of a discrete model of P: the plant's, or x1..xn for a realisation in other
/// coordinates (the matched method's canonical form).
template <ParametrizedPlant P>
std::vector<std::string> discrete_state_labels(const StateSpace& d, bool plant_states) {
  if (plant_states) return labels(P::states);
  std::vector<std::string> out;
  for (Eigen::Index i = 0; i < d.nx(); ++i) out.push_back("x" + std::to_string(i + 1));
  return out;
}

/// The DESIGN.md `discretize` object: the linearize fields for the discrete model (transfer
/// functions in z), plus "sample_time", "method" and, when the states are not the plant's
/// (matched), "realization_states".
template <ParametrizedPlant P>
Json discretization_json(const P& plant, const LinearModelOf<P>& m, const StateSpace& d, std::string_view method,
                         bool plant_states, const Analysis& a) {
  Json j = model_json_head(plant, m);
  j["sample_time"] = d.sample_time();
  j["method"] = std::string(method);
  if (!plant_states) {
    Json st = Json::array();
    for (const auto& l : discrete_state_labels<P>(d, false)) st.push_back(l);
    j["realization_states"] = st;
  }
  j["A"] = json_matrix(d.A());
  j["B"] = json_matrix(d.B());
  j["C"] = json_matrix(d.C());
  j["D"] = json_matrix(d.D());
  add_analysis_json(j, a, channel_names<P>());
  require_finite(j);
  return j;
}

/// The discrete model as text.
template <ParametrizedPlant P>
std::string discretization_text(const P& plant, const LinearModelOf<P>& m, const StateSpace& d, std::string_view method,
                                bool plant_states, const Analysis& a) {
  std::string out = operating_point_text(plant, m);
  out += "discrete model (" + std::string(method) + ", sample time Ts = " + format_short(d.sample_time()) +
         " s): dx[k+1] = Ad dx[k] + Bd du[k], dy[k] = Cd dx[k] + Dd du[k]\n";
  if (!plant_states) out += "  (a realisation of the matched transfer function: its states are not the plant's)\n";
  const auto xs = discrete_state_labels<P>(d, plant_states);
  std::vector<std::string> next;
  for (const auto& x : xs) next.push_back(x + "[k+1]");
  out += text_matrix("Ad", d.A(), next, xs);
  out += text_matrix("Bd", d.B(), next, labels(P::inputs));
  out += text_matrix("Cd", d.C(), labels(P::outputs), xs);
  out += text_matrix("Dd", d.D(), labels(P::outputs), labels(P::inputs));
  return out + analysis_text(a, channel_names<P>(), "Ad");
}

}  // namespace plantkit::apps
