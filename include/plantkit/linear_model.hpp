#pragma once
/// @file
/// The two forms of a linear model: LinearModel, the fixed-size first-order Taylor model of a plant
/// about an operating point (what linearize() returns), and StateSpace, the dynamic-size
/// x' = A x + B u, y = C x + D u that every analysis function takes. A LinearModel converts to a
/// StateSpace implicitly, so `stability(model)`, `transfer_function(model, 0, 0)` and
/// `analyze(model)` all read the same.

#include <complex>

#include <Eigen/Core>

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
  /// f(x0, u0), zero at an equilibrium; for a discrete plant f(x0, u0) - x0, zero at a fixed point.
  Eigen::Matrix<double, NX, 1> residual;
  double sample_time = 0.0;  ///< 0 for a continuous plant, Ts [s] for a discrete one (DiscretePlant)

  /// True if max_i |residual_i| <= tol (absolute, in the units of x', or of x for a discrete plant).
  bool is_equilibrium(double tol = 1e-9) const {
    return residual.size() == 0 || residual.cwiseAbs().maxCoeff() <= tol;
  }

  /// The affine prediction of x' at (x, u), residual included (of x[k+1] - x0 for a discrete plant).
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

/// x' = A x + B u, y = C x + D u with A n x n, B n x m, C p x n, D p x m (dynamic sizes), or,
/// with a sample time Ts > 0, the discrete-time model x[k+1] = A x[k] + B u[k],
/// y[k] = C x[k] + D u[k]. The model carries its sample time, and every function that takes a
/// StateSpace reads it: stability is judged against the imaginary axis or the unit circle,
/// transfer functions are in s or z, a continuous-time design (lqr, lqe, c2d) refuses a discrete
/// model and a discrete one (dlqr, dlqe, d2c) a continuous model.
/// The constructors refuse matrices that do not fit together or hold a non-finite entry.
class StateSpace {
 public:
  /// @param sample_time 0 for continuous time (the default), or Ts > 0 [s] for discrete time.
  /// @throws std::invalid_argument naming the matrix and both shapes, if the shapes do not fit,
  ///         naming the matrix and the entry if it is not finite, or if the sample time is
  ///         negative or not finite.
  StateSpace(Eigen::MatrixXd A, Eigen::MatrixXd B, Eigen::MatrixXd C, Eigen::MatrixXd D, double sample_time = 0.0);

  /// The linear part (A, B, C, D) of a linearisation, in the deviations from its operating point
  /// (implicit: a LinearModel is accepted wherever a StateSpace is).
  template <int NX, int NU, int NY>
  StateSpace(const LinearModel<NX, NU, NY>& m)  // NOLINT(google-explicit-constructor)
      : StateSpace(m.A, m.B, m.C, m.D, m.sample_time) {}

  const Eigen::MatrixXd& A() const { return A_; }
  const Eigen::MatrixXd& B() const { return B_; }
  const Eigen::MatrixXd& C() const { return C_; }
  const Eigen::MatrixXd& D() const { return D_; }
  Eigen::Index nx() const { return A_.rows(); }  ///< number of states n
  Eigen::Index nu() const { return B_.cols(); }  ///< number of inputs m
  Eigen::Index ny() const { return C_.rows(); }  ///< number of outputs p
  double sample_time() const { return Ts_; }     ///< Ts [s], 0 for a continuous-time model
  bool is_discrete() const { return Ts_ > 0.0; }

  /// The single-input single-output channel from input `input` to output `output` (the same
  /// sample time).
  /// @throws std::out_of_range if an index is out of range.
  StateSpace channel(Eigen::Index output, Eigen::Index input) const;

  /// C (sI - A)^-1 B + D at the complex point s (the frequency s, or z for a discrete model: pass
  /// z = exp(j w Ts) for the frequency w), by a linear solve (no polynomials).
  /// @throws std::domain_error if s is an eigenvalue of A (to working precision).
  Eigen::MatrixXcd frequency_response(std::complex<double> s) const;

 private:
  Eigen::MatrixXd A_, B_, C_, D_;
  double Ts_ = 0.0;
};

}  // namespace plantkit
