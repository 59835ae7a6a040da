#pragma once
// Argument checks and small helpers shared by the control-design sources. Internal.

#include <Eigen/Core>

#include "plantkit/matrix_equations.hpp"

namespace plantkit::detail {

/// ControlError mis_sized unless M is rows x cols, not_finite naming the first bad entry.
void require_shape(const char* fn, const char* name, const Eigen::Ref<const Eigen::MatrixXd>& M, Eigen::Index rows,
                   Eigen::Index cols);
/// ControlError not_symmetric unless max |M - M'| <= 1e-10 max |M|, naming the worst pair.
void require_symmetric(const char* fn, const char* name, const Eigen::Ref<const Eigen::MatrixXd>& M);
/// Q and R symmetric, R positive definite (positive semidefinite when `singular_r`, as dare takes
/// it), and (when `semidefinite`) [Q N; N' R] positive semidefinite (to -1e-10
/// relative), each failure named with the given names. Definiteness is
/// decided on the weights scaled to a unit diagonal, so that the units of the variables do not
/// change the verdict. care and dare solve the equation for any symmetric Q and N (as MATLAB's
/// icare and SLICOT do: a stabilising solution can exist, and be indefinite); lqr, dlqr, lqe and
/// dlqe ask for a cost or a covariance, which is semidefinite.
void require_weights(const char* fn, const char* qname, const char* rname, const char* nname, const Eigen::MatrixXd& Q,
                     const Eigen::MatrixXd& R, const Eigen::MatrixXd& N, bool semidefinite = true, bool singular_r = false);
/// Sorted by decreasing real part, then increasing imaginary part.
Eigen::VectorXcd sorted(Eigen::VectorXcd v);
Eigen::VectorXcd eigenvalues_of_schur(const Eigen::VectorXd& wr, const Eigen::VectorXd& wi);

}  // namespace plantkit::detail
