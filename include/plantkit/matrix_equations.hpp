#pragma once
/// @file
/// The matrix equations of linear control, on LAPACK: Sylvester and Lyapunov equations by
/// Bartels-Stewart (Schur forms, then a triangular solve), and the continuous and discrete
/// algebraic Riccati equations by the ordered generalized Schur (QZ) method on the extended
/// pencil (Van Dooren; Arnold and Laub), with cross-weighting N and balancing. Every function
/// returns a finite solution with its relative residual, or throws ControlError naming why
/// there is none. Compiled (src/matrix_equations.cpp).

#include <complex>
#include <stdexcept>
#include <string>

#include <Eigen/Core>

namespace plantkit {

/// Why a matrix equation, a gain or a pole placement has no answer.
enum class ControlFailure {
  mis_sized,                ///< a matrix has the wrong shape
  not_finite,               ///< a matrix has an Inf or NaN entry
  not_symmetric,            ///< a weight (Q, R, Qn, Rn) is not symmetric
  not_positive_definite,    ///< R (Rn) is not symmetric positive definite (dare: not semidefinite, or R + B'XB singular for every X)
  not_positive_semidefinite,  ///< [Q N; N' R] is not positive semidefinite
  not_stabilizable,         ///< (A, B) is not stabilizable (for an estimator: (C, A) not detectable)
  mode_on_boundary,         ///< a mode that the weight does not see lies on the imaginary axis (unit circle)
  no_stabilizing_solution,  ///< the stabilising solution does not exist or is lost to rounding
  singular_equation,        ///< the Sylvester/Lyapunov operator is singular (no unique solution)
  invalid_poles,            ///< poles not finite or not closed under conjugation
  multiplicity_above_rank,  ///< a pole repeated more often than rank B
  uncontrollable_mode,      ///< an uncontrollable mode of A is not among the requested poles
  placement_failed,         ///< the placed poles are not the requested ones to working accuracy
  not_stable,               ///< A is not asymptotically stable (lyap_cholesky needs it)
  wrong_time_domain,        ///< a discrete model given to a continuous-time design, or the other way
  infinite_norm,            ///< the norm asked for is infinite (the H2 norm of a continuous model with D != 0)
};

/// "not_stabilizable", ... (the JSON spelling).
const char* to_string(ControlFailure f);

/// The error of the control-design functions: what() is one sentence that names the reason and
/// the offending matrix or mode; reason() tells it to code.
class ControlError : public std::runtime_error {
 public:
  ControlError(ControlFailure reason, const std::string& what) : std::runtime_error(what), reason_(reason) {}
  ControlFailure reason() const { return reason_; }
  /// True when the arguments are at fault (shapes, non-finite entries, weights that are not
  /// symmetric or definite, poles that cannot be asked for), false when the problem is
  /// well-posed but has no solution.
  bool bad_input() const;

