#include "plantkit/structure.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>

#include "eigen_clusters.hpp"
#include "plantkit/analysis.hpp"

namespace plantkit {
namespace {

using Eigen::Index;
using Eigen::MatrixXd;

double scale_of(const MatrixXd& A, const MatrixXd& B) {
  return std::max({1.0, A.norm(), B.norm()});
}

// Kalman rank test of (A, B): rank [B, aB, a^2 B, ...] with a = A / max(1, |A|_F).
RankTest kalman_test(const MatrixXd& A, const MatrixXd& B, const StructureOptions& opt) {
  const Index n = A.rows(), m = B.cols();
  RankTest t;
  t.method = "Kalman rank of [B AB ... A^(n-1) B]";
  t.tolerance = opt.rank_tolerance;
  t.required = static_cast<int>(n);
  if (n == 0) return t;
  const MatrixXd As = A / std::max(1.0, A.norm());
  MatrixXd K(n, n * m);
  MatrixXd block = B;
  for (Index k = 0; k < n; ++k) {
    K.middleCols(k * m, m) = block;
    block = As * block;
  }
  const Eigen::VectorXd sv = Eigen::JacobiSVD<MatrixXd>(K).singularValues();
  const double top = sv.size() ? sv(0) : 0.0;
  t.rank = top > 0 ? static_cast<int>((sv.array() > opt.rank_tolerance * top).count()) : 0;
  t.smallest_singular_value = top > 0 && sv.size() >= n ? sv(n - 1) / top : 0.0;
  t.passed = t.rank == n;
  return t;
}

// PBH test of (A, B) at the (clustered) eigenvalues of A that `select` picks.
template <class Select>
RankTest pbh_test(const MatrixXd& A, const MatrixXd& B, const StructureOptions& opt, Select select,
                  const char* method) {
  const Index n = A.rows(), m = B.cols();
  RankTest t;
  t.method = method;
  t.tolerance = opt.rank_tolerance;
  t.required = static_cast<int>(n);
  t.rank = static_cast<int>(n);
  if (n == 0) return t;
  const double scale = scale_of(A, B);
  const double cluster_tol = opt.cluster_tolerance * std::max(1.0, A.norm());
  for (const auto& c : detail::cluster_eigenvalues(detail::to_vector(eigenvalues(A)), cluster_tol)) {
    if (!select(c.mean, cluster_tol)) continue;
    Eigen::MatrixXcd M(n, n + m);
    M.leftCols(n) = A.cast<std::complex<double>>() - c.mean * Eigen::MatrixXcd::Identity(n, n);
    M.rightCols(m) = B.cast<std::complex<double>>();
    const Eigen::VectorXd sv = Eigen::JacobiSVD<Eigen::MatrixXcd>(M).singularValues();
    const double smallest = sv(n - 1) / scale;
    const int rank = static_cast<int>((sv.array() > opt.rank_tolerance * scale).count());
    if (smallest < t.smallest_singular_value) {
      t.smallest_singular_value = smallest;
      t.weakest_mode = c.mean;
    }
    t.rank = std::min(t.rank, rank);
  }
  t.passed = t.rank == n;
  return t;
}

void check_options(const StructureOptions& opt) {
  if (!(opt.rank_tolerance > 0 && opt.rank_tolerance < 1) || !(opt.cluster_tolerance > 0)) {
    throw std::invalid_argument("StructureOptions: rank_tolerance must be in (0, 1) and cluster_tolerance > 0");
  }
}

Structure full_test(const MatrixXd& A, const MatrixXd& B, const StructureOptions& opt, const char* pbh_method) {
  check_options(opt);
  Structure s;
  s.kalman = kalman_test(A, B, opt);
  s.pbh = pbh_test(A, B, opt, [](std::complex<double>, double) { return true; }, pbh_method);
  s.holds = s.pbh.passed;
  return s;
}

Structure unstable_modes_test(const MatrixXd& A, const MatrixXd& B, const StructureOptions& opt,
                              const char* pbh_method) {
  check_options(opt);
  Structure s;
  s.pbh = pbh_test(A, B, opt, [](std::complex<double> l, double tol) { return l.real() >= -tol; }, pbh_method);
  s.holds = s.pbh.passed;
  return s;
}

}  // namespace

Structure controllability(const StateSpace& sys, const StructureOptions& opt) {
  return full_test(sys.A(), sys.B(), opt, "PBH: rank [A - lambda I, B] = n at every eigenvalue");
}

Structure observability(const StateSpace& sys, const StructureOptions& opt) {
  Structure s = full_test(sys.A().transpose(), sys.C().transpose(), opt,
                          "PBH: rank [A - lambda I; C] = n at every eigenvalue");
  s.kalman->method = "Kalman rank of [C; CA; ...; CA^(n-1)]";
  return s;
}

Structure stabilizability(const StateSpace& sys, const StructureOptions& opt) {
  return unstable_modes_test(sys.A(), sys.B(), opt, "PBH: rank [A - lambda I, B] = n at every eigenvalue with Re >= 0");
}

Structure detectability(const StateSpace& sys, const StructureOptions& opt) {
  return unstable_modes_test(sys.A().transpose(), sys.C().transpose(), opt,
                             "PBH: rank [A - lambda I; C] = n at every eigenvalue with Re >= 0");
}

ControllabilityStaircase controllability_staircase(const Eigen::Ref<const MatrixXd>& A,
                                                   const Eigen::Ref<const MatrixXd>& B,
                                                   const StructureOptions& opt) {
  check_options(opt);
  const Index n = A.rows();
  if (A.cols() != n || B.rows() != n) {
    throw std::invalid_argument("controllability_staircase: A must be square and B have as many rows");
  }
  const double tol = opt.rank_tolerance * scale_of(A, B);
  MatrixXd At = A;
  MatrixXd Q = MatrixXd::Identity(n, n);
  MatrixXd Bk = B;  // the block to compress, in rows k.. of the current coordinates
  Index k = 0;
  while (k < n && Bk.cols() > 0) {
    Eigen::JacobiSVD<MatrixXd> svd(Bk, Eigen::ComputeFullU);
    const Index rho = (svd.singularValues().array() > tol).count();
    if (rho == 0) break;
    const MatrixXd U = svd.matrixU();  // (n - k) x (n - k), orthogonal
    At.bottomRows(n - k) = U.transpose() * At.bottomRows(n - k);
    At.rightCols(n - k) = At.rightCols(n - k) * U;
    Q.rightCols(n - k) = Q.rightCols(n - k) * U;
    // The next block to compress maps the new controllable directions into the rest.
    Bk = At.block(k + rho, k, n - k - rho, rho);
    k += rho;
  }
  return {Q, k};
}

MinimalRealization minimal_realization(const StateSpace& sys, const StructureOptions& opt) {
  const auto empty = Eigen::VectorXcd(0);
  // Controllable part: Q^T A Q = [Ac *; 0 Au].
  const ControllabilityStaircase c = controllability_staircase(sys.A(), sys.B(), opt);
  const Index nc = c.controllable, n = sys.nx();
  // When nothing is removed the original coordinates are kept, so that exact zeros survive.
  const MatrixXd Qc = nc < n ? MatrixXd(c.Q.leftCols(nc)) : MatrixXd::Identity(n, n);
  const MatrixXd At = c.Q.transpose() * sys.A() * c.Q;
  const Eigen::VectorXcd uncontrollable = nc < n ? eigenvalues(At.bottomRightCorner(n - nc, n - nc)) : empty;
  const MatrixXd Ac = nc < n ? MatrixXd(At.topLeftCorner(nc, nc)) : sys.A();
  const MatrixXd Bc = Qc.transpose() * sys.B(), Cc = sys.C() * Qc;
  // Observable part of that: the controllable subspace of the dual (Ac^T, Cc^T).
  const ControllabilityStaircase o = controllability_staircase(Ac.transpose(), Cc.transpose(), opt);
  const Index no = o.controllable;
  if (no == nc) return {StateSpace(Ac, Bc, Cc, sys.D()), uncontrollable, empty};
  const MatrixXd Qo = o.Q.leftCols(no);
  const MatrixXd Ao = o.Q.transpose() * Ac * o.Q;
  const Eigen::VectorXcd unobservable = eigenvalues(Ao.bottomRightCorner(nc - no, nc - no));
  return {StateSpace(Ao.topLeftCorner(no, no), Qo.transpose() * Bc, Cc * Qo, sys.D()), uncontrollable,
          unobservable};
}

}  // namespace plantkit
