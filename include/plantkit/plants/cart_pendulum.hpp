#pragma once
/// @file
/// Exercises 1.2 and 1.4: an inverted pendulum on a cart.

#include <array>
#include <cmath>
#include <string_view>

#include <Eigen/Core>

#include "plantkit/detail/macros.hpp"
#include "plantkit/parameters.hpp"
#include "plantkit/plant.hpp"

namespace plantkit {

/// Parameters of a CartPendulum, SI units. Defaults are those the notes' numbers for
/// exercise 1.4 were computed with (the notes never state them).
struct CartPendulumParams {
  double M = 1.0;   ///< cart mass [kg], > 0
  double m = 0.3;   ///< pendulum point mass [kg], > 0
  double l = 0.3;   ///< rod length, pivot to the point mass [m], > 0
  double g = 9.81;  ///< gravitational acceleration [m/s^2], >= 0

  static constexpr std::array<ParamInfo<CartPendulumParams>, 4> info() {
    return {{{"M", "kg", "cart mass", &CartPendulumParams::M, Bound::positive},
             {"m", "kg", "pendulum point mass", &CartPendulumParams::m, Bound::positive},
             {"l", "m", "rod length", &CartPendulumParams::l, Bound::positive},
             {"g", "m/s^2", "gravitational acceleration", &CartPendulumParams::g,
              Bound::nonnegative}}};
  }
};

/// Inverted pendulum on a cart: a point mass m on a massless rod of length l, hinged on a cart
/// of mass M that a horizontal force u pushes along a frictionless rail.
///
///     (M + m) x'' + m l cos(theta) theta'' - m l sin(theta) theta'^2 = u
///     x'' cos(theta) + l theta'' = g sin(theta)
///
/// solved for the accelerations, with D(theta) = M + m sin(theta)^2 (>= M > 0, never singular):
///
///     theta'' = ((M + m) g sin(theta) - u cos(theta) - m l sin(theta) cos(theta) theta'^2) / (l D)
///     x''     = (u + m l sin(theta) theta'^2 - m g sin(theta) cos(theta)) / D
///
/// State x = [theta (rad), theta_dot (rad/s), x (m), x_dot (m/s)]; input u = [u (N)];
/// output y = [theta, x]. theta = 0 is upright, theta = pi hanging; theta > 0 tilts the mass
/// towards +x (mass at (x + l sin(theta), l cos(theta))). u > 0 pushes the cart towards +x.
/// @tparam T double, or an autodiff scalar.
template <typename T = double>
class CartPendulum {
 public:
  using Scalar = T;
  using Params = CartPendulumParams;
  static constexpr int nx = 4, nu = 1, ny = 2;
  using State = Eigen::Matrix<T, nx, 1>;
  using Input = Eigen::Matrix<T, nu, 1>;
  using Output = Eigen::Matrix<T, ny, 1>;
  template <typename U>
  using rebind = CartPendulum<U>;

  static constexpr std::string_view name = "cart_pendulum";
  static constexpr std::array<SignalInfo, nx> states{{
      {"theta", "rad", "rod angle from upright, > 0 towards +x"},
      {"theta_dot", "rad/s", "rod angular velocity"},
      {"x", "m", "cart position"},
      {"x_dot", "m/s", "cart velocity"},
  }};
  static constexpr std::array<SignalInfo, nu> inputs{{{"u", "N", "horizontal force on the cart"}}};
  static constexpr std::array<SignalInfo, ny> outputs{{
      {"theta", "rad", "rod angle from upright"},
      {"x", "m", "cart position"},
  }};
  /// The equations of motion as f implements them, one line each (printed by the exercises).
  static constexpr std::array<std::string_view, 6> equations{{
      "(M + m) x'' + m l cos(theta) theta'' - m l sin(theta) theta'^2 = u",
      "x'' cos(theta) + l theta'' = g sin(theta)",
      "solved, with D = M + m sin(theta)^2:",
      "theta'' = ((M + m) g sin(theta) - u cos(theta) - m l sin(theta) cos(theta) theta'^2) / (l D)",
      "x''     = (u + m l sin(theta) theta'^2 - m g sin(theta) cos(theta)) / D",
      "state x = [theta, theta_dot, x, x_dot] (theta = 0 upright), input u = [u], output y = [theta, x]",
  }};


