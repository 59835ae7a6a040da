#include "plantkit/polynomial.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "small_vector.hpp"

namespace plantkit {

void sort_roots(Eigen::VectorXcd& v) {
  std::sort(v.data(), v.data() + v.size(), [](std::complex<double> a, std::complex<double> b) {
    return a.real() != b.real() ? a.real() > b.real() : a.imag() < b.imag();
  });
}

Eigen::VectorXd poly_from_roots(const Eigen::Ref<const Eigen::VectorXcd>& roots, double leading) {
  const Eigen::Index n = roots.size();
  const auto size = static_cast<std::size_t>(n + 1);
  // The complex coefficients and prod (s + |root|), the size of each sum: on the stack up to
  // degree 31.
  detail::SmallVector<std::complex<double>, 32> c(size, 0.0);
  detail::SmallVector<double, 32> a(size, 0.0);
  c[0] = leading;
  a[0] = std::abs(leading);
  for (std::size_t k = 0; k + 1 < size; ++k) {  // multiply by (s - root_k)
    const std::complex<double> root = roots(static_cast<Eigen::Index>(k));
    const double mag = std::abs(root);
    for (std::size_t j = k + 1; j >= 1; --j) {
      c[j] -= root * c[j - 1];
      a[j] += mag * a[j - 1];
    }
  }
  const double floor = 4.0 * static_cast<double>(n + 1) * std::numeric_limits<double>::epsilon();
  Eigen::VectorXd r(n + 1);
  for (std::size_t j = 0; j < size; ++j) {
    if (!std::isfinite(c[j].real()) || !std::isfinite(a[j])) {
      throw std::overflow_error("poly_from_roots: the coefficient of s^" + std::to_string(size - 1 - j) +
                                " overflows the double range");
    }
    r(static_cast<Eigen::Index>(j)) = std::abs(c[j].real()) <= floor * a[j] ? 0.0 : c[j].real();
  }
  return r;
}

std::complex<double> poly_eval(const Eigen::Ref<const Eigen::VectorXd>& c, std::complex<double> s) {
  std::complex<double> v = 0.0;
  for (Eigen::Index i = 0; i < c.size(); ++i) v = v * s + c(i);
  return v;
}

}  // namespace plantkit
