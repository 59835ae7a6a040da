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
      out.push_back({std::string(y.name), std::string(u.name), k < exercise_names.size() ? exercise_names[k] : ""});
    }
  return out;
}

/// The DESIGN.md linearisation object.
template <ParametrizedPlant P>
Json linearization_json(const P& plant, const LinearModelOf<P>& m, const Analysis& a,
                        const std::vector<std::string>& tf_names = {}) {
  const StabilityReport& s = a.stability;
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
  j["A"] = json_matrix(m.A);
  j["B"] = json_matrix(m.B);
  j["C"] = json_matrix(m.C);
  j["D"] = json_matrix(m.D);
  j["eigenvalues"] = json_complex(s.eigenvalues);
  j["stability"] = std::string(to_string(s.verdict));
  j["controllable"] = a.controllability.holds;
  j["observable"] = a.observability.holds;
  const auto channels = channel_names<P>(tf_names);
  Json tfs = Json::array();
  for (std::size_t k = 0; k < a.transfer_functions.size(); ++k) {
    tfs.push_back(json_transfer_function(a.transfer_functions[k], channels[k]));
  }
  j["transfer_functions"] = tfs;
  j["stabilizable"] = a.stabilizability.holds;
  j["detectable"] = a.detectability.holds;
  j["structure_tests"] = json_structure_tests(a);
  require_finite(j);
  return j;
}

/// The linearisation as a student would want to read it.
template <ParametrizedPlant P>
std::string linearization_text(const P& plant, const LinearModelOf<P>& m, const Analysis& a,
                               const std::vector<std::string>& tf_names = {}) {
  std::string out = parameters_text<P>(plant.params());
  out += "operating point:\n";
  out += "  x0 = [" + text_values(m.x0, infos(P::states)) + "]\n";
  out += "  u0 = [" + text_values(m.u0, infos(P::inputs)) + "]\n";
  out += "  y0 = [" + text_values(m.y0, infos(P::outputs)) + "]\n";
  out += "  f(x0, u0) = [";
  for (Eigen::Index i = 0; i < m.residual.size(); ++i) out += (i ? ", " : "") + format_short(m.residual(i));
  out += m.is_equilibrium() ? "]  (an equilibrium)\n"
                            : "]  (NOT an equilibrium: the model below is affine, x' ~ f(x0,u0) + A dx + B du)\n";
  out += "linearised model: dx' = A dx + B du, dy = C dx + D du  (dx = x - x0, du = u - u0, dy = y - y0)\n";
  const auto xdot = labels(P::states, "'");
  out += text_matrix("A = df/dx", m.A, xdot, labels(P::states));
  out += text_matrix("B = df/du", m.B, xdot, labels(P::inputs));
  out += text_matrix("C = dh/dx", m.C, labels(P::outputs), labels(P::states));
  out += text_matrix("D = dh/du", m.D, labels(P::outputs), labels(P::inputs));
  out += text_stability(a.stability);
  out += text_structure(a);
  out += "transfer functions (minimal per channel; cancelled = modes uncontrollable from the input or "
         "unobservable from the output):\n";
  const auto channels = channel_names<P>(tf_names);
  for (std::size_t k = 0; k < a.transfer_functions.size(); ++k) {
    out += text_transfer_function(a.transfer_functions[k], channels[k]);
  }
  return out;
}

}  // namespace plantkit::apps
