#include "plantkit/transfer_function.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>
#include <numbers>
#include <vector>

#include <Eigen/QR>
#include <catch2/catch.hpp>

#include "plantkit/analysis.hpp"
#include "plantkit/linearize.hpp"
#include "plantkit/plants/cart_pendulum.hpp"
#include "plantkit/plants/dc_motor.hpp"
#include "plantkit/plants/manipulator.hpp"
#include "plantkit/trim.hpp"
#include "linear_models.hpp"
#include "test_utils.hpp"

using namespace plantkit;
using namespace plantkit::test;
using plantkit::test::M;
using Eigen::MatrixXd;
using Eigen::VectorXd;
using cd = std::complex<double>;

namespace {

// num(s)/den(s) equals C (sI - A)^-1 B + D (a linear solve) at `count` seeded complex s.
void check_frequency_response(const StateSpace& sys, Random& rng, int count = 40, double tol = 1e-8) {
  const auto tfs = transfer_functions(sys);
  for (int k = 0; k < count; ++k) {
    const cd s(rng.uniform(-5, 5), rng.uniform(-5, 5));
    const Eigen::MatrixXcd G = sys.frequency_response(s);
    for (const auto& tf : tfs) {
      const cd direct = G(tf.output, tf.input), poly = tf(s);
      INFO("s = " << s << ", channel (" << tf.output << ", " << tf.input << "): direct " << direct << ", polynomials " << poly
                  << "\nnum " << tf.num.transpose() << "\nden " << tf.den.transpose());
      CHECK(std::abs(poly - direct) <= tol * std::max(1.0, std::abs(direct)));
    }
  }
}

// The SISO system with transfer function num/den (den monic), in controllable canonical form.
StateSpace canonical(const VectorXd& num, const VectorXd& den) {
  const Eigen::Index n = den.size() - 1;
  MatrixXd A = MatrixXd::Zero(n, n), B = MatrixXd::Zero(n, 1), C(1, n), D(1, 1);
  for (Eigen::Index i = 0; i + 1 < n; ++i) A(i, i + 1) = 1.0;
  for (Eigen::Index j = 0; j < n; ++j) A(n - 1, j) = -den(n - j);
  B(n - 1, 0) = 1.0;
  VectorXd b = VectorXd::Zero(n + 1);  // num padded to degree n
  b.tail(num.size()) = num;
  D(0, 0) = b(0);
  for (Eigen::Index j = 0; j < n; ++j) C(0, j) = b(n - j) - b(0) * den(n - j);
  return StateSpace(A, B, C, D);
}

void check_poly(const VectorXd& actual, const VectorXd& expected, double tol) {
  INFO("actual " << actual.transpose() << "\nexpected " << expected.transpose());
  REQUIRE(actual.size() == expected.size());
  for (Eigen::Index i = 0; i < actual.size(); ++i)
    CHECK(std::abs(actual(i) - expected(i)) <= tol * std::max(1.0, expected.cwiseAbs().maxCoeff()));
}

}  // namespace

TEST_CASE("transfer functions: num/den equals C (sI - A)^-1 B + D on the exercises", "[transfer_function]") {
  Random rng(31);
  check_frequency_response(StateSpace(linearize(DcMotor<>{}, DcMotor<>::State::Zero(), DcMotor<>::Input::Zero())), rng);
  check_frequency_response(
      StateSpace(linearize(CartPendulum<>{}, CartPendulum<>::State::Zero(), CartPendulum<>::Input::Zero())), rng);
  const Manipulator<> arm;
  const auto t = trim(arm, TrimSpec<Manipulator<>>::hold_state({std::numbers::pi / 4, 0.0}));
  check_frequency_response(StateSpace(linearize(arm, t.x, t.u)), rng);
}

TEST_CASE("transfer functions: num/den equals the frequency response on random systems of order 1 to 8", "[transfer_function]") {
  Random rng(2718);
  for (int n = 1; n <= 8; ++n) {
    for (int trial = 0; trial < 5; ++trial) {
      const Eigen::Index m = 1 + trial % 2, p = 1 + (trial / 2) % 2;
      MatrixXd D = trial % 3 == 0 ? random_matrix(rng, p, m) : MatrixXd::Zero(p, m);
      INFO("n = " << n << ", trial " << trial);
      check_frequency_response(StateSpace(random_matrix(rng, n, n), random_matrix(rng, n, m), random_matrix(rng, p, n), D),
                               rng, 20);
    }
  }
}

