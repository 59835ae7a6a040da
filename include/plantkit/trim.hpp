#pragma once
/// @file
/// Trim: find an equilibrium f(x, u) = 0 with some entries of x and u held fixed.

#include <array>
#include <cmath>
#include <cstddef>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "plantkit/detail/checks.hpp"
#include "plantkit/format.hpp"
#include "plantkit/plant.hpp"

namespace plantkit {

namespace detail {
// The plant-independent linear algebra of trim's Newton iteration, compiled once in the library
// (src/trim.cpp) rather than in every program that trims a plant.
/// The numerical rank of J: its singular values above rank_tolerance times the largest.
Eigen::Index trim_rank(const Eigen::MatrixXd& J, double rank_tolerance);
/// The minimum-norm least-squares step -J^+ F, J's rank decided by a complete orthogonal
/// decomposition with the threshold rank_tolerance.
Eigen::VectorXd trim_newton_step(const Eigen::MatrixXd& J, const Eigen::VectorXd& F, double rank_tolerance);
}  // namespace detail

/// Why trim failed.
enum class TrimFailure {
  underdetermined,  ///< more free unknowns than independent equations: no isolated solution
  overdetermined,   ///< fewer free unknowns than equations, and no exact solution
  no_solution,      ///< Newton stopped at a least-squares minimum with |f| > tolerance
  not_converged,    ///< the iteration limit was reached
  not_finite,       ///< f or its Jacobian is not finite at the guess or on the way (the plant overflows there)
};

/// Thrown by trim() when no isolated, finite equilibrium was found: the one error type of trim()
/// beside std::invalid_argument for a malformed problem. what() says which case and why.
class TrimError : public std::runtime_error {
 public:
  TrimError(TrimFailure reason, const std::string& what) : std::runtime_error(what), reason_(reason) {}
  TrimFailure reason() const { return reason_; }

 private:
  TrimFailure reason_;
};

/// What to solve: x and u hold the fixed values and the initial guesses of the free entries;
/// x_fixed[i] / u_fixed[j] say which entries are held.
template <Plant P>
struct TrimSpec {
  typename P::State x = P::State::Zero();
  typename P::Input u = P::Input::Zero();
  std::array<bool, P::nx> x_fixed{};
  std::array<bool, P::nu> u_fixed{};

