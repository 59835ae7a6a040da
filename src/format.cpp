#include "plantkit/format.hpp"

#include <array>
#include <charconv>
#include <cmath>
#include <cstdio>

namespace plantkit {

std::string format_double(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  std::array<char, 32> buf{};
  const auto res = std::to_chars(buf.data(), buf.data() + buf.size(), v);
  return std::string(buf.data(), res.ptr);
}

std::string format_short(double v, int digits) {
  if (v == 0.0) v = 0.0;  // no "-0"
  // to_chars with a precision is printf's %.*g in the C locale, character for character, without
  // the format string's parsing (the analysis writes its reasons with dozens of these).
  std::array<char, 64> buf;
  const auto res = std::to_chars(buf.data(), buf.data() + buf.size(), v, std::chars_format::general, digits);
  if (res.ec == std::errc{}) return std::string(buf.data(), res.ptr);
  std::array<char, 400> wide{};  // more digits than 64 characters hold (printf pads them with zeros)
  std::snprintf(wide.data(), wide.size(), "%.*g", digits, v);
  return wide.data();
}

std::string format_short(std::complex<double> z, int digits) {
  if (z.imag() == 0.0) return format_short(z.real(), digits);
  const std::string im = format_short(std::abs(z.imag()), digits) + "i";
  if (z.real() == 0.0) return (z.imag() < 0 ? "-" : "") + im;
  return format_short(z.real(), digits) + (z.imag() < 0 ? " - " : " + ") + im;
}

std::string format_polynomial(const Eigen::Ref<const Eigen::VectorXd>& coeffs, std::string_view var, int digits) {
  std::string out;
  const Eigen::Index n = coeffs.size() - 1;
  for (Eigen::Index k = 0; k <= n; ++k) {
    const double c = coeffs(k);
    if (c == 0.0 && !(k == n && out.empty())) continue;
    const Eigen::Index power = n - k;
    const double mag = std::abs(c);
    if (out.empty()) out += c < 0 ? "-" : "";
    else out += c < 0 ? " - " : " + ";
    if (mag != 1.0 || power == 0) out += format_short(mag, digits) + (power ? " " : "");
    if (power >= 1) out += std::string(var);
    if (power >= 2) out += "^" + std::to_string(power);
  }
  return out.empty() ? "0" : out;
}

std::string format_values(const double* values, int n) {
  std::string s = "[";
  for (int i = 0; i < n; ++i) s += (i ? ", " : "") + format_double(values[i]);
  return s + "]";
}

}  // namespace plantkit
