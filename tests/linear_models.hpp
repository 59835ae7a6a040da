#pragma once
// Small linear models written out for the frequency- and time-domain tests.

#include <initializer_list>

#include <Eigen/Core>

#include "plantkit/linear_model.hpp"

namespace plantkit::test {

/// A matrix from its rows: M({{1, 2}, {3, 4}}).
inline Eigen::MatrixXd M(std::initializer_list<std::initializer_list<double>> rows) {
  Eigen::MatrixXd m(static_cast<Eigen::Index>(rows.size()), static_cast<Eigen::Index>(rows.begin()->size()));
  Eigen::Index i = 0;
  for (const auto& r : rows) {
    Eigen::Index j = 0;
    for (const double v : r) m(i, j++) = v;
    ++i;
  }
  return m;
}

/// wn^2 / (s^2 + 2 zeta wn s + wn^2) in companion form (a discrete model with Ts > 0).
inline StateSpace second_order(double wn, double zeta, double Ts = 0.0) {
  return StateSpace(M({{0, 1}, {-wn * wn, -2 * zeta * wn}}), M({{0}, {wn * wn}}), M({{1, 0}}), M({{0}}), Ts);
}

}  // namespace plantkit::test
