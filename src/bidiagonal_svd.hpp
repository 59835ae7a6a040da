#pragma once
// Singular values of a small real or complex matrix to absolute accuracy: Householder reduction to
// a real upper bidiagonal form, then the implicit-shift QR of Golub and Kahan on the bidiagonal,
// values only (Golub and Van Loan, "Matrix Computations", 4th ed., algorithms 5.4.2 and 8.6.2;
// LAPACK's zgebd2 for the complex reflections). Internal to src/.
//
// Every value comes out within a small multiple of eps |M|_F of the exact one (the method is
// backward stable), not to the high relative accuracy of jacobi_svd.hpp's one-sided Jacobi. It is
// for the matrices that are known only to that absolute accuracy: A - lambda I at a computed
// eigenvalue lambda, whose own error is of order eps |A|, as in the PBH pencils and the geometric
// multiplicities, where what is decided is whether a value is below a threshold relative to |M|.
// There it takes less work than Jacobi: for a 4 x 5 pencil about 3.3k instructions against
// Jacobi's 4.0k real, and 7.0k against 22.8k complex, where Jacobi's rotations are complex and it
// needs more sweeps.

#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>
#include <type_traits>

#include <Eigen/Core>

#include "jacobi_svd.hpp"
#include "numeric.hpp"

