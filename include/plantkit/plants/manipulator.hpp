#pragma once
/// @file
/// Exercises 1.3 and 1.5: a single-link manipulator carrying a load at its tip.

#include <array>
#include <cmath>
#include <stdexcept>
#include <string>
#include <string_view>

#include <Eigen/Core>

#include "plantkit/detail/macros.hpp"
#include "plantkit/parameters.hpp"
#include "plantkit/plant.hpp"

namespace plantkit {

/// Parameters of a Manipulator, SI units. Defaults are those stated in exercise 1.3.
struct ManipulatorParams {
  double M = 3.52;  ///< link mass [kg], > 0
  double m = 0.66;  ///< load mass at the tip [kg], >= 0
  double l = 1.4;   ///< link length, axis to load [m], > 0
  double lc = 0.5;  ///< axis to the link's centre of gravity [m], > 0 and <= l
  double B = 0.01;  ///< viscous friction at the axis [N m s], >= 0
  double g = 9.81;  ///< gravitational acceleration [m/s^2], >= 0

  static constexpr std::array<ParamInfo<ManipulatorParams>, 6> info() {
    return {{{"M", "kg", "link mass", &ManipulatorParams::M, Bound::positive},
             {"m", "kg", "load mass at the tip", &ManipulatorParams::m, Bound::nonnegative},
             {"l", "m", "link length", &ManipulatorParams::l, Bound::positive},
             {"lc", "m", "axis to link centre of gravity", &ManipulatorParams::lc, Bound::positive},
             {"B", "N m s", "viscous friction at the axis", &ManipulatorParams::B,
              Bound::nonnegative},
             {"g", "m/s^2", "gravitational acceleration", &ManipulatorParams::g,
              Bound::nonnegative}}};
  }

  /// Inertia about the axis, M lc^2 + m l^2 [kg m^2] (link as a point mass at lc, as in the notes).
  constexpr double inertia() const { return M * lc * lc + m * l * l; }
  /// Gravity moment coefficient M lc + m l [kg m]: the gravity torque is (M lc + m l) g cos(theta).
  constexpr double first_moment() const { return M * lc + m * l; }
};

/// Single link rotating in a vertical plane about a horizontal axis, with a load at the tip:
///
///     (M lc^2 + m l^2) theta'' + (M lc + m l) g cos(theta) + B theta' = u
///
/// State x = [theta (rad), theta_dot (rad/s)]; input u = [u (N m)]; output y = [theta].
/// theta is the angle between the link and the horizontal, positive upwards (theta = pi/2 points
/// the link straight up); u > 0 turns the link towards positive theta.
/// Equilibria: theta' = 0 and u = (M lc + m l) g cos(theta).
/// @tparam T double, or an autodiff scalar.
template <typename T = double>
class Manipulator {
 public:
  using Scalar = T;
  using Params = ManipulatorParams;
  static constexpr int nx = 2, nu = 1, ny = 1;
  using State = Eigen::Matrix<T, nx, 1>;
  using Input = Eigen::Matrix<T, nu, 1>;
  using Output = Eigen::Matrix<T, ny, 1>;
  template <typename U>
  using rebind = Manipulator<U>;

  static constexpr std::string_view name = "manipulator";
  static constexpr std::array<SignalInfo, nx> states{{
      {"theta", "rad", "link angle from the horizontal, > 0 upwards"},
      {"theta_dot", "rad/s", "link angular velocity"},
  }};
  static constexpr std::array<SignalInfo, nu> inputs{{{"u", "N m", "joint torque"}}};
  static constexpr std::array<SignalInfo, ny> outputs{{{"theta", "rad", "link angle"}}};
  /// The equations of motion as f implements them, one line each (printed by the exercises).
  static constexpr std::array<std::string_view, 3> equations{{
      "(M lc^2 + m l^2) theta'' + (M lc + m l) g cos(theta) + B theta' = u",
      "theta from the horizontal, > 0 upwards; the link is a point mass M at lc, the load m at l",
      "state x = [theta, theta_dot], input u = [u], output y = [theta]",
  }};


  /// @throws std::invalid_argument naming the parameter, if one is non-finite, subnormal or out
  ///         of range, if a coefficient of the model (the inertia, its inverse, friction and
  ///         gravity over the inertia) overflows, or if lc > l (the centre of gravity must lie on the link).
  explicit Manipulator(const Params& p = {}) : p_(p) {
    validate_parameters(p_, name);
    if (p_.lc > p_.l) {
      throw std::invalid_argument("manipulator parameter lc = " + format_double(p_.lc) +
                                  " is not allowed: the centre of gravity must lie on the link, "
                                  "lc <= l = " + format_double(p_.l) + " [m]");
    }
    // theta'' = (u - B theta' - (M lc + m l) g cos(theta)) / I, with the divisions done once.
    inv_inertia_ = 1.0 / p_.inertia();
    friction_ = p_.B * inv_inertia_;
    gravity_ = p_.first_moment() * p_.g * inv_inertia_;
    require_derived(p_.inertia(), true, "the inertia M lc^2 + m l^2", p_, {"M", "lc", "m", "l"}, name);
    require_derived(inv_inertia_, true, "1 / (M lc^2 + m l^2)", p_, {"M", "lc", "m", "l"}, name);
    require_derived(friction_, false, "B / (M lc^2 + m l^2)", p_, {"B", "M", "lc", "m", "l"}, name);
    require_derived(gravity_, false, "(M lc + m l) g / (M lc^2 + m l^2)", p_, {"M", "lc", "m", "l", "g"}, name);
  }

  const Params& params() const { return p_; }

  PLANTKIT_ALWAYS_INLINE State f(const State& x, const Input& u) const {
    using std::cos;
    State xdot;
    xdot(0) = x(1);
    xdot(1) = inv_inertia_ * u(0) - friction_ * x(1) - gravity_ * cos(x(0));
    return xdot;
  }

  PLANTKIT_ALWAYS_INLINE Output h(const State& x, const Input& /*u*/) const { return x.template head<ny>(); }

  PLANTKIT_ALWAYS_INLINE Eigen::Matrix<T, nx, nx> dfdx(const State& x, const Input& /*u*/) const {
    using std::sin;
    Eigen::Matrix<T, nx, nx> A;
    A << T(0), T(1),  //
        gravity_ * sin(x(0)), T(-friction_);
    return A;
  }

  PLANTKIT_ALWAYS_INLINE Eigen::Matrix<T, nx, nu> dfdu(const State& /*x*/, const Input& /*u*/) const {
    Eigen::Matrix<T, nx, nu> B;
    B << T(0), T(inv_inertia_);
    return B;
  }

  PLANTKIT_ALWAYS_INLINE Eigen::Matrix<T, ny, nx> dhdx(const State& /*x*/, const Input& /*u*/) const {
    Eigen::Matrix<T, ny, nx> C;
    C << T(1), T(0);
    return C;
  }

  PLANTKIT_ALWAYS_INLINE Eigen::Matrix<T, ny, nu> dhdu(const State& /*x*/, const Input& /*u*/) const {
    return Eigen::Matrix<T, ny, nu>::Zero();
  }

 private:
  Params p_;
  double inv_inertia_, friction_, gravity_;  // 1/I, B/I, (M lc + m l) g / I
};

}  // namespace plantkit
