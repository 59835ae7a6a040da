#include "plantkit/structure.hpp"

#include <cmath>
#include <numbers>
#include <random>
#include <tuple>

#include <Eigen/QR>

#include <catch2/catch.hpp>

#include "plantkit/analysis.hpp"
#include "plantkit/linearize.hpp"
#include "plantkit/plants/cart_pendulum.hpp"
#include "plantkit/plants/dc_motor.hpp"
#include "plantkit/plants/manipulator.hpp"
#include "plantkit/transfer_function.hpp"
#include "plantkit/trim.hpp"

using namespace plantkit;
using Eigen::MatrixXd;

namespace {

// `count` hidden modes, all at 0.
void check_modes(const Eigen::VectorXcd& modes, Eigen::Index count) {
  INFO("hidden modes " << modes.transpose());
  REQUIRE(modes.size() == count);
  for (const auto& z : modes) CHECK(std::abs(z) <= 1e-12);
}

StateSpace cart_upright() {
  return StateSpace(linearize(CartPendulum<>{}, CartPendulum<>::State::Zero(), CartPendulum<>::Input::Zero()));
}

}  // namespace

TEST_CASE("structure: every exercise is controllable and observable from its outputs", "[structure]") {
  const Manipulator<> arm;
  const auto t = trim(arm, TrimSpec<Manipulator<>>::hold_state({std::numbers::pi / 4, 0.0}));
  for (const StateSpace& sys :
       {StateSpace(linearize(DcMotor<>{}, DcMotor<>::State::Zero(), DcMotor<>::Input::Zero())), cart_upright(),
        StateSpace(linearize(arm, t.x, t.u))}) {
    for (const Structure& s : {controllability(sys), observability(sys)}) {
      CHECK(s.holds);
      CHECK(s.tests_agree());
      REQUIRE(s.kalman);
      CHECK(s.kalman->rank == sys.nx());
      REQUIRE(s.pbh);
      CHECK(s.pbh->rank == sys.nx());
      CHECK(s.pbh->smallest_singular_value > 1e-4);
    }
    CHECK(stabilizability(sys).holds);
    CHECK(detectability(sys).holds);
  }
}

TEST_CASE("structure: the cart pendulum observed from theta alone is not observable, from x alone it is", "[structure]") {
  const StateSpace full = cart_upright();
  const StateSpace from_theta(full.A(), full.B(), full.C().row(0), full.D().row(0));
  const Structure o = observability(from_theta);
  CHECK_FALSE(o.holds);
  REQUIRE(o.kalman);
  CHECK(o.order == 2);
  CHECK(o.kalman->rank == 2);  // x and x_dot are invisible in theta
  REQUIRE(o.pbh);
  CHECK(o.pbh->rank < 4);
  CHECK(o.tests_agree());
  check_modes(o.hidden_modes, 2);
  REQUIRE(o.pbh->weakest_mode);
  CHECK(std::abs(*o.pbh->weakest_mode) <= 1e-12);  // the cart's mode at 0
  // The unobservable mode 0 is not asymptotically stable: not detectable either.
  CHECK_FALSE(detectability(from_theta).holds);

  const StateSpace from_x(full.A(), full.B(), full.C().row(1), full.D().row(1));
  const Structure ox = observability(from_x);
  CHECK(ox.holds);
  CHECK(ox.kalman->rank == 4);
}