TEST_CASE("transfer functions: known uncontrollable and unobservable modes are cancelled and reported", "[transfer_function]") {
  Random rng(161);
  for (int n1 = 1; n1 <= 4; ++n1) {
    for (int n2 = 1; n2 <= 3; ++n2) {
      const int n = n1 + n2;
      // Uncontrollable: A = [A11 A12; 0 A22], B = [B1; 0], hidden by a random orthogonal T.
      MatrixXd A = random_matrix(rng, n, n);
      A.bottomLeftCorner(n2, n1).setZero();
      A.bottomRightCorner(n2, n2) = Eigen::VectorXd::LinSpaced(n2, -0.5, -3.0).asDiagonal();  // known modes
      MatrixXd B = MatrixXd::Zero(n, 1);
      B.topRows(n1) = random_matrix(rng, n1, 1);
      const MatrixXd T = random_orthogonal(rng, n);
      const StateSpace hidden(T * A * T.transpose(), T * B, random_matrix(rng, 1, n) * T.transpose(), MatrixXd::Zero(1, 1));
      const TransferFunction tf = transfer_function(hidden, 0, 0);
      std::vector<cd> modes;
      for (int k = 0; k < n2; ++k) modes.emplace_back(A(n1 + k, n1 + k), 0.0);
      INFO("uncontrollable: n1 = " << n1 << ", n2 = " << n2);
      CHECK(tf.poles.size() == n1);
      check_same_roots(tf.cancelled, modes, 1e-8);
      CHECK_FALSE(controllability(hidden).holds);
      check_frequency_response(hidden, rng, 10);

      // Unobservable: the dual construction.
      const StateSpace dual(T * A.transpose() * T.transpose(), random_matrix(rng, n, 1),
                            B.transpose() * T.transpose(), MatrixXd::Zero(1, 1));
      const TransferFunction tf2 = transfer_function(dual, 0, 0);
      INFO("unobservable");
      CHECK(tf2.poles.size() == n1);
      check_same_roots(tf2.cancelled, modes, 1e-8);
      CHECK_FALSE(observability(dual).holds);
      check_frequency_response(dual, rng, 10);
    }
  }
}

TEST_CASE("transfer functions: known zeros, poles and gain come back from a hidden realisation", "[transfer_function]") {
  Random rng(4);
  // G = 2.5 (s + 1)(s - 3)(s^2 + 2 s + 5) / ((s + 2)(s + 4)(s^2 + s + 10)(s + 0.5)(s - 1))
  const std::vector<cd> zeros{-1.0, 3.0, cd(-1, 2), cd(-1, -2)};
  const std::vector<cd> poles{-2.0, -4.0, cd(-0.5, std::sqrt(9.75)), cd(-0.5, -std::sqrt(9.75)), -0.5, 1.0};
  const Eigen::VectorXcd z = Eigen::Map<const Eigen::VectorXcd>(zeros.data(), 4);
  const Eigen::VectorXcd p = Eigen::Map<const Eigen::VectorXcd>(poles.data(), 6);
  const StateSpace c = canonical(poly_from_roots(z, 2.5), poly_from_roots(p));
  const MatrixXd T = random_orthogonal(rng, 6);
  const StateSpace sys(T * c.A() * T.transpose(), T * c.B(), c.C() * T.transpose(), c.D());
  const TransferFunction tf = transfer_function(sys, 0, 0);
  check_same_roots(tf.zeros, zeros, 1e-9);
  check_same_roots(tf.poles, poles, 1e-9);
  CHECK(tf.gain == Approx(2.5).epsilon(1e-12));
  CHECK(tf.relative_degree == 2);
  CHECK(tf.cancelled.size() == 0);
  // DC gain from the factors: 2.5 * (1)(-3)(5) / ((2)(4)(10)(0.5)(-1)).
  REQUIRE(tf.dc_gain);
  CHECK(*tf.dc_gain == Approx(2.5 * 1 * -3 * 5 / (2 * 4 * 10 * 0.5 * -1)).epsilon(1e-10));
}

