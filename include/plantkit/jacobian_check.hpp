#pragma once
/// @file
/// Check a plant's analytic Jacobians against automatic differentiation through the same class
/// and against central differences, at one point (x, u).

#include <algorithm>
#include <cmath>
#include <limits>
#include <string_view>
#include <type_traits>

#include <Eigen/Core>
#include <unsupported/Eigen/AutoDiff>

#include "plantkit/detail/checks.hpp"
#include "plantkit/plant.hpp"

namespace plantkit {

/// The worst disagreement between an analytic Jacobian and a reference.
struct JacobianDiscrepancy {
  double abs_error = 0.0;  ///< largest |analytic - reference| over all entries of all Jacobians
  double rel_error = 0.0;  ///< largest |analytic - reference| / max(|reference|, abs_floor)
  std::string_view matrix = "";  ///< where rel_error occurred: "dfdx", "dfdu", "dhdx" or "dhdu"
  int row = -1;            ///< row of that entry
  int col = -1;            ///< column of that entry
  double analytic = 0.0;   ///< the analytic value there
  double reference = 0.0;  ///< the reference value there
};

/// Options of check_jacobians().
struct JacobianCheckOptions {
  /// Relative errors are taken against max(|reference|, abs_floor), so that entries near zero
  /// are held to an absolute error of rel * abs_floor instead of a meaningless relative one.
  double abs_floor = 1.0;
  /// Central-difference step for variable z_j is fd_step * max(1, |z_j|); the default
  /// eps^(1/3) balances truncation (O(h^2)) against rounding (O(eps / h)).
  double fd_step = 6.0554544523933395e-06;
};

/// The result of check_jacobians().
struct JacobianCheck {
  bool autodiff_checked = false;    ///< false if the plant is not a RebindablePlant
  JacobianDiscrepancy autodiff;     ///< analytic against forward-mode autodiff
  JacobianDiscrepancy finite_diff;  ///< analytic against central differences

  /// True if the autodiff check (when it ran) and the central-difference check are within tolerance.
  bool passed(double autodiff_tol = 1e-12, double finite_diff_tol = 1e-6) const {
    return (!autodiff_checked || autodiff.rel_error <= autodiff_tol) &&
           finite_diff.rel_error <= finite_diff_tol;
  }
};

namespace detail {

template <class Analytic, class Reference>
void accumulate(JacobianDiscrepancy& d, std::string_view name, const Analytic& a,
                const Reference& r, double floor) {
  for (Eigen::Index i = 0; i < a.rows(); ++i) {
    for (Eigen::Index j = 0; j < a.cols(); ++j) {
      const double err = std::abs(a(i, j) - r(i, j));
      const double rel = err / std::max(std::abs(r(i, j)), floor);
      d.abs_error = std::max(d.abs_error, err);
      if (!(rel <= d.rel_error)) {  // also records a NaN
        d.rel_error = std::isnan(rel) ? std::numeric_limits<double>::infinity() : rel;
        d.matrix = name;
        d.row = static_cast<int>(i);
        d.col = static_cast<int>(j);
        d.analytic = a(i, j);
        d.reference = r(i, j);
      }
    }
  }
}

}  // namespace detail

/// Compares plant.dfdx, dfdu, dhdx and dhdu at (x, u) with
/// (1) forward-mode automatic differentiation of f and h through the same plant class on
///     Eigen::AutoDiffScalar (when P is a RebindablePlant: `P::rebind<AD>(plant.params())`), and
/// (2) central differences with step fd_step * max(1, |z_j|).
/// Works on any plant satisfying the concepts, a user's own as well.
/// @throws std::invalid_argument if x or u has a non-finite entry.
template <DoublePlant P>
JacobianCheck check_jacobians(const P& plant, const typename P::State& x, const typename P::Input& u,
                              const JacobianCheckOptions& opt = {}) {
  constexpr int nx = P::nx, nu = P::nu, ny = P::ny, nz = nx + nu;
  detail::require_finite(x, P::states, "check_jacobians: x");
  detail::require_finite(u, P::inputs, "check_jacobians: u");
  const Eigen::Matrix<double, nx, nx> A = plant.dfdx(x, u);
  const Eigen::Matrix<double, nx, nu> B = plant.dfdu(x, u);
  const Eigen::Matrix<double, ny, nx> C = plant.dhdx(x, u);
  const Eigen::Matrix<double, ny, nu> D = plant.dhdu(x, u);
  JacobianCheck out;

  // Both references are stored as [d/dx d/du] of f and of h.
  const auto compare = [&](JacobianDiscrepancy& d, const Eigen::Matrix<double, nx, nz>& Jf,
                           const Eigen::Matrix<double, ny, nz>& Jh) {
    detail::accumulate(d, "dfdx", A, Jf.template leftCols<nx>(), opt.abs_floor);
    detail::accumulate(d, "dfdu", B, Jf.template rightCols<nu>(), opt.abs_floor);
    detail::accumulate(d, "dhdx", C, Jh.template leftCols<nx>(), opt.abs_floor);
    detail::accumulate(d, "dhdu", D, Jh.template rightCols<nu>(), opt.abs_floor);
  };

  using AD = Eigen::AutoDiffScalar<Eigen::Matrix<double, nz, 1>>;
  if constexpr (RebindablePlant<P>) {
    using PA = typename P::template rebind<AD>;
    static_assert(std::is_constructible_v<PA, decltype(plant.params())>,
                  "P::rebind<AD> must be constructible from plant.params(): keep the parameter "
                  "struct outside the scalar template");
    const PA plant_ad(plant.params());
    typename PA::State xa;
    typename PA::Input ua;
    for (int i = 0; i < nx; ++i) xa(i) = AD(x(i), nz, i);
    for (int j = 0; j < nu; ++j) ua(j) = AD(u(j), nz, nx + j);
    const typename PA::State fa = plant_ad.f(xa, ua);
    const typename PA::Output ha = plant_ad.h(xa, ua);
    Eigen::Matrix<double, nx, nz> Jf;
    Eigen::Matrix<double, ny, nz> Jh;
    // An output that does not depend on any variable may carry an empty derivative vector.
    Jf.setZero();
    Jh.setZero();
    for (int i = 0; i < nx; ++i) {
      if (fa(i).derivatives().size()) Jf.row(i) = fa(i).derivatives().transpose();
    }
    for (int i = 0; i < ny; ++i) {
      if (ha(i).derivatives().size()) Jh.row(i) = ha(i).derivatives().transpose();
    }
    compare(out.autodiff, Jf, Jh);
    out.autodiff_checked = true;
  }

  Eigen::Matrix<double, nx, nz> Jf;
  Eigen::Matrix<double, ny, nz> Jh;
  for (int j = 0; j < nz; ++j) {
    typename P::State xp = x, xm = x;
    typename P::Input up = u, um = u;
    const double zj = j < nx ? x(j) : u(j - nx);
    const double h = opt.fd_step * std::max(1.0, std::abs(zj));
    if (j < nx) { xp(j) += h; xm(j) -= h; } else { up(j - nx) += h; um(j - nx) -= h; }
    const double step = (j < nx ? xp(j) - xm(j) : up(j - nx) - um(j - nx));  // exact in floating point
    Jf.col(j) = (plant.f(xp, up) - plant.f(xm, um)) / step;
    Jh.col(j) = (plant.h(xp, up) - plant.h(xm, um)) / step;
  }
  compare(out.finite_diff, Jf, Jh);
  return out;
}

}  // namespace plantkit