TEST_CASE("structure: a weak coupling of a decoupled mode is a matter of units; two nearly equal modes are not", "[structure][tolerance]") {
  // x1' = -x1 + u, x2' = -2 x2 + eps u with y = x1 + c2 x2. Measuring x2 in other units scales
  // eps by k and c2 by 1/k: what no change of units alters is the product eps c2, and balancing
  // decides with it. Seen by nothing (c2 = 0), x2's unit is free, and any eps != 0 is found.
  const MatrixXd A = (MatrixXd(2, 2) << -1, 0, 0, -2).finished();
  for (const auto& [eps, c2, expected] : {std::tuple{1e-6, 1.0, true}, std::tuple{1e-10, 1.0, true},
                                          std::tuple{1e-30, 1.0, false}, std::tuple{1e-10, 0.0, true},
                                          std::tuple{1e-200, 0.0, true}}) {
    const StateSpace sys(A, (MatrixXd(2, 1) << 1, eps).finished(), (MatrixXd(1, 2) << 1, c2).finished(), MatrixXd::Zero(1, 1));
    INFO("eps = " << eps << ", c2 = " << c2);
    CHECK(controllability(sys).holds == expected);
    for (const double k : {1e-100, 1e100}) {  // the same model, x2 in other units
      const StateSpace other(A, (MatrixXd(2, 1) << 1, eps * k).finished(), (MatrixXd(1, 2) << 1, c2 / k).finished(), MatrixXd::Zero(1, 1));
      CHECK(controllability(other).holds == expected);
    }
  }
  const StateSpace zero(A, (MatrixXd(2, 1) << 1, 0.0).finished(), MatrixXd::Ones(1, 2), MatrixXd::Zero(1, 1));
  const Structure c0 = controllability(zero);
  CHECK_FALSE(c0.holds);
  REQUIRE(c0.hidden_modes.size() == 1);
  CHECK(c0.hidden_modes(0) == std::complex<double>(-2.0, 0.0));
  CHECK(stabilizability(zero).holds);  // the hidden mode -2 is stable
  // Two modes -1 and -1 - delta driven through [1; 1]: controllable iff delta != 0. No change of
  // units separates them; the staircase's second block is about delta / sqrt(2) against |A| ~ 1,
  // so the rank tolerance (1e-8) decides: delta = 1e-6 is found, 1e-10 is taken as a double mode.
  for (const auto& [delta, expected] : {std::pair{1e-6, true}, std::pair{1e-10, false}}) {
    const MatrixXd Ad = (MatrixXd(2, 2) << -1, 0, 0, -1 - delta).finished();
    const StateSpace sys(Ad, MatrixXd::Ones(2, 1), (MatrixXd(1, 2) << 1, 2).finished(), MatrixXd::Zero(1, 1));
    INFO("delta = " << delta);
    CHECK(controllability(sys).holds == expected);
  }
  // The same hidden mode, unstable: not stabilizable.
  const MatrixXd Au = (MatrixXd(2, 2) << -1, 0, 0, 0.5).finished();
  const StateSpace unstable(Au, (MatrixXd(2, 1) << 1, 0).finished(), MatrixXd::Ones(1, 2), MatrixXd::Zero(1, 1));
  CHECK_FALSE(stabilizability(unstable).holds);
  CHECK(detectability(unstable).holds);
}

TEST_CASE("structure: the staircase is orthogonal and exposes the uncontrollable block", "[structure]") {
  // Two decoupled integrators driven by one input through [1; 1]: one direction is unreachable.
  MatrixXd A = MatrixXd::Zero(3, 3), B(3, 1);
  A(2, 2) = -1.0;
  B << 1, 1, 0;
  const auto st = controllability_staircase(A, B);
  CHECK(st.controllable == 1);
  const MatrixXd& Q = st.Q;
  CHECK((Q.transpose() * Q - MatrixXd::Identity(3, 3)).cwiseAbs().maxCoeff() <= 1e-15);
  const MatrixXd At = Q.transpose() * A * Q, Bt = Q.transpose() * B;
  CHECK(At.bottomLeftCorner(2, 1).cwiseAbs().maxCoeff() <= 1e-15);
  CHECK(Bt.bottomRows(2).cwiseAbs().maxCoeff() <= 1e-15);
}

TEST_CASE("structure: SLICOT's AB01ND example: a controllable part of order 2 with one block, and the mode -2 left out", "[structure][reference]") {
  // TAB01ND.dat (B read by columns, as its program reads it). SLICOT gives the order 2, one block
  // of 2, and the controllable realisation [-3 2.2361; 0 -1] (so the uncontrollable mode is the
  // trace's remainder, -2).
  MatrixXd A(3, 3), B(3, 2);
  A << -1, 0, 0, -2, -2, -2, -1, 0, -3;
  B << 1, 0, 0, 2, 0, 1;
  const ControllabilityStaircase st = controllability_staircase(A, B);
  CHECK(st.controllable == 2);
  REQUIRE(st.blocks.size() == 1);
  CHECK(st.blocks[0] == 2);
  const MatrixXd At = st.Q.transpose() * A * st.Q, Bt = st.Q.transpose() * B;
  CHECK(At.bottomLeftCorner(1, 2).norm() <= 1e-14);
  CHECK(Bt.bottomRows(1).norm() <= 1e-14);
  // The controllable block is SLICOT's up to an orthogonal change of its basis: the same
  // eigenvalues -3 and -1 and the same Frobenius norm, sqrt(9 + 5 + 1).
  const Eigen::Matrix2d Ac = At.topLeftCorner(2, 2);
  CHECK(std::abs(Ac.trace() + 4.0) <= 1e-14);
  CHECK(std::abs(Ac.determinant() - 3.0) <= 1e-13);
  CHECK(std::abs(Ac.norm() - std::sqrt(15.0)) <= 1e-13);
  CHECK(std::abs(At(2, 2) + 2.0) <= 1e-14);
  const Structure c = controllability(StateSpace(A, B, MatrixXd::Identity(3, 3), MatrixXd::Zero(3, 2)));
  CHECK_FALSE(c.holds);
  CHECK(c.order == 2);
  REQUIRE(c.hidden_modes.size() == 1);
  CHECK(std::abs(c.hidden_modes(0) - std::complex<double>(-2.0, 0.0)) <= 1e-14);
}

