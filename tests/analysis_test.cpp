#include "plantkit/analysis.hpp"

#include <cmath>
#include <limits>
#include <numbers>
#include <random>

#include <catch2/catch.hpp>

#include "plantkit/balance.hpp"
#include "plantkit/frequency.hpp"
#include "plantkit/linearize.hpp"
#include "plantkit/plants/cart_pendulum.hpp"
#include "plantkit/plants/dc_motor.hpp"
#include "plantkit/plants/manipulator.hpp"
#include "plantkit/trim.hpp"
#include "test_utils.hpp"

using namespace plantkit;
using namespace plantkit::test;
using Eigen::MatrixXd;
using Eigen::VectorXd;
using cd = std::complex<double>;
#ifndef TRIALS
#define TRIALS 10
#endif
#ifndef KINDS
#define KINDS 1
#endif

namespace {

// How a model was transformed: G'(s) = diag(dy) G(s / alpha) diag(du) (a state similarity
// changes nothing).
struct Change {
  double alpha = 1.0;
  VectorXd du, dy;
};

// The same verdicts, orders and number of channels.
void check_same_structure(const Analysis& a, const Analysis& b) {
  CHECK(a.stability.verdict == b.stability.verdict);
  CHECK(a.controllability.holds == b.controllability.holds);
  CHECK(a.observability.holds == b.observability.holds);
  CHECK(a.stabilizability.holds == b.stabilizability.holds);
  CHECK(a.detectability.holds == b.detectability.holds);
  CHECK(a.controllability.order == b.controllability.order);
  CHECK(a.observability.order == b.observability.order);
  REQUIRE(a.transfer_functions.size() == b.transfer_functions.size());
}

// analyze(b) says what analyze(a) says, transformed by `ch`: the same verdicts, orders and
// cancellations; poles, zeros and cancelled modes times alpha; gains times dy du alpha^r.
void check_same_analysis(const Analysis& a, const Analysis& b, const Change& ch, double tol) {
  check_same_structure(a, b);
  const auto scaled = [&](const Eigen::VectorXcd& v) { return to_vector(v * ch.alpha); };
  const double floor = ch.alpha;  // roots are compared relative to max(alpha, |root|)
  for (std::size_t k = 0; k < a.transfer_functions.size(); ++k) {
    const TransferFunction &ta = a.transfer_functions[k], &tb = b.transfer_functions[k];
    INFO("channel (" << ta.output << ", " << ta.input << ")");
    CHECK(ta.relative_degree == tb.relative_degree);
    check_same_roots(tb.poles, scaled(ta.poles), tol, floor);
    check_same_roots(tb.zeros, scaled(ta.zeros), tol, floor);
    check_same_roots(tb.cancelled, scaled(ta.cancelled), tol, floor);
    const double expected_gain = ta.gain * ch.dy(ta.output) * ch.du(ta.input) * std::pow(ch.alpha, ta.relative_degree);
    CHECK(std::abs(tb.gain - expected_gain) <= tol * std::abs(expected_gain));
  }
}

struct Model {
  MatrixXd A, B, C, D;
  StateSpace ss() const { return StateSpace(A, B, C, D); }
};

// A seeded random model of order n with m inputs and p outputs; some with hidden modes (an
// uncontrollable or unobservable block), some with feedthrough.
Model random_model(Random& rng, Eigen::Index n, Eigen::Index m, Eigen::Index p, int kind) {
  Model s{random_matrix(rng, n, n), random_matrix(rng, n, m), random_matrix(rng, p, n),
          kind % 3 == 0 ? random_matrix(rng, p, m) : MatrixXd::Zero(p, m)};
  if (n >= 3 && kind % 4 == 1) {  // the last state is uncontrollable
    s.A.bottomLeftCorner(1, n - 1).setZero();
    s.B.bottomRows(1).setZero();
  }
  if (n >= 3 && kind % 4 == 2) {  // the last state is unobservable
    s.A.topRightCorner(n - 1, 1).setZero();
    s.C.rightCols(1).setZero();
  }
  return s;
}

}  // namespace

