#pragma once
/// @file
/// First-order Taylor approximation of a plant about an operating point (x0, u0): linearize().

#include <cmath>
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
/// @throws std::invalid_argument if x0 or u0 has a non-finite entry (the message names it);
///         std::domain_error if an entry of the model is not finite (the plant overflows at this
///         operating point; the message names the first such entry). A returned model is finite.
namespace detail {

/// The exact check behind linearize's screen: throws naming the first entry that is not finite,
/// returns if there is none.
template <class Model>
[[gnu::noinline, gnu::cold]] void throw_if_model_not_finite(const Model& m) {
  const auto first = [](const auto& M, const char* name) -> std::string {
    for (Eigen::Index j = 0; j < M.cols(); ++j)
      for (Eigen::Index i = 0; i < M.rows(); ++i)
        if (!std::isfinite(M(i, j))) {
          return std::string(name) + (M.cols() == 1 ? "[" + std::to_string(i) + "]"
                                                    : "(" + std::to_string(i) + "," + std::to_string(j) + ")") +
                 " = " + format_double(M(i, j));
        }
    return "";
  };
  std::string bad;
  for (const std::string& s : {first(m.residual, "f(x0, u0)"), first(m.y0, "h(x0, u0)"), first(m.A, "A"), first(m.B, "B"),
                               first(m.C, "C"), first(m.D, "D")}) {
    if (bad.empty()) bad = s;
  }
  if (bad.empty()) return;
  throw std::domain_error("linearize: the linear model is not finite at this operating point: " + bad +
                          " (the plant overflows there)");
}

}  // namespace detail

template <DoublePlant P>
PLANTKIT_ALWAYS_INLINE LinearModelOf<P> linearize(const P& plant, const typename P::State& x0,
                                                  const typename P::Input& u0) {
  detail::require_finite(x0, P::states, "linearize: x0");
  detail::require_finite(u0, P::inputs, "linearize: u0");
  // Local copies: the result cannot alias them, so the compiler may share sin/cos and other
  // common terms between f and the Jacobians.
  const typename P::State x = x0;
  const typename P::Input u = u0;
  LinearModelOf<P> m = [&]() PLANTKIT_ALWAYS_INLINE_LAMBDA {
    if constexpr (DiscretePlant<P> && requires { plant.step(x, u).f; plant.step(x, u).dfdx; plant.step(x, u).dfdu; }) {
      // A plant that computes its map and both Jacobians in one go (a discretised plant: one
      // integration with sensitivities instead of three).
      const auto s = plant.step(x, u);
      return LinearModelOf<P>{s.dfdx, s.dfdu, plant.dhdx(x, u), plant.dhdu(x, u), x, u, plant.h(x, u), s.f};
    } else {
      return LinearModelOf<P>{plant.dfdx(x, u), plant.dfdu(x, u), plant.dhdx(x, u), plant.dhdu(x, u),
                              x,                u,                plant.h(x, u),    plant.f(x, u)};
    }
  }();
  if constexpr (DiscretePlant<P>) {
    m.residual -= x;  // a discrete equilibrium is a fixed point of f
    m.sample_time = plant.sample_time();
  }
  const double sum = (detail::entry_sum(m.A) + detail::entry_sum(m.B)) + (detail::entry_sum(m.C) + detail::entry_sum(m.D)) +
                     (detail::entry_sum(m.y0) + detail::entry_sum(m.residual));
  if (detail::screen_fails(sum)) [[unlikely]] detail::throw_if_model_not_finite(m);
  return m;
}

}  // namespace plantkit
