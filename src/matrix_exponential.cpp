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

// a^(1/2^k) - 1 without cancellation (Al-Mohy and Higham 2012, Algorithm 5.1):
// (a - 1) / prod_{j=1..k} (1 + a^(1/2^j)), after one root first when arg a >= pi/2 (where a - 1
// itself would cancel against the product); that root may leave no product (k = 1).
cd root_minus_one(cd a, int k) {
  if (k == 0) return a - 1.0;
  int k0 = k;
  if (std::abs(std::arg(a)) >= std::acos(0.0)) {
    a = std::sqrt(a);
    --k0;
  }
  if (k0 == 0) return a - 1.0;
  const cd z0 = a - 1.0;
  a = std::sqrt(a);
  cd r = 1.0 + a;
  for (int j = 1; j < k0; ++j) {
    a = std::sqrt(a);
    r *= 1.0 + a;
  }
  return z0 / r;
}

// The divided difference (log b - log a) / (b - a) of the principal logarithm, without
// cancellation (Higham, Functions of Matrices, 2008, eq. (11.28)): 2 atanh(z) + 2 pi i U over
// b - a with z = (b - a) / (b + a) and U the unwinding number of log b - log a, where a and b are
// within a factor 2 of each other.
cd divided_difference_log(cd a, cd b) {
  if (a == b) return 1.0 / a;
  if (std::abs(a) < 0.5 * std::abs(b) || std::abs(b) < 0.5 * std::abs(a)) return (std::log(b) - std::log(a)) / (b - a);
  const double pi = std::acos(-1.0);
  const cd z = (b - a) / (b + a);
  const double u = std::ceil(((std::log(b) - std::log(a)).imag() - pi) / (2.0 * pi));
  return (2.0 * std::atanh(z) + cd(0.0, 2.0 * pi * u)) / (b - a);
}

double norm1(const Eigen::MatrixXcd& X) { return X.cwiseAbs().colwise().sum().maxCoeff(); }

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

Eigen::MatrixXd logm(const Eigen::MatrixXd& M, const std::function<std::string()>& what) {
  const Eigen::Index n = M.rows();
  if (n == 0) return M;
  LapackComplexSchur schur;
  try {
    schur = lapack_complex_schur(M);
  } catch (const std::runtime_error&) {  // zgees did not converge: Eigen's Schur-Parlett
    return M.log();
  }
  const Eigen::MatrixXcd& T = schur.T;
  const Eigen::VectorXcd lambda = T.diagonal();
  // [7/7] Pade approximant of log(I + X): 7-point Gauss-Legendre nodes and weights on [0, 1].
  static constexpr double node[7] = {0.025446043828620737, 0.12923440720030277, 0.29707742431130141, 0.5,
                                     0.70292257568869859,  0.87076559279969723, 0.97455395617137926};
  static constexpr double weight[7] = {0.064742483084434847, 0.13985269574463833, 0.19091502525255947,
                                       0.20897959183673469,  0.19091502525255947, 0.13985269574463833,
                                       0.064742483084434847};
  constexpr double theta7 = 0.288;  // |X| below which the Pade error is below the unit roundoff
  // Square roots of T (Bjorck and Hammarling's recurrence, column by column) until |R - I| <= theta7.
  Eigen::MatrixXcd R = T;
  int s = 0;
  auto minus_identity = [&] {
    Eigen::MatrixXcd X = R.triangularView<Eigen::Upper>();
    for (Eigen::Index i = 0; i < n; ++i) X(i, i) = root_minus_one(lambda(i), s);
    return X;
  };
  Eigen::MatrixXcd X = minus_identity();
  while (!(norm1(X) <= theta7)) {
    if (s == 1000) throw std::domain_error(what() + " is outside the double range");  // 2^s |X|: beyond 1e300
    ++s;
    Eigen::VectorXcd root(n);  // the diagonal of T^(1/2^s): each eigenvalue's own roots
    for (Eigen::Index i = 0; i < n; ++i) root(i) = std::sqrt(R(i, i));
    for (Eigen::Index j = 0; j < n; ++j) {
      R(j, j) = root(j);
      for (Eigen::Index i = j - 1; i >= 0; --i) {
        cd sum = R(i, j);
        for (Eigen::Index k = i + 1; k < j; ++k) sum -= R(i, k) * R(k, j);
        R(i, j) = sum / (root(i) + root(j));
      }
    }
    X = minus_identity();
  }
  // L = 2^s sum_j w_j X (I + x_j X)^-1 (X and (I + x_j X)^-1 commute: triangular solves).
  Eigen::MatrixXcd L = Eigen::MatrixXcd::Zero(n, n);
  const Eigen::MatrixXcd I = Eigen::MatrixXcd::Identity(n, n);
  for (int j = 0; j < 7; ++j) {
    const Eigen::MatrixXcd K = I + node[j] * X;
    L += weight[j] * K.triangularView<Eigen::Upper>().solve(X);
  }
  L *= std::ldexp(1.0, s);
  // The diagonal and first superdiagonal exactly.
  for (Eigen::Index i = 0; i < n; ++i) L(i, i) = std::log(lambda(i));
  for (Eigen::Index i = 0; i + 1 < n; ++i) L(i, i + 1) = T(i, i + 1) * divided_difference_log(lambda(i), lambda(i + 1));
  Eigen::MatrixXd log = (schur.U * L.triangularView<Eigen::Upper>() * schur.U.adjoint()).real();
  if (!log.allFinite()) throw std::domain_error(what() + " is outside the double range");
  return log;
}

}  // namespace plantkit::detail