TEST_CASE("structure: matrices that do not fit together are refused with their shapes", "[structure][state_space]") {
  CHECK_THROWS_WITH(StateSpace(MatrixXd::Zero(2, 2), MatrixXd::Zero(3, 1), MatrixXd::Zero(1, 2), MatrixXd::Zero(1, 1)),
                    Catch::Contains("B must have as many rows as A") && Catch::Contains("B 3x1"));
  CHECK_THROWS_WITH(StateSpace(MatrixXd::Zero(2, 3), MatrixXd::Zero(2, 1), MatrixXd::Zero(1, 3), MatrixXd::Zero(1, 1)),
                    Catch::Contains("A must be square"));
  CHECK_THROWS_WITH(StateSpace(MatrixXd::Zero(2, 2), MatrixXd::Zero(2, 1), MatrixXd::Zero(1, 3), MatrixXd::Zero(1, 1)),
                    Catch::Contains("C must have as many columns as A"));
  CHECK_THROWS_WITH(StateSpace(MatrixXd::Zero(2, 2), MatrixXd::Zero(2, 1), MatrixXd::Zero(1, 2), MatrixXd::Zero(2, 1)),
                    Catch::Contains("D must be"));
  MatrixXd bad = MatrixXd::Zero(2, 2);
  bad(0, 1) = std::nan("");
  CHECK_THROWS_WITH(StateSpace(bad, MatrixXd::Zero(2, 1), MatrixXd::Zero(1, 2), MatrixXd::Zero(1, 1)),
                    Catch::Contains("A has a non-finite entry"));
  const StateSpace ok(MatrixXd::Zero(2, 2), MatrixXd::Ones(2, 1), MatrixXd::Ones(1, 2), MatrixXd::Zero(1, 1));
  CHECK_THROWS_AS(ok.frequency_response(0.0), std::domain_error);  // s = 0 is an eigenvalue
}

// The singular values behind the PBH and Kalman tests and the staircase's compressions
// (src/jacobi_svd.hpp, internal): one-sided Jacobi, against Eigen's two-sided JacobiSVD; and the
// bidiagonal QR of the PBH pencils (src/bidiagonal_svd.hpp), to absolute accuracy.
#include <Eigen/Eigenvalues>
#include <Eigen/SVD>

#include "../src/bidiagonal_svd.hpp"
#include "../src/jacobi_svd.hpp"

namespace {

template <class Mat>
void check_against_eigen(const Mat& M) {
  const Eigen::VectorXd ours = detail::singular_values(M);
  const Eigen::VectorXd ref = Eigen::JacobiSVD<Mat>(M).singularValues();
  INFO("M =\n" << M << "\nours " << ours.transpose() << "\nEigen " << ref.transpose());
  REQUIRE(ours.size() == ref.size());
  const double top = ref.size() ? ref(0) : 0.0;
  for (Eigen::Index i = 0; i < ref.size(); ++i) {
    CHECK(std::abs(ours(i) - ref(i)) <= 1e-14 * static_cast<double>(M.rows() + M.cols()) * top);
    if (i > 0) CHECK(ours(i) <= ours(i - 1));
  }
}

}  // namespace

