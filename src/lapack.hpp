#pragma once
// The few LAPACK routines the analysis uses (through LAPACKE), with Eigen types and checked
// return codes. Internal to src/: no public header includes LAPACK.

#include <vector>

#include <Eigen/Core>

namespace plantkit::detail {

/// dgebal with JOB = 'S': A <- D^-1 A D with D a diagonal of powers of 2 (returned), so that the
/// rows and columns of A have comparable norms. Rounding-free. Below order 8 its loop runs here
/// (the same scaling, bit for bit: tests/eigenvalues_test.cpp), without LAPACK's call overhead.
Eigen::VectorXd lapack_balance(Eigen::MatrixXd& A);
/// The same without D (kept on the stack for small A).
void lapack_balance_in_place(Eigen::Ref<Eigen::MatrixXd> A);
/// The same scaling by the loop used below order 8, whatever the order: for the Riccati solvers'
/// pencils of order 2n + m (9 for the cart pendulum), where LAPACK's call costs more than the loop.
Eigen::VectorXd balance_by_loop(Eigen::MatrixXd& A);

/// What dgeevx gives without balancing (the caller balances): the eigenvalues wr + i wi, their
/// reciprocal condition numbers rconde and the 1-norm of A. For order 2, LAPACK's own deflation
/// test and dlanv2 (the same eigenvalues, bit for bit) and the condition numbers in closed form
/// (to a few ulps of dtrsna's). The vectors are the caller's storage (the analysis keeps it on the
/// stack), each of A's order. @throws std::runtime_error if QR did not converge.
struct LapackEigen {
  Eigen::Map<Eigen::VectorXd> wr, wi, rconde;
  double norm1 = 0.0;
};
void lapack_eigen(const Eigen::Ref<const Eigen::MatrixXd>& A, LapackEigen& out);

/// dgees then dtrsen (JOB = 'E'): the reciprocal condition number of the mean of the selected
/// eigenvalues of A, and the 1-norm of A. `select(re, im)` picks eigenvalues; choosing one of a
/// complex pair chooses both. @throws std::runtime_error if QR did not converge.
template <class Select>
double lapack_mean_rcond(Eigen::MatrixXd A, Select select);

/// The untemplated core of lapack_mean_rcond: the real Schur form T of A and its eigenvalues.
struct LapackSchur {
  Eigen::MatrixXd T;
  Eigen::VectorXd wr, wi;
};
LapackSchur lapack_schur(Eigen::MatrixXd A);
double lapack_mean_rcond(LapackSchur schur, const std::vector<int>& select);

template <class Select>
double lapack_mean_rcond(Eigen::MatrixXd A, Select select) {
  LapackSchur s = lapack_schur(std::move(A));
  std::vector<int> chosen(static_cast<std::size_t>(s.wr.size()));
  for (Eigen::Index i = 0; i < s.wr.size(); ++i) chosen[static_cast<std::size_t>(i)] = select(s.wr(i), s.wi(i)) ? 1 : 0;
  return lapack_mean_rcond(std::move(s), chosen);
}

/// dgees with Schur vectors: A = U T U^T, T quasi-upper-triangular (real Schur form).
struct LapackRealSchur {
  Eigen::MatrixXd T, U;
  Eigen::VectorXd wr, wi;
};
LapackRealSchur lapack_real_schur(Eigen::MatrixXd A);

/// zgees with Schur vectors: A = U T U^H, T upper triangular (complex Schur form).
struct LapackComplexSchur {
  Eigen::MatrixXcd T, U;
};
LapackComplexSchur lapack_complex_schur(const Eigen::MatrixXd& A);

/// dtrsyl: solves op(TA) X + isgn X op(TB) = scale C for X (overwriting C) with TA, TB in real
/// Schur form; returns scale (<= 1, chosen against overflow) and whether the equation was
/// perturbed because TA and -isgn TB have (nearly) common eigenvalues (dtrsyl's INFO = 1).
struct TrsylResult {
  double scale = 1.0;
  bool perturbed = false;
};
TrsylResult lapack_trsyl(char trana, char tranb, int isgn, const Eigen::MatrixXd& TA, const Eigen::MatrixXd& TB,
                         Eigen::MatrixXd& C);

/// dggbal (JOB = 'S') then dgges with the right Schur vectors Z, the eigenvalues selected by
/// `region` ordered first: the ordered generalized real Schur form of the pencil (H, J).
/// Z is returned unbalanced (its rows multiplied by dggbal's right scaling), so that its leading
/// columns span the selected deflating subspace of the original pencil (no longer orthonormal).
enum class Region { open_left_half_plane, open_unit_disc };
struct LapackOrderedQz {
  Eigen::MatrixXd Z;                   ///< unbalanced right Schur vectors
  Eigen::VectorXd alphar, alphai, beta;  ///< eigenvalues (alphar + i alphai) / beta, in Schur order
  int selected = 0;                    ///< number of eigenvalues in the region (sdim)
  bool reordering_failed = false;      ///< dgges INFO n + 2 or n + 3: the region cannot be separated to working accuracy
};
LapackOrderedQz lapack_ordered_qz(Eigen::MatrixXd H, Eigen::MatrixXd J, Region region);

/// dggev without vectors: the generalized eigenvalues (alphar + i alphai) / beta of the pencil
/// (H, J), beta = 0 for an infinite one. Not scaled (dggev permutes only): the caller balances,
/// as dggbal's scaling of a pencil whose J is singular can spread it over many orders (a balanced
/// model's pencil came out with J's diagonal from 1e-2 to 1e6, and lost two finite eigenvalues).
/// @throws std::runtime_error if the QZ iteration did not converge.
struct LapackPencilEigenvalues {
  Eigen::VectorXd alphar, alphai, beta;
};
LapackPencilEigenvalues lapack_pencil_eigenvalues(Eigen::MatrixXd H, Eigen::MatrixXd J);

/// dggevx without scaling: the eigenvalues of the pencil (H, J), each with the absolute error
/// bound of LAPACK's users' guide (eps |(H, J)|_F / rconde in the chordal metric, times
/// 1 + |lambda|^2): infinite for an infinite eigenvalue or a zero rconde.
/// @throws std::runtime_error if the QZ iteration did not converge.
struct LapackPencilEigenvalueBounds {
  Eigen::VectorXcd values;
  Eigen::VectorXd bounds;
};
LapackPencilEigenvalueBounds lapack_pencil_eigenvalue_bounds(Eigen::MatrixXd H, Eigen::MatrixXd J);

/// dgees with the eigenvalues in the open left half-plane ordered first: A = U T U^T.
struct LapackOrderedSchur {
  Eigen::MatrixXd U;
  Eigen::VectorXd wr, wi;              ///< eigenvalues in Schur order
  int selected = 0;                    ///< sdim
  bool reordering_failed = false;      ///< dgees INFO n + 1 or n + 2: the region cannot be separated to working accuracy
};
LapackOrderedSchur lapack_ordered_schur(Eigen::MatrixXd A);

}  // namespace plantkit::detail
