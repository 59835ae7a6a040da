#pragma once
// Singular values (and left singular vectors) by one-sided Jacobi, the method of Hestenes as in
// Demmel and Veselic, "Jacobi's method is more accurate than QR" (SIAM J. Matrix Anal. Appl. 13,
// 1992) and LAPACK's dgesvj: plane rotations applied to the columns of X until every pair is
// orthogonal to working precision; the column norms are then the singular values. Internal to src/.
//
// Why not Eigen's JacobiSVD or LAPACK's dgesvd: the analysis computes many SVDs of matrices of
// a few rows (PBH pencils, Kalman matrices, staircase blocks), where those spend most of their
// work outside the arithmetic (for a 4 x 5 matrix, JacobiSVD of fixed maximum size takes 12.8k
// instructions, dgesvd and dgesvj 21k, this 6.5k; complex: JacobiSVD 44k, zgesvj 27k, this
// 24k), and JacobiSVD's instantiations for real and complex, fixed and dynamic sizes were most
// of the compile time of the files that used them.

#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>
#include <numeric>
#include <vector>

#include <Eigen/Core>

#include "numeric.hpp"
#include "small_vector.hpp"

namespace plantkit::detail {

namespace jacobi {

inline double abs2(double x) { return x * x; }
inline double abs2(std::complex<double> z) { return std::norm(z); }
inline double conj(double x) { return x; }
inline std::complex<double> conj(std::complex<double> z) { return std::conj(z); }

// Orthogonalises the columns of X (p x k, entries of modest size: the caller scales by a power of
// 2) by rotations X <- X G, applying the same G to the columns of V when V is not null. The
// squared column norms are kept up to date through the rotations, as dgesvj does (a rotation of
// x_i and x_j by t moves t |x_i^H x_j| from the one to the other), and recomputed when one falls
// below 1e-4 of what it was, where that update would lose more than a few digits: so a pair costs
// one inner product, not three.
template <class MatX, class MatV>
void orthogonalize_columns(MatX& X, MatV* V) {
  using Scalar = typename MatX::Scalar;
  const Eigen::Index p = X.rows(), k = X.cols(), ldx = X.outerStride();
  Scalar* const x = X.data();
  const double tol = std::sqrt(static_cast<double>(std::max<Eigen::Index>(p, 1))) * std::numeric_limits<double>::epsilon();
  const double tol2 = tol * tol;
  const auto squared_norm = [&](Eigen::Index j) {
    double sum = 0.0;
    for (Eigen::Index r = 0; r < p; ++r) sum += abs2(x[r + j * ldx]);
    return sum;
  };
  SmallVector<double, 16> norm2(static_cast<std::size_t>(k));
  for (Eigen::Index j = 0; j < k; ++j) norm2[static_cast<std::size_t>(j)] = squared_norm(j);
  constexpr int max_sweeps = 40;  // quadratic convergence: 5 to 10 sweeps are usual
  for (int sweep = 0; sweep < max_sweeps; ++sweep) {
    bool rotated = false;
    for (Eigen::Index i = 0; i + 1 < k; ++i) {
      Scalar* const xi = x + i * ldx;
      for (Eigen::Index j = i + 1; j < k; ++j) {
        Scalar* const xj = x + j * ldx;
        double& a = norm2[static_cast<std::size_t>(i)];
        double& b = norm2[static_cast<std::size_t>(j)];
        Scalar g(0);
        for (Eigen::Index r = 0; r < p; ++r) g += conj(xi[r]) * xj[r];
        // Orthogonal already (or a zero column) when |g| <= tol |x_i| |x_j|: compared in squares
        // where a b is safely normal (no square root), as the norms themselves elsewhere.
        const double ab = a * b, g2 = abs2(g);
        if (ab >= 0x1p-900 ? !(g2 > tol2 * ab) : !(std::abs(g) > tol * std::sqrt(a) * std::sqrt(b))) continue;
        const double ag = std::abs(g);
        rotated = true;
        const Scalar phase = g / ag;  // the rotation acts on x_i and phase^-1 x_j, whose product is real
        const double zeta = (b - a) / (2.0 * ag);
        const double t = std::copysign(1.0, zeta) / (std::abs(zeta) + std::sqrt(1.0 + zeta * zeta));
        const double c = 1.0 / std::sqrt(1.0 + t * t), s = c * t;
        const auto rotate = [&](Scalar* ci, Scalar* cj, Eigen::Index rows) {
          for (Eigen::Index r = 0; r < rows; ++r) {
            const Scalar ui = ci[r], uj = cj[r] * conj(phase);
            ci[r] = c * ui - s * uj;
            cj[r] = s * ui + c * uj;
          }
        };
        rotate(xi, xj, p);
        if (V) rotate(V->data() + i * V->outerStride(), V->data() + j * V->outerStride(), V->rows());
        const double ai = a - t * ag, bj = b + t * ag;
        a = ai < 1e-4 * a ? squared_norm(i) : ai;
        b = bj < 1e-4 * b ? squared_norm(j) : bj;
      }
    }
    if (!rotated) return;
  }
}

// Orthogonalises the columns of X (finite) as orthogonalize_columns does, after scaling it by
// the power of 2 that brings its largest |entry| to [1, 2) (exact, so that no sum of squares
// overflows), and returns the column norms in the units of the X given.
template <class Values = Eigen::VectorXd, class MatX, class MatV>
Values orthogonal_column_norms(MatX& X, MatV* V) {
  const int e = exponent_of(X);
  X *= detail::ldexp(1.0, -e);
  orthogonalize_columns(X, V);
  Values norms(X.cols());
  for (Eigen::Index j = 0; j < X.cols(); ++j) {
    double s = 0.0;
    for (Eigen::Index r = 0; r < X.rows(); ++r) s += abs2(X(r, j));
    norms(j) = detail::ldexp(std::sqrt(s), e);
  }
  return norms;
}

template <class Scalar>
using Work = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic, 0, 16, 16>;  // on the stack

template <class Values, class Mat, class Derived>
Values singular_values_in(const Eigen::MatrixBase<Derived>& M) {
  // X with at least as many rows as columns: M itself, or M^H (the same singular values).
  const bool wide = M.rows() < M.cols();
  Mat X = wide ? Mat(M.adjoint()) : Mat(M);
  Values sv = orthogonal_column_norms<Values>(X, static_cast<Mat*>(nullptr));
  std::sort(sv.begin(), sv.end(), [](double x, double y) { return x > y; });
  return sv;
}

}  // namespace jacobi

/// A vector of at most 16 values, on the stack: the singular values of a small matrix.
using SmallValues = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, 16, 1>;

/// The min(rows, cols) singular values of M (real or complex), largest first; NaN if M is not
/// finite. No heap storage for the work when M has at most 16 rows and 16 columns, nor for the
/// result when `Values` is SmallValues (which needs min(rows, cols) <= 16).
template <class Values = Eigen::VectorXd, class Derived>
Values singular_values(const Eigen::MatrixBase<Derived>& M) {
  using Scalar = typename Derived::Scalar;
  if (!M.allFinite()) return Values::Constant(std::min(M.rows(), M.cols()), std::numeric_limits<double>::quiet_NaN());
  if (M.rows() <= 16 && M.cols() <= 16) return jacobi::singular_values_in<Values, jacobi::Work<Scalar>>(M);
  return jacobi::singular_values_in<Values, Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>>(M);
}

/// f(singular_values(M)), with the values on the stack when there are at most 16 of them.
template <class Derived, class F>
decltype(auto) with_singular_values(const Eigen::MatrixBase<Derived>& M, F&& f) {
  if (std::min(M.rows(), M.cols()) <= 16) return f(singular_values<SmallValues>(M));
  return f(singular_values(M));
}

/// The largest singular value of M (0 for an empty M).
template <class Derived>
double largest_singular_value(const Eigen::MatrixBase<Derived>& M) {
  if (M.size() == 0) return 0.0;
  return singular_values(M)(0);
}

/// A real M (k x p, finite): an orthogonal U (k x k) and the number of singular values above
/// `threshold`, with U^T M having orthogonal rows of decreasing norms (the singular values, zeros
/// included when k > p). `place(i, j, u)` receives each entry U(i, j). No heap storage when M has
/// at most 16 rows and 16 columns.
template <class Derived, class Place>
Eigen::Index left_svd(const Eigen::MatrixBase<Derived>& M, double threshold, Place&& place) {
  // One-sided Jacobi on the columns of X = M^T: X G has orthogonal columns, so G^T M has
  // orthogonal rows, and U = G.
  const Eigen::Index k = M.rows();
  const auto run = [&]<class Values>(Values*, auto X, auto G) {
    G.setIdentity();
    const Values norms = jacobi::orthogonal_column_norms<Values>(X, &G);
    SmallVector<Eigen::Index, 16> order(static_cast<std::size_t>(k));
    std::iota(order.begin(), order.end(), Eigen::Index{0});
    std::stable_sort(order.begin(), order.end(), [&](Eigen::Index x, Eigen::Index y) { return norms(x) > norms(y); });
    Eigen::Index rank = 0;
    for (Eigen::Index j = 0; j < k; ++j) {
      const Eigen::Index from = order[static_cast<std::size_t>(j)];
      for (Eigen::Index i = 0; i < k; ++i) place(i, j, G(i, from));
      if (norms(from) > threshold) ++rank;
    }
    return rank;
  };
  if (M.rows() <= 16 && M.cols() <= 16) {
    return run(static_cast<SmallValues*>(nullptr), jacobi::Work<double>(M.transpose()), jacobi::Work<double>(k, k));
  }
  return run(static_cast<Eigen::VectorXd*>(nullptr), Eigen::MatrixXd(M.transpose()), Eigen::MatrixXd(k, k));
}

}  // namespace plantkit::detail
