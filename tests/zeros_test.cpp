#include "plantkit/zeros.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <stdexcept>
#include <vector>

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <Eigen/QR>
#include <catch2/catch.hpp>

#include "plantkit/polynomial.hpp"
#include "test_utils.hpp"

using namespace plantkit;
using plantkit::test::Random;
using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXcd;
using Eigen::VectorXd;
using cd = std::complex<double>;
using Roots = std::vector<cd>;

// Random matrices and bases come from test_utils.hpp.
namespace {

// diag(10^U(lo, hi)).
MatrixXd log_uniform_diagonal(Random& rng, Index n, double lo = -8, double hi = 8) {
  VectorXd d(n);
  for (Index i = 0; i < n; ++i) d(i) = std::pow(10.0, rng.uniform(lo, hi));
  return d.asDiagonal();
}

// The model in the states x = T x~: (T^-1 A T, T^-1 B, C T, D).
StateSpace in_basis(const StateSpace& s, const MatrixXd& T) {
  const MatrixXd Ti = T.inverse();
  return StateSpace(Ti * s.A() * T, Ti * s.B(), s.C() * T, s.D());
}

// The SISO system with transfer function num/den (den monic), in controllable canonical form.
StateSpace canonical(const VectorXd& num, const VectorXd& den) {
  const Index n = den.size() - 1;
  MatrixXd A = MatrixXd::Zero(n, n), B = MatrixXd::Zero(n, 1), C(1, n), D(1, 1);
  for (Index i = 0; i + 1 < n; ++i) A(i, i + 1) = 1.0;
  for (Index j = 0; j < n; ++j) A(n - 1, j) = -den(n - j);
  B(n - 1, 0) = 1.0;
  VectorXd b = VectorXd::Zero(n + 1);  // num padded to degree n
  b.tail(num.size()) = num;
  D(0, 0) = b(0);
  for (Index j = 0; j < n; ++j) C(0, j) = b(n - j) - b(0) * den(n - j);
  return StateSpace(A, B, C, D);
}

VectorXd poly(const Roots& r, double gain = 1.0) {
  return poly_from_roots(Eigen::Map<const VectorXcd>(r.data(), static_cast<Index>(r.size())), gain);
}

// Every expected root appears in `actual` to tol * max(floor, |root|) (greedy matching), and the
// counts agree.
void check_roots(const VectorXcd& actual, Roots expected, double tol, double floor = 1.0) {
  INFO("actual roots " << actual.transpose());
  REQUIRE(actual.size() == static_cast<Index>(expected.size()));
  for (const cd& a : actual) {
    const auto it = std::min_element(expected.begin(), expected.end(),
                                     [&](cd x, cd y) { return std::abs(x - a) < std::abs(y - a); });
    INFO("root " << a << ", nearest expected " << *it);
    CHECK(std::abs(*it - a) <= tol * std::max(floor, std::abs(*it)));
    expected.erase(it);
  }
}

bool all_finite(const SystemZeros& z) {
  return z.invariant.allFinite() && z.transmission.allFinite() && z.input_decoupling.allFinite() &&
         z.output_decoupling.allFinite();
}

// 2 outputs, 1 input: y_k = num_k / ((s + 1)(s + 2)(s + 3)(s + 4)), one canonical (A, B) for both.
StateSpace two_outputs(const Roots& z1, const Roots& z2) {
  const VectorXd den = poly({-1.0, -2.0, -3.0, -4.0});
  const StateSpace a = canonical(poly(z1), den), b = canonical(poly(z2, 3.0), den);
  MatrixXd C(2, 4), D(2, 1);
  C << a.C(), b.C();
  D << a.D(), b.D();
  return StateSpace(a.A(), a.B(), C, D);
}

StateSpace dual(const StateSpace& s) {
  return StateSpace(s.A().transpose(), s.C().transpose(), s.B().transpose(), s.D().transpose());
}

// diag(g1, g2) mixed by the constant orthogonal Qy, Qu (G -> Qy G Qu, which keeps its zeros):
// g1 = (s + 2) / ((s + 1)(s + 3)), g2 = 2 (s - 1)(s + 4) / ((s + 0.5)(s + 2.5)(s + 5)).
const Roots mimo_zeros{-2.0, 1.0, -4.0};
StateSpace mimo(Random& rng) {
  const StateSpace g1 = canonical(poly({-2.0}), poly({-1.0, -3.0}));
  const StateSpace g2 = canonical(poly({1.0, -4.0}, 2.0), poly({-0.5, -2.5, -5.0}));
  MatrixXd A = MatrixXd::Zero(5, 5), B = MatrixXd::Zero(5, 2), C = MatrixXd::Zero(2, 5);
  A.topLeftCorner(2, 2) = g1.A();
  A.bottomRightCorner(3, 3) = g2.A();
  B.block(0, 0, 2, 1) = g1.B();
  B.block(2, 1, 3, 1) = g2.B();
  C.block(0, 0, 1, 2) = g1.C();
  C.block(1, 2, 1, 3) = g2.C();
  const MatrixXd Qy = plantkit::test::random_orthogonal(rng, 2), Qu = plantkit::test::random_orthogonal(rng, 2);
  return in_basis(StateSpace(A, B * Qu, Qy * C, MatrixXd::Zero(2, 2)), plantkit::test::random_orthogonal(rng, 5));
}

// A controllable canonical part (zeros 2 and -3) with the modes -0.5 and 0.25 that no input
// moves; the dual has them unobservable. Rotated.
const Roots hidden_modes{-0.5, 0.25}, visible_zeros{2.0, -3.0};
StateSpace uncontrollable(Random& rng) {
  const StateSpace c = canonical(poly(visible_zeros), poly({-1.0, -2.0, -4.0, -5.0}));
  MatrixXd A = MatrixXd::Zero(6, 6), B = MatrixXd::Zero(6, 1), C(1, 6);
  A.topLeftCorner(4, 4) = c.A();
  A.topRightCorner(4, 2) = plantkit::test::random_matrix(rng, 4, 2);
  A(4, 4) = hidden_modes[0].real();
  A(5, 5) = hidden_modes[1].real();
  B.topRows(4) = c.B();
  C << c.C(), plantkit::test::random_matrix(rng, 1, 2);
  return in_basis(StateSpace(A, B, C, c.D()), plantkit::test::random_orthogonal(rng, 6));
}

}  // namespace

