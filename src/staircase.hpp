#pragma once
// The orthogonal compressions behind the structure tests, the minimal realisation and the
// reduction of the system pencil. Internal to src/ (structure.cpp implements it).

#include <vector>

#include <Eigen/Core>

#include "plantkit/tolerances.hpp"

namespace plantkit::detail {

/// Writes into U (square, as many rows as M) an orthogonal U with U^T M = [M1; 0], M1 of the
/// returned rank's rows: M's singular values above `threshold`. Rows of M that are exactly zero are
/// permuted below the others and never mixed with them, so that exact structure survives; the part
/// taken as zero is not returned (the caller sets it to 0). U is the caller's storage (the
/// staircase and the reduction keep it on the stack).
Eigen::Index compress_rows(const Eigen::Ref<const Eigen::MatrixXd>& M, double threshold, Eigen::Ref<Eigen::MatrixXd> U);

/// The controllability staircase of (A, B) as given (see controllability_staircase): At = Q^T A Q,
/// Bt = Q^T B, with the parts taken as zero set to exactly 0.
struct Staircase {
  Eigen::MatrixXd At, Bt;
  Eigen::Index order = 0;
  std::vector<Eigen::Index> blocks;
  /// Q, the product of the steps' rotations, formed when asked for: most callers need At, Bt and
  /// the order only (the structure tests, a minimal realisation that removes nothing). The same
  /// products in the same order as forming it along the way, so the same Q bit for bit.
  Eigen::MatrixXd Q() const;
  /// Each step's rotation U of the trailing rows (r x r, r = the rows not yet in a block), one
  /// after the other, column-major.
  std::vector<double> rotations;
  Eigen::Index steps = 0;
  /// The rounding floor of its rank decisions, 16 n eps |[A B]|_F: At is A rotated, and known
  /// to about this much (absolute).
  double noise = 0.0;
};
/// (A and B by value: they become At and Bt, so that a transpose passed in is formed once.)
Staircase staircase(Eigen::MatrixXd A, Eigen::MatrixXd B, const Tolerances& tol);

/// The staircase of (A, B) and the eigenvalues of the part it cannot reach: the first half of the
/// minimal realisation, which depends on the inputs only (every output of one input shares it).
struct ControllablePart {
  Staircase stair;
  Eigen::VectorXcd uncontrollable;
};
ControllablePart controllable_part(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Tolerances& tol);

/// The minimal part of (A, B, C, D) as given, and the eigenvalues of the removed parts.
struct Minimal {
  Eigen::MatrixXd A, B, C, D;
  Eigen::VectorXcd uncontrollable, unobservable;
  double noise = 0.0;  ///< the larger of the two staircases' floors (Staircase::noise): A's rounding
};
Minimal minimal(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& C,
                const Eigen::MatrixXd& D, const Tolerances& tol);
/// The same from the controllable part `c` of (A, B), as controllable_part(A, B, tol) gives it.
/// (B, C and D by value: they become the result's when nothing is removed, so that a channel's
/// column, row and entry passed in are formed once.)
Minimal minimal(const ControllablePart& c, const Eigen::MatrixXd& A, Eigen::MatrixXd B, Eigen::MatrixXd C,
                Eigen::MatrixXd D, const Tolerances& tol);

}  // namespace plantkit::detail