 private:
  ControlFailure reason_;
};

/// A solution X with its relative residual: the Frobenius norm of the equation's left-hand side
/// at X divided by the sum of the norms of its terms (about n eps for a backward-stable solution).
struct MatrixEquationSolution {
  Eigen::MatrixXd X;
  double residual = 0.0;
};

/// Solves A X + X B = C (A m x m, B n x n, C m x n) by Bartels-Stewart: real Schur forms of A and
/// B (dgees), then dtrsyl. @throws ControlError (singular_equation) if A and -B share an
/// eigenvalue to working precision.
MatrixEquationSolution sylvester(const Eigen::Ref<const Eigen::MatrixXd>& A, const Eigen::Ref<const Eigen::MatrixXd>& B,
                                 const Eigen::Ref<const Eigen::MatrixXd>& C);

/// A Lyapunov solution with the eigenvalues of A (the evidence for stability: X is positive
/// semidefinite for a positive semidefinite Q exactly when A is stable, or (A, Q) has hidden modes).
struct LyapunovSolution {
  Eigen::MatrixXd X;
  double residual = 0.0;
  Eigen::VectorXcd eigenvalues;  ///< of A, from its Schur form
};

/// Continuous Lyapunov equation A X + X A' + Q = 0 (MATLAB's lyap(A, Q)), Q symmetric; X is
/// returned exactly symmetric. Bartels-Stewart on the real Schur form of A (dgees, dtrsyl).
/// @throws ControlError: mis_sized, not_finite, not_symmetric (Q), singular_equation (two
///         eigenvalues of A add up to 0 to working precision, e.g. one on the imaginary axis).
LyapunovSolution lyap(const Eigen::Ref<const Eigen::MatrixXd>& A, const Eigen::Ref<const Eigen::MatrixXd>& Q);

/// A Cholesky factor of a Lyapunov solution: X = L L', L lower triangular.
struct LyapunovFactor {
  Eigen::MatrixXd L;
  double residual = 0.0;  ///< relative residual of A X + X A' + B B' = 0 at X = L L'
};

/// The Cholesky factor of the solution of A X + X A' + B B' = 0 for a stable A (a
/// controllability Gramian's square root, as balanced truncation wants), by Hammarling's method:
/// on the complex Schur form A = Q T Q^H, the triangular factor U of Q^H X Q = U U^H is found
/// column by column from the last, without forming X (so that its small eigenvalues keep their
/// relative accuracy), then L from a QR factorisation of (Q U)^H.
/// @throws ControlError: mis_sized, not_finite, not_stable (an eigenvalue of A with Re >= 0).
LyapunovFactor lyap_cholesky(const Eigen::Ref<const Eigen::MatrixXd>& A, const Eigen::Ref<const Eigen::MatrixXd>& B);

/// Discrete Lyapunov (Stein) equation A X A' - X + Q = 0 (MATLAB's dlyap(A, Q)), Q symmetric.
/// Bartels-Stewart on the complex Schur form of A (zgees), one triangular solve per column.
/// @throws ControlError as lyap(); singular_equation when lambda_i conj(lambda_j) = 1.
LyapunovSolution dlyap(const Eigen::Ref<const Eigen::MatrixXd>& A, const Eigen::Ref<const Eigen::MatrixXd>& Q);

/// The stabilising solution of an algebraic Riccati equation with its gain.
struct RiccatiSolution {
  Eigen::MatrixXd X;  ///< symmetric (positive semidefinite when [Q N; N' R] is)
  Eigen::MatrixXd K;  ///< the gain: u = -K x
  double residual = 0.0;  ///< relative residual of the equation at X
  Eigen::VectorXcd closed_loop_eigenvalues;  ///< of A - B K, sorted by decreasing real part
};

/// Continuous algebraic Riccati equation
///     A'X + X A - (X B + N) R^-1 (B'X + N') + Q = 0,   K = R^-1 (B'X + N'),
/// its stabilising solution (A - B K stable). Empty N means zero. The states and inputs are
/// balanced first (powers of 2), then the stable deflating subspace of the extended pencil
/// [A 0 B; -Q -A' -N; N' B' R] - s diag(I, I, 0), compressed to order 2n, is found by balanced QZ
/// with reordering (dggbal, dgges). Q and N may make [Q N; N' R] indefinite (as in MATLAB's icare
/// and SLICOT's SB02OD): the stabilising solution is returned when it exists, and X may then be
/// indefinite (lqr and dlqr, which minimise a cost, refuse such weights).
/// @throws ControlError: mis_sized, not_finite, not_symmetric (Q or R), not_positive_definite (R),
///         not_stabilizable, mode_on_boundary (a generalised eigenvalue within 1e-7 (|lambda| +
///         |A|) of the imaginary axis: with a semidefinite weight, a mode on the axis that
///         Q - N R^-1 N' does not weight), no_stabilizing_solution.
RiccatiSolution care(const Eigen::Ref<const Eigen::MatrixXd>& A, const Eigen::Ref<const Eigen::MatrixXd>& B,
                     const Eigen::Ref<const Eigen::MatrixXd>& Q, const Eigen::Ref<const Eigen::MatrixXd>& R,
                     const Eigen::Ref<const Eigen::MatrixXd>& N = Eigen::MatrixXd());

/// Discrete algebraic Riccati equation
///     A'X A - X - (A'X B + N) (R + B'X B)^-1 (B'X A + N') + Q = 0,   K = (R + B'X B)^-1 (B'X A + N'),
/// its stabilising solution (A - B K inside the unit circle), by QZ on the pencil
/// [A 0 B; -Q I -N; N' 0 R] - z [I 0 0; 0 A' 0; 0 -B' 0]. R may be singular (positive
/// semidefinite, as in scipy's solve_discrete_are and SLICOT's SB02OD: the pencil does not invert
/// it), where R + B'X B is definite at the solution (R = 0: inputs that cost nothing). Errors
/// as care(), the boundary being the unit circle; not_positive_definite when R is not
/// semidefinite, or when a combination of the inputs neither acts nor costs ([B; N; R] of rank
/// below m, so that R + B'X B is singular for every X). dlqr still asks for R > 0.
RiccatiSolution dare(const Eigen::Ref<const Eigen::MatrixXd>& A, const Eigen::Ref<const Eigen::MatrixXd>& B,
                     const Eigen::Ref<const Eigen::MatrixXd>& Q, const Eigen::Ref<const Eigen::MatrixXd>& R,
                     const Eigen::Ref<const Eigen::MatrixXd>& N = Eigen::MatrixXd());

}  // namespace plantkit
