// Controllers on the nonlinear plants: LQR and placed poles catch the cart pendulum and hold the
// manipulator, the closed-loop Jacobian, input limits, observer-based output feedback (the
// separation principle), and the region of attraction (independent of the thread count).
#include "plantkit/controllers.hpp"

#include <cmath>
#include <numbers>
#include <vector>

#include <catch2/catch.hpp>
#include <unsupported/Eigen/MatrixFunctions>

#include "plantkit/control_design.hpp"
#include "plantkit/linearize.hpp"
#include "plantkit/plants/cart_pendulum.hpp"
#include "plantkit/plants/manipulator.hpp"
#include "plantkit/region_of_attraction.hpp"
#include "plantkit/simulate.hpp"
#include "plantkit/trim.hpp"

using namespace plantkit;
using Eigen::MatrixXd;
using Cart = CartPendulum<>;

namespace {

MatrixXd cart_q() { return Eigen::Vector4d(10, 1, 10, 1).asDiagonal(); }

struct CartLqr {
  Cart plant;
  LinearModelOf<Cart> model = linearize(plant, Cart::State::Zero(), Cart::Input::Zero());
  LqrResult lqr_result = lqr(model, cart_q(), MatrixXd::Constant(1, 1, 0.1));
  StateFeedback<Cart> feedback{lqr_result.K, model};
};

Cart::State tilted(double theta) { return (Cart::State() << theta, 0, 0, 0).finished(); }

}  // namespace

TEST_CASE("closed loop: LQR catches the cart pendulum from 0.3 rad and settles upright", "[closed_loop]") {
  const CartLqr c;
  const Trajectory tr = simulate(c.plant, tilted(0.3), c.feedback, output_times(0, 15, 0.05));
  REQUIRE(tr.t.back() == Approx(15.0));
  CHECK(tr.x.col(tr.x.cols() - 1).cwiseAbs().maxCoeff() <= 1e-4);
  CHECK(tr.x.row(0).cwiseAbs().maxCoeff() == Approx(0.3));  // never tilts further than it started
  // The input is the feedback's: u = -K x at every output.
  for (Eigen::Index k = 0; k < tr.x.cols(); ++k) {
    CHECK(tr.u(0, k) == Approx((-c.lqr_result.K * tr.x.col(k))(0)).margin(1e-12));
  }
}

TEST_CASE("closed loop: for small angles the nonlinear response is the linear one to second order", "[closed_loop]") {
  const CartLqr c;
  const MatrixXd Acl = c.model.A - c.model.B * c.lqr_result.K;
  const std::vector<double> times = output_times(0, 5, 0.05);
  SimulationOptions opt;
  opt.rtol = 1e-12;
  opt.atol = 1e-14;
  const auto deviation = [&](double a) {
    const Trajectory tr = simulate(c.plant, tilted(a), c.feedback, times, opt);
    double worst = 0.0;
    for (std::size_t k = 0; k < times.size(); ++k) {
      const Eigen::VectorXd lin = (Acl * times[k]).exp() * tilted(a);
      worst = std::max(worst, (tr.x.col(static_cast<Eigen::Index>(k)) - lin).cwiseAbs().maxCoeff());
    }
    return worst;
  };
  const double e1 = deviation(0.08), e2 = deviation(0.04), e3 = deviation(0.02);
  INFO("max |x_nl - x_lin|: " << e1 << " " << e2 << " " << e3);
  // The error of the linear model is at least quadratic in the amplitude (cubic here: the
  // upright pendulum's f is odd, so the quadratic term vanishes).
  CHECK(e1 / e2 >= 3.5);
  CHECK(e2 / e3 >= 3.5);
  CHECK(e3 <= 0.02 * 0.02);
}

TEST_CASE("closed loop: placed poles hold the manipulator at pi/4", "[closed_loop]") {
  const Manipulator<> arm;
  const auto t = trim(arm, TrimSpec<Manipulator<>>::hold_state({std::numbers::pi / 4, 0.0}));
  const auto model = linearize(arm, t.x, t.u);
  const PlacementResult p = place(model, {{-4.0, 3.0}, {-4.0, -3.0}});
  CHECK(p.max_error <= 1e-12);
  const StateFeedback<Manipulator<>> k(p.K, model);
  const Manipulator<>::State x0(std::numbers::pi / 4 + 0.2, 0.0);
  const Trajectory tr = simulate(arm, x0, k, output_times(0, 5, 0.01));
  CHECK(std::abs(tr.x(0, tr.x.cols() - 1) - std::numbers::pi / 4) <= 1e-6);
  CHECK(std::abs(tr.u(0, tr.u.cols() - 1) - t.u(0)) <= 1e-5);
}

