#include "refined_response.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "numeric.hpp"
#include "small_vector.hpp"
#include "plantkit/balance.hpp"

namespace plantkit::detail {
namespace {

using cd = std::complex<double>;
constexpr double kEps = std::numeric_limits<double>::epsilon();

/// A sum carried as an unevaluated pair hi + lo of doubles (about 106 bits), to which products of
/// doubles are added exactly (the product's rounding error by fma) and whose own rounding errors
/// are gathered in lo (Ogita, Rump and Oishi's Sum2 and Dot2, SIAM J. Sci. Comput. 26, 2005).
struct TwoSum {
  double hi = 0.0, lo = 0.0;
  void add(double a) {
    const double s = hi + a, t = s - hi;
    lo += (hi - (s - t)) + (a - t);
    hi = s;
  }
  /// += a (xh + xl)
  void add_product(double a, double xh, double xl) {
    const double p = a * xh;
    add(p);
    lo += std::fma(a, xh, -p) + a * xl;
  }
  double value() const { return hi + lo; }
  /// value() and the part of the sum it leaves out
  void split(double& h, double& l) const {
    h = value();
    l = lo - (h - hi);
  }
};

/// M = alpha I - beta A = P L U by Gaussian elimination with partial pivoting, in place (with
/// Eigen's PartialPivLU and its blocked triangular solves a refined point cost twice as much).
class Lu {
 public:
  Lu(const Eigen::MatrixXd& A, cd alpha, cd beta) : M_(-beta * A.cast<cd>()), swaps_(A.rows()) {
    const Eigen::Index n = A.rows();
    M_.diagonal().array() += alpha;
    for (Eigen::Index k = 0; k < n; ++k) {
      Eigen::Index r = k;
      for (Eigen::Index i = k + 1; i < n; ++i) {
        if (abs1(M_(i, k)) > abs1(M_(r, k))) r = i;
      }
      swaps_[k] = static_cast<int>(r);
      if (r != k) M_.row(k).swap(M_.row(r));
      if (M_(k, k) == 0.0) {  // singular: the point is a pole
        singular_ = true;
        return;
      }
      const cd inv = recip(M_(k, k));
      for (Eigen::Index i = k + 1; i < n; ++i) M_(i, k) = mul(M_(i, k), inv);
      for (Eigen::Index j = k + 1; j < n; ++j) {
        for (Eigen::Index i = k + 1; i < n; ++i) M_(i, j) -= mul(M_(i, k), M_(k, j));
      }
    }
  }
  bool singular() const { return singular_; }
  void solve(Eigen::MatrixXcd& X) const {  // X := M^-1 X
    const Eigen::Index n = M_.rows();
    for (Eigen::Index q = 0; q < X.cols(); ++q) {
      cd* x = X.col(q).data();
      for (Eigen::Index k = 0; k < n; ++k) std::swap(x[k], x[swaps_[k]]);
      for (Eigen::Index k = 0; k < n; ++k) {
        for (Eigen::Index i = k + 1; i < n; ++i) x[i] -= mul(M_(i, k), x[k]);
      }
      for (Eigen::Index k = n - 1; k >= 0; --k) {
        x[k] = x[k] / M_(k, k);
        for (Eigen::Index i = 0; i < k; ++i) x[i] -= mul(M_(i, k), x[k]);
      }
    }
  }