TEST_CASE("transfer functions: the gain is the first Markov parameter, exact where the entries are integers (ControlSystems.jl's zpkdata)",
          "[transfer_function]") {
  // ControlSystems.jl's test_analysis: G = [0, 3 s / (s^2 + s + 10); (s + 1) / (s + 5), 2 / (s + 6)].
  // The gain of G[1, 2] is c b = 3; the reduction's rotations left it 2.9999999999999982.
  const MatrixXd A = M({{-5, 0, 0, 0}, {0, -1, -2.5, 0}, {0, 4, 0, 0}, {0, 0, 0, -6}});
  const MatrixXd B = M({{2, 0}, {0, 1}, {0, 0}, {0, 2}}), C = M({{0, 3, 0, 0}, {-2, 0, 0, 1}}), D = M({{0, 0}, {1, 0}});
  const MatrixXd k = M({{0, 3}, {1, 2}});
  // The same in state units of powers of 2 (exact) and of 10 (not).
  for (const VectorXd& t : {VectorXd::Ones(4).eval(), (VectorXd(4) << 0x1p-20, 0x1p10, 0x1p3, 0x1p-7).finished(),
                            (VectorXd(4) << 1e-3, 1e5, 10, 0.1).finished()}) {
    const StateSpace sys(t.cwiseInverse().asDiagonal() * A * t.asDiagonal(), t.cwiseInverse().asDiagonal() * B, C * t.asDiagonal(), D);
    const bool exact = std::all_of(t.data(), t.data() + t.size(), [](double v) { return std::exp2(std::round(std::log2(v))) == v; });
    for (const TransferFunction& tf : transfer_functions(sys)) {
      INFO("G[" << tf.output << ", " << tf.input << "], state units " << t.transpose());
      if (exact) CHECK(tf.gain == k(tf.output, tf.input));
      else CHECK(tf.gain == Approx(k(tf.output, tf.input)).epsilon(4e-16));
    }
  }
  // A relative degree of 3 through a chain: c A^2 b = 2 * 3 * 5 * 7.
  const StateSpace chain(M({{-1, 0, 0}, {3, -2, 0}, {0, 5, -3}}), M({{2}, {0}, {0}}), M({{0, 0, 7}}), M({{0}}));
  const TransferFunction tf = transfer_function(chain, 0, 0);
  CHECK(tf.relative_degree == 3);
  CHECK(tf.gain == 210.0);
}

