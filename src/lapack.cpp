#include "lapack.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#define lapack_complex_float std::complex<float>
#define lapack_complex_double std::complex<double>
#include <lapacke.h>

#include "small_vector.hpp"

namespace plantkit::detail {
namespace {

lapack_int to_int(Eigen::Index n) { return static_cast<lapack_int>(n); }

void check(lapack_int info, const char* routine) {
  if (info < 0) throw std::logic_error(std::string(routine) + ": argument " + std::to_string(-info) + " is invalid");
  if (info > 0) throw std::runtime_error(std::string(routine) + ": the QR iteration did not converge");
}

lapack_logical in_left_half_plane(const double* ar, const double* /*ai*/, const double* b) {
  return (*ar < 0.0 && *b > 0.0) || (*ar > 0.0 && *b < 0.0);
}
lapack_logical real_part_negative(const double* wr, const double* /*wi*/) { return *wr < 0.0; }
lapack_logical in_unit_disc(const double* ar, const double* ai, const double* b) {
  return std::hypot(*ar, *ai) < std::abs(*b);
}

}  // namespace

namespace {

// The 2-norm of x[0], x[inc], ... (n < 8 entries) as this machine's dnrm2 computes it (OpenBLAS's
// x86-64 kernel): the squares summed in order in x87 extended precision, its square root rounded
// once to double. (Where long double is another format the norm is as good, not the same bits.)
double short_nrm2(const double* x, Eigen::Index n, Eigen::Index inc) {
  long double s = 0.0L;
  for (Eigen::Index i = 0; i < n; ++i) {
    const long double v = x[i * inc];
    s += v * v;
  }
  return static_cast<double>(std::sqrt(s));
}

// dgebal (JOB = 'S', LAPACK 3.5 and later: 2-norms of the rows and columns, diagonal included) for
// n < 8, step for step: the analysis balances a dozen blocks of order 2 to 4 per call, for which
// LAPACK's call (its argument checks, dlamch, and a BLAS call per norm, maximum and scaling)
// costs ten times the arithmetic. Every scaling is by a power of 2, so the result is dgebal's
// exactly wherever the norms are; tests/eigenvalues_test.cpp compares the two.
void small_dgebal(Eigen::Ref<Eigen::MatrixXd> A, double* scale) {
  const Eigen::Index n = A.rows(), lda = A.outerStride();
  constexpr double radix = 2.0, factor = 0.95;
  constexpr double sfmin1 = std::numeric_limits<double>::min() / std::numeric_limits<double>::epsilon();
  constexpr double sfmax1 = 1.0 / sfmin1, sfmin2 = sfmin1 * radix, sfmax2 = 1.0 / sfmin2;
  for (Eigen::Index i = 0; i < n; ++i) scale[i] = 1.0;
  bool noconv = true;
  while (noconv) {
    noconv = false;
    for (Eigen::Index i = 0; i < n; ++i) {
      double c = short_nrm2(&A(0, i), n, 1), r = short_nrm2(&A(i, 0), n, lda);
      double ca = A.col(i).cwiseAbs().maxCoeff(), ra = A.row(i).cwiseAbs().maxCoeff();
      if (c == 0.0 || r == 0.0) continue;
      double g = r / radix, f = 1.0;
      const double s = c + r;
      while (!(c >= g || std::max({f, c, ca}) >= sfmax2 || std::min({r, g, ra}) <= sfmin2)) {
        // dgebal's own exit for a NaN, which would otherwise scale without end (the callers pass
        // finite matrices: this is the same error LAPACK's INFO = -3 gives).
        if (std::isnan(c + f + ca + r + g + ra)) throw std::logic_error("dgebal: argument 3 is invalid");
        f *= radix, c *= radix, ca *= radix, r /= radix, g /= radix, ra /= radix;
      }
      g = c / radix;
      while (!(g < r || std::max(r, ra) >= sfmax2 || std::min({f, c, g, ca}) <= sfmin2)) {
        f /= radix, c /= radix, g /= radix, ca /= radix, r *= radix, ra *= radix;
      }
      if (c + r >= factor * s) continue;
      if (f < 1.0 && scale[i] < 1.0 && f * scale[i] <= sfmin1) continue;
      if (f > 1.0 && scale[i] > 1.0 && scale[i] >= sfmax1 / f) continue;
      g = 1.0 / f;
      scale[i] *= f;
      noconv = true;
      A.row(i) *= g;
      A.col(i) *= f;
    }
  }
}

// dgebal: the loop above for small matrices; LAPACK's own through its _work entry otherwise
// (the callers' matrices are finite: LAPACKE_dgebal would scan them for NaN once more).
void dgebal_scaling(Eigen::Ref<Eigen::MatrixXd> A, double* scale) {
  const lapack_int n = to_int(A.rows());
  if (n < 8) return small_dgebal(A, scale);
  lapack_int ilo = 0, ihi = 0;
  check(LAPACKE_dgebal_work(LAPACK_COL_MAJOR, 'S', n, A.data(), to_int(A.outerStride()), &ilo, &ihi, scale), "dgebal");
}
}  // namespace

Eigen::VectorXd balance_by_loop(Eigen::MatrixXd& A) {
  Eigen::VectorXd scale = Eigen::VectorXd::Ones(A.rows());
  if (A.rows() > 0) small_dgebal(A, scale.data());
  return scale;
}

Eigen::VectorXd lapack_balance(Eigen::MatrixXd& A) {
  Eigen::VectorXd scale = Eigen::VectorXd::Ones(A.rows());
  if (A.rows() > 0) dgebal_scaling(A, scale.data());
  return scale;
}

void lapack_balance_in_place(Eigen::Ref<Eigen::MatrixXd> A) {
  if (A.rows() == 0) return;
  SmallVector<double, 16> scale(static_cast<std::size_t>(A.rows()), 1.0);
  dgebal_scaling(A, scale.begin());
}

namespace {

extern "C" void dlanv2_(double* a, double* b, double* c, double* d, double* rt1r, double* rt1i, double* rt2r, double* rt2i,
                        double* cs, double* sn);

// lapack_eigen for order 2, which the block decomposition finds for every plant here (a pendulum's
// angle and rate, a motor's current and speed): what dhseqr does for it, without its calls into
// LAPACK's machinery, and T's condition numbers in closed form instead of from dtrevc's
// eigenvectors and dtrsna. dhseqr sends a 2 x 2 to dlahqr, whose first step is its deflation
// test on the one subdiagonal entry (a tiny entry, or Ahues and Kressner's criterion); if that
// splits the matrix, the eigenvalues are the diagonal, else dlanv2 brings it to standard form. Both
// are done here exactly so (dlanv2 is LAPACK's own), so the eigenvalues are LAPACK's bit for bit.
void eigen_of_order_2(const Eigen::Ref<const Eigen::MatrixXd>& A0, LapackEigen& r) {
  double a = A0(0, 0), b = A0(0, 1), c = A0(1, 0), d = A0(1, 1);
  constexpr double ulp = std::numeric_limits<double>::epsilon();                  // dlamch('P')
  constexpr double smlnum = std::numeric_limits<double>::min() * (2.0 / ulp);    // safmin (nh / ulp)
  bool split = std::abs(c) <= smlnum;
  if (!split && std::abs(c) <= ulp * (std::abs(a) + std::abs(d))) {
    const double ab = std::max(std::abs(c), std::abs(b)), ba = std::min(std::abs(c), std::abs(b));
    const double aa = std::max(std::abs(d), std::abs(a - d)), bb = std::min(std::abs(d), std::abs(a - d));
    const double s = aa + ab;
    split = ba * (ab / s) <= std::max(smlnum, ulp * (bb * (aa / s)));
  }
  if (split) {
    c = 0.0;
    r.wr << a, d;
    r.wi << 0.0, 0.0;
  } else {
    double cs = 0.0, sn = 0.0;
    dlanv2_(&a, &b, &c, &d, &r.wr(0), &r.wi(0), &r.wr(1), &r.wi(1), &cs, &sn);
  }
  // T = [a b; c d]. Its reciprocal condition numbers |y^H x| / (|x| |y|) from its right and left
  // eigenvectors x, y, which are short closed forms:
  // - triangular (c = 0): x = e1, y = (1, -b / q) for a, and x = (-b / q, 1), y = e2 for d, with q
  //   the pivot d - a (a - d) of dtrevc's solve, which raises it to smin = max(ulp |lambda|,
  //   smlnum) when it is smaller (dlaln2): both are |q| / |(q, b)|, about ulp |lambda| / |b| for a
  //   defective pair, 1 for a multiple of the identity;
  // - a complex pair in standard form (a = d, b c < 0): x = (b, i w), y = (c, -i w) with
  //   w = sqrt(|b| |c|), so both are 2 sqrt(|b| |c|) / (|b| + |c|).
  if (c == 0.0) {
    const auto rcond = [&](double lambda) {
      const double q = std::max(std::abs(a - d), std::max(ulp * std::abs(lambda), smlnum));
      return q / std::hypot(q, b);
    };
    r.rconde << rcond(a), rcond(d);
  } else {
    const double s = 2.0 * (std::sqrt(std::abs(b)) * std::sqrt(std::abs(c))) / (std::abs(b) + std::abs(c));
    r.rconde << s, s;
  }
}

}  // namespace

// What dgeevx (BALANC = 'N', SENSE = 'E') does, without the parts that only its eigenvectors of A
// need: the Hessenberg form (dgehrd), the Schur form T (dhseqr, no Schur vectors: the iteration
// on T is the same, so the eigenvalues are dgeevx's), T's own left and right eigenvectors (dtrevc)
// and from them the reciprocal condition numbers (dtrsna, which takes the eigenvectors of T or of
// any orthogonal similarity of it). No eigenvectors of A, no Q, no workspace queries for the
// small matrices the analysis mostly sees.
void lapack_eigen(const Eigen::Ref<const Eigen::MatrixXd>& A0, LapackEigen& r) {
  const lapack_int n = to_int(A0.rows());
  r.norm1 = 0.0;
  if (n == 0) return;
  for (Eigen::Index j = 0; j < n; ++j) {  // dlange('1'): the largest column sum, in its order
    double sum = 0.0;
    for (Eigen::Index i = 0; i < n; ++i) sum += std::abs(A0(i, j));
    r.norm1 = std::max(r.norm1, sum);
  }
  if (n == 2) return eigen_of_order_2(A0, r);
  // Workspace: dtrevc's 3n, which also covers dgehrd and dhseqr below their crossovers (dgehrd
  // blocks from 128, dhseqr switches to its multishift code from 75); beyond them, their queries.
  lapack_int lwork = std::max<lapack_int>(1, 3 * n);
  if (n >= 75) {
    // (A query reads no matrix: `none` stands for A and tau.)
    double q1 = 0.0, q2 = 0.0, none = 0.0, z = 0.0;
    check(LAPACKE_dgehrd_work(LAPACK_COL_MAJOR, n, 1, n, &none, n, &none, &q1, -1), "dgehrd");
    check(LAPACKE_dhseqr_work(LAPACK_COL_MAJOR, 'S', 'N', n, 1, n, &none, n, r.wr.data(), r.wi.data(), &z, 1, &q2, -1),
          "dhseqr");
    lwork = std::max({lwork, static_cast<lapack_int>(q1), static_cast<lapack_int>(q2)});
  }
  // One block of storage for tau, the workspace, T's left and right eigenvectors and the copy of A
  // that becomes T: on the stack up to n = 16 (the analysis calls this a dozen times for a small
  // plant).
  const std::size_t nn = static_cast<std::size_t>(n) * static_cast<std::size_t>(n);
  const std::size_t ntau = static_cast<std::size_t>(std::max<lapack_int>(1, n - 1));
  SmallVector<double, 15 + 48 + 3 * 256> store(ntau + static_cast<std::size_t>(lwork) + 3 * nn);
  Eigen::Map<Eigen::MatrixXd> A(store.begin() + ntau + static_cast<std::size_t>(lwork) + 2 * nn, n, n);
  A = A0;  // overwritten: the Hessenberg form, then T
  double* tau = store.begin();
  double* work = tau + ntau;
  double* vl = work + lwork;
  double* vr = vl + nn;
  // A matrix of order 1 or 2 is its own Hessenberg form: dgehrd's one reflector would be of order
  // 1, the identity (tau = 0), and A would come back unchanged (LAPACK's dgehd2 and dlarfg).
  if (n > 2) check(LAPACKE_dgehrd_work(LAPACK_COL_MAJOR, n, 1, n, A.data(), n, tau, work, lwork), "dgehrd");
  double z = 0.0;
  check(LAPACKE_dhseqr_work(LAPACK_COL_MAJOR, 'S', 'N', n, 1, n, A.data(), n, r.wr.data(), r.wi.data(), &z, 1, work, lwork),
        "dhseqr");
  // dhseqr leaves the reflectors of dgehrd below the subdiagonal; dtrevc and dtrsna read T's
  // upper quasi-triangle only.
  lapack_int m = 0;
  check(LAPACKE_dtrevc_work(LAPACK_COL_MAJOR, 'B', 'A', nullptr, n, A.data(), n, vl, n, vr, n, n, &m, work), "dtrevc");
  double sep = 0.0, w = 0.0;
  lapack_int iw = 0;
  check(LAPACKE_dtrsna_work(LAPACK_COL_MAJOR, 'E', 'A', nullptr, n, A.data(), n, vl, n, vr, n,
                            r.rconde.data(), &sep, n, &m, &w, 1, &iw),
        "dtrsna");
}

LapackSchur lapack_schur(Eigen::MatrixXd A) {
  const lapack_int n = to_int(A.rows());
  LapackSchur s;
  s.wr.resize(n);
  s.wi.resize(n);
  if (n > 0) {
    lapack_int sdim = 0;
    double vs = 0.0;
    check(LAPACKE_dgees(LAPACK_COL_MAJOR, 'N', 'N', nullptr, n, A.data(), n, &sdim, s.wr.data(), s.wi.data(), &vs, 1),
          "dgees");
  }
  s.T = std::move(A);
  return s;
}

double lapack_mean_rcond(LapackSchur schur, const std::vector<int>& select) {
  const lapack_int n = to_int(schur.T.rows());
  if (n == 0) return 1.0;
  std::vector<lapack_logical> sel(select.begin(), select.end());
  lapack_int m = 0;
  double s = 1.0, sep = 0.0, q = 0.0;
  // LAPACKE_dtrsen passes no IWORK for JOB = 'E', into which dtrsen writes: call the _work form.
  std::vector<double> work(static_cast<std::size_t>(n) * static_cast<std::size_t>(n) + 1);
  std::vector<lapack_int> iwork(static_cast<std::size_t>(n) * static_cast<std::size_t>(n) + 1);
  check(LAPACKE_dtrsen_work(LAPACK_COL_MAJOR, 'E', 'N', sel.data(), n, schur.T.data(), n, &q, 1, schur.wr.data(),
                            schur.wi.data(), &m, &s, &sep, work.data(), static_cast<lapack_int>(work.size()),
                            iwork.data(), static_cast<lapack_int>(iwork.size())),
        "dtrsen");
  return s;
}

LapackRealSchur lapack_real_schur(Eigen::MatrixXd A) {
  const lapack_int n = to_int(A.rows());
  LapackRealSchur s;
  s.wr.resize(n);
  s.wi.resize(n);
  s.U = Eigen::MatrixXd::Identity(n, n);
  if (n > 0) {
    lapack_int sdim = 0;
    check(LAPACKE_dgees(LAPACK_COL_MAJOR, 'V', 'N', nullptr, n, A.data(), n, &sdim, s.wr.data(), s.wi.data(),
                        s.U.data(), n),
          "dgees");
  }
  s.T = std::move(A);
  return s;
}

LapackComplexSchur lapack_complex_schur(const Eigen::MatrixXd& A) {
  const lapack_int n = to_int(A.rows());
  LapackComplexSchur s;
  s.T = A.cast<std::complex<double>>();
  s.U = Eigen::MatrixXcd::Identity(n, n);
  if (n > 0) {
    lapack_int sdim = 0;
    Eigen::VectorXcd w(n);
    check(LAPACKE_zgees(LAPACK_COL_MAJOR, 'V', 'N', nullptr, n, s.T.data(), n, &sdim, w.data(), s.U.data(), n),
          "zgees");
  }
  return s;
}

TrsylResult lapack_trsyl(char trana, char tranb, int isgn, const Eigen::MatrixXd& TA, const Eigen::MatrixXd& TB,
                         Eigen::MatrixXd& C) {
  TrsylResult r;
  const lapack_int m = to_int(TA.rows()), n = to_int(TB.rows());
  if (m == 0 || n == 0) return r;
  const lapack_int info = LAPACKE_dtrsyl(LAPACK_COL_MAJOR, trana, tranb, isgn, m, n, TA.data(), m, TB.data(), n,
                                         C.data(), m, &r.scale);
  if (info < 0) check(info, "dtrsyl");
  r.perturbed = info == 1;
  return r;
}

LapackOrderedQz lapack_ordered_qz(Eigen::MatrixXd H, Eigen::MatrixXd J, Region region) {
  const lapack_int n = to_int(H.rows());
  LapackOrderedQz q;
  q.alphar.resize(n);
  q.alphai.resize(n);
  q.beta.resize(n);
  q.Z = Eigen::MatrixXd::Identity(n, n);
  if (n == 0) return q;
  lapack_int ilo = 0, ihi = 0;
  Eigen::VectorXd lscale(n), rscale(n);
  check(LAPACKE_dggbal(LAPACK_COL_MAJOR, 'S', n, H.data(), n, J.data(), n, &ilo, &ihi, lscale.data(), rscale.data()),
        "dggbal");
  lapack_int sdim = 0;
  double vsl = 0.0;
  const lapack_int info = LAPACKE_dgges(LAPACK_COL_MAJOR, 'N', 'V', 'S',
                                        region == Region::open_left_half_plane ? &in_left_half_plane : &in_unit_disc, n,
                                        H.data(), n, J.data(), n, &sdim, q.alphar.data(), q.alphai.data(),
                                        q.beta.data(), &vsl, 1, q.Z.data(), n);
  if (info < 0) check(info, "dgges");
  if (info > 0 && info <= n + 1) throw std::runtime_error("dgges: the QZ iteration did not converge");
  // INFO = n + 2: rounding moved a reordered eigenvalue across the boundary; n + 3: dtgsen
  // refused a swap (the eigenvalues to be exchanged are too close). Either way the region's
  // eigenvalues cannot be separated from the others to working accuracy.
  q.reordering_failed = info > n + 1;
  q.selected = static_cast<int>(sdim);
  q.Z = rscale.asDiagonal() * q.Z;
  return q;
}

LapackPencilEigenvalues lapack_pencil_eigenvalues(Eigen::MatrixXd H, Eigen::MatrixXd J) {
  const lapack_int n = to_int(H.rows());
  LapackPencilEigenvalues e;
  e.alphar.resize(n);
  e.alphai.resize(n);
  e.beta.resize(n);
  if (n == 0) return e;
  double none = 0.0;
  const lapack_int info = LAPACKE_dggev(LAPACK_COL_MAJOR, 'N', 'N', n, H.data(), n, J.data(), n, e.alphar.data(),
                                        e.alphai.data(), e.beta.data(), &none, 1, &none, 1);
  if (info < 0) check(info, "dggev");
  if (info > 0) throw std::runtime_error("dggev: the QZ iteration did not converge");
  return e;
}

LapackPencilEigenvalueBounds lapack_pencil_eigenvalue_bounds(Eigen::MatrixXd H, Eigen::MatrixXd J) {
  const lapack_int n = to_int(H.rows());
  LapackPencilEigenvalueBounds e;
  e.values.resize(n);
  e.bounds.resize(n);
  if (n == 0) return e;
  const double norm = std::hypot(H.norm(), J.norm());
  Eigen::VectorXd ar(n), ai(n), be(n), lscale(n), rscale(n), rconde(n), rcondv(n);
  Eigen::MatrixXd vl(n, n), vr(n, n);
  lapack_int ilo = 0, ihi = 0;
  double abnrm = 0.0, bbnrm = 0.0;
  const lapack_int info = LAPACKE_dggevx(LAPACK_COL_MAJOR, 'N', 'V', 'V', 'E', n, H.data(), n, J.data(), n, ar.data(), ai.data(),
                                         be.data(), vl.data(), n, vr.data(), n, &ilo, &ihi, lscale.data(), rscale.data(),
                                         &abnrm, &bbnrm, rconde.data(), rcondv.data());
  if (info < 0) check(info, "dggevx");
  if (info > 0) throw std::runtime_error("dggevx: the QZ iteration did not converge");
  for (lapack_int i = 0; i < n; ++i) {
    const bool infinite = be(i) == 0.0;
    e.values(i) = infinite ? std::complex<double>(std::numeric_limits<double>::infinity(), 0.0)
                           : std::complex<double>(ar(i) / be(i), ai(i) / be(i));
    const double chordal = rconde(i) > 0.0 ? std::numeric_limits<double>::epsilon() * norm / rconde(i)
                                           : std::numeric_limits<double>::infinity();
    e.bounds(i) = infinite ? std::numeric_limits<double>::infinity() : chordal * (1.0 + std::norm(e.values(i)));
  }
  return e;
}

LapackOrderedSchur lapack_ordered_schur(Eigen::MatrixXd A) {
  const lapack_int n = to_int(A.rows());
  LapackOrderedSchur s;
  s.wr.resize(n);
  s.wi.resize(n);
  s.U = Eigen::MatrixXd::Identity(n, n);
  if (n == 0) return s;
  lapack_int sdim = 0;
  const lapack_int info = LAPACKE_dgees(LAPACK_COL_MAJOR, 'V', 'S', &real_part_negative, n, A.data(), n, &sdim,
                                        s.wr.data(), s.wi.data(), s.U.data(), n);
  if (info < 0) check(info, "dgees");
  if (info > 0 && info <= n) throw std::runtime_error("dgees: the QR iteration did not converge");
  // INFO = n + 1: dtrsen refused a swap; n + 2: rounding moved an eigenvalue across the axis.
  s.reordering_failed = info > n;
  s.selected = static_cast<int>(sdim);
  return s;
}

}  // namespace plantkit::detail