TEST_CASE("analysis: eigenvalues are sorted by decreasing real part, pairs by imaginary part", "[analysis]") {
  Eigen::Matrix3d A;
  A << -1, 2, 0,  //
      -2, -1, 0,  //
      0, 0, 3;
  const Eigen::VectorXcd ev = eigenvalues(A);
  REQUIRE(ev.size() == 3);
  CHECK(ev(0).real() == Approx(3));
  CHECK(ev(1).real() == Approx(-1));
  CHECK(ev(1).imag() == Approx(-2));
  CHECK(ev(2).imag() == Approx(2));
  CHECK(eigenvalues(Eigen::MatrixXd(0, 0)).size() == 0);
}

TEST_CASE("analysis: the characteristic polynomial of a companion matrix is its polynomial", "[analysis]") {
  // s^3 + 6 s^2 + 11 s + 6 = (s + 1)(s + 2)(s + 3)
  Eigen::Matrix3d A;
  A << 0, 1, 0, 0, 0, 1, -6, -11, -6;
  const Eigen::VectorXd c = characteristic_polynomial(A);
  REQUIRE(c.size() == 4);
  CHECK(c(0) == 1.0);
  CHECK(c(1) == Approx(6).epsilon(1e-12));
  CHECK(c(2) == Approx(11).epsilon(1e-12));
  CHECK(c(3) == Approx(6).epsilon(1e-12));
}

TEST_CASE("analysis: the three verdicts on small matrices", "[analysis][stability]") {
  SECTION("all eigenvalues in the open left half-plane") {
    const auto r = stability(Eigen::Matrix2d(Eigen::Vector2d(-1.0, -0.5).asDiagonal()));
    CHECK(r.verdict == Stability::asymptotically_stable);
    CHECK(r.imaginary_axis.empty());
  }
  SECTION("an undamped oscillator: simple eigenvalues +-2i") {
    Eigen::Matrix2d A;
    A << 0, 1, -4, 0;
    const auto r = stability(A);
    CHECK(r.verdict == Stability::marginally_stable);
    CHECK(r.imaginary_axis.size() == 2);
  }
  SECTION("a double eigenvalue 0 that is semisimple (two decoupled integrators) is marginally stable") {
    const auto r = stability(Eigen::Matrix2d::Zero());
    CHECK(r.verdict == Stability::marginally_stable);
    REQUIRE(r.imaginary_axis.size() == 1);
    CHECK(r.imaginary_axis[0].algebraic == 2);
    CHECK(r.imaginary_axis[0].geometric == 2);
  }
  SECTION("a double integrator (a 2x2 Jordan block at 0) is unstable") {
    Eigen::Matrix2d A;
    A << 0, 1, 0, 0;
    const auto r = stability(A);
    CHECK(r.verdict == Stability::unstable);
    REQUIRE(r.imaginary_axis.size() == 1);
    CHECK(r.imaginary_axis[0].algebraic == 2);
    CHECK(r.imaginary_axis[0].geometric == 1);
    CHECK_THAT(r.reason, Catch::Contains("Jordan block"));
  }
  SECTION("a repeated oscillation +-i that is a Jordan block (resonance) is unstable") {
    Eigen::Matrix4d A = Eigen::Matrix4d::Zero();
    A.block<2, 2>(0, 0) << 0, 1, -1, 0;
    A.block<2, 2>(2, 2) << 0, 1, -1, 0;
    A.block<2, 2>(0, 2) = Eigen::Matrix2d::Identity();  // couples the two oscillators
    CHECK(stability(A).verdict == Stability::unstable);
    A.block<2, 2>(0, 2).setZero();  // decoupled: semisimple
    CHECK(stability(A).verdict == Stability::marginally_stable);
  }
  SECTION("an eigenvalue in the right half-plane") {
    const auto r = stability(Eigen::Matrix2d(Eigen::Vector2d(-1.0, 0.1).asDiagonal()));
    CHECK(r.verdict == Stability::unstable);
    CHECK(r.right_half_plane.size() == 1);
    CHECK_THAT(r.reason, Catch::Contains("positive real part"));
  }
}

TEST_CASE("analysis: a slow mode next to a fast one is judged on its own, not against |A|", "[analysis][stability]") {
  // The old rule (|Re| <= 1e-6 max(1, |A|_F)) called both of these marginally stable.
  for (const double fast : {-1.0, -1e10}) {
    const Eigen::Matrix2d A = Eigen::Vector2d(fast, -1e-8).asDiagonal();
    const auto r = stability(A);
    INFO("fast mode " << fast);
    CHECK(r.verdict == Stability::asymptotically_stable);
    CHECK(r.imaginary_axis.empty());
    CHECK(r.eigenvalues(0) == std::complex<double>(-1e-8, 0.0));  // a 1x1 block: exact
  }
  Tolerances bad;
  bad.rank = 0.0;
  CHECK_THROWS_WITH(stability(Eigen::Matrix2d::Identity(), bad), Catch::Contains("rank = 0 must be in (0, 1)"));
  bad = {};
  bad.eigenvalue_margin = 0.5;
  CHECK_THROWS_WITH(stability(Eigen::Matrix2d::Identity(), bad), Catch::Contains("eigenvalue_margin"));
}

