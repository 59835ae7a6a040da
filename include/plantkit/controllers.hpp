#pragma once
/// @file
/// Controllers that plug into simulate() as its input: a state feedback u = u0 - K (x - x0) with
/// optional input limits, which declares its Jacobian du/dx so that CVODE's BDF gets the exact
/// closed-loop Jacobian; and an observer-based output feedback (LQG), whose estimator state is
/// integrated with the plant's (ObserverLoop: the plant and the controller as one plant).

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include <Eigen/Core>

#include "plantkit/linear_model.hpp"
#include "plantkit/linearize.hpp"
#include "plantkit/plant.hpp"

namespace plantkit {

/// u = clamp(u0 - K (x - x0), lower, upper): a static state feedback about an operating point.
/// Callable as input(t, x), as simulate() wants, with the Jacobian du/dx = -K (zero rows where
/// an input is at a limit) for the closed-loop Jacobian.
template <Plant P>
class StateFeedback {
 public:
  using State = typename P::State;
  using Input = typename P::Input;
  using Gain = Eigen::Matrix<double, P::nu, P::nx>;

  /// @param K gain, nu x nx (lqr(...).K, place(...).K, or a user's); @param x0, u0 the operating point.
  /// @throws std::invalid_argument if K has the wrong shape or a non-finite entry, or x0, u0 are
  ///         not finite.
  StateFeedback(const Eigen::Ref<const Eigen::MatrixXd>& K, const State& x0, const Input& u0) : x0_(x0), u0_(u0) {
    if (K.rows() != P::nu || K.cols() != P::nx) {
      throw std::invalid_argument("StateFeedback: K is " + std::to_string(K.rows()) + "x" + std::to_string(K.cols()) +
                                  ", expected " + std::to_string(P::nu) + "x" + std::to_string(P::nx) + " (inputs x states)");
    }
    if (!K.allFinite()) throw std::invalid_argument("StateFeedback: K has a non-finite entry");
    if (!x0.allFinite() || !u0.allFinite()) throw std::invalid_argument("StateFeedback: the operating point is not finite");
    K_ = K;
    lower_.setConstant(-std::numeric_limits<double>::infinity());
    upper_.setConstant(std::numeric_limits<double>::infinity());
  }

  /// The feedback about a linear model's operating point.
  template <int NX, int NU, int NY>
  StateFeedback(const Eigen::Ref<const Eigen::MatrixXd>& K, const LinearModel<NX, NU, NY>& m)
      : StateFeedback(K, m.x0, m.u0) {}

  /// Input limits: each entry of u is clamped to [lower_i, upper_i] (infinite = no limit).
  /// @throws std::invalid_argument unless lower <= upper (no NaN).
  StateFeedback& with_limits(const Input& lower, const Input& upper) {
    for (int i = 0; i < P::nu; ++i) {
      if (!(lower(i) <= upper(i))) {
        throw std::invalid_argument("StateFeedback: the limits of input " + std::to_string(i) + " are not ordered (lower > upper, or NaN)");
      }
    }
    lower_ = lower;
    upper_ = upper;
    return *this;
  }

  Input operator()(double /*t*/, const State& x) const {
    return (u0_ - K_ * (x - x0_)).cwiseMax(lower_).cwiseMin(upper_);
  }

  /// du/dx at x: -K, with the rows of the inputs at a limit zero (the clamp's derivative from
  /// the side of the limit).
  Gain state_jacobian(double /*t*/, const State& x) const {
    const Input raw = u0_ - K_ * (x - x0_);
    Gain J = -K_;
    for (int i = 0; i < P::nu; ++i)
      if (raw(i) < lower_(i) || raw(i) > upper_(i)) J.row(i).setZero();
    return J;
  }

  const Gain& gain() const { return K_; }
  const State& x0() const { return x0_; }
  const Input& u0() const { return u0_; }

 private:
  Gain K_;
  State x0_;
  Input u0_;
  Input lower_, upper_;
};

namespace detail {

// "theta_hat", "estimate of theta" for each state of P, in storage that lives as long as the
// program (the SignalInfo views point into it).
template <Plant P>
const std::array<SignalInfo, 2 * P::nx>& observer_states() {
  static const std::array<std::string, 2 * P::nx> text = [] {
    std::array<std::string, 2 * P::nx> t;
    for (int i = 0; i < P::nx; ++i) {
      const SignalInfo& s = P::states[static_cast<std::size_t>(i)];
      t[static_cast<std::size_t>(2 * i)] = std::string(s.name) + "_hat";
      t[static_cast<std::size_t>(2 * i + 1)] = "estimate of " + std::string(s.name) + " (the observer's state)";
    }
    return t;
  }();
  static const std::array<SignalInfo, 2 * P::nx> info = [] {
    std::array<SignalInfo, 2 * P::nx> a{};
    for (int i = 0; i < P::nx; ++i) {
      a[static_cast<std::size_t>(i)] = P::states[static_cast<std::size_t>(i)];
      const SignalInfo& s = P::states[static_cast<std::size_t>(i)];
      a[static_cast<std::size_t>(P::nx + i)] = {text[static_cast<std::size_t>(2 * i)], s.unit,
                                                text[static_cast<std::size_t>(2 * i + 1)]};
    }
    return a;
  }();
  return info;
}

}  // namespace detail

/// The plant under observer-based output feedback (LQG with lqr and lqe gains), as one plant
/// whose state is [x; x^] (the plant's state and the observer's estimate of it):
///
///     u   = u0 - K (x^ - x0) + v                      (v: the loop's input, e.g. a disturbance; 0 to regulate)
///     x'  = f(x, u),  y = h(x, u)                     (the nonlinear plant)
///     x^' = r + A (x^ - x0) + B (u - u0) + L (y - y^),  y^ = y0 + C (x^ - x0) + D (u - u0)
///
/// with (A, B, C, D, x0, u0, y0, r) the linear model the design used. It satisfies Plant, with
/// analytic Jacobians, so simulate() integrates plant and observer together (and BDF sees the
/// whole closed loop), and linearize() of it gives the linear closed loop, whose eigenvalues are
/// those of A - B K and A - L C (the separation principle: a test).
template <DoublePlant P>
class ObserverLoop {
 public:
  using Scalar = double;
  static constexpr int nx = 2 * P::nx;
  static constexpr int nu = P::nu;
  static constexpr int ny = P::ny;
  using State = Eigen::Matrix<double, nx, 1>;
  using Input = Eigen::Matrix<double, nu, 1>;
  using Output = Eigen::Matrix<double, ny, 1>;
  using Model = LinearModelOf<P>;
  static inline const std::array<SignalInfo, nx>& states = detail::observer_states<P>();
  static constexpr const std::array<SignalInfo, nu>& inputs = P::inputs;
  static constexpr const std::array<SignalInfo, ny>& outputs = P::outputs;

