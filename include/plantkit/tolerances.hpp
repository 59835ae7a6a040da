#pragma once
/// @file
/// Every tolerance of the linear analysis, named and explained in one place. Each is relative to
/// the quantities it compares, so that a change of state, input, output or time units changes no
/// decision (docs/transfer-functions.md, "Tolerances").

namespace plantkit {

/// The tolerances of eigenvalues(), stability(), the structure tests, zeros() and
/// transfer_function(). The defaults suit double precision; change them only to study a
/// borderline case.
struct Tolerances {
  /// Rank decisions (staircase steps, the reduction of the system pencil): a singular value of
  /// the block a step compresses counts as zero when it is at most `rank` times the Frobenius
  /// norm of the blocks that step works on (the block and the remaining part of A, or the output
  /// rows [C D] of the pencil), never the norm of the whole matrix. 1e-8 ~ sqrt(eps): seven orders
  /// of magnitude above the rounding of a step (about n eps times those norms), so rounding is
  /// never taken for a coupling, while a coupling weaker than 1e-8 of its neighbours is taken as
  /// absent (as MATLAB's minreal does with sqrt(eps)).
  double rank = 1e-8;

  /// Eigenvalue uncertainty: a computed eigenvalue lies within `eigenvalue_margin` times LAPACK's
  /// error bound eps |A_k|_1 / rcond (A_k the balanced irreducible diagonal block of A that holds
  /// it, rcond its reciprocal condition number) of the exact one. Eigenvalues whose uncertainty
  /// discs overlap are one cluster (a multiple eigenvalue); the mean of a cluster is judged with
  /// the condition number of that mean (LAPACK dtrsen). An eigenvalue is on the imaginary axis
  /// (the unit circle) when its distance to it is within that uncertainty. 10 covers the
  /// first-order bound's underestimate for the defective eigenvalues of a Jordan block of size up
  /// to about 10 (their computed copies lie about m times the bound apart).
  double eigenvalue_margin = 10.0;
};

/// @throws std::invalid_argument naming the field, unless 0 < rank < 1 and eigenvalue_margin >= 1
/// (both finite).
void validate(const Tolerances& tol);

}  // namespace plantkit