TEST_CASE("structure: one-sided Jacobi singular values agree with Eigen's SVD, real and complex, any shape", "[structure][svd]") {
  std::srand(7);
  for (int trial = 0; trial < 300; ++trial) {
    const auto rows = static_cast<Eigen::Index>(1 + trial % 9), cols = static_cast<Eigen::Index>(1 + (trial / 9) % 11);
    MatrixXd M = MatrixXd::Random(rows, cols);
    if (trial % 3 == 1) {  // graded: columns over 12 orders of magnitude
      for (Eigen::Index j = 0; j < cols; ++j) M.col(j) *= std::pow(10.0, -12.0 * static_cast<double>(j) / static_cast<double>(cols));
    }
    if (trial % 3 == 2 && rows > 1) M.row(rows - 1) = 2.0 * M.row(0);  // rank deficient
    check_against_eigen(M);
    check_against_eigen(Eigen::MatrixXcd(M.cast<std::complex<double>>() + std::complex<double>(0, 1) * MatrixXd::Random(rows, cols)));
  }
  // Larger than the stack path; scaled far from 1 (the power-of-2 scaling is exact).
  check_against_eigen(MatrixXd(1e200 * MatrixXd::Random(20, 23)));
  check_against_eigen(MatrixXd(1e-200 * MatrixXd::Random(23, 17)));
  // Exact structure: a zero matrix, a rank-one matrix.
  CHECK(detail::singular_values(MatrixXd::Zero(3, 4)).isZero(0.0));
  const Eigen::VectorXd r1 = detail::singular_values(MatrixXd(Eigen::Vector3d(1, 2, 2) * Eigen::RowVector2d(3, 4)));
  CHECK(r1(0) == Approx(15.0).epsilon(1e-15));
  CHECK(std::abs(r1(1)) <= 1e-14);
  CHECK(std::isnan(detail::singular_values(MatrixXd::Constant(2, 2, std::nan("")))(0)));
}

namespace {

template <class Mat>
Eigen::VectorXd absolute_values(const Mat& M) {
  Eigen::VectorXd out;
  detail::with_singular_values_absolute(M, [&](const auto& sv) { out = sv; });
  return out;
}

// Within a small multiple of eps |M|_F of Eigen's values (absolute accuracy), largest first.
template <class Mat>
void check_absolute(const Mat& M) {
  const Eigen::VectorXd ours = absolute_values(M);
  const Eigen::VectorXd ref = Eigen::JacobiSVD<Mat>(M).singularValues();
  INFO("M =\n" << M << "\nours " << ours.transpose() << "\nEigen " << ref.transpose());
  REQUIRE(ours.size() == ref.size());
  for (Eigen::Index i = 0; i < ref.size(); ++i) {
    CHECK(std::abs(ours(i) - ref(i)) <= 1e-15 * static_cast<double>(M.rows() + M.cols()) * M.stableNorm());
    if (i > 0) CHECK(ours(i) <= ours(i - 1));
  }
}

}  // namespace

TEST_CASE("structure: bidiagonal QR singular values are within eps |M| of Eigen's, whatever the shape or structure", "[structure][svd]") {
  std::mt19937 g(5);
  std::uniform_int_distribution<int> entry(-2, 2), size(1, 9);
  for (int trial = 0; trial < 600; ++trial) {
    const Eigen::Index rows = size(g), cols = size(g);
    MatrixXd M = MatrixXd::Random(rows, cols);
    switch (trial % 5) {
      case 1:  // small integers: exact zeros, repeated values, exact rank deficiency
        for (Eigen::Index i = 0; i < M.size(); ++i) M.data()[i] = entry(g);
        break;
      case 2:  // rank deficient
        if (rows > 1) M.row(rows - 1) = 2.0 * M.row(0);
        break;
      case 3:  // a shifted Jordan block and a zero column: zeros on the bidiagonal's diagonal
        M.setZero();
        for (Eigen::Index i = 0; i + 1 < std::min(rows, cols); ++i) M(i, i + 1) = 1.0;
        if (cols > 2) M.col(cols / 2).setZero();
        break;
      case 4:  // graded: columns over 12 orders of magnitude
        for (Eigen::Index j = 0; j < cols; ++j) M.col(j) *= std::pow(10.0, -12.0 * static_cast<double>(j) / static_cast<double>(cols));
        break;
      default: break;
    }
    check_absolute(M);
    // Complex, and a real matrix times a phase (its complex reflections must still give its values).
    const std::complex<double> phase(0.6, 0.8);
    check_absolute(Eigen::MatrixXcd(M.cast<std::complex<double>>() + std::complex<double>(0, 1) * MatrixXd::Random(rows, cols)));
    check_absolute(Eigen::MatrixXcd(phase * M.cast<std::complex<double>>()));
  }
  // A - lambda I at the cart pendulum's eigenvalues, as the PBH test forms it, and at a complex
  // eigenvalue of two masses on springs.
  const StateSpace cart = cart_upright();
  const Eigen::VectorXcd lambdas = Eigen::EigenSolver<MatrixXd>(cart.A()).eigenvalues();
  for (const auto& lambda : lambdas) {
    MatrixXd R(4, 5);
    R << cart.A() - lambda.real() * MatrixXd::Identity(4, 4), cart.B();
    check_absolute(R);
    check_absolute(MatrixXd(R.transpose()));
  }
  MatrixXd S(4, 4);
  S << 0, 1, 0, 0, -3, -0.2, 3, 0.2, 0, 0, 0, 1, 6, 0.4, -12, -0.8;
  const Eigen::VectorXcd modes = Eigen::EigenSolver<MatrixXd>(S).eigenvalues();
  for (const auto& lambda : modes) {
    Eigen::MatrixXcd P(4, 5);
    P << S.cast<std::complex<double>>() - lambda * Eigen::MatrixXcd::Identity(4, 4), Eigen::Vector4cd(0, 1, 0, 0);
    check_absolute(P);
    CHECK(absolute_values(P)(3) > 1e-3);  // controllable from the first mass's force
  }
  // Exact structure: zero, rank one, a nilpotent Jordan block (one exact zero value), and scaled
  // far from 1 (the power-of-2 scaling is exact).
  CHECK(absolute_values(MatrixXd::Zero(3, 4)).isZero(0.0));
  const Eigen::VectorXd r1 = absolute_values(MatrixXd(Eigen::Vector3d(1, 2, 2) * Eigen::RowVector2d(3, 4)));
  CHECK(r1(0) == Approx(15.0).epsilon(1e-15));
  CHECK(std::abs(r1(1)) <= 1e-14);
  MatrixXd J = MatrixXd::Zero(4, 4);
  J(0, 1) = J(1, 2) = J(2, 3) = 1.0;
  const Eigen::VectorXd j = absolute_values(J);
  CHECK(j.head(3).isOnes(1e-15));
  CHECK(j(3) == 0.0);
  check_absolute(MatrixXd(1e200 * MatrixXd::Random(5, 7)));
  check_absolute(MatrixXd(1e-200 * MatrixXd::Random(7, 5)));
  // Larger than the stack path: Jacobi's values.
  check_absolute(MatrixXd(MatrixXd::Random(20, 17)));
  CHECK(std::isnan(absolute_values(MatrixXd::Constant(2, 3, std::nan("")))(0)));
  CHECK(std::isnan(absolute_values(MatrixXd::Constant(2, 3, HUGE_VAL))(1)));
}