  /// @param K state-feedback gain nu x nx; @param L observer gain nx x ny.
  /// @throws std::invalid_argument if a gain has the wrong shape or a non-finite entry.
  ObserverLoop(P plant, const Model& model, const Eigen::Ref<const Eigen::MatrixXd>& K,
               const Eigen::Ref<const Eigen::MatrixXd>& L)
      : plant_(std::move(plant)), m_(model) {
    if (K.rows() != P::nu || K.cols() != P::nx) throw std::invalid_argument("ObserverLoop: K must be inputs x states");
    if (L.rows() != P::nx || L.cols() != P::ny) throw std::invalid_argument("ObserverLoop: L must be states x outputs");
    if (!K.allFinite() || !L.allFinite()) throw std::invalid_argument("ObserverLoop: a gain has a non-finite entry");
    K_ = K;
    L_ = L;
  }

  /// [x0; x0]: plant and estimate at the operating point.
  State operating_state() const {
    State z;
    z << m_.x0, m_.x0;
    return z;
  }

  State f(const State& z, const Input& v) const {
    const auto x = z.template head<P::nx>();
    const auto xh = z.template tail<P::nx>();
    const typename P::Input u = control(z, v);
    const typename P::State xs = x;
    const typename P::Output y = plant_.h(xs, u);
    const typename P::Output yh = m_.y0 + m_.C * (xh - m_.x0) + m_.D * (u - m_.u0);
    State dz;
    dz << plant_.f(xs, u), m_.residual + m_.A * (xh - m_.x0) + m_.B * (u - m_.u0) + L_ * (y - yh);
    return dz;
  }
  Output h(const State& z, const Input& v) const { return plant_.h(typename P::State(z.template head<P::nx>()), control(z, v)); }

  Eigen::Matrix<double, nx, nx> dfdx(const State& z, const Input& v) const {
    const typename P::State xs = z.template head<P::nx>();
    const typename P::Input u = control(z, v);
    const auto fu = plant_.dfdu(xs, u);
    const auto hu = plant_.dhdu(xs, u);
    Eigen::Matrix<double, nx, nx> J;
    J.template topLeftCorner<P::nx, P::nx>() = plant_.dfdx(xs, u);
    J.template topRightCorner<P::nx, P::nx>() = -fu * K_;
    J.template bottomLeftCorner<P::nx, P::nx>() = L_ * plant_.dhdx(xs, u);
    J.template bottomRightCorner<P::nx, P::nx>() = m_.A - m_.B * K_ - L_ * m_.C - L_ * (hu - m_.D) * K_;
    return J;
  }
  Eigen::Matrix<double, nx, nu> dfdu(const State& z, const Input& v) const {
    const typename P::State xs = z.template head<P::nx>();
    const typename P::Input u = control(z, v);
    Eigen::Matrix<double, nx, nu> J;
    J << plant_.dfdu(xs, u), m_.B + L_ * (plant_.dhdu(xs, u) - m_.D);
    return J;
  }
  Eigen::Matrix<double, ny, nx> dhdx(const State& z, const Input& v) const {
    const typename P::State xs = z.template head<P::nx>();
    const typename P::Input u = control(z, v);
    Eigen::Matrix<double, ny, nx> J;
    J << plant_.dhdx(xs, u), -plant_.dhdu(xs, u) * K_;
    return J;
  }
  Eigen::Matrix<double, ny, nu> dhdu(const State& z, const Input& v) const {
    return plant_.dhdu(typename P::State(z.template head<P::nx>()), control(z, v));
  }

  /// The plant's input at loop state z and loop input v.
  typename P::Input control(const State& z, const Input& v) const {
    return m_.u0 - K_ * (z.template tail<P::nx>() - m_.x0) + v;
  }

 private:
  P plant_;
  Model m_;
  Eigen::Matrix<double, P::nu, P::nx> K_;
  Eigen::Matrix<double, P::nx, P::ny> L_;
};

}  // namespace plantkit
