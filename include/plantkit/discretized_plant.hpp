#pragma once
/// @file
/// The exact discretisation of a nonlinear plant: discretize(plant, Ts) is the discrete-time plant
/// x[k+1] = F(x[k], u[k]), the state after one sample of x' = f(x, u) with u held (zero-order
/// hold), y[k] = h(x[k], u[k]); dF/dx and dF/du come from CVODES forward sensitivities with the
/// plant's analytic dfdx and dfdu in the sensitivity equations, exact to the integration
/// tolerance. It is a DiscretePlant, so that MPC or EKF code takes the map and its Jacobians from
/// one object, and linearize() gives its discrete-time model: at an equilibrium of the plant that
/// is c2d(linearize(plant, x0, u0), Ts, zoh), to the tolerance.

#include <array>
#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

#include <Eigen/Core>

#include "plantkit/detail/checks.hpp"
#include "plantkit/detail/integrator.hpp"
#include "plantkit/format.hpp"
#include "plantkit/plant.hpp"
#include "plantkit/simulation.hpp"

namespace plantkit {

/// The options discretize() uses unless told otherwise: those of simulate(), tighter (rtol 1e-10,
/// atol 1e-12), since a discretised plant is usually evaluated far more often than it is built and
/// its Jacobians feed a controller or an estimator.
inline SimulationOptions discretization_options() {
  SimulationOptions o;
  o.rtol = 1e-10;
  o.atol = 1e-12;
  return o;
}

/// The one-sample map of a continuous plant P at sample time Ts (see the file comment).
///
/// Each call of f, dfdx, dfdu or step integrates one sample; step() gives the map and both
/// Jacobians from one integration (with the nx + nu sensitivities), dfdx() and dfdu() each run
/// that integration too, so that code needing both calls step(). The object keeps its CVODES
/// memory between calls: use one object per thread (a copy has memory of its own).
///
/// Errors: std::invalid_argument for a non-finite x or u (naming the entry), a sample time that is
/// not finite and > 0, or bad options; SimulationError when the integration fails within the
/// sample (CVODES' flag, a limit of the options, or a state or sensitivity that is not finite);
/// whatever the plant throws, unchanged.
template <DoublePlant P>
  requires ContinuousPlant<P>
class DiscretizedPlant {
 public:
  using Scalar = double;
  static constexpr int nx = P::nx;
  static constexpr int nu = P::nu;
  static constexpr int ny = P::ny;
  using State = typename P::State;
  using Input = typename P::Input;
  using Output = typename P::Output;
  using StateMatrix = Eigen::Matrix<double, nx, nx>;
  using InputMatrix = Eigen::Matrix<double, nx, nu>;
  static constexpr std::array<SignalInfo, nx> states = P::states;
  static constexpr std::array<SignalInfo, nu> inputs = P::inputs;
  static constexpr std::array<SignalInfo, ny> outputs = P::outputs;

  /// The map and its Jacobians at one point, from one integration.
  struct Step {
    State f;            ///< x[k+1] = F(x, u)
    StateMatrix dfdx;   ///< dF/dx
    InputMatrix dfdu;   ///< dF/du
    SimulationStats stats;  ///< of the integration (steps, evaluations of f, ...)
  };

  /// @throws std::invalid_argument unless Ts is finite and > 0 and the options are valid for
  ///         method bdf (the sensitivities need the Newton iteration).
  DiscretizedPlant(P plant, double Ts, SimulationOptions options = discretization_options())
      : plant_(std::move(plant)), Ts_(Ts), options_(std::move(options)) {
    if (!(Ts > 0.0) || !std::isfinite(Ts)) {
      throw std::invalid_argument("discretize: the sample time " + format_double(Ts) + " must be finite and > 0");
    }
    if (options_.method != Method::bdf) {
      throw std::invalid_argument("discretize: the sensitivities need method bdf (CVODES' Newton iteration)");
    }
    const std::vector<double> times{0.0, Ts};
    const State zero = State::Zero();
    detail::validate_simulation(nx, zero.data(), times, options_, 0);
  }

  double sample_time() const { return Ts_; }
  const P& continuous() const { return plant_; }
  const SimulationOptions& options() const { return options_; }

  /// x[k+1] = F(x, u): one sample of the plant with u held.
  State f(const State& x, const Input& u) const {
    State x1;
    integrate(x, u, x1.data(), nullptr, nullptr);
    return x1;
  }
  StateMatrix dfdx(const State& x, const Input& u) const { return step(x, u).dfdx; }
  InputMatrix dfdu(const State& x, const Input& u) const { return step(x, u).dfdu; }

  /// F(x, u), dF/dx and dF/du from one integration with sensitivities.
  Step step(const State& x, const Input& u) const {
    Step s;
    Eigen::Matrix<double, nx, nx + nu> S;
    integrate(x, u, s.f.data(), S.data(), &s.stats);
    s.dfdx = S.template leftCols<nx>();
    s.dfdu = S.template rightCols<nu>();
    return s;
  }

  /// The plant's output map, unchanged by sampling.
  Output h(const State& x, const Input& u) const { return plant_.h(x, u); }
  Eigen::Matrix<double, ny, nx> dhdx(const State& x, const Input& u) const { return plant_.dhdx(x, u); }
  Eigen::Matrix<double, ny, nu> dhdu(const State& x, const Input& u) const { return plant_.dhdu(x, u); }

 private:
  struct Glue {
    const P* plant;
    static void rhs(void* c, const double* x, const double* u, double* xdot) {
      const auto& g = *static_cast<const Glue*>(c);
      Eigen::Map<State> out(xdot);
      out = g.plant->f(State(Eigen::Map<const State>(x)), Input(Eigen::Map<const Input>(u)));
    }
    static void jacobians(void* c, const double* x, const double* u, double* A, double* B) {
      const auto& g = *static_cast<const Glue*>(c);
      const State xs = Eigen::Map<const State>(x);
      const Input us = Eigen::Map<const Input>(u);
      Eigen::Map<StateMatrix> dfdx(A);
      Eigen::Map<InputMatrix> dfdu(B);
      dfdx = g.plant->dfdx(xs, us);
      dfdu = g.plant->dfdu(xs, us);
    }
  };

  void integrate(const State& x, const Input& u, double* x1, double* S, SimulationStats* stats) const {
    detail::require_finite(x, P::states, "discretize: x");
    detail::require_finite(u, P::inputs, "discretize: u");
    Glue glue{&plant_};
    detail::SampleSystem sys;
    sys.nx = nx;
    sys.nu = nu;
    sys.context = &glue;
    sys.rhs = &Glue::rhs;
    sys.jacobians = &Glue::jacobians;
    integrator_.step(sys, x.data(), u.data(), Ts_, options_, x1, S, stats);
  }

  P plant_;
  double Ts_;
  SimulationOptions options_;
  mutable detail::SampleIntegrator integrator_;
};

/// The exact discretisation of `plant` at sample time Ts: DiscretizedPlant(plant, Ts, options).
template <DoublePlant P>
  requires ContinuousPlant<P>
DiscretizedPlant<P> discretize(const P& plant, double Ts, const SimulationOptions& options = discretization_options()) {
  return DiscretizedPlant<P>(plant, Ts, options);
}

}  // namespace plantkit