TEST_CASE("structure: left_svd gives an orthogonal U with U^T M of orthogonal rows, their norms the singular values", "[structure][svd]") {
  std::srand(11);
  for (int trial = 0; trial < 200; ++trial) {
    const auto rows = static_cast<Eigen::Index>(1 + trial % 7), cols = static_cast<Eigen::Index>(1 + (trial / 7) % 6);
    MatrixXd M = MatrixXd::Random(rows, cols);
    if (trial % 2 == 1 && rows > 2) M.row(1) = M.row(0) - 0.5 * M.row(2);  // rank deficient
    INFO("M =\n" << M);
    MatrixXd U = MatrixXd::Constant(rows, rows, std::nan(""));
    const double threshold = 1e-8 * M.norm();
    const Eigen::Index rank = detail::left_svd(M, threshold, [&](Eigen::Index i, Eigen::Index j, double u) { U(i, j) = u; });
    REQUIRE(U.allFinite());  // every entry placed
    CHECK((U.transpose() * U - MatrixXd::Identity(rows, rows)).norm() <= 1e-14 * static_cast<double>(rows));
    const MatrixXd W = U.transpose() * M;
    const MatrixXd gram = W * W.transpose();
    const Eigen::VectorXd s = W.rowwise().norm();
    const double top = s(0);
    for (Eigen::Index i = 0; i < rows; ++i) {
      for (Eigen::Index j = 0; j < i; ++j) CHECK(std::abs(gram(i, j)) <= 1e-14 * static_cast<double>(rows + cols) * top * top);
      if (i > 0) CHECK(s(i) <= s(i - 1) + 1e-14 * static_cast<double>(rows + cols) * top);  // (to rounding)
    }
    // The singular values are Eigen's (and zeros beyond min(rows, cols)); the rank counts those above the threshold.
    const Eigen::VectorXd ref = Eigen::JacobiSVD<MatrixXd>(M).singularValues();
    for (Eigen::Index i = 0; i < rows; ++i) {
      CHECK(std::abs(s(i) - (i < ref.size() ? ref(i) : 0.0)) <= 1e-14 * static_cast<double>(rows + cols) * top);
    }
    CHECK(rank == (ref.array() > threshold).count());
  }
}