TEST_CASE("transfer functions: the cases the usual tools get wrong", "[transfer_function][regression]") {
  SECTION("a DC motor with theta and omega outputs: no spurious zeros near the origin") {
    const auto m = linearize(DcMotor<>{}, DcMotor<>::State::Zero(), DcMotor<>::Input::Zero());
    const auto tfs = transfer_functions(StateSpace(m));
    REQUIRE(tfs.size() == 2);
    CHECK(tfs[0].poles.size() == 3);  // G_theta third order
    CHECK(tfs[0].zeros.size() == 0);
    CHECK(tfs[0].cancelled.size() == 0);
    CHECK(!tfs[0].dc_gain);          // integrator
    CHECK(tfs[1].poles.size() == 2);  // G_omega second order: the theta mode cancels
    CHECK(tfs[1].zeros.size() == 0);
    check_same_roots(tfs[1].cancelled, {0.0}, 1e-12);
  }
  SECTION("a double integrator: 1/s^2 with no false zero; its velocity 1/s") {
    MatrixXd A(2, 2), B(2, 1), C(1, 2);
    A << 0, 1, 0, 0;
    B << 0, 1;
    C << 1, 0;
    const TransferFunction pos = transfer_function(StateSpace(A, B, C, MatrixXd::Zero(1, 1)), 0, 0);
    check_poly(pos.num, (VectorXd(1) << 1).finished(), 0);
    check_poly(pos.den, (VectorXd(3) << 1, 0, 0).finished(), 0);
    CHECK(pos.zeros.size() == 0);
    C << 0, 1;
    const TransferFunction vel = transfer_function(StateSpace(A, B, C, MatrixXd::Zero(1, 1)), 0, 0);
    check_poly(vel.den, (VectorXd(2) << 1, 0).finished(), 1e-15);
    check_same_roots(vel.cancelled, {0.0}, 1e-12);
  }
  SECTION("a zero exactly at the origin: s / ((s + 1)(s + 2)), DC gain 0") {
    const TransferFunction tf =
        transfer_function(canonical((VectorXd(2) << 1, 0).finished(), (VectorXd(3) << 1, 3, 2).finished()), 0, 0);
    REQUIRE(tf.zeros.size() == 1);
    CHECK(tf.zeros(0) == cd(0.0, 0.0));
    REQUIRE(tf.dc_gain);
    CHECK(std::abs(*tf.dc_gain) <= 1e-15);
    check_poly(tf.num, (VectorXd(2) << 1, 0).finished(), 1e-14);
  }
  SECTION("poles exactly on the imaginary axis: 1 / (s^2 + 4)") {
    const TransferFunction tf =
        transfer_function(canonical((VectorXd(1) << 1).finished(), (VectorXd(3) << 1, 0, 4).finished()), 0, 0);
    check_same_roots(tf.poles, {cd(0, 2), cd(0, -2)}, 1e-14);
    for (const auto& p : tf.poles) CHECK(p.real() == 0.0);
    CHECK(tf.pole_info[0].damping.value() == 0.0);
    CHECK(tf.pole_info[0].natural_frequency.value() == Approx(2.0));
    CHECK(*tf.dc_gain == Approx(0.25));
  }
  SECTION("D != 0: (s + 3) / (s + 1) = 1 + 2 / (s + 1)") {
    const TransferFunction tf = transfer_function(
        StateSpace(MatrixXd::Constant(1, 1, -1), MatrixXd::Ones(1, 1), MatrixXd::Constant(1, 1, 2), MatrixXd::Ones(1, 1)), 0, 0);
    CHECK(tf.relative_degree == 0);
    CHECK(tf.gain == 1.0);
    check_same_roots(tf.zeros, {-3.0}, 1e-14);
    check_poly(tf.num, (VectorXd(2) << 1, 3).finished(), 1e-14);
    CHECK(*tf.dc_gain == Approx(3.0));
  }
  SECTION("no transfer at all: C = 0 or B = 0") {
    const MatrixXd A = (MatrixXd(2, 2) << -1, 1, 0, -2).finished();
    for (const auto& sys : {StateSpace(A, MatrixXd::Ones(2, 1), MatrixXd::Zero(1, 2), MatrixXd::Zero(1, 1)),
                            StateSpace(A, MatrixXd::Zero(2, 1), MatrixXd::Ones(1, 2), MatrixXd::Zero(1, 1))}) {
      const TransferFunction tf = transfer_function(sys, 0, 0);
      CHECK(tf.is_zero());
      check_poly(tf.num, VectorXd::Zero(1), 0);
      check_poly(tf.den, VectorXd::Ones(1), 0);
      CHECK(tf.poles.size() == 0);
      check_same_roots(tf.cancelled, {-1.0, -2.0}, 1e-14);
      CHECK(*tf.dc_gain == 0.0);
    }
  }
  SECTION("a pure gain: no states") {
    const TransferFunction tf = transfer_function(
        StateSpace(MatrixXd(0, 0), MatrixXd(0, 1), MatrixXd(1, 0), MatrixXd::Constant(1, 1, 4.0)), 0, 0);
    CHECK(tf.gain == 4.0);
    check_poly(tf.num, VectorXd::Constant(1, 4.0), 0);
    CHECK(*tf.dc_gain == 4.0);
  }
}

