#pragma once
// G(s) of a state-space model to about a unit roundoff by iterative refinement. Internal.

#include <complex>
#include <optional>

#include <Eigen/Core>

#include "plantkit/balance.hpp"
#include "plantkit/linear_model.hpp"

namespace plantkit::detail {

/// G at a point to about a unit roundoff whatever the conditioning of the realisation (below
/// 1/eps): x = (z I - A)^-1 B from M x = beta B, M = alpha I - beta A, z = alpha / beta, by a
/// dense LU of M in double refined with residuals beta B - alpha x + beta A x summed in twice the
/// working precision against A itself, x kept as a pair of doubles (mixed-precision iterative
/// refinement; Higham, Accuracy and Stability of Numerical Algorithms, 2nd ed., section 12.1), and
/// C x + D summed the same way. The point is alpha = jw, beta = 1 (continuous) or alpha = 1 + jt,
/// beta = 1 - jt (discrete: z = e^{jw Ts} with t = tan(w Ts / 2), on the unit circle exactly,
/// where a rounded e^{jw Ts} would move G by eps over the distance of a pole from the circle).
/// The Hessenberg solve of FrequencyEvaluator is backward stable: its relative error is
/// cond(s I - A) eps, 3e-7 at the peak of a lightly damped model with entries of 1e3, far above
/// the rtol of a norm. The matrices must be the model's up to exact scalings (powers of 2).
class RefinedResponse {
 public:
  RefinedResponse(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& C, const Eigen::MatrixXd& D)
      : A_(A), B_(B), C_(C), D_(D) {}

  /// G(alpha / beta); empty where the refinement does not contract to a unit roundoff (the point
  /// within the rounding of a pole).
  /// Of `sys` balanced (exactly: balance()), its input and output scales folded into B and C,
  /// so that at() gives G itself; the balancing's time unit is 2^e, and a point s of the model is
  /// s / 2^e here (e = 0 for a discrete model).
  static RefinedResponse balanced(const StateSpace& sys);
  /// The same from `b`, balance(sys) when the caller has it.
  static RefinedResponse balanced(const StateSpace& sys, const BalancedSystem& b);

  std::optional<Eigen::MatrixXcd> at(std::complex<double> alpha, std::complex<double> beta) const;

  /// G and dG/dp at the point alpha(p) / beta(p), alpha and beta moving at the rates dalpha and
  /// dbeta: x' = dx/dp from M x' = dbeta B - dalpha x + dbeta A x (the derivative of M x = beta B),
  /// its right side summed in twice the working precision from the refined x and x' refined as x
  /// is. dG/dp = C x'. Empty as at().
  struct WithDerivative {
    Eigen::MatrixXcd G, dG;
  };
  std::optional<WithDerivative> derivative_at(std::complex<double> alpha, std::complex<double> beta, std::complex<double> dalpha,
                                              std::complex<double> dbeta) const;

 private:
  Eigen::MatrixXd A_, B_, C_, D_;
};

/// c A^(r-1) b (r >= 1), the r-th Markov parameter of a channel (its gain k when r is its
/// relative degree), each product A v summed in twice the working precision with v kept as a
/// pair of doubles, rounded once at the end: exact where the entries are small integers, and
/// within a unit roundoff unless the terms cancel by more than about 2^50.
double markov_parameter(const Eigen::MatrixXd& A, const Eigen::Ref<const Eigen::VectorXd>& b, const Eigen::Ref<const Eigen::RowVectorXd, 0, Eigen::InnerStride<>>& c,
                        int r);

}  // namespace plantkit::detail
