#pragma once
// The few LAPACK routines the analysis uses (through LAPACKE), with Eigen types and checked
// return codes. Internal to src/: no public header includes LAPACK.

#include <vector>

#include <Eigen/Core>

namespace plantkit::detail {

/// dgebal with JOB = 'S': A <- D^-1 A D with D a diagonal of powers of 2 (returned), so that the
/// rows and columns of A have comparable norms. Rounding-free.
Eigen::VectorXd lapack_balance(Eigen::MatrixXd& A);

/// dgeevx without balancing (the caller balances): the eigenvalues wr + i wi, their reciprocal
/// condition numbers rconde and the 1-norm of A. @throws std::runtime_error if QR did not converge.
struct LapackEigen {
  Eigen::VectorXd wr, wi, rconde;
  double norm1 = 0.0;
};
LapackEigen lapack_eigen(Eigen::MatrixXd A);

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

}  // namespace plantkit::detail
