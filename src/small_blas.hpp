#pragma once
// Products of small column-major blocks in plain loops. Internal to src/.
//
// Why not Eigen's products: for the blocks of a few rows that the staircases and the pencil
// reductions multiply (4 x 4 for the cart pendulum), Eigen's dynamic-size product evaluates
// each entry as a reduction with run-time alignment bookkeeping, and each assignment of a block
// pays the same per column. These loops have the sizes' work and nothing else: each column of
// the result is a sum of columns of the left factor (a loop the compiler vectorises), the terms
// added in the order of the inner index.

#include <cstddef>

namespace plantkit::detail::blas {

using Index = std::ptrdiff_t;

namespace kernel {
// C = A B with the rows M a constant (a column of C is then a few registers, the loop over them unrolled) or,
// for M = 0, m of them.
template <int M>
inline void gemm(Index m, Index n, Index k, const double* __restrict A, Index lda, const double* __restrict B, Index ldb,
                 double* __restrict C, Index ldc) {
  if constexpr (M > 0) m = M;
  for (Index j = 0; j < n; ++j) {
    double* __restrict c = C + j * ldc;
    const double* __restrict b = B + j * ldb;
    for (Index i = 0; i < m; ++i) c[i] = 0.0;
    for (Index l = 0; l < k; ++l) {
      const double blj = b[l];
      const double* __restrict a = A + l * lda;
      for (Index i = 0; i < m; ++i) c[i] += a[i] * blj;
    }
  }
}
}  // namespace kernel

/// C = A B: A is m x k (leading dimension lda), B is k x n (ldb), C is m x n (ldc), all
/// column-major; C shares no storage with A or B.
inline void gemm(Index m, Index n, Index k, const double* A, Index lda, const double* B, Index ldb, double* C, Index ldc) {
  switch (m) {
    case 1: return kernel::gemm<1>(m, n, k, A, lda, B, ldb, C, ldc);
    case 2: return kernel::gemm<2>(m, n, k, A, lda, B, ldb, C, ldc);
    case 3: return kernel::gemm<3>(m, n, k, A, lda, B, ldb, C, ldc);
    case 4: return kernel::gemm<4>(m, n, k, A, lda, B, ldb, C, ldc);
    default: return kernel::gemm<0>(m, n, k, A, lda, B, ldb, C, ldc);
  }
}

/// The m x n block at X (leading dimension ldx) into T (leading dimension ldt).
inline void copy(Index m, Index n, const double* X, Index ldx, double* T, Index ldt) {
  for (Index j = 0; j < n; ++j)
    for (Index i = 0; i < m; ++i) T[i + j * ldt] = X[i + j * ldx];
}

/// T = X^T: X is m x n (ldx), T is n x m (ldt).
inline void transpose(Index m, Index n, const double* X, Index ldx, double* T, Index ldt) {
  for (Index j = 0; j < n; ++j)
    for (Index i = 0; i < m; ++i) T[j + i * ldt] = X[i + j * ldx];
}

/// X <- Ut X for the m x n block at X (leading dimension ldx), Ut m x m (leading dimension m);
/// `work` holds m n doubles.
inline void multiply_left(Index m, Index n, const double* Ut, double* X, Index ldx, double* work) {
  copy(m, n, X, ldx, work, m);
  gemm(m, n, m, Ut, m, work, m, X, ldx);
}

/// X <- X U for the m x n block at X (leading dimension ldx), U n x n (leading dimension n);
/// `work` holds m n doubles.
inline void multiply_right(Index m, Index n, const double* U, double* X, Index ldx, double* work) {
  copy(m, n, X, ldx, work, m);
  gemm(m, n, n, work, m, U, n, X, ldx);
}

}  // namespace plantkit::detail::blas
