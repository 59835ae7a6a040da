#pragma once
// The reduction of the system pencil, shared by zeros() and the transfer functions. Internal.

#include <Eigen/Core>

#include "plantkit/tolerances.hpp"

namespace plantkit::detail {

/// One pass of the reduction (AB08NX's idea): a model with the same finite zeros whose D has
/// full row rank. For a single output that is not identically zero, `gain` is the product of the
/// pivots removed, so that the leading coefficient of det([sI - A, -B; C, D]) is gain * D.
struct Reduced {
  Eigen::MatrixXd A, B, C, D;
  double gain = 1.0;
};
Reduced reduce(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& C, const Eigen::MatrixXd& D,
               const Tolerances& tol, double noise);

/// Both passes (the second on the dual): D square and invertible. The zeros are the eigenvalues
/// of A - B D^-1 C (of A when D is empty).
Reduced reduce_both(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& C,
                    const Eigen::MatrixXd& D, const Tolerances& tol);

/// The zeros of a reduced model (D square and invertible, or empty), in its units.
Eigen::VectorXcd reduced_zeros(const Reduced& r);

/// 16 n eps |[A B; C D]|_F: the rounding floor of the rank decisions.
double rounding_floor(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& C,
                      const Eigen::MatrixXd& D);

}  // namespace plantkit::detail
