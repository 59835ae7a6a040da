#include "plantkit/zeros.hpp"

#include <algorithm>
#include <stdexcept>

#include <Eigen/LU>

#include "numeric.hpp"
#include "plantkit/balance.hpp"
#include "plantkit/eigenvalues.hpp"
#include "staircase.hpp"
#include "zeros.hpp"

namespace plantkit {

using Eigen::Index;
using Eigen::MatrixXd;

namespace detail {

double rounding_floor(const MatrixXd& A, const MatrixXd& B, const MatrixXd& C, const MatrixXd& D) {
  MatrixXd S(A.rows() + C.rows(), A.cols() + B.cols());
  S << A, B, C, D;
  return 16.0 * static_cast<double>(std::max<Index>(1, A.rows())) * eps * S.stableNorm();
}

Reduced reduce(MatrixXd A, MatrixXd B, MatrixXd C, MatrixXd D, const Tolerances& tol, double noise) {
  double gain = 1.0;
  while (C.rows() > 0) {
    const Index n = A.rows(), m = B.cols(), p = C.rows();
    MatrixXd CD(p, n + m);
    CD << C, D;
    const double scale = CD.stableNorm();
    if (scale == 0.0) {  // outputs identically zero: no constraint at all
      C.resize(0, n);
      D.resize(0, m);
      break;
    }
    const double threshold = std::max(tol.rank * scale, noise);
    // Compress the feedthrough rows: U^T D = [D1; 0].
    const Compression cd = compress_rows(D, threshold);
    const Index sigma = cd.rank;
    MatrixXd Cu = cd.U.transpose() * C, Du = cd.U.transpose() * D;
    Du.bottomRows(p - sigma).setZero();
    if (sigma == p) {
      C = std::move(Cu);
      D = std::move(Du);
      break;
    }
    if (n == 0) {  // the rows without feedthrough are zero (and Cu has no columns to take a block of)
      C = Cu.topRows(sigma);
      D = Du.topRows(sigma);
      break;
    }
    const MatrixXd C2 = Cu.bottomRows(p - sigma);
    C = Cu.topRows(sigma);
    D = Du.topRows(sigma);
    // Compress the columns of the rows without feedthrough: C2 V = [0, C22], C22 of full column rank.
    const Compression cc = compress_rows(C2.transpose(), threshold);
    const Index tau = cc.rank;
    if (tau == 0) break;  // those rows are zero: dropped
    MatrixXd V(n, n);
    V << cc.U.rightCols(n - tau), cc.U.leftCols(tau);
    if (p - sigma == 1 && tau == 1) gain *= (C2 * V.col(n - 1))(0, 0);
    // At a zero the tau states that C22 sees vanish, and so does their derivative: its rows
    // [A21 B2] are new output rows, whose feedthrough B2 the next step examines.
    const MatrixXd At = V.transpose() * A * V, Bt = V.transpose() * B, C1 = C * V;
    const Index n1 = n - tau;
    MatrixXd Cn(sigma + tau, n1), Dn(sigma + tau, m);
    if (n1 > 0) Cn << C1.leftCols(n1), At.bottomLeftCorner(tau, n1);  // (no block of an empty matrix)
    if (m > 0) Dn << D, Bt.bottomRows(tau);
    A = At.topLeftCorner(n1, n1);
    B = Bt.topRows(n1);
    C = std::move(Cn);
    D = std::move(Dn);
  }
  return {std::move(A), std::move(B), std::move(C), std::move(D), gain};
}

Reduced reduce_both(const MatrixXd& A, const MatrixXd& B, const MatrixXd& C, const MatrixXd& D, const Tolerances& tol) {
  const double noise = rounding_floor(A, B, C, D);
  Reduced r = reduce(A, B, C, D, tol, noise);
  // The dual pass on (A^T, C^T, B^T, D^T) gives D full column rank as well; it keeps the row rank.
  Reduced d = reduce(r.A.transpose(), r.C.transpose(), r.B.transpose(), r.D.transpose(), tol, noise);
  if (d.D.rows() != d.D.cols()) {  // the passes took different rank decisions: found by fuzzing, entries 1e-310..1e245
    throw std::domain_error("zeros: the normal rank of the system pencil cannot be decided in double precision (the "
                            "row and column reductions disagree); the entries span too many orders of magnitude");
  }
  return {d.A.transpose(), d.C.transpose(), d.B.transpose(), d.D.transpose(), r.gain * d.gain};
}

Eigen::VectorXcd reduced_zeros(const Reduced& r) {
  if (r.A.rows() == 0) return {};
  if (r.D.size() == 0) return eigenvalues(r.A);
  const MatrixXd Z = r.A - r.B * Eigen::FullPivLU<MatrixXd>(r.D).solve(r.C);
  return eigenvalues(Z);
}

}  // namespace detail

SystemZeros zeros(const StateSpace& sys, const Tolerances& tol) {
  validate(tol);
  const BalancedSystem b = balance(sys);
  const MatrixXd &A = b.system.A(), &B = b.system.B(), &C = b.system.C(), &D = b.system.D();
  const int e = b.scaling.frequency_exponent;
  SystemZeros z;
  const detail::Reduced r = detail::reduce_both(A, B, C, D, tol);
  z.invariant = detail::unscaled(detail::reduced_zeros(r), e, "zeros: a zero");
  z.normal_rank = static_cast<int>(r.D.rows());
  z.singular = z.normal_rank < std::min(sys.ny(), sys.nu());
  const detail::Minimal m = detail::minimal(A, B, C, D, tol);
  z.transmission = detail::unscaled(detail::reduced_zeros(detail::reduce_both(m.A, m.B, m.C, m.D, tol)), e, "zeros: a zero");
  const Index n = A.rows();
  const detail::Staircase c = detail::staircase(A, B, tol);
  if (c.order < n) {
    z.input_decoupling = detail::unscaled(eigenvalues(c.At.bottomRightCorner(n - c.order, n - c.order)), e, "zeros: a zero");
  }
  const detail::Staircase o = detail::staircase(A.transpose(), C.transpose(), tol);
  if (o.order < n) {
    z.output_decoupling = detail::unscaled(eigenvalues(o.At.bottomRightCorner(n - o.order, n - o.order)), e, "zeros: a zero");
  }
  return z;
}

Eigen::VectorXcd invariant_zeros(const StateSpace& sys, const Tolerances& tol) { return zeros(sys, tol).invariant; }

}  // namespace plantkit