TEST_CASE("zeros: known SISO zeros come back from a realisation hidden by an orthogonal or a badly scaled diagonal similarity", "[zeros]") {
  Random rng(21);
  struct Case { Roots zeros, poles; double gain; };
  const Case cases[] = {
      {{-1.0, 3.0, cd(-1, 2), cd(-1, -2)}, {-2.0, -4.0, cd(-0.5, std::sqrt(9.75)), cd(-0.5, -std::sqrt(9.75)), -0.5, 1.0}, 2.5},
      {{0.0, -10.0, -0.1}, {-1.0, -2.0, -3.0, -4.0, -5.0}, -3.0},             // a zero at the origin
      {{-3.0}, {-1.0}, 1.0},                                                   // (s + 3)/(s + 1): D != 0
      {{cd(-1, 3), cd(-1, -3), 0.5}, {-2.0, -2.5, -6.0}, 0.8}};               // relative degree 0
  for (const Case& c : cases) {
    const StateSpace base = canonical(poly(c.zeros, c.gain), poly(c.poles));
    const Index n = base.nx();
    for (int trial = 0; trial < 10; ++trial) {
      const bool diagonal = trial % 2 == 1;
      const MatrixXd T = diagonal ? log_uniform_diagonal(rng, n) : plantkit::test::random_orthogonal(rng, n);
      const SystemZeros z = zeros(in_basis(base, T));
      INFO("zeros " << VectorXcd::Map(c.zeros.data(), static_cast<Index>(c.zeros.size())).transpose() << ", "
                    << (diagonal ? "diagonal" : "orthogonal") << " T =\n" << T);
      // 1e-8 relative: the zeros of a companion realisation are sensitive to its coefficients (up
      // to ~100 here), which a rotation rounds by eps |A|; the worst error seen is 2e-13.
      check_roots(z.invariant, c.zeros, 1e-8);
      check_roots(z.transmission, c.zeros, 1e-8);
      CHECK(z.input_decoupling.size() == 0);
      CHECK(z.output_decoupling.size() == 0);
      CHECK(z.normal_rank == 1);
      CHECK_FALSE(z.singular);
      CHECK(invariant_zeros(in_basis(base, T)).size() == static_cast<Index>(c.zeros.size()));
    }
  }
}