TEST_CASE("transfer functions: the exercises' equal their closed forms for several parameter sets", "[transfer_function][exercises]") {
  for (const CartPendulumParams& p : {CartPendulumParams{}, CartPendulumParams{2.0, 0.5, 0.8, 9.81},
                                      CartPendulumParams{0.4, 1.7, 0.25, 1.62}}) {
    const auto tfs = transfer_functions(
        StateSpace(linearize(CartPendulum<>(p), CartPendulum<>::State::Zero(), CartPendulum<>::Input::Zero())));
    const double a = (p.M + p.m) * p.g / (p.M * p.l);
    // F1 = -(1/(M l)) / (s^2 - a): second order after the double pole-zero pair at 0 cancels.
    check_poly(tfs[0].num, VectorXd::Constant(1, -1 / (p.M * p.l)), 1e-13);
    check_poly(tfs[0].den, (VectorXd(3) << 1, 0, -a).finished(), 1e-13);
    check_same_roots(tfs[0].cancelled, {0.0, 0.0}, 1e-12);
    // F2 = (s^2 - g/l) / (M s^2 (s^2 - a)): fourth order, two real zeros.
    check_poly(tfs[1].num, (VectorXd(3) << 1 / p.M, 0, -p.g / (p.l * p.M)).finished(), 1e-12);
    check_poly(tfs[1].den, (VectorXd(5) << 1, 0, -a, 0, 0).finished(), 1e-12);
    check_same_roots(tfs[1].zeros, {std::sqrt(p.g / p.l), -std::sqrt(p.g / p.l)}, 1e-12);
  }
  for (const DcMotorParams& p : {DcMotorParams{}, DcMotorParams{0.01, 0.1, 0.01, 1.0, 0.5}}) {
    const auto tfs = transfer_functions(StateSpace(linearize(DcMotor<>(p), DcMotor<>::State::Zero(), DcMotor<>::Input::Zero())));
    // K / (s ((L s + R)(J s + b) + K^2)) and K / ((L s + R)(J s + b) + K^2), made monic.
    const double jl = p.J * p.L;
    const VectorXd q = (VectorXd(3) << 1, (p.J * p.R + p.b * p.L) / jl, (p.b * p.R + p.K * p.K) / jl).finished();
    check_poly(tfs[0].num, VectorXd::Constant(1, p.K / jl), 1e-13);
    check_poly(tfs[0].den, (VectorXd(4) << q, 0).finished(), 1e-13);
    check_poly(tfs[1].num, VectorXd::Constant(1, p.K / jl), 1e-13);
    check_poly(tfs[1].den, q, 1e-13);
  }
  for (const ManipulatorParams& p : {ManipulatorParams{}, ManipulatorParams{3.5, 0.6, 1.4, 0.5, 0.01, 9.81}}) {
    const Manipulator<> arm(p);
    const double th = std::numbers::pi / 4, I = p.M * p.lc * p.lc + p.m * p.l * p.l;
    const auto t = trim(arm, TrimSpec<Manipulator<>>::hold_state({th, 0.0}));
    const TransferFunction gp = transfer_function(StateSpace(linearize(arm, t.x, t.u)), 0, 0);
    // G_p = (1/I) / (s^2 + (B/I) s - (M lc + m l) g sin(theta_bar) / I): u0 never enters it.
    check_poly(gp.num, VectorXd::Constant(1, 1 / I), 1e-14);
    check_poly(gp.den, (VectorXd(3) << 1, p.B / I, -(p.M * p.lc + p.m * p.l) * p.g * std::sin(th) / I).finished(), 1e-13);
  }
}

TEST_CASE("transfer functions: a channel out of range is refused", "[transfer_function]") {
  const StateSpace sys(MatrixXd::Identity(2, 2), MatrixXd::Ones(2, 1), MatrixXd::Ones(1, 2), MatrixXd::Zero(1, 1));
  CHECK_THROWS_AS(transfer_function(sys, 1, 0), std::out_of_range);
  CHECK_THROWS_WITH(transfer_function(sys, 0, 3), Catch::Contains("outside 1 outputs x 1 inputs"));
}

TEST_CASE("transfer functions: the DC motor's closed forms over L in [1e-9, 10] H and J in [1e-8, 100] kg m^2", "[transfer_function][wide]") {
  Random rng(9);
  for (int trial = 0; trial < 400; ++trial) {
    DcMotorParams p;
    p.L = std::pow(10.0, rng.uniform(-9, 1));
    p.J = std::pow(10.0, rng.uniform(-8, 2));
    p.b = std::pow(10.0, rng.uniform(-8, 0));
    p.K = std::pow(10.0, rng.uniform(-3, 0));
    p.R = std::pow(10.0, rng.uniform(-2, 2));
    INFO("J = " << p.J << ", b = " << p.b << ", K = " << p.K << ", R = " << p.R << ", L = " << p.L);
    const auto tfs = transfer_functions(linearize(DcMotor<>(p), DcMotor<>::State::Zero(), DcMotor<>::Input::Zero()));
    // theta/V = K/(J L) / (s (s^2 + (R/L + b/J) s + (R b + K^2)/(J L))), omega/V without the s.
    const double jl = p.J * p.L;
    const VectorXd q = (VectorXd(3) << 1, p.R / p.L + p.b / p.J, (p.b * p.R + p.K * p.K) / jl).finished();
    // The roots of s^2 + q1 s + q2: a slow one q2/q1 and a fast one q1 (roughly). A backward
    // stable eigenvalue solver gets the slow one to eps |fast| absolute, so q2 (their product) to
    // eps |fast| / |slow| relative: the stiffness ratio is the accuracy that floating point allows.
    const double stiffness = q(1) * q(1) / q(2);
    const double tol = 1e-12 + 8 * std::numeric_limits<double>::epsilon() * stiffness;
    REQUIRE(tfs.size() == 2);
    for (const auto& tf : tfs) {
      CHECK(tf.zeros.size() == 0);
      CHECK(tf.gain == Approx(p.K / jl).epsilon(1e-12));
    }
    REQUIRE(tfs[0].den.size() == 4);
    REQUIRE(tfs[1].den.size() == 3);
    CHECK(tfs[0].den(3) == 0.0);
    for (Eigen::Index k = 0; k < 3; ++k) {
      INFO("coefficient " << k << ": " << tfs[0].den.transpose() << " / " << q.transpose());
      CHECK(tfs[0].den(k) == Approx(q(k)).epsilon(tol));
      CHECK(tfs[1].den(k) == Approx(q(k)).epsilon(tol));
    }
    check_same_roots(tfs[1].cancelled, {0.0}, 0.0);
    CHECK(tfs[0].cancelled.size() == 0);
  }
}

