#pragma once
// An independent route to the equations of motion for the tests: Euler-Lagrange for point masses
// in a vertical plane, from nothing but their positions r_k(q) and masses.
//
//   T = 1/2 qd' M(q) qd,  M(q) = sum_k m_k J_k' J_k,  J_k = dr_k/dq   (autodiff)
//   V = sum_k m_k g y_k(q)                                           (autodiff for dV/dq)
//   d/dt(dL/dqd) - dL/dq = Q  =>  M qdd = Q - Mdot qd + dT/dq - dV/dq
//
// Mdot and dT/dq need dM/dq, taken by central differences of M (error ~1e-10 relative).

#include <array>

#include <Eigen/Dense>
#include <unsupported/Eigen/AutoDiff>

namespace plantkit::test {

template <int NQ, int K, class Positions>
Eigen::Matrix<double, NQ, NQ> mass_matrix(const Positions& positions, const std::array<double, K>& masses,
                                          const Eigen::Matrix<double, NQ, 1>& q) {
  using AD = Eigen::AutoDiffScalar<Eigen::Matrix<double, NQ, 1>>;
  Eigen::Matrix<AD, NQ, 1> qa;
  for (int j = 0; j < NQ; ++j) qa(j) = AD(q(j), NQ, j);
  const std::array<Eigen::Matrix<AD, 2, 1>, K> r = positions(qa);
  Eigen::Matrix<double, NQ, NQ> M = Eigen::Matrix<double, NQ, NQ>::Zero();
  for (int k = 0; k < K; ++k) {
    Eigen::Matrix<double, 2, NQ> J;
    J.row(0) = r[k](0).derivatives().transpose();
    J.row(1) = r[k](1).derivatives().transpose();
    M += masses[k] * J.transpose() * J;
  }
  return M;
}

/// qdd from the Euler-Lagrange equations with generalised force Q.
template <int NQ, int K, class Positions>
Eigen::Matrix<double, NQ, 1> lagrange_qdd(const Positions& positions, const std::array<double, K>& masses,
                                          double g, const Eigen::Matrix<double, NQ, 1>& q,
                                          const Eigen::Matrix<double, NQ, 1>& qd,
                                          const Eigen::Matrix<double, NQ, 1>& Q) {
  using AD = Eigen::AutoDiffScalar<Eigen::Matrix<double, NQ, 1>>;
  const Eigen::Matrix<double, NQ, NQ> M = mass_matrix<NQ, K>(positions, masses, q);
  Eigen::Matrix<double, NQ, NQ> Mdot = Eigen::Matrix<double, NQ, NQ>::Zero();
  Eigen::Matrix<double, NQ, 1> dTdq;
  for (int j = 0; j < NQ; ++j) {
    const double h = 1e-5 * std::max(1.0, std::abs(q(j)));
    Eigen::Matrix<double, NQ, 1> qp = q, qm = q;
    qp(j) += h;
    qm(j) -= h;
    const Eigen::Matrix<double, NQ, NQ> dM =
        (mass_matrix<NQ, K>(positions, masses, qp) - mass_matrix<NQ, K>(positions, masses, qm)) / (qp(j) - qm(j));
    Mdot += dM * qd(j);
    dTdq(j) = 0.5 * qd.dot(dM * qd);
  }
  Eigen::Matrix<AD, NQ, 1> qa;
  for (int j = 0; j < NQ; ++j) qa(j) = AD(q(j), NQ, j);
  const std::array<Eigen::Matrix<AD, 2, 1>, K> r = positions(qa);
  Eigen::Matrix<double, NQ, 1> dVdq = Eigen::Matrix<double, NQ, 1>::Zero();
  for (int k = 0; k < K; ++k) dVdq += masses[k] * g * r[k](1).derivatives();
  return M.ldlt().solve(Q - Mdot * qd + dTdq - dVdq);
}

}  // namespace plantkit::test
