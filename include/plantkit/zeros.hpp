#pragma once
/// @file
/// Zeros of a linear model of any shape, from the system pencil [A - sI, B; C, D] after its
/// infinite and singular parts are removed (Emami-Naeini & Van Dooren's reduction, as SLICOT
/// AB08ND does), so that no infinite zero can pose as a large finite one.

#include <Eigen/Core>

#include "plantkit/linear_model.hpp"
#include "plantkit/tolerances.hpp"

namespace plantkit {

/// The zeros of a model and the rank of its transfer matrix.
struct SystemZeros {
  /// Invariant zeros: the s where the system pencil loses rank below its normal rank (every
  /// finite one, with multiplicity).
  Eigen::VectorXcd invariant;
  /// Transmission zeros: the invariant zeros of a minimal realisation (zeros of the transfer matrix).
  Eigen::VectorXcd transmission;
  /// Input-decoupling zeros: the modes the inputs cannot move (uncontrollable eigenvalues).
  Eigen::VectorXcd input_decoupling;
  /// Output-decoupling zeros: the modes the outputs cannot see (unobservable eigenvalues).
  Eigen::VectorXcd output_decoupling;
  int normal_rank = 0;    ///< rank of the transfer matrix G(s) for almost every s
  bool singular = false;  ///< normal_rank < min(outputs, inputs): the pencil is singular (non-square structure)
};

/// The zeros of `sys`, computed on the balanced model and reported in its own units. Each step
/// of the reduction compresses the feedthrough rows, then the columns of the output rows that
/// have none, and takes a singular value as zero when it is at most Tolerances::rank times the
/// norm of the current output rows [C D] (or below the rounding floor 16 n eps of the balanced
/// system matrix); once D is square and invertible the zeros are the eigenvalues of
/// A - B D^-1 C of the reduced model (spectrum(), with its clusters and uncertainty).
/// @throws std::overflow_error if a zero is outside the double range; std::domain_error if the
///         normal rank cannot be decided in double precision (the reductions disagree).
SystemZeros zeros(const StateSpace& sys, const Tolerances& tol = {});

/// zeros(sys).invariant.
Eigen::VectorXcd invariant_zeros(const StateSpace& sys, const Tolerances& tol = {});

}  // namespace plantkit