TEST_CASE("transfer functions: the cart pendulum from a 1 g pendulum on a 1 t cart to the reverse", "[transfer_function][wide]") {
  for (const auto& [M, m] : {std::pair{1000.0, 0.001}, std::pair{0.001, 1000.0}, std::pair{1e4, 1e-2}, std::pair{1e-2, 1e4}}) {
    for (const double l : {1e-3, 0.3, 100.0}) {
      const CartPendulumParams p{M, m, l, 9.81};
      INFO("M = " << M << ", m = " << m << ", l = " << l);
      const auto tfs = transfer_functions(linearize(CartPendulum<>(p), CartPendulum<>::State::Zero(), CartPendulum<>::Input::Zero()));
      const double a = (p.M + p.m) * p.g / (p.M * p.l);
      // The zeros +-sqrt(g/l) come out of a pencil whose entries are of size a: to eps a/(g/l)
      // = eps (M + m)/M relative, what rounding allows.
      const double tol = 1e-12 + 8 * std::numeric_limits<double>::epsilon() * (p.M + p.m) / p.M;
      check_poly(tfs[0].num, VectorXd::Constant(1, -1 / (p.M * p.l)), tol);
      check_poly(tfs[0].den, (VectorXd(3) << 1, 0, -a).finished(), tol);
      check_same_roots(tfs[0].cancelled, {0.0, 0.0}, 0.0);
      check_poly(tfs[1].num, (VectorXd(3) << 1 / p.M, 0, -p.g / (p.l * p.M)).finished(), tol);
      check_poly(tfs[1].den, (VectorXd(5) << 1, 0, -a, 0, 0).finished(), tol);
      check_same_roots(tfs[1].zeros, {std::sqrt(p.g / p.l), -std::sqrt(p.g / p.l)}, tol);
    }
  }
  // A near-cancellation the rank tolerance decides: F2's zeros +-sqrt(g/l) sit a relative
  // m/(2M) from the poles +-sqrt((M + m) g/(M l)). At m/M = 1e-14 the pendulum's coupling to the
  // cart is below Tolerances::rank and the pair is cancelled: x/u = 1/(M s^2), the pendulum's
  // modes reported as cancelled. At m/M = 1e-10 it is kept. Either way, whatever the units of the
  // cart's and the pendulum's states: the decision is taken on the balanced model, whose starting
  // point does not depend on them. (Before the balancing started from the Curtis-Reid scaling,
  // the pair at m/M = 1e-10 was cancelled in some units and kept in others.)
  for (const double m : {1e-6, 1e-10}) {
    const CartPendulumParams p{1e4, m, 0.3, 9.81};
    const StateSpace sys(linearize(CartPendulum<>(p), CartPendulum<>::State::Zero(), CartPendulum<>::Input::Zero()));
    const bool cancelled = m < 1e-8;
    for (const double position : {1e-6, 1.0, 1e6})
      for (const double angle : {1e-9, 1e-3, 1.0, 1e3, 1e9}) {
        INFO("m/M = " << m / p.M << ", cart's states in units of " << position << ", the pendulum's in " << angle);
        const Eigen::Vector4d t(position, position, angle, angle);
        const StateSpace scaled(t.cwiseInverse().asDiagonal() * sys.A() * t.asDiagonal(), t.cwiseInverse().asDiagonal() * sys.B(),
                                sys.C() * t.asDiagonal(), sys.D());
        const TransferFunction tf = transfer_function(scaled, 1, 0);
        if (cancelled) {
          check_poly(tf.den, (VectorXd(3) << 1, 0, 0).finished(), 1e-12);
          check_poly(tf.num, VectorXd::Constant(1, 1 / p.M), 1e-12);
          check_same_roots(tf.cancelled, {std::sqrt(p.g / p.l), -std::sqrt(p.g / p.l)}, 1e-8);
        } else {
          CHECK(tf.cancelled.size() == 0);
          check_same_roots(tf.zeros, {std::sqrt(p.g / p.l), -std::sqrt(p.g / p.l)}, 1e-10);
        }
      }
  }
}