namespace plantkit::detail {

namespace golub_kahan {

// The Householder reflection H = I - tau v v^H (v(0) = 1, beta real) with H^H x = beta e_1, for
// x = (x[0], x[stride], ..., x[(len - 1) stride]), as LAPACK's dlarfg and zlarfg: x[0] becomes
// beta and the rest of x becomes v's tail. Returns tau (0 when H = I: x's tail is zero and x[0]
// real).
template <class Scalar>
[[gnu::always_inline]] inline Scalar reflect(Scalar* x, Eigen::Index len, Eigen::Index stride) {
  double tail = 0.0;
  for (Eigen::Index i = 1; i < len; ++i) tail += jacobi::abs2(x[i * stride]);
  if constexpr (std::is_same_v<Scalar, double>) {
    const double alpha = x[0];
    if (tail == 0.0) return 0.0;
    const double beta = -std::copysign(std::sqrt(alpha * alpha + tail), alpha);
    x[0] = beta;
    const double inv = 1.0 / (alpha - beta);
    for (Eigen::Index i = 1; i < len; ++i) x[i * stride] *= inv;
    return (beta - alpha) / beta;
  } else {
    const double ar = std::real(x[0]), ai = std::imag(x[0]);
    if (tail == 0.0 && ai == 0.0) return Scalar(0);
    const double beta = -std::copysign(std::sqrt(ar * ar + ai * ai + tail), ar);
    x[0] = beta;
    // 1 / z for z = alpha - beta, as (1 - i t) / (zr (1 + t^2)) with t = ai / zr: |zr| = |ar| +
    // |beta| >= |ai|, so |t| <= 1 and nothing overflows or underflows (and no library call).
    const double zr = ar - beta, t = ai / zr, q = 1.0 / (zr * (1.0 + t * t));
    const Scalar inv(q, -t * q);
    for (Eigen::Index i = 1; i < len; ++i) x[i * stride] *= inv;
    return Scalar((beta - ar) / beta, -ai / beta);
  }
}

// Reduces X (p x k, column-major with leading dimension ld, p >= k, entries of modest size, real
// or complex) to a real upper bidiagonal form by unitary reflections from both sides, as LAPACK's
// dgebd2 and zgebd2: d (k) the diagonal, e (k - 1) the superdiagonal. X is overwritten.
template <class Scalar>
void bidiagonalize(Scalar* X, Eigen::Index p, Eigen::Index k, Eigen::Index ld, double* d, double* e) {
  using jacobi::conj;
  for (Eigen::Index j = 0; j < k; ++j) {
    // From the left: X(j:, j) to beta e_1, and X(j:, j+1:) <- H^H X(j:, j+1:).
    Scalar* const xj = X + j + j * ld;
    const Eigen::Index rows = p - j;
    Scalar tau = reflect(xj, rows, 1);
    d[j] = std::real(xj[0]);
    if (tau != Scalar(0)) {
      for (Eigen::Index c = j + 1; c < k; ++c) {
        Scalar* const xc = X + j + c * ld;
        Scalar w = xc[0];
        for (Eigen::Index i = 1; i < rows; ++i) w += conj(xj[i]) * xc[i];
        w *= conj(tau);
        xc[0] -= w;
        for (Eigen::Index i = 1; i < rows; ++i) xc[i] -= w * xj[i];
      }
    }
    if (j + 1 >= k) break;
    // From the right: the row X(j, j+1:) (stride ld) to beta e_1^T, by the H with H^H taking its
    // conjugate to beta e_1; X(j+1:, j+1:) <- X(j+1:, j+1:) H.
    Scalar* const row = X + j + (j + 1) * ld;
    const Eigen::Index cols = k - j - 1;
    if constexpr (!std::is_same_v<Scalar, double>) {
      for (Eigen::Index c = 0; c < cols; ++c) row[c * ld] = conj(row[c * ld]);
    }
    tau = reflect(row, cols, ld);
    e[j] = std::real(row[0]);
    if (tau == Scalar(0)) continue;
    for (Eigen::Index r = j + 1; r < p; ++r) {
      Scalar* const xr = X + r + (j + 1) * ld;
      Scalar w = xr[0];
      for (Eigen::Index c = 1; c < cols; ++c) w += row[c * ld] * xr[c * ld];
      w *= tau;
      xr[0] -= w;
      for (Eigen::Index c = 1; c < cols; ++c) xr[c * ld] -= w * conj(row[c * ld]);
    }
  }
}

// (c, s, r) with c y + s z = r and -s y + c z = 0 (c = 1, s = 0 when y = z = 0).
struct Rotation {
  double c, s, r;
};
inline Rotation rotation(double y, double z) {
  const double r = hypot(y, z);
  if (r == 0.0) return {1.0, 0.0, 0.0};
  return {y / r, z / r, r};
}

// The singular values of the upper bidiagonal (d, e) (k, k - 1), left in |d| in no order: the
// implicit-shift QR of Golub and Kahan with Wilkinson's shift, deflating where an entry is below
// eps |B| (absolute accuracy), or an off-diagonal below eps times its neighbours. False if it did
// not converge within 30 k steps (not seen: a few steps per value are usual).
inline bool bidiagonal_values(double* d, double* e, Eigen::Index k) {
  if (k <= 1) return true;
  double norm = 0.0;
  for (Eigen::Index i = 0; i < k; ++i) norm = std::max(norm, std::abs(d[i]) + (i + 1 < k ? std::abs(e[i]) : 0.0));
  const double small = eps * norm;
  Eigen::Index h = k - 1;
  for (Eigen::Index step = 0; h > 0; ++step) {
    if (step > 30 * k) return false;
    for (Eigen::Index i = 0; i < h; ++i)
      if (std::abs(e[i]) <= small || std::abs(e[i]) <= eps * (std::abs(d[i]) + std::abs(d[i + 1]))) e[i] = 0.0;
    for (Eigen::Index i = 0; i <= h; ++i)
      if (std::abs(d[i]) <= small) d[i] = 0.0;
    if (e[h - 1] == 0.0) {
      --h;
      continue;
    }
    Eigen::Index l = h - 1;
    while (l > 0 && e[l - 1] != 0.0) --l;
    // A zero on the diagonal: rotations from the left move its row's off-diagonal entry along to
    // the end, leaving the row zero (a zero value splits off).
    Eigen::Index zero = l;
    while (zero < h && d[zero] != 0.0) ++zero;
    if (zero < h) {
      double x = e[zero];
      e[zero] = 0.0;
      for (Eigen::Index j = zero + 1; j <= h && x != 0.0; ++j) {
        const Rotation g = rotation(d[j], x);
        d[j] = g.r;
        if (j < h) {
          x = -g.s * e[j];
          e[j] *= g.c;
        }
      }
      continue;
    }
    if (d[h] == 0.0) {  // a zero last column: rotations from the right move e(h - 1) up
      double x = e[h - 1];
      e[h - 1] = 0.0;
      for (Eigen::Index j = h - 1; j >= l && x != 0.0; --j) {
        const Rotation g = rotation(d[j], x);
        d[j] = g.r;
        if (j > l) {
          x = -g.s * e[j - 1];
          e[j - 1] *= g.c;
        }
      }
      continue;
    }
    // Wilkinson's shift: the eigenvalue of the trailing 2 x 2 of B^T B nearer its last entry.
    const double dm = d[h - 1], dn = d[h], em = e[h - 1], el = h - 1 > l ? e[h - 2] : 0.0;
    const double t11 = dm * dm + el * el, t12 = dm * em, t22 = dn * dn + em * em;
    const double delta = 0.5 * (t11 - t22);
    const double mu = t22 - t12 * t12 / (delta + std::copysign(hypot(delta, t12), delta));
    double y = d[l] * d[l] - mu, z = d[l] * e[l];
    for (Eigen::Index j = l; j < h; ++j) {
      // From the right on columns j, j + 1: zero z (the bulge at (j - 1, j + 1), or the shift's).
      Rotation g = rotation(y, z);
      if (j > l) e[j - 1] = g.r;
      const double dj = g.c * d[j] + g.s * e[j];
      const double ej = -g.s * d[j] + g.c * e[j];
      const double below = g.s * d[j + 1];  // the bulge at (j + 1, j)
      const double dj1 = g.c * d[j + 1];
      // From the left on rows j, j + 1: zero the bulge below the diagonal.
      g = rotation(dj, below);
      d[j] = g.r;
      e[j] = g.c * ej + g.s * dj1;
      d[j + 1] = -g.s * ej + g.c * dj1;
      if (j + 1 < h) {
        z = g.s * e[j + 1];  // the bulge at (j, j + 2)
        e[j + 1] *= g.c;
        y = e[j];
      }
    }
  }
  return true;
}

}  // namespace golub_kahan

/// f(the min(rows, cols) singular values of M (real or complex), largest first), each value within
/// a small multiple of eps |M|_F of the exact one (see above); NaN if M is not finite. On the stack
/// when M has at most 16 rows and 16 columns; larger matrices go to with_singular_values
/// (jacobi_svd.hpp).
template <class Derived, class F>
decltype(auto) with_singular_values_absolute(const Eigen::MatrixBase<Derived>& M, F&& f) {
  using Scalar = typename Derived::Scalar;
  const Eigen::Index k = std::min(M.rows(), M.cols()), p = std::max(M.rows(), M.cols());
  if (p > 16) return with_singular_values(M, f);
  // X = M or M^T (p x k, at least as many rows as columns: the same singular values), in one pass
  // that also finds the largest |entry| (NaN if there is a NaN), then scaled so that it is in
  // [1, 2) (exact): no sum of squares overflows or underflows.
  Scalar X[16 * 16];
  const bool wide = M.rows() < M.cols();
  double top = 0.0;
  for (Eigen::Index j = 0; j < M.cols(); ++j)
    for (Eigen::Index i = 0; i < M.rows(); ++i) {
      const Scalar x = M(i, j);
      X[wide ? j + i * p : i + j * p] = x;
      double a = std::abs(std::real(x));
      if constexpr (!std::is_same_v<Scalar, double>) a = std::max(a, std::abs(std::imag(x)));
      if (!(a <= top)) top = a;
    }
  if (!std::isfinite(top)) return f(SmallValues::Constant(k, std::numeric_limits<double>::quiet_NaN()));
  int ex = 0;
  if (top > 0.0) {
    std::frexp(top, &ex);
    --ex;
    const double factor = ldexp(1.0, -ex);
    for (Eigen::Index i = 0; i < p * k; ++i) X[i] *= factor;
  }
  double d[16], e[16];
  golub_kahan::bidiagonalize(X, p, k, p, d, e);
  if (!golub_kahan::bidiagonal_values(d, e, k)) return with_singular_values(M, f);
  SmallValues sv(k);
  for (Eigen::Index i = 0; i < k; ++i) sv(i) = ldexp(std::abs(d[i]), ex);
  std::sort(sv.begin(), sv.end(), [](double x, double y) { return x > y; });
  return f(sv);
}

}  // namespace plantkit::detail
