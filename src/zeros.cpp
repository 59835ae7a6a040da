#include "plantkit/zeros.hpp"

#include <algorithm>
#include <stdexcept>
#include <utility>

#include <Eigen/LU>

#include "numeric.hpp"
#include "small_blas.hpp"
#include "small_vector.hpp"
#include "plantkit/balance.hpp"
#include "plantkit/eigenvalues.hpp"
#include "staircase.hpp"
#include "zeros.hpp"

namespace plantkit {

using Eigen::Index;
using Eigen::MatrixXd;

namespace detail {

namespace {
using Work = Eigen::Map<MatrixXd, Eigen::Aligned16>;
}  // namespace

double rounding_floor(const MatrixXd& A, const MatrixXd& B, const MatrixXd& C, const MatrixXd& D) {
  SmallVector<double, 256> store(static_cast<std::size_t>((A.rows() + C.rows()) * (A.cols() + B.cols())));
  Work S(store.begin(), A.rows() + C.rows(), A.cols() + B.cols());
  S << A, B, C, D;
  return 16.0 * static_cast<double>(std::max<Index>(1, A.rows())) * eps * frobenius_norm(S);
}

Reduced reduce(const MatrixXd& A0, const MatrixXd& B0, const MatrixXd& C0, const MatrixXd& D0, const Tolerances& tol,
               double noise) {
  const Index m = B0.cols();
  Index n = A0.rows(), p = C0.rows();
  // Storage for the whole pass, on the stack for small systems: the current system, the next one
  // (each step writes it from the current), and the step's temporaries (the products are
  // src/small_blas.hpp's loops). The order shrinks and the rows never grow, so the first sizes
  // bound every step.
  const Index nn = aligned_size(n * n), nm = aligned_size(n * m), pn = aligned_size(p * n), pm = aligned_size(p * m);
  const Index pp = aligned_size(p * p), cd = aligned_size(p * (n + m));
  SmallVector<double, 1024> store(static_cast<std::size_t>(2 * (nn + nm + pn + pm) + cd + 5 * pn + pm + 5 * nn + nm + 2 * pp));
  double* next_free = store.begin();
  const auto carve = [&](Index size) {
    double* q = next_free;
    next_free += size;
    return q;
  };
  double* cur[4] = {carve(nn), carve(nm), carve(pn), carve(pm)};  // A, B, C, D
  double* nxt[4] = {carve(nn), carve(nm), carve(pn), carve(pm)};
  double* const w_cd = carve(cd);  // [C D]
  double *const w_ud = carve(pp), *const w_udt = carve(pp), *const w_cu = carve(pn), *const w_du = carve(pm);  // U^T [C D] with U^T D = [D1; 0]
  double *const w_c2 = carve(pn), *const w_c2t = carve(pn), *const w_ctop = carve(pn);  // Cu's two parts, C2^T
  double *const w_uc = carve(nn), *const w_v = carve(nn), *const w_vt = carve(nn);  // C2^T's compression, V and V^T
  double *const w_t1 = carve(nn), *const w_at = carve(nn), *const w_bt = carve(nm), *const w_c1 = carve(pn);  // the products
  Work{cur[0], n, n} = A0;
  Work{cur[1], n, m} = B0;
  Work{cur[2], p, n} = C0;
  Work{cur[3], p, m} = D0;
  // The step's last part: C and D become Cu's and Du's first sigma rows (A and B stay).
  const auto keep_rows = [&](const Work& Cu, const Work& Du, Index sigma) {
    Work{nxt[2], sigma, n} = Cu.topRows(sigma);
    Work{nxt[3], sigma, m} = Du.topRows(sigma);
    std::swap(cur[2], nxt[2]);
    std::swap(cur[3], nxt[3]);
    p = sigma;
  };
  double gain = 1.0;
  while (p > 0) {
    const Work A{cur[0], n, n}, B{cur[1], n, m}, C{cur[2], p, n}, D{cur[3], p, m};
    Work CD{w_cd, p, n + m};
    CD << C, D;
    const double scale = frobenius_norm(CD);
    if (scale == 0.0) {  // outputs identically zero: no constraint at all
      p = 0;
      break;
    }
    const double threshold = std::max(tol.rank * scale, noise);
    // Compress the feedthrough rows: U^T D = [D1; 0].
    Work Ud{w_ud, p, p};
    const Index sigma = compress_rows(D, threshold, Ud);
    Work Cu{w_cu, p, n}, Du{w_du, p, m};
    blas::transpose(p, p, w_ud, p, w_udt, p);
    blas::gemm(p, n, p, w_udt, p, C.data(), p, w_cu, p);
    blas::gemm(p, m, p, w_udt, p, D.data(), p, w_du, p);
    Du.bottomRows(p - sigma).setZero();
    // Every row has feedthrough, or there are no states: the rows without feedthrough are zero
    // (and Cu has no columns to take a block of).
    if (sigma == p || n == 0) {
      keep_rows(Cu, Du, sigma);
      break;
    }
    Work C2{w_c2, p - sigma, n}, C2t{w_c2t, n, p - sigma}, Ctop{w_ctop, sigma, n};
    C2 = Cu.bottomRows(p - sigma);
    C2t = C2.transpose();
    Ctop = Cu.topRows(sigma);
    // Compress the columns of the rows without feedthrough: C2 V = [0, C22], C22 of full column rank.
    Work Uc{w_uc, n, n};
    const Index tau = compress_rows(C2t, threshold, Uc);
    if (tau == 0) {  // those rows are zero: dropped
      keep_rows(Cu, Du, sigma);
      break;
    }
    Work V{w_v, n, n};
    V << Uc.rightCols(n - tau), Uc.leftCols(tau);
    if (p - sigma == 1 && tau == 1) gain *= (C2 * V.col(n - 1))(0, 0);
    // At a zero the tau states that C22 sees vanish, and so does their derivative: its rows
    // [A21 B2] are new output rows, whose feedthrough B2 the next step examines.
    Work At{w_at, n, n}, Bt{w_bt, n, m}, C1{w_c1, sigma, n};
    blas::transpose(n, n, w_v, n, w_vt, n);
    blas::gemm(n, n, n, w_vt, n, A.data(), n, w_t1, n);
    blas::gemm(n, n, n, w_t1, n, w_v, n, w_at, n);
    blas::gemm(n, m, n, w_vt, n, B.data(), n, w_bt, n);
    blas::gemm(sigma, n, n, w_ctop, sigma, w_v, n, w_c1, sigma);
    const Index n1 = n - tau, p1 = sigma + tau;
    Work An{nxt[0], n1, n1}, Bn{nxt[1], n1, m}, Cn{nxt[2], p1, n1}, Dn{nxt[3], p1, m};
    if (n1 > 0) Cn << C1.leftCols(n1), At.bottomLeftCorner(tau, n1);  // (no block of an empty matrix)
    if (m > 0) Dn << Du.topRows(sigma), Bt.bottomRows(tau);
    An = At.topLeftCorner(n1, n1);
    Bn = Bt.topRows(n1);
    for (int k = 0; k < 4; ++k) std::swap(cur[k], nxt[k]);
    n = n1;
    p = p1;
  }
  return {MatrixXd(Work{cur[0], n, n}), MatrixXd(Work{cur[1], n, m}), MatrixXd(Work{cur[2], p, n}),
          MatrixXd(Work{cur[3], p, m}), gain};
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
  if (r.D.size() == 1 && r.D(0, 0) != 0.0) {  // one input and one output (every channel of a transfer function): D^-1 C is C / d
    const MatrixXd Z = r.A - r.B * (r.C / r.D(0, 0));
    return eigenvalues(Z);
  }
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