  /// @throws std::invalid_argument naming the parameter, if one is non-finite, subnormal or out
  ///         of range, or if a product or quotient the model forms from them overflows.
  explicit CartPendulum(const Params& p = {}) : p_(p) {
    validate_parameters(p_, name);
    // f divides by l (M + m sin^2 theta) >= l M and multiplies (M + m) g, m l and m g.
    require_derived(p_.M + p_.m, true, "M + m", p_, {"M", "m"}, name);
    require_derived((p_.M + p_.m) * p_.g, false, "(M + m) g", p_, {"M", "m", "g"}, name);
    require_derived(p_.m * p_.l, true, "m l", p_, {"m", "l"}, name);
    require_derived(p_.m * p_.g, false, "m g", p_, {"m", "g"}, name);
    require_derived(p_.l * p_.M, true, "l M", p_, {"l", "M"}, name);
    require_derived(p_.l * (p_.M + p_.m), true, "l (M + m)", p_, {"l", "M", "m"}, name);
    require_derived(1.0 / (p_.l * p_.M), true, "1 / (l M)", p_, {"l", "M"}, name);
  }

  const Params& params() const { return p_; }

  PLANTKIT_ALWAYS_INLINE State f(const State& x, const Input& u) const {
    using std::cos;
    using std::sin;
    const T s = sin(x(0));
    const T c = cos(x(0));
    const T w2 = x(1) * x(1);
    const T D = p_.M + p_.m * s * s;
    State xdot;
    xdot(0) = x(1);
    xdot(1) = ((p_.M + p_.m) * p_.g * s - u(0) * c - p_.m * p_.l * s * c * w2) / (p_.l * D);
    xdot(2) = x(3);
    xdot(3) = (u(0) + p_.m * p_.l * s * w2 - p_.m * p_.g * s * c) / D;
    return xdot;
  }

  PLANTKIT_ALWAYS_INLINE Output h(const State& x, const Input& /*u*/) const {
    Output y;
    y << x(0), x(2);
    return y;
  }

  PLANTKIT_ALWAYS_INLINE Eigen::Matrix<T, nx, nx> dfdx(const State& x, const Input& u) const {
    using std::cos;
    using std::sin;
    const T s = sin(x(0));
    const T c = cos(x(0));
    const T w = x(1);
    const T w2 = w * w;
    const T c2 = c * c - s * s;  // cos(2 theta)
    const T D = p_.M + p_.m * s * s;
    const T dD = 2 * p_.m * s * c;  // dD/dtheta
    const T N2 = (p_.M + p_.m) * p_.g * s - u(0) * c - p_.m * p_.l * s * c * w2;
    const T N4 = u(0) + p_.m * p_.l * s * w2 - p_.m * p_.g * s * c;
    const T dN2 = (p_.M + p_.m) * p_.g * c + u(0) * s - p_.m * p_.l * c2 * w2;
    const T dN4 = p_.m * p_.l * c * w2 - p_.m * p_.g * c2;
    // Every entry written once (a Zero() and then the entries made GCC clear the matrix with
    // `rep stos`, slow to start for 128 bytes).
    Eigen::Matrix<T, nx, nx> A;
    A << T(0), T(1), T(0), T(0),
         (dN2 * D - N2 * dD) / (p_.l * D * D), -2 * p_.m * s * c * w / D, T(0), T(0),
         T(0), T(0), T(0), T(1),
         (dN4 * D - N4 * dD) / (D * D), 2 * p_.m * p_.l * s * w / D, T(0), T(0);
    return A;
  }

  PLANTKIT_ALWAYS_INLINE Eigen::Matrix<T, nx, nu> dfdu(const State& x, const Input& /*u*/) const {
    using std::cos;
    using std::sin;
    const T s = sin(x(0));
    const T c = cos(x(0));
    const T D = p_.M + p_.m * s * s;
    Eigen::Matrix<T, nx, nu> B;
    B << T(0), -c / (p_.l * D), T(0), 1.0 / D;
    return B;
  }

  PLANTKIT_ALWAYS_INLINE Eigen::Matrix<T, ny, nx> dhdx(const State& /*x*/, const Input& /*u*/) const {
    Eigen::Matrix<T, ny, nx> C = Eigen::Matrix<T, ny, nx>::Zero();
    C(0, 0) = T(1);
    C(1, 2) = T(1);
    return C;
  }

  PLANTKIT_ALWAYS_INLINE Eigen::Matrix<T, ny, nu> dhdu(const State& /*x*/, const Input& /*u*/) const {
    return Eigen::Matrix<T, ny, nu>::Zero();
  }

 private:
  Params p_;
};

}  // namespace plantkit