TEST_CASE("closed loop: the Jacobian BDF gets is that of the closed loop", "[closed_loop]") {
  const CartLqr c;
  using Glue = detail::PlantSystem<Cart, StateFeedback<Cart>>;
  const std::vector<Event<Cart>> none;
  Glue glue{&c.plant, &c.feedback, &none};
  const Cart::State x = (Cart::State() << 0.4, -0.3, 0.2, 0.1).finished();
  const Cart::Input u = c.feedback(0.0, x);
  Eigen::Matrix4d J;
  Glue::jac(&glue, 0.0, x.data(), u.data(), J.data());
  // Central differences of g(x) = f(x, k(x)).
  Eigen::Matrix4d fd;
  for (int j = 0; j < 4; ++j) {
    const double h = 1e-6;
    Cart::State xp = x, xm = x;
    xp(j) += h;
    xm(j) -= h;
    fd.col(j) = (c.plant.f(xp, c.feedback(0, xp)) - c.plant.f(xm, c.feedback(0, xm))) / (2 * h);
  }
  CHECK((J - fd).cwiseAbs().maxCoeff() <= 1e-6 * fd.cwiseAbs().maxCoeff());
  CHECK((J - c.plant.dfdx(x, u)).cwiseAbs().maxCoeff() > 1.0);  // the open-loop Jacobian is not it
  // And the run with it gives the same trajectory as the run without it.
  const auto hidden = [&c](double t, const Cart::State& s) { return c.feedback(t, s); };
  const std::vector<double> times = output_times(0, 5, 0.1);
  const Trajectory with = simulate(c.plant, tilted(0.3), c.feedback, times);
  const Trajectory without = simulate(c.plant, tilted(0.3), hidden, times);
  CHECK((with.x - without.x).cwiseAbs().maxCoeff() <= 1e-6);
  CHECK(with.stats.nonlinear_convergence_failures <= without.stats.nonlinear_convergence_failures);
}

TEST_CASE("closed loop: input limits hold, and the saturated rows of du/dx are zero", "[closed_loop]") {
  const CartLqr c;
  StateFeedback<Cart> k = c.feedback;
  k.with_limits(Cart::Input::Constant(-10.0), Cart::Input::Constant(10.0));
  const Trajectory tr = simulate(c.plant, tilted(0.3), k, output_times(0, 10, 0.01));
  CHECK(tr.u.cwiseAbs().maxCoeff() <= 10.0);
  CHECK(tr.u.cwiseAbs().maxCoeff() == Approx(10.0));  // it saturates at the start (-K x0 = 16.4 N)
  CHECK(tr.x.col(tr.x.cols() - 1).cwiseAbs().maxCoeff() <= 1e-3);  // and still recovers
  CHECK(k.state_jacobian(0.0, tilted(0.3)).isZero());
  CHECK(k.state_jacobian(0.0, tilted(0.001)) == -c.lqr_result.K);
  CHECK_THROWS_AS(k.with_limits(Cart::Input::Constant(1.0), Cart::Input::Constant(-1.0)), std::invalid_argument);
  CHECK_THROWS_AS(StateFeedback<Cart>(MatrixXd::Ones(2, 4), c.model), std::invalid_argument);
  CHECK_THROWS_AS(StateFeedback<Cart>(MatrixXd::Constant(1, 4, NAN), c.model), std::invalid_argument);
}

TEST_CASE("closed loop: observer-based output feedback (LQG), the separation principle", "[closed_loop][lqg]") {
  const CartLqr c;
  const EstimatorResult e = lqe(c.model, MatrixXd(), 1e-2 * MatrixXd::Identity(4, 4), 1e-4 * MatrixXd::Identity(2, 2));
  const ObserverLoop<Cart> loop(c.plant, c.model, c.lqr_result.K, e.L);
  static_assert(DoublePlant<ObserverLoop<Cart>>);
  CHECK(ObserverLoop<Cart>::states[6].name == "x_hat");
  // The linearised loop has the eigenvalues of A - B K and of A - L C.
  const auto lin = linearize(loop, loop.operating_state(), ObserverLoop<Cart>::Input::Zero());
  Eigen::VectorXcd ev = eigenvalues(MatrixXd(lin.A));
  std::vector<std::complex<double>> want;
  for (const auto& z : c.lqr_result.closed_loop_eigenvalues) want.push_back(z);
  for (const auto& z : e.estimator_eigenvalues) want.push_back(z);
  for (const auto& z : want) CHECK((ev.array() - z).abs().minCoeff() <= 1e-8 * (1 + std::abs(z)));
  // The analytic Jacobians against central differences, away from the operating point.
  ObserverLoop<Cart>::State z;
  z << 0.3, 0.1, -0.2, 0.4, 0.25, 0.0, -0.1, 0.3;
  const ObserverLoop<Cart>::Input v(0.7);
  Eigen::Matrix<double, 8, 8> fd;
  Eigen::Matrix<double, 2, 8> hd;
  for (int j = 0; j < 8; ++j) {
    const double h = 1e-6;
    ObserverLoop<Cart>::State zp = z, zm = z;
    zp(j) += h;
    zm(j) -= h;
    fd.col(j) = (loop.f(zp, v) - loop.f(zm, v)) / (2 * h);
    hd.col(j) = (loop.h(zp, v) - loop.h(zm, v)) / (2 * h);
  }
  CHECK((loop.dfdx(z, v) - fd).cwiseAbs().maxCoeff() <= 1e-6 * fd.cwiseAbs().maxCoeff());
  CHECK((loop.dhdx(z, v) - hd).cwiseAbs().maxCoeff() <= 1e-8);
  const ObserverLoop<Cart>::Input dv(1e-6);
  const auto fu = ((loop.f(z, v + dv) - loop.f(z, v - dv)) / 2e-6).eval();
  CHECK((loop.dfdu(z, v) - fu).cwiseAbs().maxCoeff() <= 1e-6 * fu.cwiseAbs().maxCoeff());
  // From a tilted pendulum and an estimate that starts upright, the loop catches it.
  ObserverLoop<Cart>::State z0 = ObserverLoop<Cart>::State::Zero();
  z0(0) = 0.1;
  const Trajectory tr = simulate(loop, z0, constant_input<ObserverLoop<Cart>>(ObserverLoop<Cart>::Input::Zero()),
                                 output_times(0, 15, 0.05));
  CHECK(tr.x.col(tr.x.cols() - 1).cwiseAbs().maxCoeff() <= 1e-4);
}