TEST_CASE("analysis: the exercises' verdicts: the DC motor marginally stable, the others unstable", "[analysis][stability]") {
  const DcMotor<> motor;
  const auto rm = stability(linearize(motor, DcMotor<>::State::Zero(), DcMotor<>::Input::Zero()));
  CHECK(rm.verdict == Stability::marginally_stable);

  const CartPendulum<> cart;
  const auto rc = stability(linearize(cart, CartPendulum<>::State::Zero(), CartPendulum<>::Input::Zero()));
  CHECK(rc.verdict == Stability::unstable);
  // sqrt((M + m) g / (M l)) and the cart's Jordan block at 0.
  const auto& p = cart.params();
  CHECK(rc.eigenvalues(0).real() == Approx(std::sqrt((p.M + p.m) * p.g / (p.M * p.l))).epsilon(1e-12));
  REQUIRE(rc.imaginary_axis.size() == 1);
  CHECK(rc.imaginary_axis[0].algebraic == 2);
  CHECK(rc.imaginary_axis[0].geometric == 1);

  const Manipulator<> arm;
  const auto t = trim(arm, TrimSpec<Manipulator<>>::hold_state(Manipulator<>::State(std::numbers::pi / 4, 0.0)));
  const auto model = linearize(arm, t.x, t.u);
  CHECK(stability(model).verdict == Stability::unstable);
  // The constant term of s^2 + (B/I) s - a21 is negative: one positive real root.
  CHECK(characteristic_polynomial(model.A)(2) == Approx(-model.A(1, 0)));
  CHECK(characteristic_polynomial(model.A)(2) < 0);
}

TEST_CASE("analysis: a matrix that is not square or not finite is refused", "[analysis]") {
  CHECK_THROWS_WITH(eigenvalues(Eigen::MatrixXd::Zero(2, 3)), Catch::Contains("must be square, got 2x3"));
  Eigen::Matrix2d A = Eigen::Matrix2d::Zero();
  A(1, 0) = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_WITH(stability(A), Catch::Contains("non-finite"));
}

TEST_CASE("analysis: nothing changes under a change of state units, a rotation of the state, or input and output units", "[analysis][invariance]") {
  Random rng(20261214);
  for (int n = 1; n <= 10; ++n) {
    for (int kind = 0; kind < 6 * KINDS; ++kind) {
      const Eigen::Index m = 1 + kind % 2, p = 1 + (kind / 2) % 2;
      const Model s = random_model(rng, n, m, p, kind);
      const Analysis ref = analyze(s.ss());
      INFO("n = " << n << ", kind " << kind << "\nA =\n" << s.A << "\nB =\n" << s.B << "\nC =\n" << s.C);
      if (m == 1 && p == 1) {  // one decision procedure: the order says what the flags say
        CHECK((ref.transfer_functions[0].poles.size() == n) ==
              (ref.controllability.holds && ref.observability.holds));
      }
      Change same{1.0, VectorXd::Ones(m), VectorXd::Ones(p)};
      {  // (a) x = T x', T = diag(10^U(-8, 8))
        const VectorXd t = random_scales(rng, n, -8, 8);
        const MatrixXd T = t.asDiagonal(), Ti = t.cwiseInverse().asDiagonal();
        INFO("diagonal similarity " << t.transpose());
        check_same_analysis(ref, analyze(StateSpace(Ti * s.A * T, Ti * s.B, s.C * T, s.D)), same, 1e-7);
      }
      {  // (b) a random rotation
        const MatrixXd Q = random_orthogonal(rng, n);
        INFO("orthogonal similarity");
        check_same_analysis(ref, analyze(StateSpace(Q.transpose() * s.A * Q, Q.transpose() * s.B, s.C * Q, s.D)), same, 1e-7);
      }
      {  // (d) u = diag(du) u', y' = diag(dy) y
        const VectorXd du = random_scales(rng, m, -6, 6), dy = random_scales(rng, p, -6, 6);
        INFO("input scales " << du.transpose() << ", output scales " << dy.transpose());
        check_same_analysis(ref, analyze(StateSpace(s.A, s.B * du.asDiagonal(), dy.asDiagonal() * s.C,
                                                    dy.asDiagonal() * s.D * du.asDiagonal())),
                            {1.0, du, dy}, 1e-7);
      }
    }
  }
}