TEST_CASE("structure: a hidden mode on the stability boundary is not stabilizable, whatever rounding makes of it", "[structure][tolerance]") {
  // (A, B) = Q^T ([Ac A12; 0 Ah], [Bc; 0]) Q with Q a random rotation: the hidden block Ah has
  // its modes at 0 or at +-i, which the staircase returns as a rounding error to either side.
  // Neither is asymptotically stable; a hidden mode at -1 is, and the pair is stabilizable.
  std::mt19937 gen(77);
  std::normal_distribution<double> normal;
  const auto random = [&](Eigen::Index r, Eigen::Index c) {
    MatrixXd M(r, c);
    for (Eigen::Index i = 0; i < M.size(); ++i) M.data()[i] = normal(gen);
    return M;
  };
  for (int k = 0; k < 200; ++k) {
    const int kind = k % 3;  // 0: hidden mode 0; 1: hidden pair +-i; 2: hidden mode -1
    const Eigen::Index nh = kind == 1 ? 2 : 1, nc = 1 + k % 4, n = nc + nh;
    MatrixXd A = MatrixXd::Zero(n, n), B = MatrixXd::Zero(n, 1);
    A.topRows(nc) = random(nc, n);
    B.topRows(nc) = random(nc, 1);
    if (kind == 0) A(nc, nc) = 0.0;
    if (kind == 1) A.bottomRightCorner(2, 2) << 0.0, 1.0, -1.0, 0.0;
    if (kind == 2) A(nc, nc) = -1.0;
    const MatrixXd Q = Eigen::HouseholderQR<MatrixXd>(random(n, n)).householderQ();
    const StateSpace sys(Q * A * Q.transpose(), Q * B, random(1, n), MatrixXd::Zero(1, 1));
    INFO("case " << k << ": hidden " << (kind == 0 ? "0" : kind == 1 ? "+-i" : "-1") << ", A\n" << sys.A());
    const Structure s = stabilizability(sys);
    if (controllability(sys).order != nc) continue;  // a random (Ac, Bc) can be nearly uncontrollable itself
    CHECK(s.holds == (kind == 2));
  }
}

TEST_CASE("structure: behind a weakly reached mode, a hidden integrator is not stabilizable in any units", "[structure][tolerance]") {
  // A 3-state controllable part (one of its modes reached with |w^T B| = 5e-5) and hidden modes
  // at 0 and -1, in a random orthogonal basis (found by a differential check against mpmath). The
  // staircase returns the hidden 0 as -2.2e-13 here, and anywhere in +-2e-12 in other state
  // units, above its floor of 1e-13: its stabilizability verdict followed the sign of that
  // rounding, while stability() puts the same mode on the axis.
  const MatrixXd A{{-1.9719100747535614, -0.9295216496243724, 1.2619578333231507, -0.7007077036990346, 1.6621594820927224},
                   {0.5252196587190386, -1.5709886445892869, -0.38163072741001014, -0.24557612277380508, -1.0712051077478613},
                   {-0.0545621692511268, 0.24103347459698013, -1.1286382367943633, 0.24930435738582749, -1.3397420147648949},
                   {1.1138609720170658, -0.16058072287118638, 1.7393684368719193, -1.8910011421171968, 0.29914730176430004},
                   {-0.38019683373003493, 0.2550036914434384, -1.0111961912884813, 0.513731158286227, -0.8128959262433733}};
  const MatrixXd B{{-0.6878637126700986}, {0.03313394002644421}, {0.2755644671887602}, {-0.4106331332973023}, {0.2300030821478557}};
  const MatrixXd C{{-0.856576367714753, -0.22345951738771408, 1.5261289753827678, 0.8381147154273764, -2.5674852829598054}};
  std::mt19937 gen(5);
  std::uniform_real_distribution<double> exponent(-3.0, 3.0);
  for (int k = 0; k < 20; ++k) {
    Eigen::VectorXd t = Eigen::VectorXd::Ones(5);  // x = T x', T = diag(t)
    if (k > 0)
      for (Eigen::Index i = 0; i < 5; ++i) t(i) = std::pow(10.0, exponent(gen));
    const MatrixXd Ak = t.cwiseInverse().asDiagonal() * A * t.asDiagonal();
    const StateSpace sys(Ak, t.cwiseInverse().asDiagonal() * B, C * t.asDiagonal(), MatrixXd::Zero(1, 1));
    INFO("state units " << t.transpose());
    REQUIRE(stability(sys).verdict == Stability::marginally_stable);
    const Structure c = controllability(sys);
    REQUIRE(c.order == 3);
    CHECK_FALSE(stabilizability(sys).holds);
    CHECK_FALSE(analyze(sys).stabilizability.holds);
    // The dual pair: (A^T, C = B^T) is not detectable.
    const StateSpace dual(Ak.transpose(), sys.C().transpose(), sys.B().transpose(), MatrixXd::Zero(1, 1));
    CHECK_FALSE(detectability(dual).holds);
    CHECK_FALSE(analyze(dual).detectability.holds);
  }
}