TEST_CASE("transfer functions: eigenvalues from 1e-6 to 1e10 in one model", "[transfer_function][wide]") {
  Random rng(10);
  // A diagonal and a lower-bidiagonal (chain) model with poles -10^k, k = -6..10.
  const VectorXd poles = -VectorXd::LinSpaced(17, -6, 10).unaryExpr([](double e) { return std::pow(10.0, e); });
  const Eigen::Index n = poles.size();
  MatrixXd chain = MatrixXd(poles.asDiagonal());
  for (Eigen::Index i = 0; i + 1 < n; ++i) chain(i + 1, i) = 1.0;
  MatrixXd Bc = MatrixXd::Zero(n, 1), Cc = MatrixXd::Zero(1, n);
  Bc(0, 0) = 1.0;
  Cc(0, n - 1) = 1.0;
  // The chain: G = 1 / prod (s - p_k), no zeros, relative degree n.
  const TransferFunction tf = transfer_function(StateSpace(chain, Bc, Cc, MatrixXd::Zero(1, 1)), 0, 0);
  check_same_roots(tf.poles, to_vector(poles.cast<cd>()), 1e-14);
  CHECK(tf.zeros.size() == 0);
  CHECK(tf.relative_degree == n);
  CHECK(tf.gain == 1.0);
  CHECK(stability(chain).verdict == Stability::asymptotically_stable);
  // A diagonal model whose every mode is coupled to the input and the output: the staircase's
  // first rotation mixes all the modes, leaving rounding of eps |A| in the slow ones, so a spread
  // of 1e8 is what it keeps (docs/transfer-functions.md, "What floating point cannot decide").
  const VectorXd modal = -VectorXd::LinSpaced(9, -2, 6).unaryExpr([](double e) { return std::pow(10.0, e); });
  const StateSpace diag(MatrixXd(modal.asDiagonal()), random_matrix(rng, 9, 1), random_matrix(rng, 1, 9), MatrixXd::Zero(1, 1));
  const TransferFunction td = transfer_function(diag, 0, 0);
  check_same_roots(td.poles, to_vector(modal.cast<cd>()), 1e-14);
  CHECK(stability(diag).verdict == Stability::asymptotically_stable);
  CHECK(controllability(diag).holds);
  CHECK(observability(diag).holds);
  for (const double w : {1e-3, 1.0, 1e3, 1e6, 1e9}) {
    const cd s(0.0, w);
    const cd direct = diag.frequency_response(s)(0, 0);
    INFO("w = " << w << ": direct " << direct << ", from the factors " << td(s));
    CHECK(std::abs(td(s) - direct) <= 1e-6 * std::abs(direct));
  }
}