TEST_CASE("analysis: a change of time unit scales poles and zeros and changes no verdict", "[analysis][invariance]") {
  Random rng(77);
  for (int n = 1; n <= 8; ++n) {
    for (int kind = 0; kind < 4; ++kind) {
      const Eigen::Index m = 1 + kind % 2, p = 1 + kind / 2;
      const Model s = random_model(rng, n, m, p, kind);
      const Analysis ref = analyze(s.ss());
      for (const double alpha : {1e-6, 1e-3, 0.1, 7.0, 1e3, 1e6}) {
        INFO("n = " << n << ", kind " << kind << ", alpha " << alpha);
        // s -> alpha s: x' = alpha (A x + B u), y = C x + D u.
        check_same_analysis(ref, analyze(StateSpace(alpha * s.A, alpha * s.B, s.C, s.D)),
                            {alpha, VectorXd::Ones(m), VectorXd::Ones(p)}, 1e-7);
      }
    }
  }
}

TEST_CASE("analysis: the three plants keep their answers in any units", "[analysis][invariance][exercises]") {
  Random rng(3);
  const Manipulator<> arm;
  const auto t = trim(arm, TrimSpec<Manipulator<>>::hold_state({std::numbers::pi / 4, 0.0}));
  for (const StateSpace& sys : {StateSpace(linearize(DcMotor<>{}, DcMotor<>::State::Zero(), DcMotor<>::Input::Zero())),
                                StateSpace(linearize(CartPendulum<>{}, CartPendulum<>::State::Zero(), CartPendulum<>::Input::Zero())),
                                StateSpace(linearize(arm, t.x, t.u))}) {
    const Analysis ref = analyze(sys);
    const Eigen::Index n = sys.nx(), m = sys.nu(), p = sys.ny();
    for (int trial = 0; trial < TRIALS; ++trial) {
      const VectorXd tx = random_scales(rng, n, -8, 8), du = random_scales(rng, m, -6, 6), dy = random_scales(rng, p, -6, 6);
      const double alpha = std::pow(10.0, rng.uniform(-6, 6));
      const MatrixXd T = tx.asDiagonal(), Ti = tx.cwiseInverse().asDiagonal();
      INFO("n = " << n << ", state scales " << tx.transpose() << ", alpha " << alpha);
      const StateSpace changed(alpha * Ti * sys.A() * T, alpha * Ti * sys.B() * du.asDiagonal(), dy.asDiagonal() * sys.C() * T,
                               dy.asDiagonal() * sys.D() * du.asDiagonal());
      check_same_analysis(ref, analyze(changed), {alpha, du, dy}, 1e-8);
    }
  }
}

namespace {

void check_same_rank_test(const RankTest& a, const RankTest& b) {
  CHECK(a.method == b.method);
  CHECK(a.rank == b.rank);
  CHECK(a.required == b.required);
  CHECK(std::abs(a.smallest_singular_value - b.smallest_singular_value) <= 1e-9 * std::max(1.0, b.smallest_singular_value));
  CHECK(a.weakest_mode.has_value() == b.weakest_mode.has_value());
}

void check_same_structure(const Structure& a, const Structure& b) {
  CHECK(a.holds == b.holds);
  CHECK(a.order == b.order);
  CHECK(a.reason == b.reason);
  check_same_roots(a.hidden_modes, to_vector(b.hidden_modes), 1e-9, 1.0);
  CHECK(a.kalman.has_value() == b.kalman.has_value());
  if (a.kalman && b.kalman) check_same_rank_test(*a.kalman, *b.kalman);
  REQUIRE(a.pbh.has_value() == b.pbh.has_value());
  if (a.pbh && b.pbh) check_same_rank_test(*a.pbh, *b.pbh);
}

}  // namespace