TEST_CASE("structure: an exactly hidden mode behind a weakly observed one stays hidden, in any basis and units", "[structure][tolerance]") {
  // Q diag(-1, -2, 0) Q' read through C = [1, 0.001, 0] Q': G = 1/(s + 1) + 0.001/(s + 2), and
  // the mode 0 is unobservable (|C v| = 4e-17 once the matrices are rounded). The observability
  // staircase reaches -2 through the coupling 1e-3, which amplifies the rounding of its rotations
  // by about |A| / 1e-3: the block that reaches 0 came out 4e-13, above the floor, and the mode
  // was taken as observable in most bases (order 3, a pole and a zero at 0), though not in all
  // state units (found by a differential check against mpmath).
  std::mt19937 gen(8);
  std::normal_distribution<double> normal;
  std::uniform_real_distribution<double> exponent(-3.0, 3.0);
  const auto random_rotation = [&](Eigen::Index n) {
    MatrixXd M(n, n);
    for (Eigen::Index i = 0; i < M.size(); ++i) M.data()[i] = normal(gen);
    return MatrixXd(Eigen::HouseholderQR<MatrixXd>(M).householderQ());
  };
  for (int k = 0; k < 100; ++k) {
    const MatrixXd Q = random_rotation(3);
    Eigen::Vector3d t = Eigen::Vector3d::Ones();
    if (k % 2)
      for (Eigen::Index i = 0; i < 3; ++i) t(i) = std::pow(10.0, exponent(gen));  // x = diag(t) x'
    const MatrixXd A = t.cwiseInverse().asDiagonal() * (Q * Eigen::Vector3d(-1, -2, 0).asDiagonal() * Q.transpose()) * t.asDiagonal();
    const MatrixXd B = t.cwiseInverse().asDiagonal() * Q * Eigen::Vector3d::Ones();
    const MatrixXd C = Eigen::RowVector3d(1, 1e-3, 0) * Q.transpose() * t.asDiagonal();
    const StateSpace sys(A, B, C, MatrixXd::Zero(1, 1));
    INFO("case " << k << ", state units " << t.transpose());
    const Structure o = observability(sys);
    CHECK(o.order == 2);
    CHECK_FALSE(o.holds);
    CHECK_FALSE(detectability(sys).holds);  // the hidden mode is at 0
    const TransferFunction tf = transfer_function(sys, 0, 0);
    CHECK(tf.poles.size() == 2);
    REQUIRE(tf.dc_gain);
    CHECK(*tf.dc_gain == Approx(1.0005).epsilon(1e-9));
    // The dual pair: (A', C') is not controllable, to the same order.
    CHECK(controllability(StateSpace(A.transpose(), C.transpose(), B.transpose(), MatrixXd::Zero(1, 1))).order == 2);
  }
  // Three observed modes, the middle one weakly (0.01), and a hidden 0: order 3 in any basis.
  for (int k = 0; k < 100; ++k) {
    const MatrixXd Q = random_rotation(4);
    const MatrixXd A = Q * Eigen::Vector4d(-1, -1.3, -1.6, 0).asDiagonal() * Q.transpose();
    const StateSpace sys(A, Q * Eigen::Vector4d::Ones(), Eigen::RowVector4d(1, 0.01, 1, 0) * Q.transpose(), MatrixXd::Zero(1, 1));
    INFO("case " << k);
    CHECK(observability(sys).order == 3);
  }
}

