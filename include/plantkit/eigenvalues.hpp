#pragma once
/// @file
/// Eigenvalues of a real matrix with their uncertainty, and their clusters (multiple eigenvalues).
/// The bottom of the analysis layer: stability, structure, zeros and transfer functions all take
/// their eigenvalues from here. Compiled (src/eigenvalues.cpp, on LAPACK).

#include <algorithm>
#include <complex>
#include <stdexcept>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Eigenvalues>

#include "plantkit/tolerances.hpp"

namespace plantkit {

/// Numerically equal eigenvalues: the computed copies of one multiple eigenvalue.
struct EigenvalueCluster {
  std::complex<double> value;  ///< the mean of the copies (accurate even where each copy is not)
  int multiplicity = 1;        ///< algebraic multiplicity: the number of copies
  /// How far `value` may be from the exact mean (absolute): eigenvalue_margin times LAPACK's
  /// error bound of the copy (multiplicity 1) or of the mean (dtrsen).
  double uncertainty = 0.0;
  /// Radius of the disc about `value` that holds every copy with its own uncertainty: for an
  /// m-fold defective eigenvalue about eps^(1/m) |A|.
  double radius = 0.0;
};

/// The eigenvalues of a real square matrix, computed the careful way:
/// 1. A is permuted to block upper-triangular form (the strongly connected components of its
///    pattern: exact, and blind to units); the eigenvalue of a 1x1 diagonal block is its entry,
///    with the first-order error bound of every other block, eps |A_k| / s, which for a 1x1
///    block is eps |entry| (its own rounding: in other units the entry rounds differently);
/// 2. each larger diagonal block is balanced (LAPACK dgebal) and scaled by a power of 2, and its
///    eigenvalues and their condition numbers come from LAPACK dgeevx;
/// 3. eigenvalues whose uncertainty discs overlap form a cluster; each copy is replaced by the
///    cluster's mean, and a real or imaginary part within the cluster's uncertainty of 0 is set
///    to exactly 0.
struct Spectrum {
  Eigen::VectorXcd values;                  ///< sorted by decreasing real part, then increasing imaginary part
  Eigen::VectorXd uncertainty;              ///< per value: its cluster's uncertainty
  std::vector<EigenvalueCluster> clusters;  ///< in the order of `values`
};

/// @throws std::invalid_argument if A is not square or has a non-finite entry, or tol is invalid.
/// @throws std::runtime_error if the QR iteration did not converge; std::overflow_error if an
///         eigenvalue is outside the double range.
Spectrum spectrum(const Eigen::Ref<const Eigen::MatrixXd>& A, const Tolerances& tol = {});

/// spectrum(A).values: the eigenvalues, sorted, multiple ones as their cluster's mean.
/// @throws as spectrum().
Eigen::VectorXcd eigenvalues(const Eigen::Ref<const Eigen::MatrixXd>& A);

/// The eigenvalues of a fixed-size matrix straight from Eigen's real Schur form, sorted, without
/// heap allocation: the fast path for control loops, with no clustering or uncertainty.
template <int N>
  requires(N > 0)
Eigen::Matrix<std::complex<double>, N, 1> eigenvalues(const Eigen::Matrix<double, N, N>& A) {
  if (!A.allFinite()) throw std::invalid_argument("eigenvalues: A has a non-finite entry");
  const Eigen::EigenSolver<Eigen::Matrix<double, N, N>> es(A, /*computeEigenvectors=*/false);
  if (es.info() != Eigen::Success) throw std::runtime_error("eigenvalues: the QR iteration did not converge");
  Eigen::Matrix<std::complex<double>, N, 1> ev = es.eigenvalues();
  std::sort(ev.data(), ev.data() + N, [](std::complex<double> a, std::complex<double> b) {
    return a.real() != b.real() ? a.real() > b.real() : a.imag() < b.imag();
  });
  return ev;
}
// The plants' sizes are compiled once, in the library (src/eigenvalues.cpp), not in every file
// that calls them: EigenSolver's fixed-size instantiations are a large part of a program's compile.
extern template Eigen::Matrix<std::complex<double>, 2, 1> eigenvalues<2>(const Eigen::Matrix<double, 2, 2>&);
extern template Eigen::Matrix<std::complex<double>, 3, 1> eigenvalues<3>(const Eigen::Matrix<double, 3, 3>&);
extern template Eigen::Matrix<std::complex<double>, 4, 1> eigenvalues<4>(const Eigen::Matrix<double, 4, 4>&);

/// Coefficients of det(sI - A), highest power first, monic (size n + 1), from the eigenvalues
/// (as numpy.poly does), so that the roots are accurate even where the coefficients are not.
Eigen::VectorXd characteristic_polynomial(const Eigen::Ref<const Eigen::MatrixXd>& A);

/// Balances the square matrix A (LAPACK dgebal, powers of 2) and scales it by a power of 2 so
/// that its largest entry is in [1, 2): A_b = 2^-e D^-1 A D. Returns A_b and e. Exact.
/// @throws std::invalid_argument if A is not square or has a non-finite entry.
struct BalancedMatrix {
  Eigen::MatrixXd matrix;
  Eigen::VectorXd scale;  ///< D
  int exponent = 0;       ///< e
};
BalancedMatrix balance_matrix(const Eigen::Ref<const Eigen::MatrixXd>& A);

}  // namespace plantkit