TEST_CASE("region of attraction: the same for 1, 2 and 4 threads, and sensible", "[closed_loop][roa]") {
  const CartLqr c;
  RoaOptions opt;
  opt.ranges = {{"theta", -1.2, 1.2, 9}, {"theta_dot", -4.0, 4.0, 5}};
  opt.t_end = 8.0;
  opt.dt = 0.02;
  opt.tolerance = {1e-2};
  opt.bounds = {std::numbers::pi / 2, 50.0, 50.0, 100.0};
  std::vector<RegionOfAttraction<4>> runs;
  for (unsigned threads : {1u, 2u, 4u}) {
    opt.threads = threads;
    runs.push_back(region_of_attraction(c.plant, Cart::State::Zero(), c.feedback, opt));
  }
  const auto& r = runs[0];
  REQUIRE(r.points.size() == 45);
  for (const auto& other : runs) {
    REQUIRE(other.points.size() == r.points.size());
    for (std::size_t k = 0; k < r.points.size(); ++k) {
      CHECK(other.points[k].outcome == r.points[k].outcome);
      CHECK(other.points[k].time == r.points[k].time);
      CHECK(other.points[k].x0 == r.points[k].x0);
    }
  }
  CHECK(r.converged + r.escaped + r.undecided == 45);
  // The grid's order: the first range varies slowest; the centre (the equilibrium) converges at once.
  CHECK(r.points[22].x0.isZero());
  CHECK(r.points[22].outcome == Outcome::converged);
  CHECK(r.points[22].time == 0.0);
  CHECK(r.points[0].x0(0) == -1.2);
  CHECK(r.points[1].x0(1) == -2.0);
  // Small tilts are caught, the largest tilt falling further is not.
  CHECK(r.points[22 + 5].outcome == Outcome::converged);
  CHECK(r.points[44].outcome == Outcome::escaped);
  CHECK(r.fraction() > 0.1);
  CHECK(r.fraction() < 1.0);
  // Progress reaches the total, and cancelling stops early.
  std::size_t last = 0;
  opt.threads = 2;
  opt.progress = [&](std::size_t d, std::size_t total) {
    last = d;
    return total == 45;
  };
  CHECK(region_of_attraction(c.plant, Cart::State::Zero(), c.feedback, opt).converged == r.converged);
  CHECK(last == 45);
  opt.progress = [](std::size_t, std::size_t) { return false; };
  CHECK(region_of_attraction(c.plant, Cart::State::Zero(), c.feedback, opt).cancelled);
  // A seeded random sample: reproducible.
  opt.progress = nullptr;
  opt.samples = 20;
  const auto s1 = region_of_attraction(c.plant, Cart::State::Zero(), c.feedback, opt);
  opt.threads = 1;
  const auto s2 = region_of_attraction(c.plant, Cart::State::Zero(), c.feedback, opt);
  for (std::size_t k = 0; k < 20; ++k) CHECK(s1.points[k].x0 == s2.points[k].x0);
  // Bad options.
  opt.ranges = {{"phi", 0, 1, 2}};
  CHECK_THROWS_WITH(region_of_attraction(c.plant, Cart::State::Zero(), c.feedback, opt), Catch::Contains("no state named 'phi'"));
  opt.ranges = {{"theta", 1, 0, 2}};
  CHECK_THROWS_AS(region_of_attraction(c.plant, Cart::State::Zero(), c.feedback, opt), std::invalid_argument);
}
