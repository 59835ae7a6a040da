#pragma once
/// @file
/// A linear state-space model of any size, x' = A x + B u, y = C x + D u, with its shapes checked.

#include <complex>

#include <Eigen/Core>

#include "plantkit/linearize.hpp"

namespace plantkit {

/// x' = A x + B u, y = C x + D u with A n x n, B n x m, C p x n, D p x m (dynamic sizes).
/// The constructors refuse matrices that do not fit together or hold a non-finite entry.
class StateSpace {
 public:
  /// @throws std::invalid_argument naming the matrix and both shapes, if the shapes do not fit,
  ///         or naming the matrix if it has a non-finite entry.
  StateSpace(Eigen::MatrixXd A, Eigen::MatrixXd B, Eigen::MatrixXd C, Eigen::MatrixXd D);

  /// The linear part (A, B, C, D) of a linearisation (in the deviations from its operating point).
  template <int NX, int NU, int NY>
  explicit StateSpace(const LinearModel<NX, NU, NY>& m) : StateSpace(m.A, m.B, m.C, m.D) {}

  const Eigen::MatrixXd& A() const { return A_; }
  const Eigen::MatrixXd& B() const { return B_; }
  const Eigen::MatrixXd& C() const { return C_; }
  const Eigen::MatrixXd& D() const { return D_; }
  Eigen::Index nx() const { return A_.rows(); }  ///< number of states n
  Eigen::Index nu() const { return B_.cols(); }  ///< number of inputs m
  Eigen::Index ny() const { return C_.rows(); }  ///< number of outputs p

  /// The single-input single-output channel from input `input` to output `output`.
  /// @throws std::out_of_range if an index is out of range.
  StateSpace channel(Eigen::Index output, Eigen::Index input) const;

  /// C (sI - A)^-1 B + D at the complex frequency s, by a linear solve (no polynomials).
  /// @throws std::domain_error if s is an eigenvalue of A (to working precision).
  Eigen::MatrixXcd frequency_response(std::complex<double> s) const;

 private:
  Eigen::MatrixXd A_, B_, C_, D_;
};

}  // namespace plantkit
