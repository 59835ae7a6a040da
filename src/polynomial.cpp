#include "plantkit/polynomial.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace plantkit {

void sort_roots(Eigen::VectorXcd& v) {
  std::sort(v.data(), v.data() + v.size(), [](std::complex<double> a, std::complex<double> b) {
    return a.real() != b.real() ? a.real() > b.real() : a.imag() < b.imag();
  });
}

Eigen::VectorXd poly_from_roots(const Eigen::Ref<const Eigen::VectorXcd>& roots, double leading) {
  const Eigen::Index n = roots.size();
  Eigen::VectorXcd c = Eigen::VectorXcd::Zero(n + 1);
  Eigen::VectorXd a = Eigen::VectorXd::Zero(n + 1);  // prod (s + |root|): the size of each sum
  c(0) = leading;
  a(0) = std::abs(leading);
  for (Eigen::Index k = 0; k < n; ++k) {  // multiply by (s - root_k)
    const double mag = std::abs(roots(k));
    for (Eigen::Index j = k + 1; j >= 1; --j) {
      c(j) -= roots(k) * c(j - 1);
      a(j) += mag * a(j - 1);
    }
  }
  const double floor = 4.0 * static_cast<double>(n + 1) * std::numeric_limits<double>::epsilon();
  Eigen::VectorXd r(n + 1);
  for (Eigen::Index j = 0; j <= n; ++j) {
    if (!std::isfinite(c(j).real()) || !std::isfinite(a(j))) {
      throw std::overflow_error("poly_from_roots: the coefficient of s^" + std::to_string(n - j) +
                                " overflows the double range");
    }
    r(j) = std::abs(c(j).real()) <= floor * a(j) ? 0.0 : c(j).real();
  }
  return r;
}

std::complex<double> poly_eval(const Eigen::Ref<const Eigen::VectorXd>& c, std::complex<double> s) {
  std::complex<double> v = 0.0;
  for (Eigen::Index i = 0; i < c.size(); ++i) v = v * s + c(i);
  return v;
}

}  // namespace plantkit
