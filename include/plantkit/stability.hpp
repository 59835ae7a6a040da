#pragma once
/// @file
/// The three-way Lyapunov verdict on x' = A x, judged eigenvalue by eigenvalue with each one's
/// own uncertainty (so that a slow mode next to a fast one is not taken for a mode on the axis),
/// and the Jordan structure of the eigenvalues on the imaginary axis.

#include <complex>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "plantkit/eigenvalues.hpp"
#include "plantkit/linear_model.hpp"
#include "plantkit/tolerances.hpp"

namespace plantkit {

/// The three-way Lyapunov verdict (for a discrete model: about the unit circle, |z| < 1 stable).
enum class Stability {
  asymptotically_stable,  ///< every eigenvalue has Re < 0 beyond its uncertainty
  marginally_stable,      ///< none has Re > 0; those on the axis (within their uncertainty) are semisimple
  unstable,               ///< some Re > 0 beyond its uncertainty, or an eigenvalue on the axis is defective
};

/// "asymptotically_stable", "marginally_stable" or "unstable" (the JSON spelling).
std::string_view to_string(Stability s);

/// One eigenvalue (a cluster of numerically equal ones) on the imaginary axis.
struct AxisEigenvalue {
  std::complex<double> value;  ///< the cluster's mean, projected on the axis
  int algebraic = 1;           ///< algebraic multiplicity (size of the cluster)
  int geometric = 1;           ///< geometric multiplicity, n - rank(A - value I)
  double uncertainty = 0.0;    ///< the cluster's uncertainty (EigenvalueCluster::uncertainty)
  bool semisimple() const { return algebraic == geometric; }
};

/// The stability verdict with its evidence. For a discrete-time model (`discrete`), the boundary
/// is the unit circle: `right_half_plane` holds the eigenvalues outside it (|z| > 1 beyond their
/// uncertainty) and `imaginary_axis` those on it (value = the cluster's mean projected on the
/// circle).
struct StabilityReport {
  Stability verdict = Stability::asymptotically_stable;
  bool discrete = false;         ///< judged against the unit circle
  Eigen::VectorXcd eigenvalues;  ///< as eigenvalues(A)
  Eigen::VectorXd uncertainty;   ///< per eigenvalue: the radius within which it is uncertain
  std::vector<std::complex<double>> right_half_plane;  ///< eigenvalues (clusters) with Re > their uncertainty
  std::vector<AxisEigenvalue> imaginary_axis;          ///< clusters with |Re| <= their uncertainty
  std::string reason;                                  ///< one sentence: why this verdict
};

/// Classifies x' = A x. A cluster is on the imaginary axis when |Re| of its mean is within the
/// mean's uncertainty; its geometric multiplicity counts the singular values of the balanced
/// A - value I that are at most the cluster's radius plus eigenvalue_margin n eps |A| (the
/// non-zero ones of a Jordan block are of the size of its coupling, the zero ones of the rounding).
/// @throws as spectrum().
StabilityReport stability(const Eigen::Ref<const Eigen::MatrixXd>& A, const Tolerances& tol = {});

/// Classifies x[k+1] = A x[k] about the unit circle, as stability() does about the axis: a
/// cluster is on the circle when ||z| - 1| is within its uncertainty, and is then checked for
/// a Jordan block at |z| = 1.
StabilityReport discrete_stability(const Eigen::Ref<const Eigen::MatrixXd>& A, const Tolerances& tol = {});

/// Stability of a model's A (a LinearModel converts): about the unit circle for a discrete model.
/// Meaningful as Lyapunov stability of the operating point only at an equilibrium
/// (LinearModel::is_equilibrium()).
StabilityReport stability(const StateSpace& sys, const Tolerances& tol = {});

}  // namespace plantkit