TEST_CASE("zeros: chains of integrators and (s + 1)^-k up to order 6 have no finite zeros, rotated", "[zeros]") {
  Random rng(22);
  for (Index k = 1; k <= 6; ++k) {
    MatrixXd A = MatrixXd::Zero(k, k), B = MatrixXd::Zero(k, 1), C = MatrixXd::Zero(1, k);
    for (Index i = 0; i + 1 < k; ++i) A(i, i + 1) = 1.0;
    B(k - 1, 0) = 1.0;
    C(0, 0) = 1.0;
    // 1/s^k; (s + 1)^-k as k lags in series, and as one polynomial.
    const StateSpace chains[] = {StateSpace(A, B, C, MatrixXd::Zero(1, 1)),
                                 StateSpace(A - MatrixXd::Identity(k, k), B, C, MatrixXd::Zero(1, 1)),
                                 canonical(VectorXd::Ones(1), poly(Roots(static_cast<std::size_t>(k), -1.0)))};
    for (const StateSpace& sys : chains) {
      for (int trial = 0; trial < 5; ++trial) {
        MatrixXd T = plantkit::test::random_orthogonal(rng, k);
        if (trial == 4) T *= log_uniform_diagonal(rng, k, -3, 3);  // and badly scaled
        const SystemZeros z = zeros(in_basis(sys, T));
        INFO("order " << k << ", A =\n" << sys.A() << "\nT =\n" << T);
        CHECK(z.invariant.size() == 0);
        CHECK(z.transmission.size() == 0);
        CHECK(z.normal_rank == 1);
      }
    }
  }
}

TEST_CASE("zeros: a square MIMO system has the union of its channels' zeros, and eig(A - B D^-1 C) when D is invertible", "[zeros]") {
  Random rng(23);
  for (int trial = 0; trial < 10; ++trial) {
    const SystemZeros z = zeros(mimo(rng));
    INFO("diag(g1, g2) mixed, trial " << trial);
    check_roots(z.transmission, mimo_zeros, 1e-8);
    check_roots(z.invariant, mimo_zeros, 1e-8);
    CHECK(z.normal_rank == 2);
    CHECK_FALSE(z.singular);
  }
  for (Index n = 1; n <= 6; ++n) {
    const MatrixXd A = plantkit::test::random_matrix(rng, n, n), B = plantkit::test::random_matrix(rng, n, 2), C = plantkit::test::random_matrix(rng, 2, n);
    const MatrixXd D = MatrixXd::Identity(2, 2) + 0.3 * plantkit::test::random_matrix(rng, 2, 2);
    const VectorXcd expected = Eigen::EigenSolver<MatrixXd>(A - B * D.inverse() * C, false).eigenvalues();
    const SystemZeros z = zeros(StateSpace(A, B, C, D));
    INFO("n = " << n << ", D invertible");
    check_roots(z.invariant, Roots(expected.data(), expected.data() + n), 1e-10);
    check_roots(z.transmission, Roots(expected.data(), expected.data() + n), 1e-10);
    CHECK(z.normal_rank == 2);
  }
}

TEST_CASE("zeros: a non-square system has a zero where every channel vanishes, none where they vanish apart", "[zeros]") {
  Random rng(24);
  const StateSpace shared = two_outputs({0.7, -5.0}, {0.7, 2.0}), apart = two_outputs({-5.0}, {2.0});
  for (int trial = 0; trial < 5; ++trial) {
    const MatrixXd T = plantkit::test::random_orthogonal(rng, 4);
    for (const bool transposed : {false, true}) {  // 2 outputs x 1 input, and 1 output x 2 inputs
      INFO((transposed ? "1 output, 2 inputs" : "2 outputs, 1 input") << ", trial " << trial);
      const SystemZeros z = zeros(in_basis(transposed ? dual(shared) : shared, T));
      check_roots(z.invariant, {0.7}, 1e-8);
      check_roots(z.transmission, {0.7}, 1e-8);
      CHECK(z.normal_rank == 1);
      CHECK_FALSE(z.singular);
      const SystemZeros none = zeros(in_basis(transposed ? dual(apart) : apart, T));
      CHECK(none.invariant.size() == 0);
      CHECK(none.transmission.size() == 0);
    }
  }
}

