#include "common/report.hpp"

#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace plantkit::apps {

namespace {
double clean(double v) { return v == 0.0 ? 0.0 : v; }  // JSON: 0.0, never -0.0
}  // namespace

Json json_vector(const Eigen::Ref<const Eigen::VectorXd>& v) {
  Json j = Json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) j.push_back(clean(v(i)));
  return j;
}

Json json_matrix(const Eigen::Ref<const Eigen::MatrixXd>& M) {
  Json j = Json::array();
  for (Eigen::Index r = 0; r < M.rows(); ++r) {
    Json row = Json::array();
    for (Eigen::Index c = 0; c < M.cols(); ++c) row.push_back(clean(M(r, c)));
    j.push_back(row);
  }
  return j;
}

Json json_complex(const Eigen::Ref<const Eigen::VectorXcd>& v) {
  Json j = Json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    j.push_back(Json{{"re", clean(v(i).real())}, {"im", clean(v(i).imag())}});
  }
  return j;
}

Json json_names(const std::vector<std::string_view>& names) {
  Json j = Json::array();
  for (auto n : names) j.push_back(std::string(n));
  return j;
}

void require_finite(const Json& j, const std::string& path) {
  if (j.is_number_float() && !std::isfinite(j.get<double>())) {
    throw std::runtime_error("the result " + (path.empty() ? std::string("value") : path) +
                             " is not finite");
  }
  if (j.is_object()) {
    for (const auto& [k, v] : j.items()) require_finite(v, path.empty() ? k : path + "." + k);
  } else if (j.is_array()) {
    for (std::size_t i = 0; i < j.size(); ++i) require_finite(j[i], path + "[" + std::to_string(i) + "]");
  }
}

std::string text_values(const Eigen::Ref<const Eigen::VectorXd>& v, const std::vector<SignalInfo>& info) {
  std::string out;
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    const auto& s = info[static_cast<std::size_t>(i)];
    out += (i ? ", " : "") + std::string(s.name) + " = " + format_short(v(i)) + " " + std::string(s.unit);
  }
  return out;
}

std::string text_matrix(std::string_view title, const Eigen::Ref<const Eigen::MatrixXd>& M,
                        const std::vector<std::string>& row_labels,
                        const std::vector<std::string>& col_labels) {
  constexpr int width = 13;
  std::size_t label_width = 4;
  for (const auto& r : row_labels) label_width = std::max(label_width, r.size() + 4);
  const auto pad_left = [](std::string s, std::size_t w) {
    return s.size() >= w ? " " + s : std::string(w - s.size(), ' ') + s;
  };
  std::string out = std::string(title) + ":\n" + std::string(label_width, ' ');
  for (const auto& c : col_labels) out += pad_left(c, width);
  out += "\n";
  for (Eigen::Index r = 0; r < M.rows(); ++r) {
    std::string label = "  " + row_labels[static_cast<std::size_t>(r)];
    label.resize(label_width, ' ');
    out += label;
    for (Eigen::Index c = 0; c < M.cols(); ++c) out += pad_left(format_short(M(r, c)), width);
    out += "\n";
  }
  return out;
}

namespace {

std::string list(const Eigen::VectorXcd& v) {
  if (v.size() == 0) return "none";
  std::string out;
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    if (i) out += ", ";
    out += format_short(v(i));
  }
  return out;
}

// A polynomial with its factor s^k pulled out: "s^2 (s^2 - 42.51)" (in `var`: s, or z).
std::string factored(const Eigen::VectorXd& c, bool parenthesise, const std::string& var) {
  Eigen::Index k = 0;
  while (k + 1 < c.size() && c(c.size() - 1 - k) == 0.0) ++k;
  const Eigen::VectorXd rest = c.head(c.size() - k);
  std::string s_part = k == 0 ? "" : (k == 1 ? var : var + "^" + std::to_string(k));
  const std::string r = format_polynomial(rest, var);
  if (k > 0 && rest.size() == 1 && rest(0) == 1.0) return s_part;
  const bool several = rest.size() > 1 && (rest.tail(rest.size() - 1).array() != 0.0).any();
  if (k == 0) return several && parenthesise ? "(" + r + ")" : r;
  const std::string product = several ? s_part + " (" + r + ")" : r + " " + s_part;
  return parenthesise ? "(" + product + ")" : product;
}

std::string yes_no(bool b) { return b ? "yes" : "no"; }

std::string rank_test_text(const RankTest& t) {
  std::string out = t.method + ": rank " + std::to_string(t.rank) + " of " + std::to_string(t.required);
  if (t.weakest_mode) {
    out += ", smallest sigma_n / |[A B]| " + format_short(t.smallest_singular_value) + " at lambda = " +
           format_short(*t.weakest_mode);
  } else {
    out += ", sigma_min / sigma_max " + format_short(t.smallest_singular_value);
  }
  return out + " (tolerance " + format_short(t.tolerance) + ")";
}

Json rank_test_json(const RankTest& t) {
  Json j;
  j["method"] = t.method;
  j["tolerance"] = t.tolerance;
  j["rank"] = t.rank;
  j["required"] = t.required;
  j["smallest_singular_value"] = t.smallest_singular_value;
  if (t.weakest_mode) j["weakest_mode"] = Json{{"re", t.weakest_mode->real()}, {"im", t.weakest_mode->imag()}};
  return j;
}

