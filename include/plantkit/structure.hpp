#pragma once
/// @file
/// Structure of a linear model: controllability, observability, stabilizability, detectability,
/// and the orthogonal staircase (Kalman) decomposition behind the minimal transfer functions.

#include <complex>
#include <optional>
#include <string>

#include <Eigen/Core>

#include "plantkit/linear_model.hpp"

namespace plantkit {

/// Tolerances of the structure tests. All are relative, so that they do not depend on units.
struct StructureOptions {
  /// Rank threshold. Kalman test: a singular value of the Kalman matrix of (A / a, B) counts as
  /// zero below rank_tolerance * (its largest), a = max(1, |A|_F) (dividing A by a scalar does not
  /// change the controllable subspace but evens out the blocks B, AB, A^2 B, ...). PBH test and
  /// staircase: a singular value counts as zero below rank_tolerance * max(1, |A|_F, |B|_F).
  double rank_tolerance = 1e-8;
  /// Eigenvalues closer than cluster_tolerance * max(1, |A|_F) are one eigenvalue for the PBH test
  /// (their mean is tested), so that rounding's sqrt(eps) split of a Jordan block does not hide an
  /// uncontrollable mode. Also the bound on Re for stabilizability/detectability's "Re >= 0".
  double cluster_tolerance = 1e-6;
};

/// The result of one rank test.
struct RankTest {
  std::string method;  ///< "Kalman rank of [B AB ... A^(n-1) B]" or "PBH: rank [A - lambda I, B] = n at ..."
  bool passed = true;
  double tolerance = 0.0;  ///< the relative threshold applied (see StructureOptions)
  int rank = 0;            ///< numerical rank found (Kalman), or the smallest over the eigenvalues (PBH)
  int required = 0;        ///< the rank needed: n
  /// Kalman: smallest / largest singular value of the scaled Kalman matrix. PBH: the smallest,
  /// over the eigenvalues tested, of the n-th singular value of [A - lambda I, B] divided by
  /// max(1, |A|_F, |B|_F). NaN-free: 1 when there is nothing to test.
  double smallest_singular_value = 1.0;
  std::optional<std::complex<double>> weakest_mode;  ///< PBH: the eigenvalue where that minimum occurs
};

/// A structural property with the tests that decided it.
struct Structure {
  bool holds = true;               ///< the verdict: the PBH test's (per mode, well conditioned)
  std::optional<RankTest> kalman;  ///< the Kalman rank test (controllability/observability only)
  RankTest pbh;                    ///< the Popov-Belevitch-Hautus test
  /// true if the Kalman and PBH tests agree (they can disagree only near the tolerance, or for
  /// larger n, where the Kalman matrix is ill-conditioned)
  bool tests_agree() const { return !kalman || kalman->passed == pbh.passed; }
};

/// Controllable: rank [B AB ... A^(n-1) B] = n, and rank [A - lambda I, B] = n at every eigenvalue.
Structure controllability(const StateSpace& sys, const StructureOptions& opt = {});
/// Observable: the dual test on (A^T, C^T).
Structure observability(const StateSpace& sys, const StructureOptions& opt = {});
/// Stabilizable: rank [A - lambda I, B] = n at every eigenvalue with Re >= 0 (PBH only).
Structure stabilizability(const StateSpace& sys, const StructureOptions& opt = {});
/// Detectable: rank [A - lambda I; C] = n at every eigenvalue with Re >= 0 (PBH only).
Structure detectability(const StateSpace& sys, const StructureOptions& opt = {});

/// The orthogonal controllability staircase: Q^T A Q = [Ac A12; 0 Au], Q^T B = [Bc; 0], with
/// (Ac, Bc) controllable of size `controllable` (SVD rank decisions with rank_tolerance).
struct ControllabilityStaircase {
  Eigen::MatrixXd Q;         ///< orthogonal n x n
  Eigen::Index controllable; ///< dimension of the controllable subspace
};
ControllabilityStaircase controllability_staircase(const Eigen::Ref<const Eigen::MatrixXd>& A,
                                                   const Eigen::Ref<const Eigen::MatrixXd>& B,
                                                   const StructureOptions& opt = {});

/// A minimal realisation with the modes removed to get it.
struct MinimalRealization {
  StateSpace system;             ///< controllable and observable
  Eigen::VectorXcd uncontrollable;  ///< eigenvalues of the removed uncontrollable part
  Eigen::VectorXcd unobservable;    ///< eigenvalues of the removed unobservable part (of the controllable part)
};

/// Removes the uncontrollable, then the unobservable modes with orthogonal staircases.
/// The transfer matrix is unchanged.
MinimalRealization minimal_realization(const StateSpace& sys, const StructureOptions& opt = {});

}  // namespace plantkit