namespace {

// `count` seeded random models of order 1 to 7 (one or two inputs, one to three outputs, some
// with hidden modes or feedthrough), then the cart at both equilibria, the DC motor, a double
// integrator with a hidden stable mode, a discrete model, and a model with no states.
std::vector<StateSpace> mixed_systems(unsigned seed, int count) {
  Random rng(seed);
  std::vector<StateSpace> systems;
  for (int kind = 0; kind < count; ++kind) {
    const Eigen::Index n = 1 + kind % 7, m = 1 + kind % 2, p = 1 + (kind / 2) % 3;
    systems.push_back(random_model(rng, n, m, p, kind).ss());
  }
  using Cart = plantkit::CartPendulum<>;
  systems.emplace_back(linearize(Cart{}, Cart::State::Zero(), Cart::Input::Zero()));
  systems.emplace_back(linearize(Cart{}, Cart::State(std::numbers::pi, 0, 0, 0), Cart::Input::Zero()));
  systems.emplace_back(linearize(plantkit::DcMotor<>{}, plantkit::DcMotor<>::State::Zero(), plantkit::DcMotor<>::Input::Zero()));
  systems.emplace_back((MatrixXd(3, 3) << 0, 1, 0, 0, 0, 0, 0, 0, -2).finished(), (MatrixXd(3, 1) << 0, 1, 0).finished(),
                       (MatrixXd(1, 3) << 1, 0, 1).finished(), MatrixXd::Zero(1, 1));
  systems.emplace_back((MatrixXd(2, 2) << 1, 0.1, 0, 1).finished(), (MatrixXd(2, 1) << 0.005, 0.1).finished(),
                       (MatrixXd(1, 2) << 1, 0).finished(), MatrixXd::Zero(1, 1), 0.1);
  systems.emplace_back(MatrixXd(0, 0), MatrixXd(0, 1), MatrixXd(1, 0), MatrixXd::Ones(1, 1));
  return systems;
}

}  // namespace

TEST_CASE("analysis: analyze, which shares one balancing and one spectrum, says what each function says alone", "[analysis]") {
  const std::vector<StateSpace> systems = mixed_systems(20261217, 24);
  for (std::size_t k = 0; k < systems.size(); ++k) {
    INFO("system " << k);
    const StateSpace& sys = systems[k];
    const Analysis a = analyze(sys);
    const StabilityReport s = stability(sys);
    CHECK(a.stability.verdict == s.verdict);
    CHECK(a.stability.reason == s.reason);
    check_same_roots(a.stability.eigenvalues, to_vector(s.eigenvalues), 1e-12, 1.0);
    check_same_structure(a.controllability, controllability(sys));
    check_same_structure(a.observability, observability(sys));
    check_same_structure(a.stabilizability, stabilizability(sys));
    check_same_structure(a.detectability, detectability(sys));
    const auto tfs = transfer_functions(sys);
    REQUIRE(a.transfer_functions.size() == tfs.size());
    for (std::size_t c = 0; c < tfs.size(); ++c) {
      CHECK(a.transfer_functions[c].num == tfs[c].num);
      CHECK(a.transfer_functions[c].den == tfs[c].den);
      CHECK(a.transfer_functions[c].gain == tfs[c].gain);
      // The channels of one input share its controllable part; one channel alone computes its own.
      const auto one = transfer_function(sys, tfs[c].output, tfs[c].input);
      CHECK(one.num == tfs[c].num);
      CHECK(one.den == tfs[c].den);
      CHECK(one.cancelled == tfs[c].cancelled);
    }
  }
}