TEST_CASE("zeros: an uncontrollable mode is an input-decoupling and invariant zero but no transmission zero, an unobservable one an output-decoupling zero", "[zeros]") {
  Random rng(25);
  Roots all = visible_zeros;
  all.insert(all.end(), hidden_modes.begin(), hidden_modes.end());
  for (int trial = 0; trial < 5; ++trial) {
    const StateSpace sys = uncontrollable(rng);
    for (const bool observable_dual : {false, true}) {
      INFO((observable_dual ? "unobservable" : "uncontrollable") << " modes, trial " << trial);
      const SystemZeros z = zeros(observable_dual ? dual(sys) : sys);
      check_roots(z.invariant, all, 1e-8);
      check_roots(z.transmission, visible_zeros, 1e-8);
      check_roots(observable_dual ? z.output_decoupling : z.input_decoupling, hidden_modes, 1e-8);
      CHECK((observable_dual ? z.input_decoupling : z.output_decoupling).size() == 0);
    }
  }
}

TEST_CASE("zeros: a transfer matrix of rank 1 (a singular pencil) has normal rank 1 and the zeros of its regular part", "[zeros]") {
  Random rng(26);
  for (int trial = 0; trial < 5; ++trial) {
    const MatrixXd T = plantkit::test::random_orthogonal(rng, 4);
    // [g1 g1; g2 g2] with g1, g2 sharing (s - 0.7): B with two equal columns.
    const StateSpace s = in_basis(two_outputs({0.7, -5.0}, {0.7, 2.0}), T);
    MatrixXd B2(4, 2), D2(2, 2);
    B2 << s.B(), s.B();
    D2 << s.D(), s.D();
    const SystemZeros z = zeros(StateSpace(s.A(), B2, s.C(), D2));
    INFO("equal input columns, trial " << trial);
    CHECK(z.normal_rank == 1);
    CHECK(z.singular);
    check_roots(z.invariant, {0.7}, 1e-8);
    // [g1 g2; g1 g2] from random data: two identical outputs, no common zero.
    const MatrixXd A = plantkit::test::random_matrix(rng, 3, 3), c = plantkit::test::random_matrix(rng, 1, 3);
    MatrixXd C(2, 3);
    C << c, c;
    const SystemZeros w = zeros(StateSpace(A, plantkit::test::random_matrix(rng, 3, 2), C, MatrixXd::Zero(2, 2)));
    INFO("equal output rows");
    CHECK(w.normal_rank == 1);
    CHECK(w.singular);
    CHECK(w.invariant.size() == 0);
  }
}

