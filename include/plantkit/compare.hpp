#pragma once
/// @file
/// The linear model beside the nonlinear plant: from an operating point and a perturbation of
/// the state and of the input (held from t = 0), the nonlinear response (CVODE) and the linear
/// model's exact response of the same perturbation (time_response.hpp), side by side, with the
/// largest deviation; and a sweep of the perturbation's size, which shows where the linear model
/// stops being good (near an equilibrium the deviation grows as the square of the amplitude).

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "plantkit/format.hpp"
#include "plantkit/linearize.hpp"
#include "plantkit/simulate.hpp"
#include "plantkit/time_response.hpp"

namespace plantkit {

/// Both responses at the output times, in absolute units (the linear one is x0 + dx(t),
/// y0 + dy(t), residual included when the operating point is not an equilibrium).
struct LinearComparison {
  std::vector<double> t;
  Eigen::MatrixXd nonlinear_x, linear_x;  ///< nx x t.size()
  Eigen::MatrixXd nonlinear_y, linear_y;  ///< ny x t.size()
  Eigen::VectorXd max_state_deviation;    ///< per state: max over t of |linear - nonlinear|
  Eigen::VectorXd max_output_deviation;   ///< per output
  SimulationStats stats;                  ///< of the nonlinear run
};

/// The affine model's response to x(0) = x0 + dx0 and u = u0 + du held: one exponential of
/// [A, B, residual] per step (exact).
template <int NX, int NU, int NY>
TimeResponse linear_perturbation_response(const LinearModel<NX, NU, NY>& m, const Eigen::VectorXd& dx0,
                                          const Eigen::VectorXd& du, const std::vector<double>& t) {
  const Eigen::Index nx = m.A.rows(), nu = m.B.cols(), ny = m.C.rows();
  Eigen::MatrixXd B(nx, nu + 1), D = Eigen::MatrixXd::Zero(ny, nu + 1);
  B << m.B, m.residual;
  D.leftCols(nu) = m.D;
  const StateSpace aug(m.A, B, m.C, D);
  const TimeResponse steps = step_response(aug, t);
  TimeResponse r = initial_response(aug, dx0, t);
  for (Eigen::Index j = 0; j < nu; ++j) {
    r.x[0] += steps.x[static_cast<std::size_t>(j)] * du[j];
    r.y[0] += steps.y[static_cast<std::size_t>(j)] * du[j];
  }
  r.x[0] += steps.x[static_cast<std::size_t>(nu)];
  r.y[0] += steps.y[static_cast<std::size_t>(nu)];
  r.x[0].colwise() += m.x0;
  r.y[0].colwise() += m.y0;
  return r;
}

/// The nonlinear plant and its linear model about (m.x0, m.u0), from x0 + dx0 with u0 + du held.
/// @throws std::invalid_argument if a perturbation is not finite; SimulationError if the
///         nonlinear run fails (its partial trajectory kept in the error); as step_response.
template <ContinuousPlant P>
LinearComparison compare_linear(const P& plant, const LinearModelOf<P>& m, const typename P::State& dx0,
                                const typename P::Input& du, const std::vector<double>& t,
                                const SimulationOptions& options = {}) {
  if (!dx0.allFinite() || !du.allFinite()) throw std::invalid_argument("compare_linear: the perturbation is not finite");
  const typename P::Input u = m.u0 + du;
  const Trajectory tr = simulate(plant, typename P::State(m.x0 + dx0), [u](double, const typename P::State&) { return u; }, t, options);
  const TimeResponse lin = linear_perturbation_response(m, dx0, du, t);
  LinearComparison c;
  c.t = t;
  c.nonlinear_x = tr.x;
  c.linear_x = lin.x[0];
  c.nonlinear_y.resize(P::ny, static_cast<Eigen::Index>(t.size()));
  for (Eigen::Index k = 0; k < c.nonlinear_y.cols(); ++k) {
    c.nonlinear_y.col(k) = plant.h(typename P::State(tr.x.col(k)), u);
  }
  c.linear_y = lin.y[0];
  c.max_state_deviation = (c.linear_x - c.nonlinear_x).cwiseAbs().rowwise().maxCoeff();
  c.max_output_deviation = (c.linear_y - c.nonlinear_y).cwiseAbs().rowwise().maxCoeff();
  c.stats = tr.stats;
  return c;
}

/// The largest deviation of the outputs (max over outputs and times) for the perturbation
/// a * (dx0, du), at each amplitude a: near an equilibrium it grows as a^2.
/// @throws as compare_linear, and std::invalid_argument for a non-finite amplitude.
template <ContinuousPlant P>
std::vector<double> compare_sweep(const P& plant, const LinearModelOf<P>& m, const typename P::State& dx0,
                                  const typename P::Input& du, const std::vector<double>& amplitudes,
                                  const std::vector<double>& t, const SimulationOptions& options = {}) {
  std::vector<double> out;
  for (const double a : amplitudes) {
    if (!std::isfinite(a)) throw std::invalid_argument("compare_sweep: the amplitude " + format_double(a) + " is not finite");
    const LinearComparison c = compare_linear(plant, m, typename P::State(a * dx0), typename P::Input(a * du), t, options);
    out.push_back(c.max_output_deviation.size() ? c.max_output_deviation.maxCoeff() : 0.0);
  }
  return out;
}

}  // namespace plantkit
