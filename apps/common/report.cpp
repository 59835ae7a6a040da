#include "common/report.hpp"

#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace plantkit::apps {

std::string num(double v) {
  if (v == 0.0) v = 0.0;  // no "-0"
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

std::string num(std::complex<double> z) {
  if (z.imag() == 0.0) return num(z.real());
  const std::string im = num(std::abs(z.imag())) + "i";
  if (z.real() == 0.0) return (z.imag() < 0 ? "-" : "") + im;
  return num(z.real()) + (z.imag() < 0 ? " - " : " + ") + im;
}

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
    out += (i ? ", " : "") + std::string(s.name) + " = " + num(v(i)) + " " + std::string(s.unit);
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
    for (Eigen::Index c = 0; c < M.cols(); ++c) out += pad_left(num(M(r, c)), width);
    out += "\n";
  }
  return out;
}

std::string text_polynomial(const Eigen::Ref<const Eigen::VectorXd>& coeffs, std::string_view var) {
  std::string out;
  const Eigen::Index n = coeffs.size() - 1;
  for (Eigen::Index k = 0; k <= n; ++k) {
    const double c = coeffs(k);
    if (c == 0.0 && !(k == n && out.empty())) continue;
    const Eigen::Index power = n - k;
    const double mag = std::abs(c);
    if (out.empty()) out += c < 0 ? "-" : "";
    else out += c < 0 ? " - " : " + ";
    if (mag != 1.0 || power == 0) out += num(mag) + (power ? " " : "");
    if (power >= 1) out += std::string(var);
    if (power >= 2) out += "^" + std::to_string(power);
  }
  return out;
}

std::string text_stability(const StabilityReport& s) {
  std::string out = "eigenvalues of A:";
  for (Eigen::Index i = 0; i < s.eigenvalues.size(); ++i) out += (i ? ", " : " ") + num(s.eigenvalues(i));
  out += "\nstability: " + std::string(to_string(s.verdict)) + ": " + s.reason + "\n";
  return out;
}

}  // namespace plantkit::apps
