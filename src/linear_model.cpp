#include "plantkit/linear_model.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include <Eigen/LU>

namespace plantkit {
namespace {

std::string shape(const Eigen::MatrixXd& M) {
  return std::to_string(M.rows()) + "x" + std::to_string(M.cols());
}

}  // namespace

StateSpace::StateSpace(Eigen::MatrixXd A, Eigen::MatrixXd B, Eigen::MatrixXd C, Eigen::MatrixXd D, double sample_time)
    : A_(std::move(A)), B_(std::move(B)), C_(std::move(C)), D_(std::move(D)), Ts_(sample_time) {
  if (!(sample_time >= 0.0) || !std::isfinite(sample_time)) {
    throw std::invalid_argument("StateSpace: the sample time " + std::to_string(sample_time) +
                                " is not a finite number >= 0 (0 means continuous time)");
  }
  const auto refuse = [&](const std::string& why) {
    throw std::invalid_argument("StateSpace: " + why + " (A " + shape(A_) + ", B " + shape(B_) +
                                ", C " + shape(C_) + ", D " + shape(D_) + ")");
  };
  if (A_.rows() != A_.cols()) refuse("A must be square");
  if (B_.rows() != A_.rows()) refuse("B must have as many rows as A");
  if (C_.cols() != A_.cols()) refuse("C must have as many columns as A");
  if (D_.rows() != C_.rows() || D_.cols() != B_.cols()) refuse("D must be (rows of C) x (columns of B)");
  const std::pair<const char*, const Eigen::MatrixXd*> all[] = {{"A", &A_}, {"B", &B_}, {"C", &C_}, {"D", &D_}};
  for (const auto& [name, M] : all) {
    if (!M->allFinite()) refuse(std::string(name) + " has a non-finite entry");
  }
}

StateSpace StateSpace::channel(Eigen::Index output, Eigen::Index input) const {
  if (output < 0 || output >= ny() || input < 0 || input >= nu()) {
    throw std::out_of_range("StateSpace::channel: (output " + std::to_string(output) + ", input " +
                            std::to_string(input) + ") is outside " + std::to_string(ny()) + " outputs x " +
                            std::to_string(nu()) + " inputs");
  }
  return StateSpace(A_, B_.col(input), C_.row(output), D_.block(output, input, 1, 1), Ts_);
}

Eigen::MatrixXcd StateSpace::frequency_response(std::complex<double> s) const {
  const Eigen::Index n = nx();
  const Eigen::MatrixXcd M = s * Eigen::MatrixXcd::Identity(n, n) - A_.cast<std::complex<double>>();
  Eigen::MatrixXcd G = D_.cast<std::complex<double>>();
  if (n == 0) return G;
  const Eigen::FullPivLU<Eigen::MatrixXcd> lu(M);
  if (!lu.isInvertible()) {
    throw std::domain_error("StateSpace::frequency_response: s is an eigenvalue of A");
  }
  G += C_.cast<std::complex<double>>() * lu.solve(B_.cast<std::complex<double>>());
  return G;
}

}  // namespace plantkit
