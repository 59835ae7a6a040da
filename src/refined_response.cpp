#include "refined_response.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "numeric.hpp"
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
};

}  // namespace

RefinedResponse RefinedResponse::balanced(const StateSpace& sys) {
  const BalancedSystem b = balance(sys);
  return RefinedResponse(b.system.A(), b.system.B() * b.scaling.input.cwiseInverse().asDiagonal(),
                         b.scaling.output.asDiagonal() * b.system.C(), sys.D());
}

std::optional<Eigen::MatrixXcd> RefinedResponse::at(cd alpha, cd beta) const {
  const Eigen::Index n = A_.rows(), m = B_.cols(), p = C_.rows();
  Eigen::MatrixXcd M = -beta * A_.cast<cd>();
  M.diagonal().array() += alpha;
  // M = P L U by Gaussian elimination with partial pivoting, in place (with Eigen's PartialPivLU
  // and its blocked triangular solves a refined point cost twice as much).
  Eigen::VectorXi swaps(n);
  for (Eigen::Index k = 0; k < n; ++k) {
    Eigen::Index r = k;
    for (Eigen::Index i = k + 1; i < n; ++i) {
      if (abs1(M(i, k)) > abs1(M(r, k))) r = i;
    }
    swaps[k] = static_cast<int>(r);
    if (r != k) M.row(k).swap(M.row(r));
    if (M(k, k) == 0.0) return std::nullopt;  // singular: the point is a pole
    const cd inv = recip(M(k, k));
    for (Eigen::Index i = k + 1; i < n; ++i) M(i, k) = mul(M(i, k), inv);
    for (Eigen::Index j = k + 1; j < n; ++j) {
      for (Eigen::Index i = k + 1; i < n; ++i) M(i, j) -= mul(M(i, k), M(k, j));
    }
  }
  const auto solve = [&](Eigen::MatrixXcd& X) {  // X := M^-1 X
    for (Eigen::Index q = 0; q < X.cols(); ++q) {
      cd* x = X.col(q).data();
      for (Eigen::Index k = 0; k < n; ++k) std::swap(x[k], x[swaps[k]]);
      for (Eigen::Index k = 0; k < n; ++k) {
        for (Eigen::Index i = k + 1; i < n; ++i) x[i] -= mul(M(i, k), x[k]);
      }
      for (Eigen::Index k = n - 1; k >= 0; --k) {
        x[k] = x[k] / M(k, k);
        for (Eigen::Index i = 0; i < k; ++i) x[i] -= mul(M(i, k), x[k]);
      }
    }
  };
  Eigen::MatrixXcd R = beta * B_.cast<cd>();
  solve(R);
  // x = (xr + xr_lo) + j (xi + xi_lo)
  Eigen::MatrixXd xr = R.real(), xi = R.imag(), xr_lo = Eigen::MatrixXd::Zero(n, m), xi_lo = Eigen::MatrixXd::Zero(n, m);
  const double ar = alpha.real(), ai = alpha.imag(), br = beta.real(), bi = beta.imag();
  const bool unit_beta = beta == 1.0;
  double step = std::numeric_limits<double>::infinity(), error = step;
  double size = std::max(xr.cwiseAbs().maxCoeff(), xi.cwiseAbs().maxCoeff());
  for (int it = 0; it < 10; ++it) {
    for (Eigen::Index q = 0; q < m; ++q) {
      for (Eigen::Index i = 0; i < n; ++i) {
        TwoSum yr, yi;  // (A x)_i, or with beta = 1 the whole residual
        if (unit_beta) yr.add(B_(i, q));
        for (Eigen::Index j = 0; j < n; ++j) {
          yr.add_product(A_(i, j), xr(j, q), xr_lo(j, q)), yi.add_product(A_(i, j), xi(j, q), xi_lo(j, q));
        }
        if (unit_beta) {
          yr.add_product(-ar, xr(i, q), xr_lo(i, q)), yr.add_product(ai, xi(i, q), xi_lo(i, q));
          yi.add_product(-ar, xi(i, q), xi_lo(i, q)), yi.add_product(-ai, xr(i, q), xr_lo(i, q));
          R(i, q) = cd(yr.value(), yi.value());
          continue;
        }
        const double yr_hi = yr.value(), yi_hi = yi.value();
        const double yr_lo = yr.lo - (yr_hi - yr.hi), yi_lo = yi.lo - (yi_hi - yi.hi);
        TwoSum rr, ri;  // beta b - alpha x + beta y
        rr.add_product(br, B_(i, q), 0.0), ri.add_product(bi, B_(i, q), 0.0);
        rr.add_product(-ar, xr(i, q), xr_lo(i, q)), rr.add_product(ai, xi(i, q), xi_lo(i, q));
        ri.add_product(-ar, xi(i, q), xi_lo(i, q)), ri.add_product(-ai, xr(i, q), xr_lo(i, q));
        rr.add_product(br, yr_hi, yr_lo), rr.add_product(-bi, yi_hi, yi_lo);
        ri.add_product(br, yi_hi, yi_lo), ri.add_product(bi, yr_hi, yr_lo);
        R(i, q) = cd(rr.value(), ri.value());
      }
    }
    solve(R);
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
  Eigen::MatrixXcd G(p, m);
  for (Eigen::Index q = 0; q < m; ++q) {
    for (Eigen::Index i = 0; i < p; ++i) {
      TwoSum gr, gi;
      gr.add(D_(i, q));
      for (Eigen::Index j = 0; j < n; ++j) gr.add_product(C_(i, j), xr(j, q), xr_lo(j, q)), gi.add_product(C_(i, j), xi(j, q), xi_lo(j, q));
      G(i, q) = cd(gr.value(), gi.value());
    }
  }
  if (!G.allFinite()) return std::nullopt;
  return G;
}

}  // namespace plantkit::detail
