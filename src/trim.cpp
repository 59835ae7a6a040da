#include "plantkit/trim.hpp"

#include <algorithm>

#include <Eigen/QR>
#include <Eigen/SVD>

namespace plantkit::detail {

Eigen::Index trim_rank(const Eigen::MatrixXd& J, double rank_tolerance) {
  const Eigen::VectorXd sv = Eigen::JacobiSVD<Eigen::MatrixXd>(J).singularValues();
  if (sv.size() == 0) return 0;
  return (sv.array() > rank_tolerance * std::max(sv(0), 1e-300)).count();
}

Eigen::VectorXd trim_newton_step(const Eigen::MatrixXd& J, const Eigen::VectorXd& F, double rank_tolerance) {
  Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd> cod;
  cod.setThreshold(rank_tolerance);
  cod.compute(J);
  return -cod.solve(F);
}

}  // namespace plantkit::detail
