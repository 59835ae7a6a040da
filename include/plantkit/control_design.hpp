#pragma once
/// @file
/// Controller and estimator design on the linear model: LQR gains (continuous and discrete),
/// Kalman estimator gains (continuous and discrete, process noise through G, with cross
/// covariance), and pole placement (exact for one input, robust for several: Kautsky, Nichols and
/// Van Dooren). All on the solvers of matrix_equations.hpp; every failure is a ControlError.
/// Compiled (src/control_design.cpp).

#include <complex>
#include <vector>

#include <Eigen/Core>

#include "plantkit/linear_model.hpp"
#include "plantkit/matrix_equations.hpp"
#include "plantkit/stability.hpp"

namespace plantkit {

/// A linear-quadratic regulator u = -K dx.
struct LqrResult {
  Eigen::MatrixXd K;  ///< nu x nx
  Eigen::MatrixXd S;  ///< the cost matrix: the Riccati solution, V(dx) = dx' S dx
  Eigen::VectorXcd closed_loop_eigenvalues;  ///< of A - B K, sorted by decreasing real part
  Stability closed_loop_stability = Stability::asymptotically_stable;  ///< continuous: stability(A - B K)
  double residual = 0.0;  ///< relative residual of the Riccati equation
};

/// Minimises the integral of dx'Q dx + du'R du + 2 dx'N du for x' = A x + B u (the model's A, B;
/// a LinearModel converts): K = R^-1 (B'S + N'). N empty = zero.
/// @throws ControlError as care(), and not_positive_semidefinite if [Q N; N' R] is not (a cost
///         that can be negative is no minimisation; care() itself solves such equations);
///         wrong_time_domain for a discrete model (use dlqr).
LqrResult lqr(const StateSpace& sys, const Eigen::Ref<const Eigen::MatrixXd>& Q, const Eigen::Ref<const Eigen::MatrixXd>& R,
              const Eigen::Ref<const Eigen::MatrixXd>& N = Eigen::MatrixXd());

/// The discrete LQR of x[k+1] = A x[k] + B u[k], minimising the sum of x'Q x + u'R u + 2 x'N u:
/// K = (R + B'S B)^-1 (B'S A + N'). closed_loop_stability is asymptotically_stable (the
/// closed loop is inside the unit circle, or the call throws). @throws ControlError as dare(),
/// and not_positive_semidefinite if [Q N; N' R] is not (as lqr).
LqrResult dlqr(const Eigen::Ref<const Eigen::MatrixXd>& A, const Eigen::Ref<const Eigen::MatrixXd>& B,
               const Eigen::Ref<const Eigen::MatrixXd>& Q, const Eigen::Ref<const Eigen::MatrixXd>& R,
               const Eigen::Ref<const Eigen::MatrixXd>& N = Eigen::MatrixXd());

/// dlqr of a discrete model (c2d's output). @throws ControlError as dare(); wrong_time_domain for
/// a continuous model (use lqr, or c2d first).
LqrResult dlqr(const StateSpace& sys, const Eigen::Ref<const Eigen::MatrixXd>& Q, const Eigen::Ref<const Eigen::MatrixXd>& R,
               const Eigen::Ref<const Eigen::MatrixXd>& N = Eigen::MatrixXd());

/// A Kalman estimator x^' = A x^ + B u + L (y - C x^ - D u).
struct EstimatorResult {
  Eigen::MatrixXd L;  ///< nx x ny
  Eigen::MatrixXd P;  ///< steady-state error covariance
  Eigen::VectorXcd estimator_eigenvalues;  ///< of A - L C, sorted
  double residual = 0.0;  ///< relative residual of the (dual) Riccati equation
};

/// Continuous Kalman-Bucy filter of x' = A x + B u + G w, y = C x + D u + v with
/// E[w w'] = Qn, E[v v'] = Rn, E[w v'] = Nn (white): L = (P C' + G Nn) Rn^-1, P the stabilising
/// solution of the dual Riccati equation (A', C', G Qn G', Rn, G Nn). G empty = identity.
/// @throws ControlError as care(), the pair named being (C, A) (not_stabilizable means not
///         detectable); wrong_time_domain for a discrete model (use dlqe).
EstimatorResult lqe(const StateSpace& sys, const Eigen::Ref<const Eigen::MatrixXd>& G,
                    const Eigen::Ref<const Eigen::MatrixXd>& Qn, const Eigen::Ref<const Eigen::MatrixXd>& Rn,
                    const Eigen::Ref<const Eigen::MatrixXd>& Nn = Eigen::MatrixXd());

/// Discrete steady-state Kalman predictor of x[k+1] = A x[k] + B u[k] + G w[k], y[k] = C x[k] + v[k]:
/// x^[k+1] = A x^[k] + B u[k] + L (y[k] - C x^[k]), L = (A P C' + G Nn) (C P C' + Rn)^-1, P the
/// stabilising solution of the dual DARE. @throws ControlError as dare().
EstimatorResult dlqe(const Eigen::Ref<const Eigen::MatrixXd>& A, const Eigen::Ref<const Eigen::MatrixXd>& C,
                     const Eigen::Ref<const Eigen::MatrixXd>& G, const Eigen::Ref<const Eigen::MatrixXd>& Qn,
                     const Eigen::Ref<const Eigen::MatrixXd>& Rn, const Eigen::Ref<const Eigen::MatrixXd>& Nn = Eigen::MatrixXd());

/// dlqe of a discrete model's A and C. @throws as dlqe(); wrong_time_domain for a continuous model.
EstimatorResult dlqe(const StateSpace& sys, const Eigen::Ref<const Eigen::MatrixXd>& G,
                     const Eigen::Ref<const Eigen::MatrixXd>& Qn, const Eigen::Ref<const Eigen::MatrixXd>& Rn,
                     const Eigen::Ref<const Eigen::MatrixXd>& Nn = Eigen::MatrixXd());

/// A placement u = -K dx.
struct PlacementResult {
  Eigen::MatrixXd K;  ///< nu x nx
  Eigen::VectorXcd requested;  ///< the poles asked for, sorted
  Eigen::VectorXcd achieved;   ///< eigenvalues of A - B K, sorted
  /// 2-norm condition number of the closed-loop eigenvector matrix (unit columns, in the balanced
  /// units the placement works in): the sensitivity of the placed poles; an achieved pole is within about n eps |A| times this of
  /// the requested one.
  double eigenvector_condition = 1.0;
  double max_error = 0.0;  ///< max over the poles of |achieved - requested| (matched in sorted order)
  int iterations = 0;      ///< sweeps of the robust method (0 for one input)
};

/// Places the eigenvalues of A - B K at `poles` (one per state). One input: the unique gain, for
/// repeated poles too (a Jordan block, from Ackermann's formula in the staircase coordinates;
/// eigenvector_condition is then that of the computed eigenvectors, at most 1/eps). Several: the
/// Kautsky-Nichols-Van Dooren method 0, which chooses the closed-loop eigenvectors to make them
/// as well conditioned as it can. The model is balanced first (powers of 2), so that units do
/// not change K beyond rounding. Modes the inputs cannot move must be among the poles: they stay,
/// the others are placed on the controllable part of the staircase form, and K vanishes on the
/// orthogonal complement of the controllable subspace (where any gain would do).
/// @throws ControlError: mis_sized (not n poles), invalid_poles (not finite, or not closed under
///         conjugation), multiplicity_above_rank (inputs in two or more directions, rank B >= 2,
///         and a pole repeated more than rank B times; with rank B = 1 the one direction's
///         Jordan block places it),
///         uncontrollable_mode (a mode the inputs cannot move is not among the poles),
///         placement_failed (the result misses the poles by more than the conditioning allows,
///         or by more than a tenth of the largest requested pole or |A|, in balanced units).
PlacementResult place(const StateSpace& sys, const std::vector<std::complex<double>>& poles);

}  // namespace plantkit
