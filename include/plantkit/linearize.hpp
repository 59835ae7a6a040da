#pragma once
/// @file
/// First-order Taylor approximation of a plant about an operating point (x0, u0).

#include <stdexcept>
#include <string>

#include <Eigen/Core>

#include "plantkit/detail/checks.hpp"
#include "plantkit/detail/macros.hpp"
#include "plantkit/plant.hpp"

namespace plantkit {

/// The affine model of a plant about (x0, u0):
///
///     x' ~ residual + A (x - x0) + B (u - u0),   residual = f(x0, u0)
///     y  ~ y0       + C (x - x0) + D (u - u0),   y0 = h(x0, u0)
///
/// When (x0, u0) is an equilibrium the residual is zero and (A, B, C, D) is the usual linear
/// state-space model in the deviations x - x0, u - u0, y - y0. The residual is kept, never
/// dropped: check is_equilibrium() before reading (A, B, C, D) as a linear model.
template <int NX, int NU, int NY>
struct LinearModel {
  Eigen::Matrix<double, NX, NX> A;  ///< df/dx at (x0, u0)
  Eigen::Matrix<double, NX, NU> B;  ///< df/du at (x0, u0)
  Eigen::Matrix<double, NY, NX> C;  ///< dh/dx at (x0, u0)
  Eigen::Matrix<double, NY, NU> D;  ///< dh/du at (x0, u0)
  Eigen::Matrix<double, NX, 1> x0;  ///< operating state
  Eigen::Matrix<double, NU, 1> u0;  ///< operating input
  Eigen::Matrix<double, NY, 1> y0;  ///< h(x0, u0)
  Eigen::Matrix<double, NX, 1> residual;  ///< f(x0, u0): zero at an equilibrium

  /// True if max_i |f_i(x0, u0)| <= tol (absolute, in the units of x').
  bool is_equilibrium(double tol = 1e-9) const {
    return residual.size() == 0 || residual.cwiseAbs().maxCoeff() <= tol;
  }

  /// The affine prediction of x' at (x, u), residual included.
  Eigen::Matrix<double, NX, 1> xdot(const Eigen::Matrix<double, NX, 1>& x,
                                    const Eigen::Matrix<double, NU, 1>& u) const {
    return residual + A * (x - x0) + B * (u - u0);
  }

  /// The affine prediction of y at (x, u).
  Eigen::Matrix<double, NY, 1> y(const Eigen::Matrix<double, NX, 1>& x,
                                 const Eigen::Matrix<double, NU, 1>& u) const {
    return y0 + C * (x - x0) + D * (u - u0);
  }
};

/// The LinearModel type of a plant.
template <Plant P>
using LinearModelOf = LinearModel<P::nx, P::nu, P::ny>;

/// Linearises `plant` about (x0, u0) with its analytic Jacobians.
/// @param x0 operating state, size P::nx, finite.
/// @param u0 operating input, size P::nu, finite.
/// @returns A, B, C, D, the operating point, y0 = h(x0, u0) and the residual f(x0, u0).
/// The plant's values are not checked here (linearize sits in control loops): the analysis
/// functions (eigenvalues, stability, StateSpace, ...) refuse a non-finite matrix with a clear
/// error, and check_jacobians tests a plant's derivatives.
/// @throws std::invalid_argument if x0 or u0 has a non-finite entry (the message names it).
template <DoublePlant P>
PLANTKIT_ALWAYS_INLINE LinearModelOf<P> linearize(const P& plant, const typename P::State& x0,
                                                  const typename P::Input& u0) {
  detail::require_finite(x0, P::states, "linearize: x0");
  detail::require_finite(u0, P::inputs, "linearize: u0");
  // Local copies: the result cannot alias them, so the compiler may share sin/cos and other
  // common terms between f and the Jacobians.
  const typename P::State x = x0;
  const typename P::Input u = u0;
  return {plant.dfdx(x, u), plant.dfdu(x, u), plant.dhdx(x, u), plant.dhdu(x, u),
          x,                u,                plant.h(x, u),    plant.f(x, u)};
}

}  // namespace plantkit