TEST_CASE("analysis: without evidence, analyze gives every other result bit for bit, and no Kalman or PBH figures", "[analysis]") {
  std::vector<StateSpace> systems = mixed_systems(20261222, 36);
  // Each also in badly scaled decimal state units, 10^-6 to 10^6.
  for (std::size_t k = 0, count = systems.size(); k < count; ++k) {
    const StateSpace& s = systems[k];
    Eigen::VectorXd t(s.nx());
    for (Eigen::Index i = 0; i < s.nx(); ++i) t(i) = std::pow(10.0, static_cast<double>((static_cast<Eigen::Index>(k) * 5 + i * 7) % 13 - 6));
    systems.emplace_back(MatrixXd(t.cwiseInverse().asDiagonal() * s.A() * t.asDiagonal()), MatrixXd(t.cwiseInverse().asDiagonal() * s.B()),
                         MatrixXd(s.C() * t.asDiagonal()), s.D(), s.sample_time());
  }
  const auto same_structure = [](const Structure& lean, const Structure& full) {
    CHECK(lean.holds == full.holds);
    CHECK(lean.order == full.order);
    CHECK(lean.required == full.required);
    CHECK(lean.hidden_modes == full.hidden_modes);
    CHECK(lean.reason == full.reason);
    CHECK_FALSE(lean.kalman);
    CHECK_FALSE(lean.pbh);
    CHECK(lean.tests_agree());
    CHECK(full.pbh);
  };
  for (std::size_t k = 0; k < systems.size(); ++k) {
    INFO("system " << k);
    const Analysis full = analyze(systems[k]);
    const Analysis lean = analyze(systems[k], {}, AnalysisOptions{.evidence = false});
    CHECK(lean.stability.verdict == full.stability.verdict);
    CHECK(lean.stability.reason == full.stability.reason);
    CHECK(lean.stability.eigenvalues == full.stability.eigenvalues);
    CHECK(lean.stability.uncertainty == full.stability.uncertainty);
    CHECK(lean.stability.right_half_plane == full.stability.right_half_plane);
    CHECK(lean.stability.imaginary_axis.size() == full.stability.imaginary_axis.size());
    same_structure(lean.controllability, full.controllability);
    same_structure(lean.observability, full.observability);
    same_structure(lean.stabilizability, full.stabilizability);
    same_structure(lean.detectability, full.detectability);
    REQUIRE(lean.transfer_functions.size() == full.transfer_functions.size());
    for (std::size_t c = 0; c < full.transfer_functions.size(); ++c) {
      const TransferFunction &a = lean.transfer_functions[c], &b = full.transfer_functions[c];
      CHECK(a.num == b.num);
      CHECK(a.den == b.den);
      CHECK(a.gain == b.gain);
      CHECK(a.zeros == b.zeros);
      CHECK(a.poles == b.poles);
      CHECK(a.cancelled == b.cancelled);
      CHECK(a.dc_gain == b.dc_gain);
    }
    CHECK(lean.scaling.state == full.scaling.state);
    CHECK(lean.scaling.frequency_exponent == full.scaling.frequency_exponent);
  }
}

TEST_CASE("analysis: a nilpotent chain keeps its observable order in decimal state units (the balancing's flat direction)", "[analysis][invariance]") {
  // x3 is a constant that drives x1 and, through x4, x2; the output reads x1, x2 and x3: the
  // observable subspace has dimension 3 (C, CA, CA^2 independent, CA^3 = 0). With these decimal
  // state units, the balancing's sweeps once drifted from Curtis and Reid's start to a model
  // with a coupling of 2^-40 beside entries of 1, and the staircase found dimension 2.
  MatrixXd A(4, 4), B(4, 2), C(1, 4);
  A << 0, 0, 1, 0, 0, 0, 0, -2, 0, 0, 0, 0, 0, 0, -2, 0;
  B << 0, 0, 0, 0, 0, 0, -1, -2;
  C << 1, -2, -1, 0;
  const MatrixXd D = MatrixXd::Zero(1, 2);
  VectorXd d(4);
  d << 70.315994212117928, 14724513.128730102, 0.007302842837202725, 67459.150793385299;
  const Analysis own = analyze(StateSpace(A, B, C, D));
  const Analysis other = analyze(StateSpace(d.cwiseInverse().asDiagonal() * A * d.asDiagonal(), d.cwiseInverse().asDiagonal() * B,
                                            C * d.asDiagonal(), D));
  CHECK(own.observability.order == 3);
  CHECK(other.observability.order == 3);
  CHECK(own.controllability.order == other.controllability.order);
  // The balanced model's entries stay within the binary orders of Curtis and Reid's start.
  const BalancedSystem b = balance(StateSpace(d.cwiseInverse().asDiagonal() * A * d.asDiagonal(), d.cwiseInverse().asDiagonal() * B,
                                              C * d.asDiagonal(), D));
  double lo = std::numeric_limits<double>::infinity(), hi = 0.0;
  for (const MatrixXd& M : {b.system.A(), b.system.B(), b.system.C()})
    for (Eigen::Index i = 0; i < M.size(); ++i)
      if (M.data()[i] != 0.0) {
        lo = std::min(lo, std::abs(M.data()[i]));
        hi = std::max(hi, std::abs(M.data()[i]));
      }
  CHECK(hi / lo < 1e6);
}