 private:
  Eigen::MatrixXcd M_;
  Eigen::VectorXi swaps_;
  bool singular_ = false;
};

/// A solution x = (xr + xr_lo) + j (xi + xi_lo), each part a pair of doubles.
struct Solution {
  Eigen::MatrixXd xr, xi, xr_lo, xi_lo;
};

/// f(i, q) - alpha x(i, q) + beta (A x)(i, q) into the sums re and im, the products of A x
/// summed first; `add_f(i, q, re, im)` adds f(i, q).
template <class AddF>
void residual(const Eigen::MatrixXd& A, const Solution& x, Eigen::Index i, Eigen::Index q, cd alpha, cd beta, AddF&& add_f, TwoSum& re,
              TwoSum& im) {
  const double ar = alpha.real(), ai = alpha.imag(), br = beta.real(), bi = beta.imag();
  TwoSum yr, yi;  // (A x)_i
  for (Eigen::Index j = 0; j < A.cols(); ++j) {
    yr.add_product(A(i, j), x.xr(j, q), x.xr_lo(j, q)), yi.add_product(A(i, j), x.xi(j, q), x.xi_lo(j, q));
  }
  double yr_hi, yr_lo, yi_hi, yi_lo;
  yr.split(yr_hi, yr_lo), yi.split(yi_hi, yi_lo);
  add_f(i, q, re, im);
  re.add_product(-ar, x.xr(i, q), x.xr_lo(i, q)), re.add_product(ai, x.xi(i, q), x.xi_lo(i, q));
  im.add_product(-ar, x.xi(i, q), x.xi_lo(i, q)), im.add_product(-ai, x.xr(i, q), x.xr_lo(i, q));
  re.add_product(br, yr_hi, yr_lo), re.add_product(-bi, yi_hi, yi_lo);
  im.add_product(br, yi_hi, yi_lo), im.add_product(bi, yr_hi, yr_lo);
}

/// x with M x = f (M = alpha I - beta A, factored in `lu`) by iterative refinement from
/// x0 = M^-1 f (in double: R on entry holds f rounded, and is overwritten), with the residuals
/// f - alpha x + beta A x summed in twice the working precision. `add_f(i, q, re, im)` adds f(i, q)
/// itself to a residual's real and imaginary sums (with beta = 1, before A x). Empty where the
/// refinement does not contract to a unit roundoff.
template <class AddF>
std::optional<Solution> refine(const Eigen::MatrixXd& A, const Lu& lu, cd alpha, cd beta, Eigen::MatrixXcd& R, AddF&& add_f) {
  const Eigen::Index n = A.rows(), m = R.cols();
  lu.solve(R);
  Solution s{R.real(), R.imag(), Eigen::MatrixXd::Zero(n, m), Eigen::MatrixXd::Zero(n, m)};
  Eigen::MatrixXd &xr = s.xr, &xi = s.xi, &xr_lo = s.xr_lo, &xi_lo = s.xi_lo;
  const double ar = alpha.real(), ai = alpha.imag();
  const bool unit_beta = beta == 1.0;
  double step = std::numeric_limits<double>::infinity(), error = step;
  double size = std::max(xr.cwiseAbs().maxCoeff(), xi.cwiseAbs().maxCoeff());
  for (int it = 0; it < 10; ++it) {
    for (Eigen::Index q = 0; q < m; ++q) {
      for (Eigen::Index i = 0; i < n; ++i) {
        if (unit_beta) {  // f + A x - alpha x, in one sum
          TwoSum yr, yi;
          add_f(i, q, yr, yi);
          for (Eigen::Index j = 0; j < n; ++j) {
            yr.add_product(A(i, j), xr(j, q), xr_lo(j, q)), yi.add_product(A(i, j), xi(j, q), xi_lo(j, q));
          }
          yr.add_product(-ar, xr(i, q), xr_lo(i, q)), yr.add_product(ai, xi(i, q), xi_lo(i, q));
          yi.add_product(-ar, xi(i, q), xi_lo(i, q)), yi.add_product(-ai, xr(i, q), xr_lo(i, q));
          R(i, q) = cd(yr.value(), yi.value());
          continue;
        }
        TwoSum rr, ri;  // f - alpha x + beta A x
        residual(A, s, i, q, alpha, beta, add_f, rr, ri);
        R(i, q) = cd(rr.value(), ri.value());
      }
    }
    lu.solve(R);
    const Eigen::MatrixXcd& dx = R;
    const double next = dx.cwiseAbs().maxCoeff();
    if (!std::isfinite(next) || !(next < 0.5 * step)) {  // not contracting: x is as good as it gets
      error = next;
      break;
    }
    const double ratio = next / (it == 0 ? size : step);  // the contraction, estimated
    step = next;
    for (Eigen::Index e = 0; e < n * m; ++e) {
      TwoSum r{xr(e), xr_lo(e)}, i{xi(e), xi_lo(e)};
      r.add(dx(e).real()), i.add(dx(e).imag());
      xr(e) = r.value(), xr_lo(e) = r.lo - (xr(e) - r.hi);
      xi(e) = i.value(), xi_lo(e) = i.lo - (xi(e) - i.hi);
    }
    size = std::max(xr.cwiseAbs().maxCoeff(), xi.cwiseAbs().maxCoeff());
    error = step * ratio;  // the next correction, estimated
    if (!(error > 0x1p-70 * size)) break;
  }
  if (!(error <= kEps * size)) return std::nullopt;
  return s;
}

/// C x (+ D), each entry summed in twice the working precision and rounded once.
Eigen::MatrixXcd times(const Eigen::MatrixXd& C, const Solution& s, const Eigen::MatrixXd* D) {
  const Eigen::Index n = C.cols(), p = C.rows(), m = s.xr.cols();
  Eigen::MatrixXcd G(p, m);
  for (Eigen::Index q = 0; q < m; ++q) {
    for (Eigen::Index i = 0; i < p; ++i) {
      TwoSum gr, gi;
      if (D) gr.add((*D)(i, q));
      for (Eigen::Index j = 0; j < n; ++j) gr.add_product(C(i, j), s.xr(j, q), s.xr_lo(j, q)), gi.add_product(C(i, j), s.xi(j, q), s.xi_lo(j, q));
      G(i, q) = cd(gr.value(), gi.value());
    }
  }
  return G;
}

/// x = (alpha I - beta A)^-1 beta B, refined.
std::optional<Solution> solution(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Lu& lu, cd alpha, cd beta) {
  const double br = beta.real(), bi = beta.imag();
  Eigen::MatrixXcd R = beta * B.cast<cd>();
  return refine(A, lu, alpha, beta, R, [&](Eigen::Index i, Eigen::Index q, TwoSum& re, TwoSum& im) {
    if (beta == 1.0) return re.add(B(i, q));  // f = B
    re.add_product(br, B(i, q), 0.0), im.add_product(bi, B(i, q), 0.0);  // f = beta B
  });
}

}  // namespace

double markov_parameter(const Eigen::MatrixXd& A, const Eigen::Ref<const Eigen::VectorXd>& b, const Eigen::Ref<const Eigen::RowVectorXd, 0, Eigen::InnerStride<>>& c,
                        int r) {
  const auto n = static_cast<std::size_t>(A.rows());
  SmallVector<double, 4 * 16> store(4 * n, 0.0);  // v and w, each as hi and lo parts
  double *v = store.begin(), *v_lo = v + n, *w = v_lo + n, *w_lo = w + n;
  for (std::size_t i = 0; i < n; ++i) v[i] = b(static_cast<Eigen::Index>(i));
  for (int k = 1; k < r; ++k) {
    for (std::size_t i = 0; i < n; ++i) {
      TwoSum s;
      for (std::size_t j = 0; j < n; ++j) s.add_product(A(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)), v[j], v_lo[j]);
      s.split(w[i], w_lo[i]);
    }
    std::swap(v, w), std::swap(v_lo, w_lo);
  }
  TwoSum s;
  for (std::size_t j = 0; j < n; ++j) s.add_product(c(static_cast<Eigen::Index>(j)), v[j], v_lo[j]);
  return s.value();
}

