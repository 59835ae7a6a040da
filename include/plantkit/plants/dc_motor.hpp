#pragma once
/// @file
/// Exercise 1.1: a DC motor driven by its armature voltage.

#include <array>
#include <string_view>

#include <Eigen/Core>

#include "plantkit/detail/macros.hpp"
#include "plantkit/parameters.hpp"
#include "plantkit/plant.hpp"

namespace plantkit {

/// Parameters of a DcMotor, SI units. Defaults are those of exercise 1.1.
struct DcMotorParams {
  double J = 0.02;  ///< rotor inertia [kg m^2], > 0
  double b = 0.05;  ///< viscous friction [N m s], >= 0
  double K = 0.02;  ///< torque constant = back-emf constant [N m/A = V s], >= 0
  double R = 1.0;   ///< armature resistance [Ohm], >= 0
  double L = 0.03;  ///< armature inductance [H], > 0

  static constexpr std::array<ParamInfo<DcMotorParams>, 5> info() {
    return {{{"J", "kg m^2", "rotor inertia", &DcMotorParams::J, Bound::positive},
             {"b", "N m s", "viscous friction", &DcMotorParams::b, Bound::nonnegative},
             {"K", "N m/A", "torque and back-emf constant", &DcMotorParams::K, Bound::nonnegative},
             {"R", "Ohm", "armature resistance", &DcMotorParams::R, Bound::nonnegative},
             {"L", "H", "armature inductance", &DcMotorParams::L, Bound::positive}}};
  }
};

/// Armature-controlled DC motor with a rigid rotor and shaft:
///
///     J theta'' = K i - b theta'                 (torque K i, viscous friction)
///     L i'      = V - R i - K theta'             (Kirchhoff; back-emf e = K theta')
///
/// State x = [theta (rad), omega = theta' (rad/s), i (A)]; input u = [V (V)];
/// output y = [theta, omega]. theta is positive in the direction the torque K i > 0 turns
/// the shaft; zero is wherever the encoder reads zero (the model is invariant in theta).
/// Linear: the Jacobians are constant.
/// @tparam T double, or an autodiff scalar.
template <typename T = double>
class DcMotor {
 public:
  using Scalar = T;
  using Params = DcMotorParams;
  static constexpr int nx = 3, nu = 1, ny = 2;
  using State = Eigen::Matrix<T, nx, 1>;
  using Input = Eigen::Matrix<T, nu, 1>;
  using Output = Eigen::Matrix<T, ny, 1>;
  template <typename U>
  using rebind = DcMotor<U>;

  static constexpr std::string_view name = "dc_motor";
  static constexpr std::array<SignalInfo, nx> states{{
      {"theta", "rad", "shaft angle"},
      {"omega", "rad/s", "shaft angular velocity theta'"},
      {"i", "A", "armature current"},
  }};
  static constexpr std::array<SignalInfo, nu> inputs{{{"V", "V", "armature voltage"}}};
  static constexpr std::array<SignalInfo, ny> outputs{{
      {"theta", "rad", "shaft angle"},
      {"omega", "rad/s", "shaft angular velocity"},
  }};
  /// The equations of motion as f implements them, one line each (printed by the exercises).
  static constexpr std::array<std::string_view, 3> equations{{
      "J theta'' = K i - b theta'            (torque K i, viscous friction b)",
      "L i'      = V - R i - K theta'        (back-emf e = K theta'; the notes' e = L theta' is a slip)",
      "state x = [theta, omega, i], input u = [V], output y = [theta, omega]",
  }};


  /// @throws std::invalid_argument naming the parameter, if one is non-finite, subnormal or out
  ///         of range, or if a coefficient of the model (b/J, K/J, K/L, R/L, 1/L) overflows.
  explicit DcMotor(const Params& p = {}) : p_(p) {
    validate_parameters(p_, name);
    // The model's coefficients, divided once here rather than in every call of f and dfdx.
    a22_ = -p_.b / p_.J;
    a23_ = p_.K / p_.J;
    a32_ = -p_.K / p_.L;
    a33_ = -p_.R / p_.L;
    b3_ = 1.0 / p_.L;
    require_derived(a22_, false, "-b / J", p_, {"b", "J"}, name);
    require_derived(a23_, false, "K / J", p_, {"K", "J"}, name);
    require_derived(a32_, false, "-K / L", p_, {"K", "L"}, name);
    require_derived(a33_, false, "-R / L", p_, {"R", "L"}, name);
    require_derived(b3_, true, "1 / L", p_, {"L"}, name);
  }

  const Params& params() const { return p_; }

  PLANTKIT_ALWAYS_INLINE State f(const State& x, const Input& u) const {
    State xdot;
    xdot << x(1), a22_ * x(1) + a23_ * x(2), a32_ * x(1) + a33_ * x(2) + b3_ * u(0);
    return xdot;
  }

  PLANTKIT_ALWAYS_INLINE Output h(const State& x, const Input& /*u*/) const { return x.template head<ny>(); }

  PLANTKIT_ALWAYS_INLINE Eigen::Matrix<T, nx, nx> dfdx(const State& /*x*/, const Input& /*u*/) const {
    Eigen::Matrix<T, nx, nx> A;
    A << T(0), T(1), T(0),        //
        T(0), T(a22_), T(a23_),  //
        T(0), T(a32_), T(a33_);
    return A;
  }

  PLANTKIT_ALWAYS_INLINE Eigen::Matrix<T, nx, nu> dfdu(const State& /*x*/, const Input& /*u*/) const {
    Eigen::Matrix<T, nx, nu> B;
    B << T(0), T(0), T(b3_);
    return B;
  }

  PLANTKIT_ALWAYS_INLINE Eigen::Matrix<T, ny, nx> dhdx(const State& /*x*/, const Input& /*u*/) const {
    Eigen::Matrix<T, ny, nx> C = Eigen::Matrix<T, ny, nx>::Zero();
    C(0, 0) = T(1);
    C(1, 1) = T(1);
    return C;
  }

  PLANTKIT_ALWAYS_INLINE Eigen::Matrix<T, ny, nu> dhdu(const State& /*x*/, const Input& /*u*/) const {
    return Eigen::Matrix<T, ny, nu>::Zero();
  }

 private:
  Params p_;
  double a22_, a23_, a32_, a33_, b3_;  // -b/J, K/J, -K/L, -R/L, 1/L
};

}  // namespace plantkit