namespace {
// Whether `b` is an exact balancing of `sys`: every factor a normal power of 2 (2^e too), and
// every entry of sys recovered bit for bit from the balanced one.
bool exact_balancing(const StateSpace& sys, const BalancedSystem& b) {
  const SystemScaling& s = b.scaling;
  for (const VectorXd* t : {&s.state, &s.input, &s.output})
    for (Eigen::Index i = 0; i < t->size(); ++i)
      if (!std::isnormal((*t)(i)) || std::exp2(std::ilogb((*t)(i))) != (*t)(i)) return false;
  if (s.frequency_exponent < -1022 || s.frequency_exponent > 1023) return false;
  const auto k = [](const VectorXd& t, Eigen::Index i) { return std::ilogb(t(i)); };
  const int e = s.frequency_exponent;
  const auto same = [](double original, double balanced, int shift) { return std::ldexp(balanced, shift) == original; };
  const Eigen::Index n = sys.nx(), m = sys.nu(), p = sys.ny();
  for (Eigen::Index i = 0; i < n; ++i) {
    for (Eigen::Index j = 0; j < n; ++j)
      if (!same(sys.A()(i, j), b.system.A()(i, j), e + k(s.state, i) - k(s.state, j))) return false;
    for (Eigen::Index j = 0; j < m; ++j)
      if (!same(sys.B()(i, j), b.system.B()(i, j), e + k(s.state, i) - k(s.input, j))) return false;
  }
  for (Eigen::Index l = 0; l < p; ++l) {
    for (Eigen::Index i = 0; i < n; ++i)
      if (!same(sys.C()(l, i), b.system.C()(l, i), k(s.output, l) - k(s.state, i))) return false;
    for (Eigen::Index j = 0; j < m; ++j)
      if (!same(sys.D()(l, j), b.system.D()(l, j), k(s.output, l) - k(s.input, j))) return false;
  }
  return true;
}
}  // namespace

TEST_CASE("analysis: the balancing is exact even for entries that span the double range", "[analysis][balance]") {
  // Found by fuzz_statespace: entries from 2^-1070 to 2^1009. The sweeps drove the output unit to
  // beyond 2^1023 (infinite) and balanced D = 1 to 0; the frequency response's pencil then held NaN
  // and LAPACK refused it.
  MatrixXd A(3, 3), B(3, 1), C(1, 3), D(1, 1);
  A << -0x1.5798ee2308c3ap-27, 0x0.030f8p-1022, 0.0, 0.0, -0x1.0000001p+0, -0x1p+1009, 0x0.000000000a4p-1022, 0.0,
      -0x1.4f8b588e368f1p-17;
  B << -0x1.7fe22103b4154p-534, 1.0, 1.0;
  C << 1.0, -0x1.00013p+769, -0x1.000000008p+769;
  D << 1.0;
  const StateSpace found(A, B, C, D);
  CHECK(exact_balancing(found, balance(found)));
  CHECK_NOTHROW(margins(found));
  // Random models with entries 2^(-1074..1015), half of them zero, continuous and discrete.
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> size(1, 6), io(1, 3), exponent(-1074, 1015), coin(0, 1);
  std::uniform_real_distribution<double> mantissa(1.0, 2.0);
  int inexact = 0;
  for (int trial = 0; trial < 400; ++trial) {
    const auto entry = [&] { return coin(rng) ? 0.0 : (coin(rng) ? -1.0 : 1.0) * std::ldexp(mantissa(rng), exponent(rng)); };
    const Eigen::Index n = size(rng), m = io(rng), p = io(rng);
    const auto random = [&](Eigen::Index r, Eigen::Index c) { return MatrixXd(MatrixXd::NullaryExpr(r, c, entry)); };
    const StateSpace sys(random(n, n), random(n, m), random(p, n), random(p, m), trial % 2 ? 0.1 : 0.0);
    if (!exact_balancing(sys, balance(sys))) ++inexact;
  }
  CHECK(inexact == 0);
}