Json structure_json(const Structure& s) {
  Json j;
  j["holds"] = s.holds;
  j["order"] = s.order;
  j["required"] = s.required;
  j["hidden_modes"] = json_complex(s.hidden_modes);
  j["reason"] = s.reason;
  j["evidence_agrees"] = s.tests_agree();
  if (s.kalman) j["kalman"] = rank_test_json(*s.kalman);
  if (s.pbh) j["pbh"] = rank_test_json(*s.pbh);
  return j;
}

}  // namespace

std::string text_transfer_function(const TransferFunction& tf, const ChannelNames& n) {
  std::string out = "  " + (n.name.empty() ? "" : n.name + " = ") + n.output + "/" + n.input + " = ";
  if (tf.is_zero()) {
    out += "0";
  } else {
    const std::string var = tf.sample_time > 0.0 ? "z" : "s";
    out += factored(tf.num, tf.den.size() > 1 && tf.num.size() > 1, var);
    if (tf.den.size() > 1) out += " / " + factored(tf.den, true, var);
  }
  out += "\n    zeros: " + list(tf.zeros) + "; poles: " + list(tf.poles) + "; gain " + format_short(tf.gain) +
         "; DC gain " +
         (tf.dc_gain ? format_short(*tf.dc_gain) : std::string(tf.sample_time > 0.0 ? "infinite (pole at z = 1)" : "infinite (pole at 0)")) +
         "\n";
  if (!tf.pole_info.empty()) {
    out += "    poles' natural frequency [rad/s] and damping:";
    for (std::size_t i = 0; i < tf.pole_info.size(); ++i) {
      const auto& p = tf.pole_info[i];
      out += std::string(i ? "," : "") + " " + (p.natural_frequency ? format_short(*p.natural_frequency) : std::string("inf")) + " (" +
             (p.damping ? format_short(*p.damping) : std::string("-")) + ")";
    }
    out += "\n";
  }
  out += "    cancelled: " + list(tf.cancelled) + "\n";
  return out;
}

Json json_transfer_function(const TransferFunction& tf, const ChannelNames& n) {
  Json j;
  if (!n.name.empty()) j["name"] = n.name;
  j["output"] = n.output;
  j["input"] = n.input;
  j["num"] = json_vector(tf.num);
  j["den"] = json_vector(tf.den);
  j["zeros"] = json_complex(tf.zeros);
  j["poles"] = json_complex(tf.poles);
  j["gain"] = tf.gain;
  j["cancelled"] = json_complex(tf.cancelled);
  j["relative_degree"] = tf.relative_degree;
  j["dc_gain"] = tf.dc_gain ? Json(*tf.dc_gain) : Json(nullptr);
  Json damping = Json::array();
  for (const auto& p : tf.pole_info) {
    damping.push_back(Json{{"natural_frequency", p.natural_frequency ? Json(*p.natural_frequency) : Json(nullptr)},
                           {"damping", p.damping ? Json(*p.damping) : Json(nullptr)}});
  }
  j["pole_damping"] = damping;
  return j;
}

std::string text_structure(const Analysis& a) {
  std::string out;
  const std::pair<const char*, const Structure*> all[] = {{"controllable", &a.controllability},
                                                          {"observable", &a.observability},
                                                          {"stabilizable", &a.stabilizability},
                                                          {"detectable", &a.detectability}};
  for (const auto& [name, s] : all) {
    out += std::string(name) + ": " + yes_no(s->holds) + " (staircase: " + s->reason + ")\n";
    if (s->kalman) out += "    evidence: " + rank_test_text(*s->kalman) + "\n";
    if (s->kalman && s->pbh) {
      out += "    evidence: " + rank_test_text(*s->pbh) + (s->tests_agree() ? "" : "  (DISAGREES with the staircase)") + "\n";
    }
  }
  return out;
}

Json json_structure_tests(const Analysis& a) {
  Json j;
  j["controllability"] = structure_json(a.controllability);
  j["observability"] = structure_json(a.observability);
  j["stabilizability"] = structure_json(a.stabilizability);
  j["detectability"] = structure_json(a.detectability);
  return j;
}

std::string text_stability(const StabilityReport& s, std::string_view matrix) {
  std::string out = "eigenvalues of " + std::string(matrix) + ":";
  for (Eigen::Index i = 0; i < s.eigenvalues.size(); ++i) out += (i ? ", " : " ") + format_short(s.eigenvalues(i));
  out += "\nstability: " + std::string(to_string(s.verdict)) + ": " + s.reason + "\n";
  return out;
}

void add_analysis_json(Json& j, const Analysis& a, const std::vector<ChannelNames>& channels) {
  const StabilityReport& s = a.stability;
  j["eigenvalues"] = json_complex(s.eigenvalues);
  j["stability"] = std::string(to_string(s.verdict));
  j["controllable"] = a.controllability.holds;
  j["observable"] = a.observability.holds;
  Json tfs = Json::array();
  for (std::size_t k = 0; k < a.transfer_functions.size(); ++k) {
    tfs.push_back(json_transfer_function(a.transfer_functions[k], channels[k]));
  }
  j["transfer_functions"] = tfs;
  j["stabilizable"] = a.stabilizability.holds;
  j["detectable"] = a.detectability.holds;
  j["structure_tests"] = json_structure_tests(a);
}

std::string analysis_text(const Analysis& a, const std::vector<ChannelNames>& channels, std::string_view matrix) {
  std::string out = text_stability(a.stability, matrix);
  out += text_structure(a);
  out += "transfer functions (minimal per channel; cancelled = modes uncontrollable from the input or "
         "unobservable from the output):\n";
  for (std::size_t k = 0; k < a.transfer_functions.size(); ++k) {
    out += text_transfer_function(a.transfer_functions[k], channels[k]);
  }
  return out;
}

}  // namespace plantkit::apps