RefinedResponse RefinedResponse::balanced(const StateSpace& sys) { return balanced(sys, balance(sys)); }

RefinedResponse RefinedResponse::balanced(const StateSpace& sys, const BalancedSystem& b) {
  return RefinedResponse(b.system.A(), b.system.B() * b.scaling.input.cwiseInverse().asDiagonal(),
                         b.scaling.output.asDiagonal() * b.system.C(), sys.D());
}

std::optional<Eigen::MatrixXcd> RefinedResponse::at(cd alpha, cd beta) const {
  const Lu lu(A_, alpha, beta);
  if (lu.singular()) return std::nullopt;
  const std::optional<Solution> x = solution(A_, B_, lu, alpha, beta);
  if (!x) return std::nullopt;
  Eigen::MatrixXcd G = times(C_, *x, &D_);
  if (!G.allFinite()) return std::nullopt;
  return G;
}

std::optional<RefinedResponse::WithDerivative> RefinedResponse::derivative_at(cd alpha, cd beta, cd dalpha, cd dbeta) const {
  const Lu lu(A_, alpha, beta);
  if (lu.singular()) return std::nullopt;
  const std::optional<Solution> x = solution(A_, B_, lu, alpha, beta);
  if (!x) return std::nullopt;
  const Eigen::Index n = A_.rows(), m = B_.cols();
  // f = dbeta B - dalpha x + dbeta A x, in twice the working precision from the refined x.
  Eigen::MatrixXd fr(n, m), fr_lo(n, m), fi(n, m), fi_lo(n, m);
  const double dbr = dbeta.real(), dbi = dbeta.imag();
  const auto dbeta_b = [&](Eigen::Index i, Eigen::Index q, TwoSum& re, TwoSum& im) {
    re.add_product(dbr, B_(i, q), 0.0), im.add_product(dbi, B_(i, q), 0.0);
  };
  for (Eigen::Index q = 0; q < m; ++q) {
    for (Eigen::Index i = 0; i < n; ++i) {
      TwoSum rr, ri;
      residual(A_, *x, i, q, dalpha, dbeta, dbeta_b, rr, ri);
      rr.split(fr(i, q), fr_lo(i, q)), ri.split(fi(i, q), fi_lo(i, q));
    }
  }
  Eigen::MatrixXcd F(n, m);
  F.real() = fr, F.imag() = fi;
  const std::optional<Solution> dx = refine(A_, lu, alpha, beta, F, [&](Eigen::Index i, Eigen::Index q, TwoSum& re, TwoSum& im) {
    re.add(fr(i, q)), re.add(fr_lo(i, q)), im.add(fi(i, q)), im.add(fi_lo(i, q));
  });
  if (!dx) return std::nullopt;
  WithDerivative out{times(C_, *x, &D_), times(C_, *dx, nullptr)};
  if (!out.G.allFinite() || !out.dG.allFinite()) return std::nullopt;
  return out;
}

}  // namespace plantkit::detail
