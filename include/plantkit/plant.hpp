#pragma once
/// @file
/// The Plant concept: what generic plantkit code (linearize, trim, check_jacobians, the programs)
/// needs of a plant, and the vocabulary shared by every plant: signal and parameter descriptions.

#include <array>
#include <concepts>
#include <cstddef>
#include <string_view>

#include <Eigen/Core>

namespace plantkit {

/// Name, unit and meaning of one state, input or output.
struct SignalInfo {
  std::string_view name;         ///< short identifier, as in the notes: "theta", "x_dot"
  std::string_view unit;         ///< SI unit: "rad", "m/s", "V"
  std::string_view description;  ///< one line of meaning and sign convention
};

/// Allowed range of a parameter. Every parameter must also be finite.
enum class Bound {
  positive,     ///< value > 0
  nonnegative,  ///< value >= 0
};

/// Name, unit, meaning and range of one field of a parameter struct.
template <class Params>
struct ParamInfo {
  std::string_view name;         ///< the notes' symbol: "M", "lc"
  std::string_view unit;         ///< SI unit
  std::string_view description;  ///< one line of meaning
  double Params::*member;        ///< the field it describes
  Bound bound;                   ///< allowed range
};

/// A plant x' = f(x, u), y = h(x, u) with analytic Jacobians.
///
/// - `Scalar`: the scalar type (double, or an autodiff scalar);
/// - `nx`, `nu`, `ny`: dimensions, `static constexpr int`;
/// - `State`, `Input`, `Output`: fixed-size Eigen column vectors of `Scalar`;
/// - `f`, `h`, `dfdx`, `dfdu`, `dhdx`, `dhdu`: const members of (State, Input);
/// - `states`, `inputs`, `outputs`: `std::array<SignalInfo, n>` describing each entry.
template <class P>
concept Plant = requires(const P& p, const typename P::State& x, const typename P::Input& u) {
  typename P::Scalar;
  requires std::same_as<std::remove_cv_t<decltype(P::nx)>, int>;
  requires std::same_as<std::remove_cv_t<decltype(P::nu)>, int>;
  requires std::same_as<std::remove_cv_t<decltype(P::ny)>, int>;
  requires std::same_as<typename P::State, Eigen::Matrix<typename P::Scalar, P::nx, 1>>;
  requires std::same_as<typename P::Input, Eigen::Matrix<typename P::Scalar, P::nu, 1>>;
  requires std::same_as<typename P::Output, Eigen::Matrix<typename P::Scalar, P::ny, 1>>;
  { p.f(x, u) } -> std::same_as<typename P::State>;
  { p.h(x, u) } -> std::same_as<typename P::Output>;
  { p.dfdx(x, u) } -> std::same_as<Eigen::Matrix<typename P::Scalar, P::nx, P::nx>>;
  { p.dfdu(x, u) } -> std::same_as<Eigen::Matrix<typename P::Scalar, P::nx, P::nu>>;
  { p.dhdx(x, u) } -> std::same_as<Eigen::Matrix<typename P::Scalar, P::ny, P::nx>>;
  { p.dhdu(x, u) } -> std::same_as<Eigen::Matrix<typename P::Scalar, P::ny, P::nu>>;
  { P::states } -> std::convertible_to<std::array<SignalInfo, P::nx>>;
  { P::inputs } -> std::convertible_to<std::array<SignalInfo, P::nu>>;
  { P::outputs } -> std::convertible_to<std::array<SignalInfo, P::ny>>;
};

/// A Plant whose scalar is double: what linearize, trim and the programs work on.
template <class P>
concept DoublePlant = Plant<P> && std::same_as<typename P::Scalar, double>;

/// A discrete-time plant x[k+1] = f(x[k], u[k]), y[k] = h(x[k], u[k]): a Plant whose f is the
/// one-sample map (and dfdx, dfdu its Jacobians), with `sample_time()` > 0 [s]. linearize() gives
/// its discrete-time model; simulate() and trim() take continuous plants only.
template <class P>
concept DiscretePlant = Plant<P> && requires(const P& p) {
  { p.sample_time() } -> std::convertible_to<double>;
};

/// A continuous-time plant x' = f(x, u), y = h(x, u).
template <class P>
concept ContinuousPlant = Plant<P> && !DiscretePlant<P>;

/// A plant that can be rebuilt with another scalar from its parameters:
/// `typename P::template rebind<U>` is the same plant on scalar U, constructible from
/// `p.params()`. check_jacobians uses it to differentiate f and h automatically.
template <class P>
concept RebindablePlant = Plant<P> && requires(const P& p) {
  typename P::template rebind<double>;
  requires std::constructible_from<typename P::template rebind<double>, decltype(p.params())>;
};

/// A plant with a parameter struct described field by field (`Params::info()`), and a name.
/// The programs use it to print parameters and to set them by name.
template <class P>
concept ParametrizedPlant = Plant<P> && requires(const P& p) {
  typename P::Params;
  { p.params() } -> std::convertible_to<const typename P::Params&>;
  { P::Params::info() };
  { P::name } -> std::convertible_to<std::string_view>;
};

template <Plant P> using State = typename P::State;    ///< state vector of P
template <Plant P> using Input = typename P::Input;    ///< input vector of P
template <Plant P> using Output = typename P::Output;  ///< output vector of P

}  // namespace plantkit
