#include "matrix_exponential.hpp"

#include <cmath>
#include <complex>

#include <Eigen/Eigenvalues>
#include <unsupported/Eigen/MatrixFunctions>

namespace plantkit::detail {
namespace {

using cd = std::complex<double>;

// The divided difference (e^b - e^a) / (b - a), without cancellation: e^((a+b)/2) sinh(z) / z with
// z = (b - a) / 2 where |z| < 1, the difference itself beyond (where it loses at most a factor
// e^2 / (e^2 - 1) of accuracy, and where sinh(z) could overflow while e^((a+b)/2) underflows).
cd divided_difference_exp(cd a, cd b) {
  const cd z = 0.5 * (b - a);
  if (std::abs(z) < 1.0) return std::exp(0.5 * (a + b)) * (z == 0.0 ? cd(1.0) : std::sinh(z) / z);
  return (std::exp(b) - std::exp(a)) / (b - a);
}

}  // namespace

Eigen::MatrixXd expm(const Eigen::MatrixXd& M) {
  const Eigen::Index n = M.rows();
  if (n == 0) return M;
  const double norm = M.cwiseAbs().colwise().sum().maxCoeff();
  // Eigen's count of squarings: 2^s > |M|_1 / 5.37 (its Pade 13 threshold).
  int s = 0;
  std::frexp(norm / 5.371920351148152, &s);
  if (s <= 8) return M.exp();
  const Eigen::ComplexSchur<Eigen::MatrixXd> schur(M);
  if (schur.info() != Eigen::Success) return M.exp();
  const Eigen::MatrixXcd& T = schur.matrixT();
  std::frexp(T.cwiseAbs().colwise().sum().maxCoeff() / 5.371920351148152, &s);  // T's own count
  const Eigen::MatrixXcd Ts = T * std::ldexp(1.0, -s);
  Eigen::MatrixXcd R = Ts.exp();  // |Ts|_1 <= 5.37: the Pade approximant, no squaring
  for (int k = s - 1; k >= 0; --k) {  // (s >= 0: T's norm is |M|'s to a factor of n)
    R = (R * R).eval();
    // R = exp(2^-k T) to the rounding of the squaring; its diagonal and first superdiagonal exactly.
    const double scale = std::ldexp(1.0, -k);
    for (Eigen::Index i = 0; i < n; ++i) R(i, i) = std::exp(scale * T(i, i));
    for (Eigen::Index i = 0; i + 1 < n; ++i)
      R(i, i + 1) = scale * T(i, i + 1) * divided_difference_exp(scale * T(i, i), scale * T(i + 1, i + 1));
  }
  return (schur.matrixU() * R.triangularView<Eigen::Upper>() * schur.matrixU().adjoint()).real();
}

}  // namespace plantkit::detail
