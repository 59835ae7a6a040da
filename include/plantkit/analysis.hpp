#pragma once
/// @file
/// Analysis of a linear model: eigenvalues, characteristic polynomial and stability.
/// Compiled (src/analysis.cpp); works on any real square matrix, fixed-size or dynamic.

#include <algorithm>
#include <complex>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Eigenvalues>

#include "plantkit/linearize.hpp"
#include "plantkit/linear_model.hpp"
#include "plantkit/structure.hpp"
#include "plantkit/transfer_function.hpp"

namespace plantkit {

/// Eigenvalues of the square real matrix A, sorted by decreasing real part, then by
/// increasing imaginary part (complex pairs appear as a - bi, a + bi).
/// @throws std::invalid_argument if A is not square or has a non-finite entry.
/// @throws std::runtime_error if the QR iteration did not converge.
Eigen::VectorXcd eigenvalues(const Eigen::Ref<const Eigen::MatrixXd>& A);

/// The same for a fixed-size matrix (a LinearModel's A), without heap allocation.
template <int N>
  requires(N > 0)
Eigen::Matrix<std::complex<double>, N, 1> eigenvalues(const Eigen::Matrix<double, N, N>& A) {
  if (!A.allFinite()) throw std::invalid_argument("eigenvalues: A has a non-finite entry");
  const Eigen::EigenSolver<Eigen::Matrix<double, N, N>> es(A, /*computeEigenvectors=*/false);
  if (es.info() != Eigen::Success) throw std::runtime_error("eigenvalues: the QR iteration did not converge");
  Eigen::Matrix<std::complex<double>, N, 1> ev = es.eigenvalues();
  std::sort(ev.data(), ev.data() + N, [](std::complex<double> a, std::complex<double> b) {
    return a.real() != b.real() ? a.real() > b.real() : a.imag() < b.imag();
  });
  return ev;
}

/// Coefficients of det(sI - A), highest power first, monic (size n + 1). Built from the
/// eigenvalues (as numpy.poly does), so the roots are accurate even where the coefficients are not.
Eigen::VectorXd characteristic_polynomial(const Eigen::Ref<const Eigen::MatrixXd>& A);

/// The three-way Lyapunov verdict on x' = A x.
enum class Stability {
  asymptotically_stable,  ///< every eigenvalue has Re < -tol
  marginally_stable,      ///< none has Re > tol; those with |Re| <= tol are semisimple
  unstable,               ///< some Re > tol, or an eigenvalue on the axis is not semisimple
};

/// "asymptotically_stable", "marginally_stable" or "unstable" (the JSON spelling).
std::string_view to_string(Stability s);

/// Tolerance of stability().
struct StabilityOptions {
  /// An eigenvalue with |Re| <= tolerance * max(1, |A|_F) is on the imaginary axis. Eigenvalues
  /// on the axis closer than that are one cluster, whose geometric multiplicity is n minus the
  /// numerical rank of (A - lambda I), singular values <= the same bound counting as zero.
  /// The default is well above the sqrt(eps)|A| by which rounding splits a 2x2 Jordan block.
  double tolerance = 1e-6;
};

/// One eigenvalue (or cluster of numerically equal eigenvalues) on the imaginary axis.
struct AxisEigenvalue {
  std::complex<double> value;  ///< mean of the cluster
  int algebraic;               ///< algebraic multiplicity (size of the cluster)
  int geometric;               ///< geometric multiplicity, n - rank(A - value I)
  bool semisimple() const { return algebraic == geometric; }
};

/// The stability verdict with its evidence.
struct StabilityReport {
  Stability verdict;
  Eigen::VectorXcd eigenvalues;                     ///< as eigenvalues(A)
  double tolerance;                                 ///< the absolute bound used on Re and rank
  std::vector<std::complex<double>> right_half_plane;  ///< eigenvalues with Re > tolerance
  std::vector<AxisEigenvalue> imaginary_axis;       ///< clusters with |Re| <= tolerance
  std::string reason;                               ///< one sentence: why this verdict
};

/// Classifies x' = A x as asymptotically stable, marginally stable or unstable.
/// @throws as eigenvalues().
StabilityReport stability(const Eigen::Ref<const Eigen::MatrixXd>& A, const StabilityOptions& opt = {});

/// Stability of the linear model's A. Meaningful as Lyapunov stability of the operating point
/// only at an equilibrium (model.is_equilibrium()).
template <int NX, int NU, int NY>
StabilityReport stability(const LinearModel<NX, NU, NY>& model, const StabilityOptions& opt = {}) {
  return stability(model.A, opt);
}

/// Options of analyze().
struct AnalysisOptions {
  StabilityOptions stability;
  StructureOptions structure;
};

/// Everything plantkit says about a linear model.
struct Analysis {
  StabilityReport stability;
  Structure controllability, observability, stabilizability, detectability;
  std::vector<TransferFunction> transfer_functions;  ///< every channel, output-major
};

/// Stability, the four structural properties and every minimal transfer function of `sys`.
Analysis analyze(const StateSpace& sys, const AnalysisOptions& opt = {});

}  // namespace plantkit