TEST_CASE("zeros: degenerate models: all zero, no states, a subnormal feedthrough, states in units of 1e-300 and 1e300", "[zeros]") {
  SECTION("A, B, C, D all 2x2 zero: [A - sI, B; C, D] loses rank at s = 0 only") {
    const MatrixXd O = MatrixXd::Zero(2, 2);
    const SystemZeros z = zeros(StateSpace(O, O, O, O));
    check_roots(z.invariant, {0.0, 0.0}, 0.0);
    CHECK(z.transmission.size() == 0);
    check_roots(z.input_decoupling, {0.0, 0.0}, 0.0);
    check_roots(z.output_decoupling, {0.0, 0.0}, 0.0);
    CHECK(z.normal_rank == 0);
    CHECK(z.singular);
  }
  SECTION("a static gain with 3 outputs: the normal rank is the rank of D, no zeros") {
    const MatrixXd full = (MatrixXd(3, 2) << 1, 0, 2, 1e-6, 3, 5).finished();
    const MatrixXd rank1 = (MatrixXd(3, 2) << 1, 2, 2, 4, 3, 6).finished();
    const MatrixXd column = (MatrixXd(3, 1) << 0, 0, 5).finished();
    for (const auto& [D, rank] : {std::pair{full, 2}, std::pair{rank1, 1}, std::pair{column, 1}}) {
      const SystemZeros z = zeros(StateSpace(MatrixXd(0, 0), MatrixXd(0, D.cols()), MatrixXd(3, 0), D));
      INFO("D =\n" << D);
      CHECK(z.normal_rank == rank);
      CHECK(z.singular == (rank < D.cols()));
      CHECK(z.invariant.size() == 0);
      CHECK(z.transmission.size() == 0);
    }
  }
  SECTION("a feedthrough of 1e-319: finite results") {
    // 1/(s + 1) + 1e-319 has its zero at -1e319, outside the double range: taking the
    // feedthrough as 0 (no zero) and an overflow_error are both defensible, so only finiteness
    // and the rank are tested.
    const StateSpace sys(-MatrixXd::Ones(1, 1), MatrixXd::Ones(1, 1), MatrixXd::Ones(1, 1), MatrixXd::Constant(1, 1, 1e-319));
    SystemZeros z;
    REQUIRE_NOTHROW(z = zeros(sys));
    CHECK(all_finite(z));
    CHECK(z.normal_rank == 1);
    // Alone, the same gain is a full-rank static system.
    const SystemZeros g = zeros(StateSpace(MatrixXd(0, 0), MatrixXd(0, 1), MatrixXd(1, 0), MatrixXd::Constant(1, 1, 1e-319)));
    CHECK(g.normal_rank == 1);
    CHECK(g.invariant.size() == 0);
  }
  SECTION("states in units of 1e-300 and 1e300: the same zeros, finite") {
    Random rng(27);
    const StateSpace base = in_basis(canonical(poly({-1.0, 3.0}, 2.0), poly({-2.0, -4.0, -0.5, 1.0})), plantkit::test::random_orthogonal(rng, 4));
    for (const double unit : {1e-300, 1e300}) {
      const StateSpace sys(base.A(), base.B() / unit, base.C() * unit, base.D());
      REQUIRE((sys.B().allFinite() && sys.C().allFinite()));
      const SystemZeros z = zeros(sys);
      INFO("unit " << unit);
      CHECK(all_finite(z));
      check_roots(z.invariant, {-1.0, 3.0}, 1e-8);
      check_roots(z.transmission, {-1.0, 3.0}, 1e-8);
    }
  }
}

TEST_CASE("zeros: s -> alpha s scales the zeros by alpha, and input and output units change none", "[zeros]") {
  Random rng(28);
  struct Known { StateSpace sys; Roots invariant, transmission, input_decoupling; };
  Roots all = visible_zeros;
  all.insert(all.end(), hidden_modes.begin(), hidden_modes.end());
  const Known known[] = {{in_basis(two_outputs({0.7, -5.0}, {0.7, 2.0}), plantkit::test::random_orthogonal(rng, 4)), {0.7}, {0.7}, {}},
                         {mimo(rng), mimo_zeros, mimo_zeros, {}},
                         {uncontrollable(rng), all, visible_zeros, hidden_modes}};
  const auto scaled = [](Roots r, double alpha) {
    for (cd& v : r) v *= alpha;
    return r;
  };
  for (const Known& k : known) {
    for (const double alpha : {1e-6, 1e-3, 1e3, 1e6}) {
      const SystemZeros z = zeros(StateSpace(alpha * k.sys.A(), alpha * k.sys.B(), k.sys.C(), k.sys.D()));
      INFO(k.sys.ny() << " outputs x " << k.sys.nu() << " inputs, alpha = " << alpha);
      // Relative to max(alpha, |z|): the zeros are of the size of alpha.
      check_roots(z.invariant, scaled(k.invariant, alpha), 1e-8, alpha);
      check_roots(z.transmission, scaled(k.transmission, alpha), 1e-8, alpha);
      check_roots(z.input_decoupling, scaled(k.input_decoupling, alpha), 1e-8, alpha);
    }
    for (int trial = 0; trial < 5; ++trial) {
      const MatrixXd Tu = log_uniform_diagonal(rng, k.sys.nu()), Ty = log_uniform_diagonal(rng, k.sys.ny());
      const SystemZeros z = zeros(StateSpace(k.sys.A(), k.sys.B() * Tu, Ty * k.sys.C(), Ty * k.sys.D() * Tu));
      INFO(k.sys.ny() << " outputs x " << k.sys.nu() << " inputs, input units " << Tu.diagonal().transpose()
                      << ", output units " << Ty.diagonal().transpose());
      check_roots(z.invariant, k.invariant, 1e-8);
      check_roots(z.transmission, k.transmission, 1e-8);
      check_roots(z.input_decoupling, k.input_decoupling, 1e-8);
      CHECK(z.normal_rank == std::min<int>(static_cast<int>(k.sys.ny()), static_cast<int>(k.sys.nu())));
    }
  }
}

