// c2d / d2c, discrete analysis and the discrete designs on discrete models: closed forms, series,
// simulations with held input, identities between methods, invariance under units, verdicts
// about the unit circle, and every refusal.
#include "plantkit/discrete.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <numbers>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include <catch2/catch.hpp>
#include <unsupported/Eigen/MatrixFunctions>

#include "../src/matrix_exponential.hpp"

#include "plantkit/analysis.hpp"
#include "plantkit/control_design.hpp"
#include "plantkit/linearize.hpp"
#include "plantkit/matrix_equations.hpp"
#include "plantkit/plants/cart_pendulum.hpp"
#include "plantkit/plants/dc_motor.hpp"
#include "plantkit/plants/manipulator.hpp"
#include "plantkit/simulate.hpp"
#include "plantkit/trim.hpp"

using namespace plantkit;
using Eigen::MatrixXd;
using Eigen::VectorXd;
using cd = std::complex<double>;

namespace {

double rel(const MatrixXd& a, const MatrixXd& b) { return (a - b).norm() / std::max(b.norm(), 1e-300); }

StateSpace model(const MatrixXd& A, const MatrixXd& B, const MatrixXd& C, const MatrixXd& D) { return StateSpace(A, B, C, D); }

MatrixXd mat(Eigen::Index r, Eigen::Index c, std::initializer_list<double> v) {
  MatrixXd M(r, c);
  auto it = v.begin();
  for (Eigen::Index i = 0; i < r; ++i)
    for (Eigen::Index j = 0; j < c; ++j) M(i, j) = *it++;
  return M;
}

struct Random {
  std::mt19937 gen;
  explicit Random(unsigned seed) : gen(seed) {}
  MatrixXd matrix(Eigen::Index r, Eigen::Index c) {
    std::normal_distribution<double> g;
    MatrixXd M(r, c);
    for (Eigen::Index i = 0; i < r; ++i)
      for (Eigen::Index j = 0; j < c; ++j) M(i, j) = g(gen);
    return M;
  }
  StateSpace system(Eigen::Index n, Eigen::Index m, Eigen::Index p) {
    return StateSpace(matrix(n, n), matrix(n, m), matrix(p, n), matrix(p, m));
  }
};

StateSpace dc_motor() {
  const DcMotor<> motor;
  return linearize(motor, DcMotor<>::State::Zero(), DcMotor<>::Input::Zero());
}

StateSpace cart() {
  const CartPendulum<> c;
  return linearize(c, CartPendulum<>::State::Zero(), CartPendulum<>::Input::Zero());
}

template <class F>
std::string message_of(F f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST_CASE("c2d zoh: closed forms", "[discrete][zoh]") {
  SECTION("first-order lag x' = -a x + b u") {
    const double a = 3.0, b = 2.0, T = 0.1;
    const StateSpace d = c2d(model(mat(1, 1, {-a}), mat(1, 1, {b}), mat(1, 1, {1}), mat(1, 1, {0})), T);
    CHECK(d.sample_time() == T);
    CHECK(d.is_discrete());
    CHECK(d.A()(0, 0) == Approx(std::exp(-a * T)).epsilon(1e-15));
    CHECK(d.B()(0, 0) == Approx(b * (1 - std::exp(-a * T)) / a).epsilon(1e-14));
  }
  SECTION("double integrator") {
    const double T = 0.25;
    const StateSpace d = c2d(model(mat(2, 2, {0, 1, 0, 0}), mat(2, 1, {0, 1}), mat(1, 2, {1, 0}), mat(1, 1, {0})), T);
    CHECK(rel(d.A(), mat(2, 2, {1, T, 0, 1})) <= 1e-15);
    CHECK(rel(d.B(), mat(2, 1, {T * T / 2, T})) <= 1e-15);
  }
  SECTION("the DC motor against the truncated series for a small sample time") {
    const StateSpace s = dc_motor();
    const double T = 1e-3;
    MatrixXd Ad = MatrixXd::Identity(3, 3), Gamma = MatrixXd::Zero(3, 3), term = MatrixXd::Identity(3, 3);
    for (int k = 1; k <= 20; ++k) {
      Gamma += term * T / k;  // sum A^(k-1) T^k / k!
      term = term * s.A() * T / k;
      Ad += term;
    }
    const StateSpace d = c2d(s, T);
    CHECK(rel(d.A(), Ad) <= 1e-13);
    CHECK(rel(d.B(), Gamma * s.B()) <= 1e-12);
    CHECK(d.C() == s.C());
    CHECK(d.D() == s.D());
  }
}

TEST_CASE("c2d zoh: stiff models keep their slow modes (closed forms)", "[discrete][zoh][stiff]") {
  // A fast mode of rate a beside a slow one of rate 1 (coupled: not diagonal), Ts = 1. Eigen's
  // scaling and squaring squares about log2(a) times, and each squaring doubled the relative error
  // of the slow mode: 5 digits lost at a = 1e12, and the input column came out as 0 for a >= 1e20.
  for (const double a : {1e4, 1e8, 1e12, 1e16, 1e20, 1e100}) {
    INFO("a = " << a);
    // x1' = -a x1 + x2 + u, x2' = -x2 + u: e^{A} = [e^-a, (e^-1 - e^-a) / (a - 1); 0, e^-1].
    const StateSpace d = c2d(model(mat(2, 2, {-a, 1, 0, -1}), mat(2, 1, {1, 1}), mat(1, 2, {1, 0}), mat(1, 1, {0})), 1.0);
    const double e1 = std::exp(-1.0), ea = std::exp(-a);
    CHECK(d.A()(1, 1) == Approx(e1).epsilon(1e-14));
    CHECK(d.A()(0, 1) == Approx((e1 - ea) / (a - 1)).epsilon(1e-13));
    CHECK(std::abs(d.A()(0, 0) - ea) <= 1e-15);
    CHECK(d.B()(1, 0) == Approx(1 - e1).epsilon(1e-14));
    // Gamma_1 = int_0^1 (e^{-a s} + (e^{-s} - e^{-a s}) / (a - 1)) ds = (1 - e^-a) / a + ((1 - e^-1) - (1 - e^-a) / a) / (a - 1)
    CHECK(d.B()(0, 0) == Approx((1 - ea) / a + ((1 - e1) - (1 - ea) / a) / (a - 1)).epsilon(1e-13));
  }
}

TEST_CASE("c2d zoh: a simulation of the linear plant with the input held over a sample", "[discrete][zoh]") {
  // The DC motor is linear: CVODE over one sample from x0 with u held is Ad x0 + Bd u.
  const DcMotor<> motor;
  const StateSpace d = c2d(dc_motor(), 0.05);
  const DcMotor<>::State x0(0.3, -1.0, 0.5);
  const DcMotor<>::Input u(2.0);
  SimulationOptions o;
  o.rtol = 1e-12;
  o.atol = 1e-14;
  const Trajectory tr = simulate(motor, x0, constant_input<DcMotor<>>(u), {0.0, 0.05}, o);
  const VectorXd expected = d.A() * x0 + d.B() * u;
  CHECK(rel(tr.x.col(1), expected) <= 1e-9);
}

TEST_CASE("c2d foh is exact for a ramp input, impulse invariance samples the impulse response", "[discrete][foh][impulse]") {
  Random rnd(5);
  for (int trial = 0; trial < 10; ++trial) {
    const StateSpace s(rnd.matrix(3, 3) - 2.0 * MatrixXd::Identity(3, 3), rnd.matrix(3, 1), rnd.matrix(1, 3), MatrixXd::Zero(1, 1));
    const double T = 0.1;
    // The exact response to u = t from x = 0: the augmented state [x; u; 1] with u' = 1.
    MatrixXd M = MatrixXd::Zero(5, 5);
    M.topLeftCorner(3, 3) = s.A();
    M.block(0, 3, 3, 1) = s.B();
    M(3, 4) = 1.0;
    const StateSpace f = c2d(s, T, Discretization::foh);
    VectorXd xd = VectorXd::Zero(3);  // foh states: the model is causal in u[k] = k T
    VectorXd z = VectorXd::Zero(5);
    z(4) = 1.0;
    double worst = 0.0;
    for (int k = 0; k <= 10; ++k) {
      const double uk = k * T;
      const double yd = (f.C() * xd)(0) + f.D()(0, 0) * uk;
      const VectorXd zk = (M * (k * T)).exp() * z;
      worst = std::max(worst, std::abs(yd - (s.C() * zk.head(3))(0)));
      xd = f.A() * xd + f.B() * uk;
    }
    CHECK(worst <= 1e-12);
    // Impulse invariance: h_d[k] = Ts h(k Ts), h(t) = C exp(A t) B.
    const StateSpace im = c2d(s, T, Discretization::impulse);
    CHECK(im.D()(0, 0) == Approx(T * (s.C() * s.B())(0, 0)).epsilon(1e-13));
    MatrixXd Ak = MatrixXd::Identity(3, 3);
    for (int k = 1; k <= 5; ++k) {
      const double hd = (im.C() * Ak * im.B())(0, 0);
      const double h = (s.C() * (s.A() * (k * T)).exp() * s.B())(0, 0);
      CHECK(std::abs(hd - T * h) <= 1e-13 * std::max(1.0, std::abs(T * h)));
      Ak = Ak * im.A();
    }
  }
}

TEST_CASE("d2c inverts c2d (zoh, foh and tustin, with and without pre-warping)", "[discrete][d2c]") {
  Random rnd(11);
  for (int trial = 0; trial < 40; ++trial) {
    const Eigen::Index n = 1 + trial % 6, m = 1 + trial % 2, p = 1 + trial % 3;
    const StateSpace s = rnd.system(n, m, p);
    const double T = 0.05 * (1 + trial % 4);
    INFO("trial " << trial << " n = " << n);
    for (Discretization method : {Discretization::zoh, Discretization::foh, Discretization::tustin}) {
      const double w = method == Discretization::tustin && trial % 2 ? 2.0 : 0.0;
      const StateSpace d = c2d(s, T, method, w);
      const StateSpace back = d2c(d, method, w);
      CHECK_FALSE(back.is_discrete());
      CHECK(rel(back.A(), s.A()) <= 1e-10);
      CHECK(rel(back.B(), s.B()) <= 1e-10);
      CHECK(rel(back.C(), s.C()) <= 1e-10);
      CHECK(rel(back.D(), s.D()) <= 1e-10);
    }
  }
  // foh of 1 / (s + a) in closed form: Ad = e^-aT, Bd = T ((1 - Ad) / (a T))^2,
  // Dd = T (a T - 1 + Ad) / (a T)^2; d2c gives the lag back.
  const double a = 3.0, T = 0.2, x = a * T, Ad = std::exp(-x);
  const StateSpace d(mat(1, 1, {Ad}), mat(1, 1, {T * std::pow((1.0 - Ad) / x, 2)}), mat(1, 1, {1}),
                     mat(1, 1, {T * (x - 1.0 + Ad) / (x * x)}), T);
  const StateSpace lag = d2c(d, Discretization::foh);
  CHECK(lag.A()(0, 0) == Approx(-a).epsilon(1e-14));
  CHECK(lag.B()(0, 0) == Approx(1.0).epsilon(1e-13));
  CHECK(std::abs(lag.D()(0, 0)) <= 1e-15);
}

TEST_CASE("d2c zoh: the samples of stiff models give the models back", "[discrete][d2c][stiff]") {
  // Chains of modes (upper triangular, and the same with its states permuted) of rates 10^-2 ..
  // 10^1.5 per sample: samples e^-30 .. 1 of the modes. c2d is exact on them to ~1e-14 (the test
  // above). Eigen's log() put every eigenvalue within 0.1 of another in one block and took its
  // square roots without the exact diagonal: up to 2.7e-8 on such chains.
  std::mt19937 gen(17);
  std::uniform_real_distribution<double> exponent(-2.0, 1.5);
  std::normal_distribution<double> g;
  for (int trial = 0; trial < 60; ++trial) {
    const Eigen::Index n = 2 + trial % 4;
    MatrixXd A = MatrixXd::Zero(n, n);
    for (Eigen::Index i = 0; i < n; ++i) {
      A(i, i) = -std::pow(10.0, exponent(gen));
      for (Eigen::Index j = i + 1; j < n; ++j) A(i, j) = g(gen);
    }
    if (trial % 2) {  // the states in another order: A is no longer triangular
      Eigen::PermutationMatrix<Eigen::Dynamic> P(n);
      P.setIdentity();
      std::shuffle(P.indices().data(), P.indices().data() + n, gen);
      A = (P * A * P.transpose()).eval();
    }
    MatrixXd B(n, 1), C(1, n);
    for (Eigen::Index i = 0; i < n; ++i) B(i, 0) = g(gen), C(0, i) = g(gen);
    INFO("trial " << trial << ", A =\n" << A);
    const StateSpace back = d2c(c2d(model(A, B, C, MatrixXd::Zero(1, 1)), 1.0));
    CHECK(rel(back.A(), A) <= 1e-12);
    CHECK(rel(back.B(), B) <= 1e-12);
  }
}

TEST_CASE("the matrix logarithm: rotations to near pi, scaled; stiff triangular closed forms", "[discrete][d2c]") {
  // r [cos t, -sin t; sin t, cos t] = exp([ln r, -t; t, ln r]) for |t| < pi: eigenvalues r e^(+-it),
  // up to the negative real axis (where the square roots start from arguments beyond pi / 2).
  for (const double r : {1e-3, 1.0, 10.0}) {
    for (const double t : {0.1, 1.0, 1.6, 2.5, 3.0, 3.1}) {
      INFO("r = " << r << ", t = " << t);
      const MatrixXd M = mat(2, 2, {r * std::cos(t), -r * std::sin(t), r * std::sin(t), r * std::cos(t)});
      const MatrixXd L = plantkit::detail::logm(M, [] { return std::string("test"); });
      const MatrixXd want = mat(2, 2, {std::log(r), -t, t, std::log(r)});
      CHECK(rel(L, want) <= 1e-14);
    }
  }
  // log [a, c; 0, b] = [ln a, c (ln b - ln a) / (b - a); 0, ln b], a and b far apart and close.
  for (const double a : {1e-30, 1e-13, 0.5, 0.999999}) {
    const double b = 1.0, c = 3.0;
    const MatrixXd L = plantkit::detail::logm(mat(2, 2, {a, c, 0, b}), [] { return std::string("test"); });
    const double want12 = a == 0.999999 ? c * std::log1p(a - 1.0) / (a - 1.0) : c * (std::log(b) - std::log(a)) / (b - a);
    CHECK(L(0, 0) == Approx(std::log(a)).epsilon(1e-15));
    CHECK(L(0, 1) == Approx(want12).epsilon(1e-13));
    CHECK(std::abs(L(1, 1)) <= 1e-16);
    CHECK(std::abs(L(1, 0)) <= 1e-16);
  }
}

TEST_CASE("tustin maps the imaginary axis onto the unit circle; pre-warping matches one frequency", "[discrete][tustin]") {
  const StateSpace s = dc_motor();
  const double T = 0.02;
  const StateSpace d = c2d(s, T, Discretization::tustin);
  for (double w : {0.1, 1.0, 10.0, 100.0}) {
    // G_d(e^{j w T}) = G(j w') with w' = (2 / T) tan(w T / 2).
    const Eigen::MatrixXcd gd = d.frequency_response(std::exp(cd(0.0, w * T)));
    const Eigen::MatrixXcd gc = s.frequency_response(cd(0.0, 2.0 / T * std::tan(w * T / 2)));
    CHECK((gd - gc).norm() <= 1e-9 * gc.norm());
  }
  const double w0 = 60.0;
  const StateSpace pw = c2d(s, T, Discretization::tustin, w0);
  const Eigen::MatrixXcd gd = pw.frequency_response(std::exp(cd(0.0, w0 * T)));
  const Eigen::MatrixXcd gc = s.frequency_response(cd(0.0, w0));
  CHECK((gd - gc).norm() <= 1e-10 * gc.norm());
  // Stable stays stable: the left half-plane maps inside the circle.
  CHECK(stability(d).verdict == stability(s).verdict);
}

TEST_CASE("matched keeps poles and zeros at exp(s Ts) and the low-frequency gain", "[discrete][matched]") {
  const double T = 0.1;
  SECTION("a lag with a zero: (s + 2) / ((s + 1)(s + 5))") {
    const StateSpace s(mat(2, 2, {-1, 0, 0, -5}), mat(2, 1, {1, 1}), mat(1, 2, {0.25, 0.75}), mat(1, 1, {0}));
    const TransferFunction g = transfer_function(s, 0, 0);
    REQUIRE(g.zeros.size() == 1);
    const StateSpace d = c2d(s, T, Discretization::matched);
    const TransferFunction gd = transfer_function(d, 0, 0);
    CHECK(gd.sample_time == T);
    REQUIRE(gd.poles.size() == 2);
    for (const cd& p : g.poles) CHECK((gd.poles.array() - std::exp(p * T)).abs().minCoeff() <= 1e-12);
    CHECK((gd.zeros.array() - std::exp(g.zeros(0) * T)).abs().minCoeff() <= 1e-12);
    CHECK(gd.zeros.size() == 1);  // the one zero at infinity keeps a sample of delay
    REQUIRE(gd.dc_gain.has_value());
    CHECK(*gd.dc_gain == Approx(*g.dc_gain).epsilon(1e-12));
  }
  SECTION("an integrator: the low-frequency behaviour k / s is kept as k Ts / (z - 1)") {
    const StateSpace s(mat(2, 2, {0, 1, 0, -4}), mat(2, 1, {0, 1}), mat(1, 2, {8, 0}), mat(1, 1, {0}));  // 8 / (s (s + 4))
    const StateSpace d = c2d(s, T, Discretization::matched);
    const TransferFunction gd = transfer_function(d, 0, 0);
    CHECK_FALSE(gd.dc_gain.has_value());
    // (z - 1) G_d(z) / Ts -> 8 / 4 = 2 as z -> 1.
    const cd z = 1.0 + 1e-7;
    CHECK(std::abs((z - 1.0) * gd(z) / T - 2.0) <= 1e-5);
    CHECK(gd.zeros.size() == 1);
    CHECK(std::abs(gd.zeros(0) + 1.0) <= 1e-12);  // the zero at infinity but one, at z = -1
  }
  SECTION("the same discrete model in a time unit from 1e-300 to 1e300") {
    // A and B k times, Ts 1/k times: the same samples. With k = 1e-200 the gain of the transfer
    // function of this third-order model, 0.15 k^2, underflowed to 0 and the matched model was 0;
    // from k = 1e200 it overflowed and c2d refused the model.
    const StateSpace s(mat(3, 3, {0, 1, 0, -1, -0.02, 1, 0, 0, -1}), mat(3, 1, {0, 0, 0.5}), mat(1, 3, {1, 0.3, 0}), mat(1, 1, {0}));
    const StateSpace ref = c2d(s, T, Discretization::matched);
    const TransferFunction gr = transfer_function(ref, 0, 0);
    for (const double k : {1e-300, 1e-200, 1e-100, 1e100, 1e200, 1e300}) {
      CAPTURE(k);
      const StateSpace d = c2d(StateSpace(k * s.A(), k * s.B(), s.C(), s.D()), T / k, Discretization::matched);
      const TransferFunction gd = transfer_function(d, 0, 0);
      REQUIRE_FALSE(gd.is_zero());
      REQUIRE(gd.poles.size() == gr.poles.size());
      REQUIRE(gd.zeros.size() == gr.zeros.size());
      CHECK((gd.num - gr.num).norm() <= 1e-12 * gr.num.norm());
      CHECK((gd.den - gr.den).norm() <= 1e-12 * gr.den.norm());
    }
  }
}

TEST_CASE("c2d is invariant under units: states, inputs, outputs and time", "[discrete][units]") {
  Random rnd(23);
  for (int trial = 0; trial < 20; ++trial) {
    const StateSpace s = rnd.system(4, 2, 2);
    VectorXd tx(4), tu(2), ty(2);
    tx << 1e-6, 1e3, 1.0, 1e8;
    tu << 1e4, 1e-3;
    ty << 1e-5, 1e2;
    // x = Tx x', u = Tu u', y = Ty y'.
    const StateSpace t(tx.cwiseInverse().asDiagonal() * s.A() * tx.asDiagonal(), tx.cwiseInverse().asDiagonal() * s.B() * tu.asDiagonal(),
                       ty.cwiseInverse().asDiagonal() * s.C() * tx.asDiagonal(), ty.cwiseInverse().asDiagonal() * s.D() * tu.asDiagonal());
    for (Discretization method : {Discretization::zoh, Discretization::foh, Discretization::tustin}) {
      const StateSpace d = c2d(s, 0.1, method), dt = c2d(t, 0.1, method);
      CHECK(rel(tx.asDiagonal() * dt.A() * tx.cwiseInverse().asDiagonal(), d.A()) <= 1e-12);
      CHECK(rel(tx.asDiagonal() * dt.B() * tu.cwiseInverse().asDiagonal(), d.B()) <= 1e-12);
      CHECK(rel(ty.asDiagonal() * dt.C() * tx.cwiseInverse().asDiagonal(), d.C()) <= 1e-12);
    }
    // The time unit: A and B in 1/ms, Ts in ms, give the same discrete model.
    const StateSpace ms(s.A() * 1e-3, s.B() * 1e-3, s.C(), s.D());
    CHECK(rel(c2d(ms, 100.0).A(), c2d(s, 0.1).A()) <= 1e-12);
    CHECK(rel(c2d(ms, 100.0).B(), c2d(s, 0.1).B()) <= 1e-12);
  }
}

TEST_CASE("discrete verdicts about the unit circle", "[discrete][stability]") {
  const auto verdict = [](const MatrixXd& A) { return stability(StateSpace(A, MatrixXd::Zero(A.rows(), 0), MatrixXd::Zero(0, A.rows()), MatrixXd::Zero(0, 0), 1.0)).verdict; };
  CHECK(verdict(mat(2, 2, {0.5, 0, 0, -0.9})) == Stability::asymptotically_stable);
  CHECK(verdict(mat(1, 1, {1.1})) == Stability::unstable);
  CHECK(verdict(mat(1, 1, {-1.0})) == Stability::marginally_stable);
  CHECK(verdict(mat(2, 2, {1, 0, 0, 1})) == Stability::marginally_stable);  // semisimple at z = 1
  CHECK(verdict(mat(2, 2, {1, 1, 0, 1})) == Stability::unstable);           // a Jordan block at z = 1
  const double c = std::cos(0.3), s = std::sin(0.3);
  CHECK(verdict(mat(2, 2, {c, -s, s, c})) == Stability::marginally_stable);  // a rotation
  MatrixXd J = MatrixXd::Zero(4, 4);
  J.topLeftCorner(2, 2) = mat(2, 2, {c, -s, s, c});
  J.bottomRightCorner(2, 2) = mat(2, 2, {c, -s, s, c});
  J.topRightCorner(2, 2) = MatrixXd::Identity(2, 2);
  CHECK(verdict(J) == Stability::unstable);  // a defective pair on the circle
  CHECK(verdict(mat(1, 1, {0.0})) == Stability::asymptotically_stable);  // a pure delay
  // The continuous reading of the same matrices differs: 0.5 is an unstable continuous mode.
  CHECK(stability(mat(1, 1, {0.5})).verdict == Stability::unstable);
  CHECK(discrete_stability(mat(1, 1, {0.5})).verdict == Stability::asymptotically_stable);
  // zoh maps the verdict of every plant of the notes.
  CHECK(stability(c2d(cart(), 0.01)).verdict == Stability::unstable);
  CHECK(stability(c2d(dc_motor(), 0.01)).verdict == Stability::marginally_stable);
}

TEST_CASE("discrete analysis: structure, transfer functions in z, DC gain at z = 1", "[discrete][analysis]") {
  const StateSpace s = dc_motor();
  const double T = 0.01;
  const StateSpace d = c2d(s, T);
  const Analysis a = analyze(d);
  CHECK(a.controllability.holds);
  CHECK(a.observability.holds);
  REQUIRE(a.transfer_functions.size() == 2);
  for (const auto& tf : a.transfer_functions) CHECK(tf.sample_time == T);
  // omega / V: zoh keeps the DC gain; theta / V has a pole at z = 1 (the integrator).
  const TransferFunction wc = transfer_function(s, 1, 0), wd = a.transfer_functions[1];
  REQUIRE(wd.dc_gain.has_value());
  CHECK(*wd.dc_gain == Approx(*wc.dc_gain).epsilon(1e-10));
  CHECK_FALSE(a.transfer_functions[0].dc_gain.has_value());
  for (const cd& p : wc.poles) CHECK((wd.poles.array() - std::exp(p * T)).abs().minCoeff() <= 1e-10);
  // The damping and natural frequency of the equivalent continuous poles.
  for (const auto& info : wd.pole_info) {
    REQUIRE(info.natural_frequency.has_value());
    const cd sp = std::log(info.pole) / T;
    CHECK(*info.natural_frequency == Approx(std::abs(sp)).epsilon(1e-12));
  }
  // The transfer function evaluates at z as the state space does.
  const cd z = std::exp(cd(0.0, 3.0 * T));
  CHECK(std::abs(wd(z) - d.frequency_response(z)(1, 0)) <= 1e-9 * std::abs(wd(z)));
  // Stabilizability about the unit circle: a hidden mode at z = 0.5 is harmless, at 1.5 not.
  const StateSpace hidden_stable(mat(2, 2, {0.5, 0, 0, 2}), mat(2, 1, {0, 1}), mat(1, 2, {1, 1}), mat(1, 1, {0}), 1.0);
  const StateSpace hidden_unstable(mat(2, 2, {1.5, 0, 0, 0.2}), mat(2, 1, {0, 1}), mat(1, 2, {1, 1}), mat(1, 1, {0}), 1.0);
  CHECK(stabilizability(hidden_stable).holds);
  CHECK_FALSE(stabilizability(hidden_unstable).holds);
  CHECK(stabilizability(hidden_stable).tests_agree());
  CHECK(stabilizability(hidden_unstable).tests_agree());
}

TEST_CASE("dlqr and dlqe on a discrete model; the time domains are never mixed", "[discrete][control]") {
  const StateSpace d = c2d(cart(), 0.01);
  const MatrixXd Q = VectorXd((VectorXd(4) << 10, 1, 10, 1).finished()).asDiagonal(), R = MatrixXd::Constant(1, 1, 0.1);
  const LqrResult k = dlqr(d, Q, R);
  CHECK(rel(k.K, dlqr(d.A(), d.B(), Q, R).K) == 0.0);
  CHECK(discrete_stability(MatrixXd(d.A() - d.B() * k.K)).verdict == Stability::asymptotically_stable);
  const auto failure = [](auto f) {
    try {
      f();
    } catch (const ControlError& e) {
      return e.reason();
    }
    return ControlFailure::not_finite;
  };
  CHECK(failure([&] { lqr(d, Q, R); }) == ControlFailure::wrong_time_domain);
  CHECK(failure([&] { dlqr(cart(), Q, R); }) == ControlFailure::wrong_time_domain);
  CHECK(failure([&] { lqe(d, MatrixXd(), MatrixXd::Identity(4, 4), MatrixXd::Identity(2, 2)); }) == ControlFailure::wrong_time_domain);
  const EstimatorResult e = dlqe(d, MatrixXd(), MatrixXd::Identity(4, 4), MatrixXd::Identity(2, 2));
  CHECK(discrete_stability(MatrixXd(d.A() - e.L * d.C())).verdict == Stability::asymptotically_stable);
  CHECK(message_of([&] { lqr(d, Q, R); }).find("use dlqr") != std::string::npos);
}

TEST_CASE("c2d and d2c refusals name the reason", "[discrete][refusals]") {
  const StateSpace s = dc_motor();
  CHECK_THROWS_AS(c2d(s, 0.0), std::invalid_argument);
  CHECK_THROWS_AS(c2d(s, -1.0), std::invalid_argument);
  CHECK_THROWS_AS(c2d(s, std::nan("")), std::invalid_argument);
  CHECK_THROWS_AS(c2d(s, INFINITY), std::invalid_argument);
  CHECK(message_of([&] { c2d(c2d(s, 0.1), 0.1); }).find("already discrete") != std::string::npos);
  CHECK(message_of([&] { d2c(s); }).find("continuous") != std::string::npos);
  CHECK(message_of([&] { c2d(s, 0.1, Discretization::matched); }).find("single channel") != std::string::npos);
  CHECK(message_of([&] { c2d(s, 0.1, Discretization::tustin, 100.0); }).find("Nyquist") != std::string::npos);
  CHECK(message_of([&] { c2d(s, 0.1, Discretization::zoh, 1.0); }).find("tustin") != std::string::npos);
  const StateSpace proper(mat(1, 1, {-1}), mat(1, 1, {1}), mat(1, 1, {1}), mat(1, 1, {2}));
  CHECK(message_of([&] { c2d(proper, 0.1, Discretization::impulse); }).find("strictly proper") != std::string::npos);
  // d2c zoh: no real logarithm at 0 or on the negative real axis.
  const auto discrete = [](double a) { return StateSpace(mat(1, 1, {a}), mat(1, 1, {1}), mat(1, 1, {1}), mat(1, 1, {0}), 0.1); };
  CHECK_THROWS_AS(d2c(discrete(0.0)), std::domain_error);
  CHECK_THROWS_AS(d2c(discrete(0.0), Discretization::foh), std::domain_error);
  CHECK(message_of([&] { d2c(discrete(0.5), Discretization::impulse); }).find("zoh, foh or tustin") != std::string::npos);
  CHECK(message_of([&] { d2c(discrete(-0.5)); }).find("negative real axis") != std::string::npos);
  CHECK(message_of([&] { d2c(discrete(-1.0), Discretization::tustin); }).find("-1") != std::string::npos);
  CHECK(d2c(discrete(0.5)).A()(0, 0) == Approx(std::log(0.5) / 0.1).epsilon(1e-14));
  // A mode decayed by 1e-31 in one step: its continuous rate is A's rounding, for zoh and foh alike.
  for (const Discretization method : {Discretization::zoh, Discretization::foh}) {
    const std::string why = message_of([&] { d2c(discrete(1e-31), method); });
    CHECK(why.find("d2c: A's eigenvalues go down to 1e-31") != std::string::npos);
    CHECK(why.find("against 1 ") != std::string::npos);
  }
  // tustin: an eigenvalue of A at 2/Ts.
  CHECK_THROWS_AS(c2d(StateSpace(mat(1, 1, {20}), mat(1, 1, {1}), mat(1, 1, {1}), mat(1, 1, {0})), 0.1, Discretization::tustin),
                  std::domain_error);
  CHECK_THROWS_AS(discretization_from_string("bilinear"), std::invalid_argument);
  CHECK(discretization_from_string("foh") == Discretization::foh);
  // A model's sample time must be finite and >= 0.
  CHECK_THROWS_AS(StateSpace(mat(1, 1, {1}), mat(1, 1, {1}), mat(1, 1, {1}), mat(1, 1, {0}), -0.1), std::invalid_argument);
}
