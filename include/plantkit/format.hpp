#pragma once
/// @file
/// Numbers as text, one way everywhere (results, reports and error messages): the round-trip
/// form of a double, and the short human forms of real and complex numbers and of polynomials.

#include <complex>
#include <string>
#include <string_view>

#include <Eigen/Core>

namespace plantkit {

/// Shortest text that reads back to the same double ("0.1", "-3.3333333333333335", "1e-300");
/// "nan", "inf" and "-inf" for the non-finite values.
std::string format_double(double v);

/// Values in round-trip form for messages: "[1, nan, 3]".
std::string format_values(const double* values, int n);

/// A number for people: `digits` significant digits (printf's %g), never "-0": "42.51", "1e-07".
std::string format_short(double v, int digits = 6);

/// A complex number for people: "-1.5", "3i", "-0.25 - 3i" (an exact 0 part is left out).
std::string format_short(std::complex<double> z, int digits = 6);

/// A real polynomial, highest power first: "s^2 + 0.0046 s - 8.56558" (zero terms left out,
/// "0" for the zero polynomial).
std::string format_polynomial(const Eigen::Ref<const Eigen::VectorXd>& coeffs, std::string_view var = "s",
                              int digits = 6);

}  // namespace plantkit