  /// Hold the whole state at `x` and solve for the input (starting from `u_guess`): the input
  /// that keeps the plant at rest at x.
  static TrimSpec hold_state(const typename P::State& x,
                             const typename P::Input& u_guess = P::Input::Zero()) {
    TrimSpec s;
    s.x = x;
    s.u = u_guess;
    s.x_fixed.fill(true);
    s.u_fixed.fill(false);
    return s;
  }
};

/// Tolerances of trim().
struct TrimOptions {
  double tolerance = 1e-10;      ///< converged when max_i |f_i(x, u)| <= tolerance (units of x')
  int max_iterations = 100;      ///< Newton iterations before giving up
  double rank_tolerance = 1e-9;  ///< singular values below rank_tolerance * largest count as zero
};

/// The equilibrium found by trim().
template <Plant P>
struct TrimResult {
  typename P::State x;   ///< state at the equilibrium
  typename P::Input u;   ///< input at the equilibrium
  double residual_norm;  ///< max_i |f_i(x, u)|
  int iterations;        ///< Newton iterations taken
};

/// Solves f(x, u) = 0 for the free entries of x and u by Newton's method on the analytic
/// Jacobians: each step is the minimum-norm least-squares solution of J dz = -f (complete
/// orthogonal decomposition, so that rank-deficient and rectangular J are handled), damped by
/// a backtracking line search on |f|^2.
/// @returns the equilibrium, unique near the guess: the Jacobian of f with respect to the free
///          unknowns has full column rank there.
/// @throws std::invalid_argument if a fixed value or guess is non-finite, or an option is out of range.
/// @throws TrimError (reason() says which) if the problem is under-determined (more free unknowns
///         than independent equations), over-determined without exact solution, has no solution
///         near the guess (a least-squares minimum with f != 0), did not converge, or f or its
///         Jacobian is not finite at the guess. Nothing else: a returned equilibrium is finite.
template <DoublePlant P>
  requires ContinuousPlant<P>
TrimResult<P> trim(const P& plant, const TrimSpec<P>& spec, const TrimOptions& opt = {}) {
  using Eigen::Index;
  constexpr int nx = P::nx;
  constexpr int nu = P::nu;
  detail::require_finite(spec.x, P::states, "trim: x");
  detail::require_finite(spec.u, P::inputs, "trim: u");
  if (!(opt.tolerance > 0.0) || !std::isfinite(opt.tolerance)) {
    throw std::invalid_argument("trim: tolerance = " + format_double(opt.tolerance) + " must be finite and > 0");
  }
  if (opt.max_iterations < 0) throw std::invalid_argument("trim: max_iterations = " + std::to_string(opt.max_iterations) + " must be >= 0");
  if (!(opt.rank_tolerance > 0.0 && opt.rank_tolerance < 1.0)) {
    throw std::invalid_argument("trim: rank_tolerance = " + format_double(opt.rank_tolerance) + " must be in (0, 1)");
  }

  // Free unknowns z: indices into [x; u].
  std::vector<int> free;
  std::string free_names;
  for (int i = 0; i < nx + nu; ++i) {
    const bool fixed = i < nx ? spec.x_fixed[static_cast<std::size_t>(i)]
                              : spec.u_fixed[static_cast<std::size_t>(i - nx)];
    if (!fixed) {
      free.push_back(i);
      free_names += (free_names.empty() ? "" : ", ");
      free_names += i < nx ? P::states[static_cast<std::size_t>(i)].name
                           : P::inputs[static_cast<std::size_t>(i - nx)].name;
    }
  }
  const Index nz = static_cast<Index>(free.size());
  const auto count = [](Index n, const char* what) {
    return std::to_string(n) + " " + what + (n == 1 ? "" : "s");
  };
  if (nz > nx) {
    throw TrimError(TrimFailure::underdetermined,
                    "trim: under-determined: " + count(nz, "free unknown") + " (" + free_names +
                        ") but only " + count(nx, "equation") + " f(x, u) = 0; fix more entries");
  }

  typename P::State x = spec.x;
  typename P::Input u = spec.u;
  const auto set_z = [&](const Eigen::VectorXd& z) {
    for (Index k = 0; k < nz; ++k) {
      const int i = free[static_cast<std::size_t>(k)];
      if (i < nx) x(i) = z(k); else u(i - nx) = z(k);
    }
  };
  Eigen::VectorXd z(nz);
  for (Index k = 0; k < nz; ++k) {
    const int i = free[static_cast<std::size_t>(k)];
    z(k) = i < nx ? x(i) : u(i - nx);
  }
  const auto jacobian = [&]() {
    const Eigen::Matrix<double, nx, nx> A = plant.dfdx(x, u);
    const Eigen::Matrix<double, nx, nu> B = plant.dfdu(x, u);
    Eigen::MatrixXd J(nx, nz);
    for (Index k = 0; k < nz; ++k) {
      const int i = free[static_cast<std::size_t>(k)];
      if (i < nx) J.col(k) = A.col(i); else J.col(k) = B.col(i - nx);
    }
    return J;
  };
  const auto norm_inf = [](const auto& v) { return v.size() == 0 ? 0.0 : v.cwiseAbs().maxCoeff(); };

  Eigen::Matrix<double, nx, 1> F = plant.f(x, u);
  if (!F.allFinite()) {
    throw TrimError(TrimFailure::not_finite, "trim: f(x, u) is not finite at the initial guess: f = " +
                                                 format_values(F.data(), nx));
  }
  for (int it = 0; it <= opt.max_iterations; ++it) {
    const double r = norm_inf(F);
    const Eigen::MatrixXd J = jacobian();
    if (!J.allFinite()) {
      throw TrimError(TrimFailure::not_finite, std::string("trim: the Jacobian of f is not finite ") +
                                                   (it == 0 ? std::string("at the initial guess") : "after " + count(it, "iteration")) +
                                                   " (the plant overflows there)");
    }
    if (r <= opt.tolerance) {
      if (nz > 0) {
        const Index rank = detail::trim_rank(J, opt.rank_tolerance);
        if (rank < nz) {
          throw TrimError(TrimFailure::underdetermined,
                          "trim: under-determined: the equilibrium is not isolated in the free "
                          "unknowns (" + free_names + "): the Jacobian of f with respect to them has rank " +
                              std::to_string(rank) + " < " + std::to_string(nz) + "; fix more entries");
        }
      }
      return TrimResult<P>{x, u, r, it};
    }
    const auto stationary = [&](const std::string& why) {
      const std::string res = format_double(r);
      if (nz < nx) {
        return TrimError(TrimFailure::overdetermined,
                         "trim: over-determined: " + count(nx, "equation") + " f(x, u) = 0 in " +
                             count(nz, "free unknown") + (nz ? " (" + free_names + ")" : "") +
                             " have no exact solution (" + why + "; max |f| = " + res + ")");
      }
      return TrimError(TrimFailure::no_solution,
                       "trim: no solution near the initial guess: Newton stopped at a "
                       "least-squares minimum of |f|^2 with max |f| = " + res + " (" + why + ")");
    };
    if (nz == 0) throw stationary("every entry is fixed");
    if (it == opt.max_iterations) break;

    const Eigen::VectorXd g = J.transpose() * F;  // gradient of |f|^2 / 2
    if (g.norm() <= 1e-12 * J.norm() * F.norm()) throw stationary("the gradient of |f|^2 vanishes");
    const Eigen::VectorXd dz = detail::trim_newton_step(J, F, opt.rank_tolerance);
    const double slope = F.dot(J * dz);  // directional derivative of |f|^2 / 2, <= 0
    const double phi = 0.5 * F.squaredNorm();
    double alpha = 1.0;
    bool accepted = false;
    for (int ls = 0; ls < 40 && !accepted; ++ls, alpha *= 0.5) {
      set_z(z + alpha * dz);
      const Eigen::Matrix<double, nx, 1> Fn = plant.f(x, u);
      if (Fn.allFinite() && 0.5 * Fn.squaredNorm() <= phi + 1e-4 * alpha * slope) {
        z += alpha * dz;
        F = Fn;
        accepted = true;
      }
    }
    if (!accepted) {
      set_z(z);
      throw stationary("no step along the Newton direction reduces |f|");
    }
  }
  throw TrimError(TrimFailure::not_converged,
                  "trim: did not converge in " + count(opt.max_iterations, "iteration") +
                      " (max |f| = " + format_double(norm_inf(F)) + ")");
}

}  // namespace plantkit
