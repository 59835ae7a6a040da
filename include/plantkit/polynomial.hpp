#pragma once
/// @file
/// Real polynomials (coefficients highest power first) and their roots, in the order plantkit
/// lists roots everywhere.

#include <complex>

#include <Eigen/Core>

namespace plantkit {

/// Sorts roots by decreasing real part, then by increasing imaginary part (a - bi before a + bi).
void sort_roots(Eigen::VectorXcd& roots);

/// Coefficients of leading * prod (s - roots_k), highest power first, real: the roots must come
/// in conjugate pairs (the imaginary parts of the coefficients are dropped). A coefficient is
/// set to exactly 0 where it is below the rounding of the products it sums, 4 (n + 1) eps times
/// the same coefficient of prod (s + |roots_k|), so that s^2 - 32.7 from the roots +-5.72 has no
/// 1e-16 s term; the rule is relative to the roots' own sizes and does not depend on units.
/// @throws std::overflow_error if a coefficient overflows.
Eigen::VectorXd poly_from_roots(const Eigen::Ref<const Eigen::VectorXcd>& roots, double leading = 1.0);

/// The polynomial c at the complex point s (Horner).
std::complex<double> poly_eval(const Eigen::Ref<const Eigen::VectorXd>& c, std::complex<double> s);

}  // namespace plantkit
