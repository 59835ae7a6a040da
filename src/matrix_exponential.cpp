#include "matrix_exponential.hpp"

#include <cmath>
#include <complex>
#include <limits>
#include <stdexcept>

#include <unsupported/Eigen/MatrixFunctions>

#include "lapack.hpp"
#include "plantkit/format.hpp"

namespace plantkit::detail {
namespace {

using cd = std::complex<double>;

// Eigen's count of squarings for a matrix of 1-norm `norm`: 2^s > norm / 5.37 (its Pade 13 bound).
int squarings(double norm) {
  int s = 0;
  std::frexp(norm / 5.371920351148152, &s);
  return std::max(s, 0);
}

// The divided difference (e^b - e^a) / (b - a), without cancellation: e^((a+b)/2) sinh(z) / z with
// z = (b - a) / 2 where |z| < 1, the difference itself beyond (where it loses at most a factor
// e^2 / (e^2 - 1) of accuracy, and where sinh(z) could overflow while e^((a+b)/2) underflows).
cd divided_difference_exp(cd a, cd b) {
  const cd z = 0.5 * (b - a);
  if (std::abs(z) < 1.0) return std::exp(0.5 * (a + b)) * (z == 0.0 ? cd(1.0) : std::sinh(z) / z);
  return (std::exp(b) - std::exp(a)) / (b - a);
}

}  // namespace

Eigen::MatrixXd expm(const Eigen::MatrixXd& M, const std::function<std::string()>& what) {
  const Eigen::Index n = M.rows();
  if (n == 0) return M;
  // (maxCoeff can step over a NaN: allFinite first)
  const double norm = M.allFinite() ? M.cwiseAbs().colwise().sum().maxCoeff() : std::numeric_limits<double>::quiet_NaN();
  if (!(norm <= 1e300)) {
    throw std::domain_error(what() + ": |A h| = " + format_short(norm) + " leaves exp(A h) outside the double range");
  }
  if (squarings(norm) <= 8) return M.exp();
  LapackComplexSchur schur;
  try {
    schur = lapack_complex_schur(M);
  } catch (const std::runtime_error&) {  // zgees did not converge: Eigen's squaring, as below 9
    return M.exp();
  }
  const Eigen::MatrixXcd& T = schur.T;
  const int s = squarings(T.cwiseAbs().colwise().sum().maxCoeff());  // T's own count
  Eigen::MatrixXcd R = (T * std::ldexp(1.0, -s)).exp();              // |T 2^-s|_1 <= 5.37: Pade only
  for (int k = s - 1; k >= 0; --k) {
    R = (R * R).eval();
    // R = exp(2^-k T) to the rounding of the squaring; its diagonal and first superdiagonal exactly.
    const double scale = std::ldexp(1.0, -k);
    for (Eigen::Index i = 0; i < n; ++i) R(i, i) = std::exp(scale * T(i, i));
    for (Eigen::Index i = 0; i + 1 < n; ++i)
      R(i, i + 1) = scale * T(i, i + 1) * divided_difference_exp(scale * T(i, i), scale * T(i + 1, i + 1));
  }
  return (schur.U * R.triangularView<Eigen::Upper>() * schur.U.adjoint()).real();
}

}  // namespace plantkit::detail