TEST_CASE("structure: a weakly observed mode with a hidden twin stays observed, in any basis and units", "[structure][tolerance]") {
  // Q diag(-1, -1e-6, -1e-6) Q' read through C = [1, 1e-10, 0] Q': G = 1/(s + 1) + 1e-10/(s + 1e-6),
  // whose second term has a DC gain of 1e-4. One copy of -1e-6 is observed through 1e-10, which
  // is weak beside |A| (below sqrt(eps) |[A; C]|) but not beside the modes it reaches, and the
  // other is hidden: at -1e-6 the PBH pencil has one singular value at the floor and the next
  // about 1e-10, so only one mode is hidden. The staircase's check of the weak step took both
  // copies for hidden (order 1) in every basis before it asked for two figures at the floor.
  std::mt19937 gen(5);
  std::normal_distribution<double> normal;
  std::uniform_real_distribution<double> exponent(-3.0, 3.0);
  for (int k = 0; k < 100; ++k) {
    MatrixXd M(3, 3);
    for (Eigen::Index i = 0; i < M.size(); ++i) M.data()[i] = normal(gen);
    const MatrixXd Q = Eigen::HouseholderQR<MatrixXd>(M).householderQ();
    Eigen::Vector3d t = Eigen::Vector3d::Ones();
    if (k % 2)
      for (Eigen::Index i = 0; i < 3; ++i) t(i) = std::pow(10.0, exponent(gen));  // x = diag(t) x'
    const MatrixXd A = t.cwiseInverse().asDiagonal() * (Q * Eigen::Vector3d(-1, -1e-6, -1e-6).asDiagonal() * Q.transpose()) * t.asDiagonal();
    const MatrixXd B = t.cwiseInverse().asDiagonal() * Q * Eigen::Vector3d::Ones();
    const MatrixXd C = Eigen::RowVector3d(1, 1e-10, 0) * Q.transpose() * t.asDiagonal();
    const StateSpace sys(A, B, C, MatrixXd::Zero(1, 1));
    INFO("case " << k << ", state units " << t.transpose());
    const Structure o = observability(sys);
    CHECK(o.order == 2);
    REQUIRE(o.hidden_modes.size() == 1);
    CHECK(o.hidden_modes(0).real() == Approx(-1e-6).epsilon(1e-6));
    const TransferFunction tf = transfer_function(sys, 0, 0);
    CHECK(tf.poles.size() == 2);
    REQUIRE(tf.dc_gain);
    CHECK(*tf.dc_gain == Approx(1.0001).epsilon(1e-9));
  }
}

TEST_CASE("structure: a hidden mode of a Jordan block with a reached one stays hidden, in any basis and units", "[structure][tolerance]") {
  // The Kalman form: x1 reached and observed (-1), x2 reached and unobserved (0), x3 observed and
  // unreached (-2), x4 observed and unreached (0), which drives x2. The two modes 0 are a Jordan
  // block whose eigenvector x2 nothing observes: the order is 3. In a non-orthogonal basis the
  // eigenvalues split by sqrt(eps) (+-4e-10i), and the staircase's trailing block came out -6e-11
  // (the figure there 1e-11 against a floor of 6e-14): taken as observable
  // (found by a differential check against mpmath, case 109 of its seed 5; the previous library
  // missed the hidden mode in 70 of the first 400 of these bases).
  Eigen::Matrix4d A0;
  A0 << -1, 0, 0.1, -1, 1, 0, -0.5, -0.5, 0, 0, -2, 0, 0, 0, 0, 0;
  Eigen::Matrix<double, 4, 2> B0;
  B0 << -0.4, -1, -2.3, 1.1, 0, 0, 0, 0;
  const Eigen::RowVector4d C0(0.2, 0, 0.3, 1);
  std::mt19937 gen(1);
  std::normal_distribution<double> normal;
  std::uniform_real_distribution<double> exponent(-3.0, 3.0);
  for (int k = 0; k < 200; ++k) {
    MatrixXd T(4, 4);  // x0 = T x
    for (Eigen::Index i = 0; i < T.size(); ++i) T.data()[i] = normal(gen);
    if (k % 2)
      for (Eigen::Index i = 0; i < 4; ++i) T.row(i) *= std::pow(10.0, exponent(gen));
    const MatrixXd Ti = T.inverse();
    const StateSpace sys(Ti * A0 * T, Ti * B0, C0 * T, MatrixXd::Zero(1, 2));
    INFO("case " << k);
    const Structure o = observability(sys);
    CHECK(o.order == 3);
    CHECK_FALSE(o.holds);
    CHECK_FALSE(detectability(sys).holds);  // the hidden mode is at 0
    REQUIRE(o.hidden_modes.size() == 1);
    CHECK(std::abs(o.hidden_modes(0)) < 1e-4);  // a Jordan block's eigenvalue: to about sqrt(eps)
    const Structure c = controllability(sys);
    CHECK(c.order == 2);
    CHECK_FALSE(stabilizability(sys).holds);
    // The dual pair, to the same order.
    CHECK(controllability(StateSpace(sys.A().transpose(), sys.C().transpose(), sys.B().transpose(), MatrixXd::Zero(2, 1))).order == 3);
  }
}