TEST_CASE("analysis: sparse models keep their structure in random decimal and binary state units", "[analysis][invariance]") {
  // Sparse integer models, some with a block that B does not reach, states in units up to
  // 10^+-18 or 2^+-150: the same orders and verdicts.
  std::mt19937 g(5);
  std::uniform_int_distribution<int> small(-2, 2), size(2, 7), coin(0, 3);
  for (int trial = 0; trial < 600; ++trial) {
    const int n = size(g), m = 1 + static_cast<int>(g() % 2), p = 1 + static_cast<int>(g() % 2);
    MatrixXd A = MatrixXd::Zero(n, n), B = MatrixXd::Zero(n, m), C = MatrixXd::Zero(p, n);
    const int reached = trial % 3 == 0 ? 1 + static_cast<int>(g() % static_cast<unsigned>(n)) : n;
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j)
        if (coin(g) == 0 && !(i >= reached && j < reached)) A(i, j) = small(g);
    for (int i = 0; i < reached; ++i)
      for (int j = 0; j < m; ++j)
        if (coin(g) <= 1) B(i, j) = small(g);
    for (int i = 0; i < p; ++i)
      for (int j = 0; j < n; ++j)
        if (coin(g) <= 1) C(i, j) = small(g);
    const MatrixXd D = MatrixXd::Zero(p, m);
    const Analysis own = analyze(StateSpace(A, B, C, D));
    VectorXd d(n);
    for (int i = 0; i < n; ++i) {
      d(i) = trial % 2 ? std::pow(10.0, std::uniform_real_distribution<double>(-18, 18)(g))
                       : std::ldexp(1.0, std::uniform_int_distribution<int>(-150, 150)(g));
    }
    INFO("A =\n" << A << "\nB =\n" << B << "\nC =\n" << C << "\nstate units " << d.transpose());
    const Analysis other = analyze(StateSpace(d.cwiseInverse().asDiagonal() * A * d.asDiagonal(), d.cwiseInverse().asDiagonal() * B,
                                              C * d.asDiagonal(), D));
    check_same_structure(own, other);  // (not the roots: a multiple root is only known to eps^(1/k))
    for (std::size_t c = 0; c < own.transfer_functions.size(); ++c) {
      CHECK(own.transfer_functions[c].poles.size() == other.transfer_functions[c].poles.size());
      CHECK(own.transfer_functions[c].zeros.size() == other.transfer_functions[c].zeros.size());
    }
  }
}

TEST_CASE("analysis: sparse discrete models with modes on the unit circle keep their structure in decimal state units",
          "[analysis][invariance][discrete]") {
  // Sparse half-integer models, sampled (h = 0.1), a quarter of them with every diagonal entry
  // +-1; states in decimal units up to 10^+-30, which round the diagonal. Before the 1x1 blocks'
  // eigenvalues carried their rounding as uncertainty, 77 of 3000 such models changed a verdict,
  // an order or a channel's degree.
  std::mt19937_64 g(11);
  std::uniform_int_distribution<int> size(1, 7), inputs(1, 2), coin(0, 2), value(-4, 4);
  for (int trial = 0; trial < 1000; ++trial) {
    const int n = size(g), m = inputs(g), p = inputs(g);
    MatrixXd A(n, n), B(n, m), C(p, n);
    for (MatrixXd* M : {&A, &B, &C})
      for (Eigen::Index i = 0; i < M->size(); ++i) M->data()[i] = coin(g) ? 0.0 : value(g) / 2.0;
    if (trial % 4 == 0)
      for (int i = 0; i < n; ++i) A(i, i) = g() % 2 ? 1.0 : -1.0;
    VectorXd d(n);
    for (int i = 0; i < n; ++i) d(i) = std::pow(10.0, std::uniform_real_distribution<double>(-30, 30)(g));
    const MatrixXd D = MatrixXd::Zero(p, m);
    INFO("A =\n" << A << "\nB =\n" << B << "\nC =\n" << C << "\nstate units " << d.transpose());
    const Analysis own = analyze(StateSpace(A, B, C, D, 0.1));
    const Analysis other = analyze(StateSpace(d.cwiseInverse().asDiagonal() * A * d.asDiagonal(), d.cwiseInverse().asDiagonal() * B,
                                              C * d.asDiagonal(), D, 0.1));
    check_same_structure(own, other);
    for (std::size_t c = 0; c < own.transfer_functions.size(); ++c) {
      CHECK(own.transfer_functions[c].den.size() == other.transfer_functions[c].den.size());
      CHECK(own.transfer_functions[c].num.size() == other.transfer_functions[c].num.size());
      CHECK(own.transfer_functions[c].cancelled.size() == other.transfer_functions[c].cancelled.size());
    }
  }
}