TEST_CASE("transfer functions: a chain of integrators keeps its zeros whatever the units of its states and of time", "[transfer_function][units]") {
  // G(s) = (0.3 s + 1) / s^2: a double integrator read through position and velocity. A alone
  // says nothing about the time unit (it is nilpotent, and its one entry is whatever the units of
  // the two states make it), so the balancing must not take it from A: with the velocity in units
  // of 1e-8, it once did, and the zero at -1/0.3 fell below the rank tolerance.
  for (const double velocity : {1e-12, 1e-8, 1e-3, 1.0, 1e3, 1e8, 1e12})
    for (const double time : {1e-6, 1.0, 1e6}) {  // s in units of `time`: every root times time
      INFO("velocity in units of " << velocity << ", frequency in units of " << time);
      const MatrixXd A = (MatrixXd(2, 2) << 0, velocity * time, 0, 0).finished();
      const MatrixXd B = (MatrixXd(2, 1) << 0, time / velocity).finished();
      const MatrixXd C = (MatrixXd(1, 2) << 1, 0.3 * velocity).finished();
      const TransferFunction tf = transfer_function(StateSpace(A, B, C, MatrixXd::Zero(1, 1)), 0, 0);
      CHECK(tf.relative_degree == 1);
      CHECK(tf.cancelled.size() == 0);
      check_same_roots(tf.zeros, {-time / 0.3}, 1e-12, 0.0);
      check_same_roots(tf.poles, {0.0, 0.0}, 0.0);
      CHECK(tf.gain == Approx(0.3 * time).epsilon(1e-14));
    }
  // Random chains and sparse models, each in random units of its states (up to 1e+-9) and of
  // time (up to 1e+-3): the same orders, cancellations, poles and zeros.
  Random rng(2026);
  for (int k = 0; k < 300; ++k) {
    const auto n = static_cast<Eigen::Index>(2 + k % 5);
    MatrixXd A = MatrixXd::Zero(n, n), B = MatrixXd::Zero(n, 1), C = MatrixXd::Zero(1, n);
    for (Eigen::Index i = 0; i + 1 < n; ++i) A(i, i + 1) = rng.uniform(0.5, 2);  // a chain
    for (Eigen::Index i = 0; i < n; ++i)
      for (Eigen::Index j = 0; j < n; ++j)
        if (j != i + 1 && rng.uniform(0, 1) < 0.15) A(i, j) = rng.uniform(-2, 2);
    B(n - 1, 0) = rng.uniform(0.5, 2);
    for (Eigen::Index j = 0; j < n; ++j)
      if (j == 0 || rng.uniform(0, 1) < 0.4) C(0, j) = rng.uniform(-2, 2);
    const StateSpace sys(A, B, C, MatrixXd::Zero(1, 1));
    const TransferFunction ref = transfer_function(sys, 0, 0);
    VectorXd t(n);
    for (Eigen::Index i = 0; i < n; ++i) t(i) = std::pow(10.0, rng.uniform(-9, 9));
    const double w = std::pow(10.0, rng.uniform(-3, 3));
    const StateSpace scaled(w * (t.cwiseInverse().asDiagonal() * A * t.asDiagonal()), w * (t.cwiseInverse().asDiagonal() * B),
                            C * t.asDiagonal(), MatrixXd::Zero(1, 1));
    const TransferFunction tf = transfer_function(scaled, 0, 0);
    INFO("case " << k << ": A\n" << A << "\nC " << C << "\nstate units " << t.transpose() << ", frequency unit " << w);
    REQUIRE(tf.zeros.size() == ref.zeros.size());
    REQUIRE(tf.poles.size() == ref.poles.size());
    CHECK(tf.cancelled.size() == ref.cancelled.size());
    std::vector<cd> zeros, poles;
    for (const cd& z : ref.zeros) zeros.push_back(z * w);
    for (const cd& p : ref.poles) poles.push_back(p * w);
    // (To 1e-4 of the frequency unit: a multiple pole of the chain is only that well determined.)
    check_same_roots(tf.zeros, zeros, 1e-4, w);
    check_same_roots(tf.poles, poles, 1e-4, w);
  }
}

TEST_CASE("transfer functions: an integrator behind removed modes keeps its pole at exactly 0 (no DC gain)", "[transfer_function][regression]") {
  // A = [0 0 0; a 0 0; b 0 0], C = [c 0 0]: the output integrates the input, G = c b1 / s, and
  // the other two states are unobservable. The staircases' rotations left the kept pole at
  // -5e-29, and the DC gain came out 1e27 (found by a differential check): a smaller channel's
  // pole is the model's eigenvalue it matches to the staircases' rounding.
  Random rng(41);
  for (int k = 0; k < 100; ++k) {
    const double a = rng.uniform(-2, 2), b = rng.uniform(-2, 2), c = rng.uniform(0.1, 2) * (k % 2 ? 1 : -1);
    const MatrixXd A{{0, 0, 0}, {a, 0, 0}, {b, 0, 0}};
    const MatrixXd B = random_matrix(rng, 3, 1), C{{c, 0, 0}};
    INFO("a = " << a << ", b = " << b << ", c = " << c << ", B = " << B.transpose());
    const TransferFunction tf = transfer_function(StateSpace(A, B, C, MatrixXd::Zero(1, 1)), 0, 0);
    REQUIRE(tf.poles.size() == 1);
    CHECK(tf.poles(0) == cd(0.0, 0.0));
    CHECK_FALSE(tf.dc_gain);
    CHECK(tf.gain == Approx(c * B(0, 0)).epsilon(1e-12));
    CHECK(tf.den.size() == 2);
    CHECK(tf.den(1) == 0.0);
  }
}
