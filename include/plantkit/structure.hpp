#pragma once
/// @file
/// Structure of a linear model: controllability, observability, stabilizability, detectability,
/// each decided once, by the orthogonal staircase (Kalman) decomposition of the balanced model,
/// with the Kalman and PBH rank figures reported beside the verdict as evidence; and the minimal
/// realisation built from the same staircases (so that transfer-function orders and the
/// controllable/observable flags agree by construction).

#include <complex>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "plantkit/linear_model.hpp"
#include "plantkit/tolerances.hpp"

namespace plantkit {

/// The figures of one textbook rank test: evidence beside a Structure's verdict, never a verdict.
struct RankTest {
  std::string method;  ///< "Kalman rank of [B AB ... A^(n-1) B]", "PBH: rank [A - lambda I, B] at every eigenvalue", ...
  int rank = 0;        ///< numerical rank found (Kalman), or the smallest over the eigenvalues tested (PBH)
  int required = 0;    ///< the rank that means "holds": n
  double tolerance = 0.0;  ///< relative threshold applied (Tolerances::rank)
  /// Kalman: smallest / largest singular value of the Kalman matrix of the balanced model. PBH:
  /// the smallest, over the eigenvalues tested, of the n-th singular value of [A - lambda I, B]
  /// divided by |[A B]|_F (balanced). 1 when there is nothing to test.
  double smallest_singular_value = 1.0;
  std::optional<std::complex<double>> weakest_mode;  ///< PBH: the eigenvalue where that minimum occurs
};

/// A structural property: the staircase's verdict with its evidence.
struct Structure {
  bool holds = true;         ///< the verdict
  Eigen::Index order = 0;    ///< dimension of the controllable (observable) subspace found by the staircase
  Eigen::Index required = 0; ///< n
  /// Eigenvalues of the uncontrollable (unobservable) part: the modes the inputs cannot move (the
  /// outputs cannot see). Stabilizable (detectable) means all of them are asymptotically stable.
  Eigen::VectorXcd hidden_modes;
  std::string reason;              ///< one sentence: why
  /// Evidence (controllability and observability only). Like `pbh`, absent when analyze() was
  /// asked not to compute evidence (AnalysisOptions::evidence); also absent beyond 32 states or 32
  /// inputs (outputs), where the Kalman matrix is no rank test in double precision (its blocks
  /// A^k B grow or decay as the powers of A's spectrum) and its SVD alone would take minutes.
  std::optional<RankTest> kalman;
  /// Evidence: there from the functions below up to 64 states (beyond, its SVD at every
  /// eigenvalue, O(n^4) in all, would cost seconds to minutes).
  std::optional<RankTest> pbh;
  /// true if the evidence says the same as the verdict (it can differ near the tolerance, or for
  /// larger n, where the Kalman matrix is ill-conditioned); true when no evidence was computed
  bool tests_agree() const;
};

/// Controllable: the controllability staircase of the balanced (A, B) reaches all n states.
Structure controllability(const StateSpace& sys, const Tolerances& tol = {});
/// Observable: the same on the dual (A^T, C^T).
Structure observability(const StateSpace& sys, const Tolerances& tol = {});
/// Stabilizable: every mode the staircase finds uncontrollable is asymptotically stable, and none
/// is an eigenvalue that stability() puts on the boundary (the model's own, with its uncertainty).
Structure stabilizability(const StateSpace& sys, const Tolerances& tol = {});
/// Detectable: every unobservable mode is asymptotically stable.
Structure detectability(const StateSpace& sys, const Tolerances& tol = {});

/// The orthogonal controllability staircase of (A, B) as given (balance the model first, as the
/// functions above do): Q^T A Q = [Ac A12; 0 Au], Q^T B = [Bc; 0] with (Ac, Bc) controllable of
/// size `controllable`. Each step compresses the block that A maps the directions reached so far
/// into (B itself at the first step) by an SVD of its non-zero rows only (exact zero rows are
/// permuted, never mixed), and takes a singular value as zero when it is at most Tolerances::rank
/// times the norm of that block and the rest of A (of B itself at the first step), or below the
/// rounding floor 16 n eps |[A B]|_F. A block below sqrt(eps) |[A B]|_F is also zero when the
/// modes it reaches are uncontrollable to rounding: the smallest singular value of
/// [A - mu I, B] comes to at most that floor at a mu near each of their eigenvalues (Newton's
/// method on it, from the eigenvalue), and c of them within rounding of each other have c
/// singular values at that floor (docs/transfer-functions.md). The rounding of the steps before
/// can make such a block, where one of them was weak.
struct ControllabilityStaircase {
  Eigen::MatrixXd Q;                 ///< orthogonal n x n
  Eigen::Index controllable = 0;     ///< dimension of the controllable subspace
  std::vector<Eigen::Index> blocks;  ///< the staircase's block sizes (controllability indices' conjugate)
};
ControllabilityStaircase controllability_staircase(const Eigen::Ref<const Eigen::MatrixXd>& A,
                                                   const Eigen::Ref<const Eigen::MatrixXd>& B,
                                                   const Tolerances& tol = {});

/// A minimal realisation with the modes removed to get it.
struct MinimalRealization {
  StateSpace system;                ///< controllable and observable, the same transfer matrix
  Eigen::VectorXcd uncontrollable;  ///< eigenvalues of the removed uncontrollable part
  Eigen::VectorXcd unobservable;    ///< eigenvalues of the removed unobservable part (of the controllable part)
};

/// Removes the uncontrollable, then the unobservable modes with the staircases of the balanced
/// model. The transfer matrix is unchanged.
MinimalRealization minimal_realization(const StateSpace& sys, const Tolerances& tol = {});

}  // namespace plantkit