TEST_CASE("zeros: systems found by fuzzing get an answer or a documented error, never a logic_error", "[zeros][fuzz]") {
  // Entries from 1e-310 to 1e245: the row and column reductions took different rank decisions.
  Eigen::MatrixXd A(4, 4), B(4, 1), C(2, 4), D = Eigen::MatrixXd::Zero(2, 1);
  A << 0, 0, 1.7565805753323982e+156, 0,  //
      1.4470155168793806e+213, 0, 5.235467902369867e-310, 0,  //
      2.5449000000000004e+245, 0, 0, 0,  //
      114, 0, 0, 3.4732827106519577e-310;
  B << 0, 0, -6.2919999999999994e-12, -64;
  C << 0, -4.0959999999999997e+162, 0, 0,  //
      0, 0, 0, 0;
  try {
    const auto z = zeros(StateSpace(A, B, C, D));
    CHECK(z.invariant.allFinite());
  } catch (const std::domain_error& e) {
    CHECK_THAT(e.what(), Catch::Contains("cannot be decided in double precision"));
  } catch (const std::overflow_error&) {
    SUCCEED("outside the double range");
  }
  // No inputs at all in a reduction step (an empty B): no block of an empty matrix is taken.
  Eigen::MatrixXd A2 = Eigen::MatrixXd::Identity(3, 3), B2 = Eigen::MatrixXd::Zero(3, 1), C2(2, 3), D2 = Eigen::MatrixXd::Zero(2, 1);
  C2 << 1, 0, 0, 0, 1, 0;
  CHECK_NOTHROW(zeros(StateSpace(A2, B2, C2, D2)));
}

TEST_CASE("zeros: SLICOT's AB08ND example gives SLICOT's zeros, decoupling zeros and ranks, in any orthogonal basis", "[zeros][reference]") {
  // The data of SLICOT's TAB08ND.dat (6 states, 2 inputs, 3 outputs, D = 0) and the results its
  // documentation gives: finite invariant zeros 2 and -1, the input-decoupling zero -4 (the
  // controllable subspace has dimension 5), the output-decoupling zero -1 (the observable one 5),
  // and so the transmission zero 2; normal rank 2.
  MatrixXd A = VectorXd((VectorXd(6) << 1, 1, 3, -4, -1, 3).finished()).asDiagonal();
  MatrixXd B(6, 2), C(3, 6);
  B << 0, -1, -1, 0, 1, -1, 0, 0, 0, 1, -1, -1;
  C << 1, 0, 0, 1, 0, 0, 0, 1, 0, 1, 0, 1, 0, 0, 1, 0, 0, 1;
  const StateSpace sys(A, B, C, MatrixXd::Zero(3, 2));
  Random rng(8);
  for (int basis = 0; basis < 6; ++basis) {
    INFO("basis " << basis);
    const StateSpace s = basis == 0 ? sys : in_basis(sys, plantkit::test::random_orthogonal(rng, 6));
    const SystemZeros z = zeros(s);
    check_roots(z.invariant, {2.0, -1.0}, 1e-10);
    check_roots(z.transmission, {2.0}, 1e-10);
    check_roots(z.input_decoupling, {-4.0}, 1e-10);
    check_roots(z.output_decoupling, {-1.0}, 1e-10);
    CHECK(z.normal_rank == 2);
    CHECK_FALSE(z.singular);
  }
}
