#pragma once
/// @file
/// First-order Taylor approximation of a plant about an operating point (x0, u0): linearize().

#include <stdexcept>
#include <string>

#include <Eigen/Core>

#include "plantkit/detail/checks.hpp"
#include "plantkit/detail/macros.hpp"
#include "plantkit/linear_model.hpp"
#include "plantkit/plant.hpp"

namespace plantkit {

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
