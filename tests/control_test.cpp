// Matrix equations (Sylvester, Lyapunov, Riccati) and the gains built on them (lqr, dlqr, lqe,
// dlqe, place): closed forms, residuals on seeded random systems, invariance under changes of
// basis and units, the discrete equations against the continuous ones, and every refusal.
#include "plantkit/control_design.hpp"

#include <array>
#include <cmath>
#include <complex>
#include <random>
#include <vector>

#include <catch2/catch.hpp>
#include <Eigen/SVD>
#include <unsupported/Eigen/MatrixFunctions>

#include "plantkit/eigenvalues.hpp"
#include "plantkit/matrix_equations.hpp"
#include "plantkit/structure.hpp"

using namespace plantkit;
using Eigen::MatrixXd;
using Eigen::VectorXd;
using cd = std::complex<double>;

namespace {

// The cart pendulum upright (python-control's and Octave's reference figures are for this A, B).
MatrixXd cart_A() {
  MatrixXd A(4, 4);
  A << 0, 1, 0, 0, 0, -0.1, -1.1772, 0, 0, 0, 0, 1, 0, 0.1, 25.8984, 0;
  return A;
}
MatrixXd cart_B() { return (MatrixXd(4, 1) << 0, 1, 0, -1).finished(); }
StateSpace with_states(const MatrixXd& A, const MatrixXd& B) {
  return StateSpace(A, B, MatrixXd::Identity(A.rows(), A.rows()), MatrixXd::Zero(A.rows(), B.cols()));
}

double rel(const MatrixXd& a, const MatrixXd& b) { return (a - b).norm() / std::max(b.norm(), 1e-300); }

ControlFailure failure_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const ControlError& e) {
    INFO(e.what());
    return e.reason();
  }
  FAIL("no ControlError");
  return ControlFailure::mis_sized;
}

// A random stabilizable (A, B): random entries, with n random poles of A spread over both half planes.
struct Random {
  std::mt19937 gen;
  explicit Random(unsigned seed) : gen(seed) {}
  MatrixXd matrix(Eigen::Index r, Eigen::Index c) {
    std::normal_distribution<double> d;
    MatrixXd M(r, c);
    for (Eigen::Index j = 0; j < c; ++j)
      for (Eigen::Index i = 0; i < r; ++i) M(i, j) = d(gen);
    return M;
  }
  MatrixXd spd(Eigen::Index n, double shift = 0.1) {
    const MatrixXd L = matrix(n, n);
    return L * L.transpose() + shift * MatrixXd::Identity(n, n);
  }
};

bool stable(const Eigen::VectorXcd& ev) {
  for (const cd& z : ev)
    if (!(z.real() < 0.0)) return false;
  return true;
}

}  // namespace

TEST_CASE("care: scalar closed form", "[control][riccati]") {
  for (const auto& [a, b, q, r] : {std::tuple{1.0, 1.0, 1.0, 1.0}, std::tuple{-2.0, 3.0, 5.0, 0.1}, std::tuple{1e3, 1e-2, 1e6, 1e-4}}) {
    const RiccatiSolution s = care(MatrixXd::Constant(1, 1, a), MatrixXd::Constant(1, 1, b), MatrixXd::Constant(1, 1, q),
                                   MatrixXd::Constant(1, 1, r));
    const double x = r * (a + std::sqrt(a * a + b * b * q / r)) / (b * b);
    CHECK(s.X(0, 0) == Approx(x).epsilon(1e-13));
    CHECK(s.K(0, 0) == Approx(b * x / r).epsilon(1e-13));
    CHECK(s.closed_loop_eigenvalues(0).real() == Approx(-std::sqrt(a * a + b * b * q / r)).epsilon(1e-12));
    CHECK(s.residual <= 1e-14);
  }
}

TEST_CASE("lqr: the double integrator's gains", "[control][riccati]") {
  const MatrixXd A = (MatrixXd(2, 2) << 0, 1, 0, 0).finished();
  const MatrixXd B = (MatrixXd(2, 1) << 0, 1).finished();
  // Q = diag(1, 0): K = [1, sqrt(2)]; Q = I: K = [1, sqrt(3)] (S = [sqrt(3) 1; 1 sqrt(3)]).
  const LqrResult a = lqr(with_states(A, B), (MatrixXd(2, 2) << 1, 0, 0, 0).finished(), MatrixXd::Ones(1, 1));
  CHECK(a.K(0, 0) == Approx(1.0).epsilon(1e-14));
  CHECK(a.K(0, 1) == Approx(std::sqrt(2.0)).epsilon(1e-14));
  const LqrResult b = lqr(with_states(A, B), MatrixXd::Identity(2, 2), MatrixXd::Ones(1, 1));
  CHECK(b.K(0, 0) == Approx(1.0).epsilon(1e-14));
  CHECK(b.K(0, 1) == Approx(std::sqrt(3.0)).epsilon(1e-14));
  CHECK(b.S(0, 0) == Approx(std::sqrt(3.0)).epsilon(1e-14));
  CHECK(b.S(0, 1) == Approx(1.0).epsilon(1e-14));
  CHECK(b.closed_loop_stability == Stability::asymptotically_stable);
}

TEST_CASE("lqr: the cart pendulum agrees with python-control and Octave", "[control][riccati]") {
  // control.lqr (scipy 1.17) and Octave 7.3 lqr agree with each other to 1e-14.
  const LqrResult r = lqr(with_states(cart_A(), cart_B()), VectorXd((VectorXd(4) << 10, 1, 10, 1).finished()).asDiagonal().toDenseMatrix(),
                          MatrixXd::Constant(1, 1, 0.1));
  const Eigen::RowVectorXd ref = (Eigen::RowVectorXd(4) << -9.9999999999999467, -9.724104739453022, -128.01350935997181,
                                  -25.625261532633445).finished();
  CHECK(rel(r.K, ref) <= 1e-12);
  CHECK(r.S(0, 0) == Approx(9.6241047394530241).epsilon(1e-12));
  CHECK(r.S(2, 2) == Approx(165.24107930630399).epsilon(1e-12));
  CHECK(r.S(3, 3) == Approx(6.463289832695172).epsilon(1e-12));
  CHECK(r.closed_loop_eigenvalues(0).real() == Approx(-2.5132573083514793).epsilon(1e-12));
  CHECK(std::abs(r.closed_loop_eigenvalues(0).imag()) == Approx(1.5674528700263346).epsilon(1e-12));
  CHECK(r.closed_loop_eigenvalues(3).real() == Approx(-6.877699984922021).epsilon(1e-12));
  CHECK(r.residual <= 1e-14);
}

TEST_CASE("care and dare: residuals on seeded random stabilizable systems of order 1 to 10", "[control][riccati]") {
  Random rnd(20261215);
  for (int trial = 0; trial < 60; ++trial) {
    const Eigen::Index n = 1 + trial % 10, m = 1 + trial % 3;
    const MatrixXd A = rnd.matrix(n, n), B = rnd.matrix(n, m);
    const MatrixXd Q = rnd.spd(n, 0.01), R = rnd.spd(m, 0.1);
    const MatrixXd N = trial % 2 ? MatrixXd(0.1 * rnd.matrix(n, m)) : MatrixXd::Zero(n, m);
    INFO("trial " << trial << " n = " << n << " m = " << m);
    MatrixXd W(n + m, n + m);
    W << Q, N, N.transpose(), R;
    if (Eigen::SelfAdjointEigenSolver<MatrixXd>(W).eigenvalues()(0) < 0) continue;
    const RiccatiSolution c = care(A, B, Q, R, N);
    CHECK(c.residual <= 1e-12);
    CHECK(stable(c.closed_loop_eigenvalues));
    CHECK(rel(c.K, R.ldlt().solve(B.transpose() * c.X + N.transpose())) <= 1e-10);
    CHECK(rel(c.X, c.X.transpose()) == 0.0);
    CHECK(Eigen::SelfAdjointEigenSolver<MatrixXd>(c.X).eigenvalues()(0) >= -1e-10 * c.X.norm());
    // The discrete equation for A scaled inside and outside the unit circle.
    const MatrixXd Ad = A / (0.5 * A.eigenvalues().cwiseAbs().maxCoeff() + 0.1);
    const RiccatiSolution d = dare(Ad, B, Q, R, N);
    CHECK(d.residual <= 1e-12);
    for (const cd& z : d.closed_loop_eigenvalues) CHECK(std::abs(z) < 1.0);
  }
}

TEST_CASE("dare: tends to care as the sample time goes to zero", "[control][riccati]") {
  const MatrixXd A = cart_A(), B = cart_B();
  const MatrixXd Q = VectorXd((VectorXd(4) << 10, 1, 10, 1).finished()).asDiagonal();
  const MatrixXd R = MatrixXd::Constant(1, 1, 0.1);
  const RiccatiSolution c = care(A, B, Q, R);
  double previous = 1.0;
  for (const double h : {1e-2, 1e-3, 1e-4}) {
    // Zero-order hold: exp([A B; 0 0] h); the weights of the sampled cost ~ Q h, R h.
    MatrixXd M = MatrixXd::Zero(5, 5);
    M.topLeftCorner(4, 4) = A * h;
    M.topRightCorner(4, 1) = B * h;
    const MatrixXd E = M.exp();
    const RiccatiSolution d = dare(E.topLeftCorner(4, 4), E.topRightCorner(4, 1), Q * h, R * h);
    const double err = rel(d.K, c.K);
    INFO("h = " << h << ": |K_d - K_c| / |K_c| = " << err);
    CHECK(err <= 30.0 * h);  // first order in h
    CHECK(err < previous);
    CHECK(rel(d.X, c.X) <= 30.0 * h);
    previous = err;
  }
}

TEST_CASE("lqr: a change of basis transforms K to K T and S to T' S T; the closed loop is the same", "[control][riccati]") {
  Random rnd(7);
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::Index n = 2 + trial % 6, m = 1 + trial % 2;
    const MatrixXd A = rnd.matrix(n, n), B = rnd.matrix(n, m), Q = rnd.spd(n), R = rnd.spd(m);
    const MatrixXd T = rnd.matrix(n, n) + 3.0 * MatrixXd::Identity(n, n);
    const MatrixXd Ti = T.inverse();
    const LqrResult a = lqr(with_states(A, B), Q, R);
    const LqrResult b = lqr(with_states(Ti * A * T, Ti * B), T.transpose() * Q * T, R);
    INFO("trial " << trial);
    CHECK(rel(b.K, a.K * T) <= 1e-9);
    CHECK(rel(b.S, T.transpose() * a.S * T) <= 1e-9);
    for (Eigen::Index i = 0; i < n; ++i) CHECK(std::abs(b.closed_loop_eigenvalues(i) - a.closed_loop_eigenvalues(i)) <= 1e-9 * (1 + std::abs(a.closed_loop_eigenvalues(i))));
  }
}

TEST_CASE("lqr and place: badly scaled units give the closed loop of the well-scaled model", "[control][riccati][place]") {
  // States in units 1e-6 .. 1e6 of the cart's and the input in kN: x = D xs, u = 1e3 us.
  const MatrixXd A = cart_A(), B = cart_B();
  const VectorXd d = (VectorXd(4) << 1e-6, 1e3, 1e6, 1e-3).finished();
  const double du = 1e3;
  const MatrixXd As = d.cwiseInverse().asDiagonal() * A * d.asDiagonal();
  const MatrixXd Bs = d.cwiseInverse().asDiagonal() * B * du;
  const MatrixXd Q = VectorXd((VectorXd(4) << 10, 1, 10, 1).finished()).asDiagonal();
  const MatrixXd Qs = d.asDiagonal() * Q * d.asDiagonal();
  const MatrixXd R = MatrixXd::Constant(1, 1, 0.1), Rs = R * du * du;
  const LqrResult a = lqr(with_states(A, B), Q, R), b = lqr(with_states(As, Bs), Qs, Rs);
  // u = -K x = -K D xs = du us: Ks = K D / du.
  CHECK(rel(b.K, a.K * d.asDiagonal() / du) <= 1e-12);
  for (Eigen::Index i = 0; i < 4; ++i) CHECK(std::abs(b.closed_loop_eigenvalues(i) - a.closed_loop_eigenvalues(i)) <= 1e-12 * 10);
  CHECK(b.residual <= 1e-14);
  const std::vector<cd> poles{-2.0, -3.0, {-1.0, 2.0}, {-1.0, -2.0}};
  const PlacementResult p = place(with_states(A, B), poles), q = place(with_states(As, Bs), poles);
  CHECK(rel(q.K, p.K * d.asDiagonal() / du) <= 1e-12);
  for (Eigen::Index i = 0; i < 4; ++i) CHECK(std::abs(q.achieved(i) - p.achieved(i)) <= 1e-11);
}

TEST_CASE("lqr and place: units in powers of 2 change nothing but the units", "[control][riccati][place]") {
  // Exact scalings (no rounding in the change of units): K transforms to rounding.
  const MatrixXd A = cart_A(), B = cart_B();
  const VectorXd d = (VectorXd(4) << std::ldexp(1, -20), std::ldexp(1, 10), std::ldexp(1, 20), std::ldexp(1, -10)).finished();
  const double du = std::ldexp(1, 10);
  const MatrixXd As = d.cwiseInverse().asDiagonal() * A * d.asDiagonal(), Bs = d.cwiseInverse().asDiagonal() * B * du;
  const MatrixXd Q = VectorXd((VectorXd(4) << 10, 1, 10, 1).finished()).asDiagonal();
  const LqrResult a = lqr(with_states(A, B), Q, MatrixXd::Constant(1, 1, 0.1));
  const LqrResult b = lqr(with_states(As, Bs), d.asDiagonal() * Q * d.asDiagonal(), MatrixXd::Constant(1, 1, 0.1 * du * du));
  CHECK(rel(b.K, a.K * d.asDiagonal() / du) <= 1e-12);
  const std::vector<cd> poles{-2.0, -3.0, {-1.0, 2.0}, {-1.0, -2.0}};
  const PlacementResult p = place(with_states(A, B), poles), q = place(with_states(As, Bs), poles);
  CHECK(rel(q.K, p.K * d.asDiagonal() / du) <= 1e-12);
}

TEST_CASE("lqr: Q = I in states of units 1e-5 to 1e5 gets the gain of the 80-digit solution", "[control][riccati][regression]") {
  // Found by comparing with scipy on random problems: balanced as (A, B) alone, Q's entries
  // spread over 10^10, the Hamiltonian's stable subspace came out to no accuracy, and its graph
  // was a solution with A - B K unstable (an eigenvalue 4.67): |K - K_ref| / |K_ref| = 1.
  // K_ref: the matrix sign function of the Hamiltonian in 80 digits (mpmath).
  MatrixXd A(5, 5), B(5, 1), K_ref(1, 5);
  A << -0.9844778526689465, -117.92676528930258, -5.290696787152417e-08, 6.253682032386474e-05, 113.28344828483303,
      -0.0018458663780217433, -0.7518957435991875, 3.557406382625784e-10, 2.2281004555374167e-07, -0.16554493622638947,
      23874350.262948252, 1264233398.2522316, 0.9354602752552993, 39.145155329845046, 55371604.58044844, 17744.606742430416,
      -2990326.4527884237, -0.001187418054134522, 0.08546798405284294, -958121.0061175027, 0.046090843565422854,
      -2.048494930566018, -9.67465094234271e-10, 4.960751286240171e-07, 1.5087488433376894;
  B << -0.022143738386562657, -0.0002304765640245143, 83752.4166387261, -306.065457131899, 0.0019200425040221997;
  K_ref << 6893766.0605156495, 248535435.88189602, 1.2661382436428001, 80.996937337106634, 110647297.8638905;
  const LqrResult r = lqr(with_states(A, B), MatrixXd::Identity(5, 5), MatrixXd::Identity(1, 1));
  CHECK(rel(r.K, K_ref) <= 1e-9);
  CHECK(stable(eigenvalues(A - B * r.K)));
  INFO("residual " << r.residual);
  CHECK(r.residual <= 1e-10);
}

TEST_CASE("lqr and dlqr: with Q = I and R = I in badly scaled units the gain stabilises, or the call says it cannot", "[control][riccati]") {
  // States in units 10^-5 .. 10^5 and inputs in 10^-3 .. 10^3 of a random model's, the weights
  // I in those units: the weights that the units make badly scaled (not a change of units of a
  // fixed problem). Before the symplectic balancing, 40 of 1121 such problems got a gain whose
  // closed loop was unstable, or a refusal where scipy found the solution.
  Random rnd(20261222);
  std::uniform_real_distribution<double> expo(-5.0, 5.0);
  int refused_c = 0, refused_d = 0, trials = 0;
  for (int trial = 0; trial < 120; ++trial) {
    const Eigen::Index n = 1 + trial % 7, m = 1 + (trial / 7) % 2;
    const MatrixXd A0 = rnd.matrix(n, n), B0 = rnd.matrix(n, m);
    VectorXd t(n), tu(m);
    for (Eigen::Index i = 0; i < n; ++i) t(i) = std::pow(10.0, expo(rnd.gen));
    for (Eigen::Index j = 0; j < m; ++j) tu(j) = std::pow(10.0, 0.6 * expo(rnd.gen));
    const auto in_units = [&](const MatrixXd& M) { return MatrixXd(t.cwiseInverse().asDiagonal() * M * t.asDiagonal()); };
    const MatrixXd A = in_units(A0), B = t.cwiseInverse().asDiagonal() * B0 * tu.asDiagonal();
    const MatrixXd Ad = in_units(A0 / (0.5 * A0.eigenvalues().cwiseAbs().maxCoeff() + 0.1));
    const MatrixXd Q = MatrixXd::Identity(n, n), R = MatrixXd::Identity(m, m);
    INFO("trial " << trial << " n = " << n << " m = " << m);
    ++trials;
    try {
      const LqrResult r = lqr(with_states(A, B), Q, R);
      const Eigen::VectorXcd cl = eigenvalues(A - B * r.K);
      INFO("closed loop " << cl.transpose());
      CHECK(stable(cl));
    } catch (const ControlError& e) {
      INFO(e.what());
      CHECK(e.reason() == ControlFailure::no_stabilizing_solution);
      ++refused_c;
    }
    try {
      const LqrResult r = dlqr(Ad, B, Q, R);
      const Eigen::VectorXcd cl = eigenvalues(Ad - B * r.K);
      INFO("closed loop " << cl.transpose());
      CHECK(cl.cwiseAbs().maxCoeff() < 1.0);
    } catch (const ControlError& e) {
      INFO(e.what());
      CHECK(e.reason() == ControlFailure::no_stabilizing_solution);
      ++refused_d;
    }
  }
  INFO("refused: lqr " << refused_c << ", dlqr " << refused_d << " of " << trials);
  CHECK(refused_c <= 2);
  CHECK(refused_d <= 6);
}

TEST_CASE("lqr and dlqr: random models in decimal units 1e-6 .. 1e6 give K in those units, whatever the weights", "[control][riccati][units]") {
  // x = D xs, u = Du us: As = D^-1 A D, Bs = D^-1 B Du, Qs = D Q D, Rs = Du R Du, and Ks = Du^-1 K D.
  // Decimal factors are not powers of 2, so the two balanced problems differ by a factor of at
  // most 2 per unit: K agrees to the problem's conditioning, not bit for bit.
  Random rnd(622);
  std::uniform_real_distribution<double> expo(-6.0, 6.0);
  for (int trial = 0; trial < 40; ++trial) {
    const Eigen::Index n = 1 + trial % 6, m = 1 + trial % 2;
    const MatrixXd A = rnd.matrix(n, n), B = rnd.matrix(n, m), Q = rnd.spd(n), R = rnd.spd(m);
    VectorXd d(n), du(m);
    for (Eigen::Index i = 0; i < n; ++i) d(i) = std::pow(10.0, std::round(expo(rnd.gen)));
    for (Eigen::Index j = 0; j < m; ++j) du(j) = std::pow(10.0, std::round(0.5 * expo(rnd.gen)));
    const MatrixXd As = d.cwiseInverse().asDiagonal() * A * d.asDiagonal();
    const MatrixXd Bs = d.cwiseInverse().asDiagonal() * B * du.asDiagonal();
    const MatrixXd Qs = d.asDiagonal() * Q * d.asDiagonal(), Rs = du.asDiagonal() * R * du.asDiagonal();
    INFO("trial " << trial << " n = " << n << " m = " << m << " units " << d.transpose() << " / " << du.transpose());
    const LqrResult a = lqr(with_states(A, B), Q, R), b = lqr(with_states(As, Bs), Qs, Rs);
    CHECK(rel(b.K, du.cwiseInverse().asDiagonal() * a.K * d.asDiagonal()) <= 1e-9);
    const MatrixXd Ad = A / (0.5 * A.eigenvalues().cwiseAbs().maxCoeff() + 0.1);
    const MatrixXd Ads = d.cwiseInverse().asDiagonal() * Ad * d.asDiagonal();
    const LqrResult c = dlqr(Ad, B, Q, R), e = dlqr(Ads, Bs, Qs, Rs);
    CHECK(rel(e.K, du.cwiseInverse().asDiagonal() * c.K * d.asDiagonal()) <= 1e-9);
  }
}

TEST_CASE("lqr: the time unit changes neither K nor whether there is one (1e-300 to 1e300)", "[control][riccati][units]") {
  // Time in units of 1/k s: A and B k times as large, with the same Q and R. The equation is then
  // k (A'X + X A) - k^2 X B R^-1 B' X + Q = 0, solved by X = X1 / k: K = R^-1 (k B)' X is the
  // same gain and the closed loop's eigenvalues are k times. From k = 1e20 lqr refused the
  // lightly damped model ("the stable and unstable eigenvalues of the pencil are too close to be
  // separated", "4 stable eigenvalues, not 3", "not a graph"), from 1e-50 too: the Riccati units
  // had no time unit. Random models too (stabilizable: B has full rank).
  Random rnd(2512);
  std::vector<std::pair<MatrixXd, MatrixXd>> models{
      {(MatrixXd(3, 3) << 0, 1, 0, -1, -0.02, 1, 0, 0, -1).finished(), (MatrixXd(3, 1) << 0, 0, 0.5).finished()},
      {cart_A(), cart_B()}};
  for (int trial = 0; trial < 6; ++trial) models.emplace_back(rnd.matrix(3 + trial % 3, 3 + trial % 3), rnd.matrix(3 + trial % 3, 1 + trial % 2));
  for (const auto& [A, B] : models) {
    const Eigen::Index n = A.rows(), m = B.cols();
    const MatrixXd Q = MatrixXd::Identity(n, n), R = MatrixXd::Identity(m, m);
    const LqrResult ref = lqr(with_states(A, B), Q, R);
    for (const double k : {1e-300, 1e-200, 1e-100, 1e-50, 1e-20, 1e20, 1e50, 1e100, 1e200, 1e300}) {
      INFO("n = " << n << " m = " << m << " k = " << k);
      const LqrResult r = lqr(with_states(k * A, k * B), Q, R);
      CHECK(rel(r.K, ref.K) <= 1e-10);
      CHECK(rel(r.S * k, ref.S) <= 1e-10);
      CHECK((r.closed_loop_eigenvalues / k - ref.closed_loop_eigenvalues).norm() <= 1e-10 * ref.closed_loop_eigenvalues.norm());
      CHECK(r.residual <= 1e-12);
    }
  }
}

TEST_CASE("place: the time unit changes neither K nor whether there is one (1e-300 to 1e300)", "[control][place][units]") {
  // A and B k times, the poles k times: eig(k (A - B K)) = k p, the same K. From k = 1e200 place
  // refused the gain: the check of the achieved poles compared squared distances, and poles of
  // 1e200 placed to rounding are 1e185 apart ("miss the requested ones by inf").
  const MatrixXd A = (MatrixXd(3, 3) << 0, 1, 0, -1, -0.02, 1, 0, 0, -1).finished(), B = (MatrixXd(3, 1) << 0, 0, 0.5).finished();
  const std::vector<cd> poles{-1.0, cd(-2.0, 1.0), cd(-2.0, -1.0)};
  const PlacementResult ref = place(with_states(A, B), poles);
  for (const double k : {1e-300, 1e-200, 1e-100, 1e100, 1e200, 1e300}) {
    INFO("k = " << k);
    std::vector<cd> scaled;
    for (const cd& p : poles) scaled.push_back(k * p);
    const PlacementResult r = place(with_states(k * A, k * B), scaled);
    CHECK(rel(r.K, ref.K) <= 1e-10);
    CHECK(r.max_error <= 1e-10 * k);
  }
}

TEST_CASE("lqr: inputs whose costs span 1e-12 .. 1e12 get the gain of the same problem in the units where R = I",
          "[control][riccati][units]") {
  // R = diag(r) in one set of input units is R = I in the units u = S us, S = diag(r^-1/2)
  // (Bs = B S, Ks = S^-1 K). A cheap input's fast closed-loop modes beside the others make the
  // pencil's stable subspace inaccurate, and Newton's full steps from it could raise the residual:
  // 3 of these 600 stopped at residuals of 8e-4 to 6e-3, K off by up to 47 % between the two sets
  // of units (the exact line search's steps converge).
  std::mt19937 gen(3);
  std::normal_distribution<double> nd;
  std::uniform_real_distribution<double> expo(-12.0, 12.0);
  int solved = 0;
  for (int trial = 0; trial < 600; ++trial) {
    const Eigen::Index n = 1 + trial % 6, m = 1 + (trial / 6) % 3;
    const MatrixXd A = MatrixXd::NullaryExpr(n, n, [&] { return nd(gen); });
    const MatrixXd B = MatrixXd::NullaryExpr(n, m, [&] { return nd(gen); });
    VectorXd r(m);
    for (Eigen::Index i = 0; i < m; ++i) r(i) = std::pow(10.0, expo(gen));
    const VectorXd s = r.cwiseSqrt().cwiseInverse();
    const MatrixXd Q = MatrixXd::Identity(n, n);
    INFO("trial " << trial << " n = " << n << " m = " << m << " r = " << r.transpose());
    LqrResult a, b;
    try {
      a = lqr(with_states(A, B), Q, MatrixXd(r.asDiagonal()));
      b = lqr(with_states(A, B * s.asDiagonal()), Q, MatrixXd::Identity(m, m));
    } catch (const ControlError& e) {
      // (one of them: its pencil counts n + 1 stable eigenvalues in both sets of units)
      CHECK(e.reason() == ControlFailure::no_stabilizing_solution);
      continue;
    }
    ++solved;
    CHECK(a.residual <= 1e-8);
    CHECK(b.residual <= 1e-8);
    const MatrixXd Kb = s.asDiagonal() * b.K;
    for (Eigen::Index i = 0; i < m; ++i) CHECK((a.K.row(i) - Kb.row(i)).norm() <= 1e-7 * Kb.row(i).norm());
  }
  CHECK(solved >= 598);
}

TEST_CASE("lqe and dlqe: measurements and noise in units 1e-5 .. 1e5 give L in those units (a definite Rn stays definite)",
          "[control][kalman][units]") {
  // w = W ws, y = S ys, x = D xs: Cs = S^-1 C D, Gs = D^-1 G W, Qns = W^-1 Qn W^-1, Rns = S^-1 Rn S^-1,
  // Nns = W^-1 Nn S^-1, and Ls = D^-1 L S. Rns has eigenvalues 1e-10 and 1e10 apart: its definiteness is decided on the
  // unit diagonal (the previous library refused 5 of 300 such filters as "not positive definite").
  Random rnd(1207);
  std::uniform_real_distribution<double> expo(-5.0, 5.0);
  for (int trial = 0; trial < 40; ++trial) {
    const Eigen::Index n = 1 + trial % 5, p = 2, w = 1 + trial % 2;
    const MatrixXd A = rnd.matrix(n, n), C = rnd.matrix(p, n), G = rnd.matrix(n, w), J = rnd.spd(w + p);
    const MatrixXd Qn = J.topLeftCorner(w, w), Rn = J.bottomRightCorner(p, p);  // [Qn Nn; Nn' Rn] = J > 0
    const MatrixXd Nn = trial % 2 ? MatrixXd(J.topRightCorner(w, p)) : MatrixXd::Zero(w, p);
    VectorXd d(n), sw(w), sy(p);
    for (Eigen::Index i = 0; i < n; ++i) d(i) = std::pow(10.0, std::round(expo(rnd.gen)));
    for (Eigen::Index i = 0; i < w; ++i) sw(i) = std::pow(10.0, std::round(expo(rnd.gen)));
    sy << 1e-5, 1e5;
    const MatrixXd Cs = sy.cwiseInverse().asDiagonal() * C * d.asDiagonal();
    const MatrixXd Gs = d.cwiseInverse().asDiagonal() * G * sw.asDiagonal();
    const MatrixXd Qns = sw.cwiseInverse().asDiagonal() * Qn * sw.cwiseInverse().asDiagonal();
    const MatrixXd Rns = sy.cwiseInverse().asDiagonal() * Rn * sy.cwiseInverse().asDiagonal();
    const MatrixXd Nns = sw.cwiseInverse().asDiagonal() * Nn * sy.cwiseInverse().asDiagonal();
    const MatrixXd As = d.cwiseInverse().asDiagonal() * A * d.asDiagonal();
    INFO("trial " << trial << " n = " << n << " state units " << d.transpose() << " noise units " << sw.transpose());
    const EstimatorResult a = lqe(StateSpace(A, MatrixXd::Zero(n, 1), C, MatrixXd::Zero(p, 1)), G, Qn, Rn, Nn);
    const EstimatorResult b = lqe(StateSpace(As, MatrixXd::Zero(n, 1), Cs, MatrixXd::Zero(p, 1)), Gs, Qns, Rns, Nns);
    CHECK(rel(b.L, d.cwiseInverse().asDiagonal() * a.L * sy.asDiagonal()) <= 1e-9);
    const MatrixXd Ad = A / (A.eigenvalues().cwiseAbs().maxCoeff() * 0.8);
    const MatrixXd Ads = d.cwiseInverse().asDiagonal() * Ad * d.asDiagonal();
    const EstimatorResult c = dlqe(Ad, C, G, Qn, Rn, Nn), e = dlqe(Ads, Cs, Gs, Qns, Rns, Nns);
    CHECK(rel(e.L, d.cwiseInverse().asDiagonal() * c.L * sy.asDiagonal()) <= 1e-9);
  }
  // The same weights, definite or not in any units: diag(1e-10, 1e10) is definite, and the
  // singular [1e-10 1; 1 1e10] is not; lqr refuses an indefinite [Q N; N' R] however small its
  // negative part is beside R (Q = -1e-5, R = 1e10). care solves that equation (any symmetric Q).
  const MatrixXd A1 = MatrixXd::Constant(1, 1, -1.0), B2 = MatrixXd::Ones(1, 2);
  CHECK_NOTHROW(care(A1, B2, MatrixXd::Ones(1, 1), (MatrixXd(2, 2) << 1e-10, 0, 0, 1e10).finished()));
  CHECK(failure_of([&] { care(A1, B2, MatrixXd::Ones(1, 1), (MatrixXd(2, 2) << 1e-10, 1, 1, 1e10).finished()); }) ==
        ControlFailure::not_positive_definite);
  CHECK(failure_of([&] { lqr(with_states(A1, MatrixXd::Ones(1, 1)), MatrixXd::Constant(1, 1, -1e-5), MatrixXd::Constant(1, 1, 1e10)); }) ==
        ControlFailure::not_positive_semidefinite);
  CHECK(care(A1, MatrixXd::Ones(1, 1), MatrixXd::Constant(1, 1, -1e-5), MatrixXd::Constant(1, 1, 1e10)).residual <= 1e-14);
}

TEST_CASE("care and dare: indefinite weights with a stabilising solution (python-control's mateqn cases)", "[control][riccati]") {
  // python-control's mateqn_test and statefbk_test (SLICOT's references): [Q N; N' R] indefinite,
  // and the stabilising solution exists (X itself indefinite in some). plantkit refused them
  // before 2026-12-23; lqr and dlqr still do (a cost that can be negative is no LQR problem).
  {
    const MatrixXd A = (MatrixXd(2, 2) << -1, -1.0 / 3, 0, -1.0 / 3).finished(), B = (MatrixXd(2, 1) << 2.0 / 3, -1.0 / 3).finished();
    const RiccatiSolution s = care(A, B, (MatrixXd(2, 2) << 0, 0, 0, 1).finished(), MatrixXd::Ones(1, 1), (MatrixXd(2, 1) << 1, 0).finished());
    CHECK(s.K(0, 0) == Approx(0.74456265).epsilon(1e-7));
    CHECK(s.K(0, 1) == Approx(-0.25543735).epsilon(1e-7));
    CHECK(s.X(0, 0) == Approx(-0.27718677).epsilon(1e-7));
    CHECK(s.X(1, 1) == Approx(1.19018911).epsilon(1e-7));
    CHECK(s.residual <= 1e-14);
    CHECK(s.closed_loop_eigenvalues.real().maxCoeff() < 0.0);
  }
  {
    const MatrixXd A = (MatrixXd(2, 2) << -0.6, 0, -0.1, -0.4).finished(), B = (MatrixXd(2, 2) << 2, 1, 0, 1).finished();
    const RiccatiSolution s = dare(A, B, (MatrixXd(2, 2) << 2, 1, 1, 0).finished(), MatrixXd::Identity(2, 2));
    const MatrixXd K = (MatrixXd(2, 2) << -0.1685557, -0.25093272, -0.18109556, 0.24006095).finished();
    const MatrixXd X = (MatrixXd(2, 2) << 2.06024848, 1.03872708, 1.03872708, -0.14621092).finished();
    CHECK((s.K - K).norm() <= 1e-7 * K.norm());
    CHECK((s.X - X).norm() <= 1e-7 * X.norm());
    CHECK(s.closed_loop_eigenvalues.cwiseAbs().maxCoeff() < 1.0);
  }
  {
    const MatrixXd A = (MatrixXd(2, 2) << 1, 0, -1, 1).finished(), B = (MatrixXd(2, 1) << 1, 0).finished();
    const RiccatiSolution s = dare(A, B, (MatrixXd(2, 2) << 0, 1, 1, 1).finished(), MatrixXd::Constant(1, 1, 2.0));
    CHECK(s.K(0, 0) == Approx(1.1039537).epsilon(1e-7));
    CHECK(s.K(0, 1) == Approx(-0.3525824).epsilon(1e-6));
    CHECK(s.X(0, 0) == Approx(6.04412388).epsilon(1e-8));
  }
  {
    const MatrixXd A = (MatrixXd(3, 3) << -2, 3, 1, -1, 0, 0, 0, 1, 0).finished(), B = (MatrixXd(3, 1) << -1, 0, 0).finished();
    const MatrixXd N = (MatrixXd(3, 1) << 1, 1, 2).finished();
    const RiccatiSolution s = dare(A, B, MatrixXd::Identity(3, 3), MatrixXd::Ones(1, 1), N);
    const MatrixXd K = (MatrixXd(1, 3) << 1.26295054, -2.467645, -0.76475182).finished();
    CHECK((s.K - K).norm() <= 1e-7 * K.norm());
    CHECK(failure_of([&] { dlqr(A, B, MatrixXd::Identity(3, 3), MatrixXd::Ones(1, 1), N); }) == ControlFailure::not_positive_semidefinite);
  }
}

TEST_CASE("care and dare: a stabilising solution a little off the boundary, and none on it (CAREX and DAREX)", "[control][riccati]") {
  // Abels and Benner's benchmark collections (SLICOT's BB01AD and BB02AD). Their closed loops
  // have modes within 1e-7 of the boundary, which plantkit took as modes on it (mode_on_boundary)
  // until the pencil's eigenvalue condition numbers decided it.
  SECTION("CAREX 2.4, eps = 1e-7: the closed loop at -1.4e-7 (closed form)") {
    const double a = 1.0 + 1e-7, q = 1e-14;
    const MatrixXd A = (MatrixXd(2, 2) << a, 1, 1, a).finished(), I = MatrixXd::Identity(2, 2);
    const RiccatiSolution s = care(A, I, q * I, I);
    // A = V diag(a + 1, a - 1) V' (V = [1 1; 1 -1] / sqrt 2) commutes with X: x = l + sqrt(l^2 + q).
    using L = long double;
    const L l1 = L(a) + 1, l2 = L(a) - 1, x1 = l1 + std::sqrt(l1 * l1 + q), x2 = l2 + std::sqrt(l2 * l2 + q);
    const MatrixXd X = (MatrixXd(2, 2) << double((x1 + x2) / 2), double((x1 - x2) / 2), double((x1 - x2) / 2), double((x1 + x2) / 2)).finished();
    CHECK(rel(s.X, X) <= 1e-9);
    CHECK(rel(s.K, X) <= 1e-9);
    REQUIRE(s.closed_loop_eigenvalues.size() == 2);
    // (X's eigenvalue x2 = 2.4e-7 is known to about 1e-10, so the closed loop's -1.4e-7 to 1e-3.)
    CHECK(s.closed_loop_eigenvalues(0).real() == Approx(-double(std::sqrt(l2 * l2 + q))).epsilon(2e-3));
  }
  SECTION("CAREX 2.7, eps = 1e-8: stiff, the slow closed loop at -0.25 +- 0.07i beside modes of 1e8") {
    const double e = 1e-8;
    const MatrixXd A = (MatrixXd(4, 4) << 0, .4, 0, 0, 0, 0, .345, 0, 0, -.524 / e, -.465 / e, .262 / e, 0, 0, 0, -1 / e).finished();
    const MatrixXd B = (MatrixXd(4, 1) << 0, 0, 0, 1 / e).finished();
    const MatrixXd Q = VectorXd((VectorXd(4) << 1, 0, 1, 0).finished()).asDiagonal();
    const RiccatiSolution s = care(A, B, Q, MatrixXd::Identity(1, 1));
    CHECK(s.residual <= 1e-8);
    CHECK(stable(s.closed_loop_eigenvalues));
    CHECK(stable(Eigen::EigenSolver<MatrixXd>(A - B * s.K).eigenvalues()));
    CHECK(s.closed_loop_eigenvalues(0).real() == Approx(-0.2501).epsilon(1e-3));
  }
  SECTION("DAREX 2.5, tau = 1e8: the closed loop at 1 - 2.2e-8") {
    const MatrixXd A = (MatrixXd(4, 4) << 1 - 1e-8, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0).finished();
    const MatrixXd B = (MatrixXd(4, 1) << 1e-8, 0, 0, 0).finished();
    MatrixXd Q = MatrixXd::Zero(4, 4);
    Q(3, 3) = 1;
    const RiccatiSolution s = dare(A, B, Q, MatrixXd::Constant(1, 1, 0.25));
    CHECK(s.residual <= 1e-12);
    const Eigen::VectorXcd cl = Eigen::EigenSolver<MatrixXd>(A - B * s.K).eigenvalues();
    CHECK(cl.cwiseAbs().maxCoeff() < 1.0);
    CHECK(1.0 - cl.cwiseAbs().maxCoeff() == Approx(2.236e-8).epsilon(1e-2));
  }
  SECTION("CAREX 2.5: X = [2 1; 1 1] for eps = 1e-6; for eps = 0 the pencil has +-i and no stabilising solution") {
    const auto solve = [](double e) {
      const MatrixXd A = (MatrixXd(2, 2) << 3 - e, 1, 4, 2 - e).finished();
      const MatrixXd Q = (MatrixXd(2, 2) << 4 * e - 11, 2 * e - 5, 2 * e - 5, 2 * e - 2).finished();
      return care(A, MatrixXd::Ones(2, 1), Q, MatrixXd::Identity(1, 1));
    };
    CHECK(rel(solve(1e-6).X, (MatrixXd(2, 2) << 2, 1, 1, 1).finished()) <= 1e-9);
    CHECK(failure_of([&] { solve(0.0); }) == ControlFailure::mode_on_boundary);
  }
}

TEST_CASE("care: where the units of (A, B) alone lose accuracy or the solution, units that weigh Q and R (scipy's carex #3, CAREX 2.1)", "[control][riccati]") {
  SECTION("scipy's carex #3 (CAREX 1.3): the residual within scipy's own tolerance of its test, 1.5e-13") {
    const MatrixXd A = (MatrixXd(4, 4) << 0, 1, 0, 0, 0, -1.89, 0.39, -5.53, 0, -0.034, -2.98, 2.43, 0.034, -0.0011, -0.99, -0.21).finished();
    const MatrixXd B = (MatrixXd(4, 2) << 0, 0, 0.36, -1.6, -0.95, -0.032, 0.03, 0).finished();
    const MatrixXd Q = (MatrixXd(4, 4) << 2.313, 2.727, 0.688, 0.023, 2.727, 4.271, 1.148, 0.323, 0.688, 1.148, 0.313, 0.102, 0.023,
                        0.323, 0.102, 0.083).finished();
    const RiccatiSolution s = care(A, B, Q, MatrixXd::Identity(2, 2));
    const MatrixXd& X = s.X;
    // scipy's test: the largest entry of A'X + X A - X B B' X + Q (it was 9.7e-13 in the units of
    // (A, B) alone, which spread X's entries over 2^12).
    CHECK((A.transpose() * X + X * A - X * B * B.transpose() * X + Q).cwiseAbs().maxCoeff() <= 1.5e-13);
    CHECK(s.residual <= 16 * 4 * std::numeric_limits<double>::epsilon());
  }
  SECTION("CAREX 2.1, eps = 1e-10 and 1e-12: X11 = (1 + sqrt(1 + eps^2)) / eps^2 beside entries of 1 (closed form)") {
    for (const double e : {1e-10, 1e-12}) {
      const MatrixXd A = (MatrixXd(2, 2) << 1, 0, 0, -2).finished(), B = (MatrixXd(2, 1) << e, 0).finished();
      const RiccatiSolution s = care(A, B, MatrixXd::Ones(2, 2), MatrixXd::Identity(1, 1));
      using L = long double;
      const L E = e, t = std::sqrt(1 + E * E), x11 = (1 + t) / E / E, x21 = 1 / (2 + t), tt = E * x21;
      const MatrixXd X = (MatrixXd(2, 2) << double(x11), double(x21), double(x21), double((1 - tt) * (1 + tt) / 4)).finished();
      // Entry by entry: X11 is 2e20 to 2e24, the others about 1.
      CHECK(((s.X - X).array() / X.array()).abs().maxCoeff() <= 1e-12);
      CHECK(rel(s.K, B.transpose() * X) <= 1e-12);
      CHECK(stable(Eigen::EigenSolver<MatrixXd>(A - B * s.K).eigenvalues()));
    }
  }
}

TEST_CASE("dare: a singular R (scipy's darex #3 and #4, DAREX 1.1); an input that neither acts nor costs is refused", "[control][riccati]") {
  SECTION("darex #3 (DAREX 1.1), R = 0: X = I and K = [2 -1], the closed loop at 0 (closed form)") {
    const MatrixXd A = (MatrixXd(2, 2) << 2, -1, 1, 0).finished(), B = (MatrixXd(2, 1) << 1, 0).finished();
    const MatrixXd Q = (MatrixXd(2, 2) << 0, 0, 0, 1).finished();
    const RiccatiSolution s = dare(A, B, Q, MatrixXd::Zero(1, 1));
    // X = I: A'A - A'B (B'B)^-1 B'A + Q = I. K = (B'B)^-1 B'A, and A - B K = [0 0; 1 0] is nilpotent.
    CHECK(rel(s.X, MatrixXd::Identity(2, 2)) <= 1e-14);
    CHECK(rel(s.K, (MatrixXd(1, 2) << 2, -1).finished()) <= 1e-14);
    CHECK(s.closed_loop_eigenvalues.cwiseAbs().maxCoeff() <= 1e-7);
  }
  SECTION("darex #4: R = [9 3; 3 1] (rank 1) and an indefinite Q; the solution is X = Q") {
    const MatrixXd A = (MatrixXd(2, 2) << 0, 1, 0, -1).finished(), B = (MatrixXd(2, 2) << 1, 0, 2, 1).finished();
    const MatrixXd Q = (MatrixXd(2, 2) << -4, -4, -4, 7).finished() / 11.0, R = (MatrixXd(2, 2) << 9, 3, 3, 1).finished();
    const RiccatiSolution s = dare(A, B, Q, R);
    CHECK(rel(s.X, Q) <= 1e-13);
    // scipy's test: the residual with R + B'X B solved for.
    const MatrixXd& X = s.X;
    const MatrixXd res = A.transpose() * X * A - X + Q -
                         A.transpose() * X * B * (R + B.transpose() * X * B).ldlt().solve(B.transpose() * X * A);
    CHECK(res.cwiseAbs().maxCoeff() <= 1.5e-14);
    CHECK(s.closed_loop_eigenvalues.cwiseAbs().maxCoeff() < 1.0);
  }
  SECTION("darex #4 in other units: x = T x', u = S u' give X' = T X T and K' = S^-1 K T") {
    const MatrixXd A = (MatrixXd(2, 2) << 0, 1, 0, -1).finished(), B = (MatrixXd(2, 2) << 1, 0, 2, 1).finished();
    const MatrixXd Q = (MatrixXd(2, 2) << -4, -4, -4, 7).finished() / 11.0, R = (MatrixXd(2, 2) << 9, 3, 3, 1).finished();
    const RiccatiSolution s = dare(A, B, Q, R);
    for (const auto& [t1, t2, s1, s2] : {std::array<double, 4>{1e-5, 1e5, 1e3, 1e-3}, std::array<double, 4>{3e4, 7e-3, 1e-6, 2e2}}) {
      const MatrixXd T = VectorXd((VectorXd(2) << t1, t2).finished()).asDiagonal();
      const MatrixXd S = VectorXd((VectorXd(2) << s1, s2).finished()).asDiagonal();
      const RiccatiSolution u = dare(T.inverse() * A * T, T.inverse() * B * S, T * Q * T, S * R * S);
      CHECK(rel(T.inverse() * u.X * T.inverse(), s.X) <= 1e-10);
      CHECK(rel(S * u.K * T.inverse(), s.K) <= 1e-10);
    }
  }
  SECTION("refused: R not semidefinite, and a second input that neither acts nor costs") {
    const MatrixXd A = (MatrixXd(2, 2) << 0.5, 1, 0, 0.8).finished(), I = MatrixXd::Identity(2, 2);
    CHECK(failure_of([&] { dare(A, MatrixXd::Ones(2, 1), I, -MatrixXd::Ones(1, 1)); }) == ControlFailure::not_positive_definite);
    const MatrixXd B = (MatrixXd(2, 2) << 1, 0, 1, 0).finished(), R = (MatrixXd(2, 2) << 1, 0, 0, 0).finished();
    CHECK(failure_of([&] { dare(A, B, I, R); }) == ControlFailure::not_positive_definite);
    // One that acts, however weakly (1e-12: its unit does not matter), and costs nothing is taken.
    CHECK_NOTHROW(dare(A, (MatrixXd(2, 2) << 1, 0, 1, 1e-12).finished(), I, R));
    // dlqr minimises a cost and asks for R > 0, as MATLAB's does.
    CHECK(failure_of([&] { dlqr(A, MatrixXd::Ones(2, 1), I, MatrixXd::Zero(1, 1)); }) == ControlFailure::not_positive_definite);
  }
}

TEST_CASE("care and dare: every refusal names its reason", "[control][riccati]") {
  const MatrixXd A = cart_A(), B = cart_B(), Q = MatrixXd::Identity(4, 4), R = MatrixXd::Ones(1, 1);
  CHECK(failure_of([&] { care(A, B, MatrixXd::Identity(3, 3), R); }) == ControlFailure::mis_sized);
  CHECK(failure_of([&] { care(A, B, Q, MatrixXd::Ones(2, 2)); }) == ControlFailure::mis_sized);
  CHECK(failure_of([&] { care(A, B, Q, R, MatrixXd::Ones(3, 1)); }) == ControlFailure::mis_sized);
  MatrixXd An = A;
  An(1, 2) = NAN;
  CHECK(failure_of([&] { care(An, B, Q, R); }) == ControlFailure::not_finite);
  MatrixXd Qa = Q;
  Qa(0, 1) = 1.0;
  CHECK(failure_of([&] { care(A, B, Qa, R); }) == ControlFailure::not_symmetric);
  CHECK(failure_of([&] { care(A, B, Q, MatrixXd::Zero(1, 1)); }) == ControlFailure::not_positive_definite);
  CHECK(failure_of([&] { care(A, B, Q, -R); }) == ControlFailure::not_positive_definite);
  // lqr and dlqr need a semidefinite cost; care and dare take these weights, and for the cart
  // their Hamiltonians have eigenvalues on the axis: no stabilising solution, said as such.
  CHECK(failure_of([&] { lqr(with_states(A, B), -Q, R); }) == ControlFailure::not_positive_semidefinite);
  CHECK(failure_of([&] { lqr(with_states(A, B), Q, R, MatrixXd::Constant(4, 1, 2.0)); }) == ControlFailure::not_positive_semidefinite);
  CHECK(failure_of([&] { dlqr(A, B, -Q, R); }) == ControlFailure::not_positive_semidefinite);
  CHECK(failure_of([&] { care(A, B, -Q, R); }) == ControlFailure::mode_on_boundary);
  CHECK(failure_of([&] { care(A, B, Q, R, MatrixXd::Constant(4, 1, 2.0)); }) == ControlFailure::mode_on_boundary);
  // An unstable mode the input cannot reach.
  const MatrixXd Au = (MatrixXd(2, 2) << 1, 0, 0, -1).finished(), Bu = (MatrixXd(2, 1) << 0, 1).finished();
  CHECK(failure_of([&] { care(Au, Bu, MatrixXd::Identity(2, 2), R); }) == ControlFailure::not_stabilizable);
  CHECK(failure_of([&] { dare(2 * Au, Bu, MatrixXd::Identity(2, 2), R); }) == ControlFailure::not_stabilizable);
  // An oscillator that Q does not see: its modes stay on the imaginary axis.
  const MatrixXd Ao = (MatrixXd(2, 2) << 0, 1, -1, 0).finished();
  CHECK(failure_of([&] { care(Ao, Bu, MatrixXd::Zero(2, 2), R); }) == ControlFailure::mode_on_boundary);
  // A rotation (|z| = 1) that Q does not see, discrete.
  CHECK(failure_of([&] { dare(Ao, Bu, MatrixXd::Zero(2, 2), R); }) == ControlFailure::mode_on_boundary);
  // But a stable unobserved mode is fine, and so is an observed oscillator.
  CHECK_NOTHROW(care(Ao, Bu, MatrixXd::Identity(2, 2), R));
  CHECK_NOTHROW(care(-MatrixXd::Identity(2, 2), Bu, MatrixXd::Zero(2, 2), R));
  // Found by fuzz_statespace: entries from 1e-310 to 1e258 and no input. LAPACK cannot reorder
  // the pencil's eigenvalues (dgges INFO = n + 3); that is a ControlError with its reason, not
  // a LAPACK failure.
  const MatrixXd Ax = (MatrixXd(3, 3) << 0, -3.0841e238, 3.9062499998849711e-311,  //
                       3.3633675607836841e258, 1.1699999999999831e-310, -1e-5,     //
                       -2.174537840505558e-272, 32.567, 0).finished();
  for (const bool discrete : {false, true}) {
    const auto solve = [&] {
      if (discrete) dare(Ax, MatrixXd::Zero(3, 1), MatrixXd::Identity(3, 3), R);
      else care(Ax, MatrixXd::Zero(3, 1), MatrixXd::Identity(3, 3), R);
    };
    const ControlFailure f = failure_of(solve);
    CHECK((f == ControlFailure::not_stabilizable || f == ControlFailure::no_stabilizing_solution));
  }
  // Found by fuzz_statespace: A = diag(0, -2^516) driven through 2^423 and 2^928. The balanced
  // pencil's entries span beyond double precision and QZ counted two infinite eigenvalues as its
  // stable ones: lqr returned a NaN residual and closed-loop eigenvalues of -Inf. Now refused.
  const MatrixXd Ab = (MatrixXd(2, 2) << 0, 0, 0, -0x1.6e97a52467095p+516).finished();
  const MatrixXd Bb = (MatrixXd(2, 3) << 0, 0, 0x1.6031ce54b4df8p+423, 0x1.441f6600abfedp+928, 0, 0).finished();
  try {
    const LqrResult r = lqr(with_states(Ab, Bb), MatrixXd::Identity(2, 2), MatrixXd::Identity(3, 3));
    CHECK(r.residual < 1e-10);  // (a solution, not the graph of a lost subspace)
    CHECK(r.closed_loop_eigenvalues.allFinite());
    CHECK(r.K.allFinite());
  } catch (const ControlError& e) {
    // Either refusal says why: the subspace is lost, or (with the time unit of the Riccati units,
    // 2026-12-25) the mode at 0, whose closed-loop eigenvalue is 1e-37 of |A| = 1.5e155, cannot be
    // told from one on the axis.
    CHECK((e.reason() == ControlFailure::no_stabilizing_solution || e.reason() == ControlFailure::mode_on_boundary));
  }
}

TEST_CASE("lyap, dlyap, sylvester: closed forms, residuals and singular equations", "[control][lyapunov]") {
  CHECK(lyap(MatrixXd::Constant(1, 1, -2.0), MatrixXd::Constant(1, 1, 3.0)).X(0, 0) == Approx(0.75).epsilon(1e-15));
  CHECK(dlyap(MatrixXd::Constant(1, 1, 0.5), MatrixXd::Constant(1, 1, 3.0)).X(0, 0) == Approx(4.0).epsilon(1e-15));
  Random rnd(11);
  for (int trial = 0; trial < 30; ++trial) {
    const Eigen::Index n = 1 + trial % 10;
    MatrixXd A = rnd.matrix(n, n);
    const double top = A.eigenvalues().real().maxCoeff();
    A -= (top + 0.5) * MatrixXd::Identity(n, n);  // stable
    const MatrixXd Q = rnd.spd(n);
    INFO("trial " << trial);
    const LyapunovSolution c = lyap(A, Q);
    CHECK(c.residual <= 1e-13);
    CHECK(Eigen::SelfAdjointEigenSolver<MatrixXd>(c.X).eigenvalues()(0) > 0.0);  // stable A, Q > 0
    // The Gramian integral: X = int exp(A t) Q exp(A' t) dt, checked on the discrete series:
    // dlyap(Ad, Qd) with Ad = A / rho inside the unit circle against sum Ad^k Q Ad'^k.
    const MatrixXd Ad = A / (1.5 * A.eigenvalues().cwiseAbs().maxCoeff());
    const LyapunovSolution d = dlyap(Ad, Q);
    CHECK(d.residual <= 1e-13);
    MatrixXd sum = Q, term = Q;
    for (int k = 0; k < 400; ++k) {
      term = Ad * term * Ad.transpose();
      sum += term;
    }
    CHECK(rel(d.X, sum) <= 1e-10);
    const MatrixXd B = rnd.matrix(n + 1, n + 1), C = rnd.matrix(n, n + 1);
    const MatrixEquationSolution s = sylvester(A, B + (B.eigenvalues().real().cwiseAbs().maxCoeff() + 1.0) * MatrixXd::Identity(n + 1, n + 1), C);
    CHECK(s.residual <= 1e-13);
  }
  // Singular: an eigenvalue at 0 (lambda + lambda = 0), on the unit circle for dlyap, shared by A and -B.
  const MatrixXd A0 = (MatrixXd(2, 2) << 0, 1, 0, -1).finished();
  CHECK(failure_of([&] { lyap(A0, MatrixXd::Identity(2, 2)); }) == ControlFailure::singular_equation);
  CHECK(failure_of([&] { dlyap(-A0 + MatrixXd::Identity(2, 2), MatrixXd::Identity(2, 2)); }) == ControlFailure::singular_equation);
  CHECK(failure_of([&] { sylvester(MatrixXd::Identity(2, 2), -MatrixXd::Identity(3, 3), MatrixXd::Ones(2, 3)); }) ==
        ControlFailure::singular_equation);
  CHECK(failure_of([&] { lyap(MatrixXd::Identity(2, 2), (MatrixXd(2, 2) << 1, 2, 3, 4).finished()); }) == ControlFailure::not_symmetric);
  CHECK(failure_of([&] { lyap(MatrixXd::Identity(2, 3), MatrixXd::Identity(2, 2)); }) == ControlFailure::mis_sized);
  // No states: empty solutions (Q's symmetry test took the largest entry of an empty matrix).
  CHECK(lyap(MatrixXd(0, 0), MatrixXd(0, 0)).X.size() == 0);
  CHECK(dlyap(MatrixXd(0, 0), MatrixXd(0, 0)).X.size() == 0);
  CHECK(sylvester(MatrixXd(0, 0), MatrixXd(0, 0), MatrixXd(0, 0)).X.size() == 0);
  CHECK(lyap_cholesky(MatrixXd(0, 0), MatrixXd(0, 1)).L.size() == 0);
  // Entries beyond 1e154, whose squares overflow: |A|_F was Inf, every eigenvalue sum fell below
  // eps |A|_F, and the equations were refused as singular.
  CHECK(lyap(MatrixXd::Constant(1, 1, -1e300), MatrixXd::Constant(1, 1, 1e300)).X(0, 0) == Approx(0.5).epsilon(1e-15));
  CHECK(sylvester(MatrixXd::Constant(1, 1, 1.0), MatrixXd::Constant(1, 1, 1e300), MatrixXd::Constant(1, 1, 1.0)).X(0, 0) ==
        Approx(1e-300).epsilon(1e-15));
  const MatrixEquationSolution big = sylvester(MatrixXd::Constant(1, 1, 1e-200), MatrixXd::Constant(1, 1, 1e200), MatrixXd::Constant(1, 1, 1.0));
  CHECK(big.X(0, 0) == Approx(1e-200).epsilon(1e-15));
  CHECK(std::isfinite(big.residual));
}

// The solution of a Lyapunov or Sylvester equation by Kronecker products (n^2 unknowns, full
// pivoting): the reference for small, well-conditioned equations.
static MatrixXd kronecker_solution(const MatrixXd& A, const MatrixXd& B, const MatrixXd& C, bool stein) {
  const Eigen::Index m = A.rows(), n = B.rows();
  MatrixXd K = MatrixXd::Zero(m * n, m * n);
  for (Eigen::Index j = 0; j < n; ++j)
    for (Eigen::Index i = 0; i < m; ++i) {
      const Eigen::Index r = i + j * m;
      if (stein) {  // A X B - X = C (B = A')
        K(r, r) -= 1.0;
        for (Eigen::Index k = 0; k < m; ++k)
          for (Eigen::Index l = 0; l < n; ++l) K(r, k + l * m) += A(i, k) * B(l, j);
      } else {  // A X + X B = C
        for (Eigen::Index k = 0; k < m; ++k) K(r, k + j * m) += A(i, k);
        for (Eigen::Index k = 0; k < n; ++k) K(r, i + k * m) += B(k, j);
      }
    }
  const Eigen::VectorXd x = K.fullPivLu().solve(Eigen::Map<const Eigen::VectorXd>(C.data(), m * n));
  return Eigen::Map<const MatrixXd>(x.data(), m, n);
}

TEST_CASE("dlyap: the residual of drake's 3 x 3 test within its bound (one step of refinement on the Schur form)", "[control][lyapunov]") {
  // drake's RealDiscreteLyapunovEquation Solve3by3Test3: A' X A - X + Q = 0 within 25 eps |Q|_F
  // in every entry. The complex Schur form's rounding left 8.2e-14 against the bound's 7.2e-14
  // (scipy: 1.1e-14; the exact X rounded to doubles: 3.6e-15).
  const MatrixXd A = (MatrixXd(3, 3) << 0.5, 1, -1, 1, 0, 0.5, 0, -0.5, 2).finished();
  const MatrixXd Q = (MatrixXd(3, 3) << 10, 2, 3, 2, 4, 1, 3, 1, 5).finished();
  const LyapunovSolution s = dlyap(A.transpose(), Q);
  const MatrixXd R = A.transpose() * s.X * A - s.X + Q;
  CHECK(R.cwiseAbs().maxCoeff() <= 25.0 * std::numeric_limits<double>::epsilon() * Q.norm());
  CHECK(s.X == s.X.transpose());
  Random rnd(23);
  for (int trial = 0; trial < 40; ++trial) {
    const Eigen::Index n = 1 + trial % 8;
    MatrixXd Ar = rnd.matrix(n, n);
    Ar *= 0.9 / Ar.eigenvalues().cwiseAbs().maxCoeff();  // stable, well away from lambda_i lambda_j = 1
    const MatrixXd G = rnd.matrix(n, n), Qr = G * G.transpose();
    const LyapunovSolution r = dlyap(Ar, Qr);
    INFO("trial " << trial);
    CHECK(r.residual <= 1e-14);
  }
}

TEST_CASE("lyap, dlyap, sylvester, lyap_cholesky: the states' and time units change neither the answer nor whether there is one",
          "[control][lyapunov][units]") {
  // Units 10^-5..10^5 (decimal, so the balancing's powers of 2 do not undo them exactly) made A's
  // entries 10^10 apart: dlyap refused 14 of 200 such well-posed equations (|lambda_i conj(lambda_j)
  // - 1| compared with eps |A|^2), lyap and sylvester refused some (dtrsyl's near-singularity test
  // against the largest entry of the Schur form), and the solutions lost up to 15 digits. And the
  // balancing that fixes this must not cost digits where it is not needed: a nearly triangular A
  // in good units, which balancing spreads.
  Random rnd(23);
  std::uniform_real_distribution<double> exponent(-5.0, 5.0);
  for (int trial = 0; trial < 60; ++trial) {
    const Eigen::Index n = 1 + trial % 6, m = 1 + trial % 4;
    const bool triangular = trial % 3 == 2;
    MatrixXd A0 = rnd.matrix(n, n);
    if (triangular) A0 = MatrixXd(A0.triangularView<Eigen::Upper>()) + 1e-6 * rnd.matrix(n, n);
    A0 -= (A0.eigenvalues().real().maxCoeff() + 0.3) * MatrixXd::Identity(n, n);  // stable
    const MatrixXd Ad0 = A0 / (1.2 * A0.eigenvalues().cwiseAbs().maxCoeff());     // inside the unit circle
    const MatrixXd Q0 = rnd.spd(n), G0 = rnd.matrix(n, m);
    MatrixXd B0 = rnd.matrix(m, m);
    B0 += (B0.eigenvalues().real().cwiseAbs().maxCoeff() + 0.5) * MatrixXd::Identity(m, m);  // A and -B apart
    const MatrixXd C0 = rnd.matrix(n, m);
    Eigen::VectorXd t(n), s(m);  // the units: x = T x0, and for Sylvester's columns S
    for (Eigen::Index i = 0; i < n; ++i) t(i) = triangular ? 1.0 : std::pow(10.0, exponent(rnd.gen));
    for (Eigen::Index i = 0; i < m; ++i) s(i) = triangular ? 1.0 : std::pow(10.0, exponent(rnd.gen));
    const auto T = t.asDiagonal();
    const auto Ti = t.cwiseInverse().asDiagonal();
    const auto S = s.asDiagonal();
    const auto Si = s.cwiseInverse().asDiagonal();
    INFO("trial " << trial << ", n = " << n << (triangular ? ", nearly triangular" : ", badly scaled units"));
    // Each answer, back in the reference units, against the Kronecker solution there.
    const MatrixXd X0 = kronecker_solution(A0, A0.transpose(), -Q0, false);
    CHECK(rel(Ti * lyap(T * A0 * Ti, T * Q0 * T).X * Ti, X0) <= 1e-11);
    const MatrixXd Xd0 = kronecker_solution(Ad0, Ad0.transpose(), -Q0, true);
    CHECK(rel(Ti * dlyap(T * Ad0 * Ti, T * Q0 * T).X * Ti, Xd0) <= 1e-11);
    const MatrixXd Y0 = kronecker_solution(A0, B0, C0, false);
    CHECK(rel(Ti * sylvester(T * A0 * Ti, Si * B0 * S, T * C0 * S).X * Si, Y0) <= 1e-11);
    const MatrixXd L = Ti * lyap_cholesky(T * A0 * Ti, T * G0).L;
    CHECK(rel(L * L.transpose(), kronecker_solution(A0, A0.transpose(), -G0 * G0.transpose(), false)) <= 1e-11);
    // And in another time unit: A and Q (A, B and C) times tau leave X as it is.
    const double tau = std::pow(10.0, 0.8 * exponent(rnd.gen));
    CHECK(rel(Ti * lyap(tau * (T * A0 * Ti), tau * (T * Q0 * T)).X * Ti, X0) <= 1e-11);
    CHECK(rel(Ti * sylvester(tau * (T * A0 * Ti), tau * (Si * B0 * S), tau * (T * C0 * S)).X * Si, Y0) <= 1e-11);
  }
}

TEST_CASE("lyap_cholesky: Hammarling's factor is the Cholesky factor of lyap's solution", "[control][lyapunov]") {
  // Scalar: 2 a x + b^2 = 0, x = b^2 / (-2 a), L = |b| / sqrt(-2 a).
  CHECK(lyap_cholesky(MatrixXd::Constant(1, 1, -2.0), MatrixXd::Constant(1, 1, 3.0)).L(0, 0) == Approx(1.5).epsilon(1e-15));
  Random rnd(17);
  for (int trial = 0; trial < 30; ++trial) {
    const Eigen::Index n = 1 + trial % 9, m = 1 + trial % 3;
    MatrixXd A = rnd.matrix(n, n);
    A -= (A.eigenvalues().real().maxCoeff() + 0.3) * MatrixXd::Identity(n, n);
    const MatrixXd B = rnd.matrix(n, m);
    INFO("trial " << trial);
    const LyapunovFactor f = lyap_cholesky(A, B);
    CHECK(f.residual <= 1e-12);
    CHECK(f.L.isLowerTriangular(1e-12 * f.L.norm()));
    for (Eigen::Index i = 0; i < n; ++i) CHECK(f.L(i, i) >= -1e-14 * f.L.norm());
    const LyapunovSolution x = lyap(A, B * B.transpose());
    CHECK(rel(f.L * f.L.transpose(), x.X) <= 1e-10);
  }
  // A Gramian of a nearly uncontrollable pair: the factor keeps its tiny singular value.
  const MatrixXd A = (MatrixXd(2, 2) << -1, 0, 0, -2).finished();
  const MatrixXd B = (MatrixXd(2, 1) << 1, 1e-9).finished();
  const LyapunovFactor f = lyap_cholesky(A, B);
  // X = [1/2, e/3; e/3, e^2/4]: L22 = e sqrt(1/4 - 2/9) = e/6, below the rounding of X11.
  CHECK(std::abs(f.L(1, 1)) == Approx(1e-9 / 6).epsilon(1e-6));
  CHECK(failure_of([&] { lyap_cholesky(-A, B); }) == ControlFailure::not_stable);
}

TEST_CASE("lyap_cholesky: a long, spread spectrum (A = -diag(1, ..., 400)) against X = B B' / (i + j)", "[control][lyapunov]") {
  // The rows of Q' B shrink through the recursion (by (lambda_i - tau) / (lambda_i + tau) per step)
  // to below 1e-154, where |beta| from its squares underflowed: the factor came out 1.4e-2 off
  // entries of 0.5, returned as a success (MatrixEquations.jl's FOM benchmark, n = 408: 27 %).
  const Eigen::Index n = 400;
  for (const bool reversed : {false, true}) {
    for (const Eigen::Index m : {1, 2}) {
      MatrixXd A = MatrixXd::Zero(n, n), B(n, m);
      for (Eigen::Index i = 0; i < n; ++i) {
        const Eigen::Index k = reversed ? n - 1 - i : i;  // the state's eigenvalue is -(k + 1)
        A(i, i) = -static_cast<double>(k + 1);
        B(i, 0) = 1.0;
        if (m == 2) B(i, 1) = k % 2 ? -0.5 : 0.5;
      }
      MatrixXd X(n, n);
      for (Eigen::Index i = 0; i < n; ++i)
        for (Eigen::Index j = 0; j < n; ++j) X(i, j) = B.row(i).dot(B.row(j)) / (-A(i, i) - A(j, j));
      INFO("reversed " << reversed << ", " << m << " inputs");
      const LyapunovFactor f = lyap_cholesky(A, B);
      CHECK((f.L * f.L.transpose() - X).cwiseAbs().maxCoeff() <= 1e-13);
      CHECK(f.residual <= 1e-14);
    }
  }
  // A lightly damped pair beside -diag(1, ..., 20), B = ones: X has condition 1e21, and the
  // factor taken from the QR of the complex (Q U)^H, its rows' phases removed, was 3e-6 off lyap's
  // X (50 % with the pair first), as a success; so was MatrixEquations.jl's FOM benchmark
  // (n = 408, 27 %; four such pairs, then -diag(1, ..., 400)).
  for (const bool pair_first : {false, true}) {
    const Eigen::Index m = 22, o = pair_first ? 0 : 20, d0 = pair_first ? 2 : 0;
    MatrixXd A = MatrixXd::Zero(m, m);
    for (Eigen::Index i = 0; i < 20; ++i) A(d0 + i, d0 + i) = -static_cast<double>(i + 1);
    A.block(o, o, 2, 2) << -0.01, -200, 200, 0.001;
    const MatrixXd B = MatrixXd::Ones(m, 1);
    INFO("pair first " << pair_first);
    const LyapunovFactor f = lyap_cholesky(A, B);
    const LyapunovSolution x = lyap(A, B * B.transpose());
    CHECK(rel(f.L * f.L.transpose(), x.X) <= 1e-10);  // |X| = 111 (1 / 0.009), condition 7e2 for lyap
    CHECK(f.residual <= 1e-14);
    CHECK(f.L.isLowerTriangular(0.0));
    CHECK((f.L.diagonal().array() >= 0.0).all());
  }
}

TEST_CASE("lqe and dlqe: the duals of lqr and dlqr", "[control][kalman]") {
  Random rnd(5);
  for (int trial = 0; trial < 10; ++trial) {
    const Eigen::Index n = 2 + trial % 5, p = 1 + trial % 2, w = 1 + trial % 3;
    const MatrixXd A = rnd.matrix(n, n), C = rnd.matrix(p, n), G = rnd.matrix(n, w);
    const MatrixXd Qn = rnd.spd(w), Rn = rnd.spd(p);
    const StateSpace sys(A, MatrixXd::Zero(n, 1), C, MatrixXd::Zero(p, 1));
    INFO("trial " << trial);
    const EstimatorResult e = lqe(sys, G, Qn, Rn);
    const LqrResult d = lqr(StateSpace(A.transpose(), C.transpose(), MatrixXd::Zero(0, n), MatrixXd::Zero(0, p)),
                            G * Qn * G.transpose(), Rn);
    CHECK(rel(e.L, d.K.transpose()) <= 1e-10);
    CHECK(rel(e.L, (e.P * C.transpose()) * Rn.inverse()) <= 1e-9);
    CHECK(stable(e.estimator_eigenvalues));
    const MatrixXd Ad = A / (A.eigenvalues().cwiseAbs().maxCoeff() * 0.8);
    const EstimatorResult k = dlqe(Ad, C, G, Qn, Rn);
    CHECK(rel(k.L, Ad * k.P * C.transpose() * (C * k.P * C.transpose() + Rn).inverse()) <= 1e-9);
    for (const cd& z : k.estimator_eigenvalues) CHECK(std::abs(z) < 1.0);
  }
  // Scalar discrete filter: x+ = a x + w, y = x + v: P = a^2 P - a^2 P^2 / (P + r) + q.
  const double a = 0.9, q = 2.0, r = 0.5;
  const EstimatorResult s = dlqe(MatrixXd::Constant(1, 1, a), MatrixXd::Ones(1, 1), MatrixXd(), MatrixXd::Constant(1, 1, q),
                                 MatrixXd::Constant(1, 1, r));
  const double P = s.P(0, 0);
  CHECK(a * a * P - a * a * P * P / (P + r) + q == Approx(P).epsilon(1e-14));
  // Not detectable: an unstable mode the output does not see.
  const StateSpace hidden((MatrixXd(2, 2) << 1, 0, 0, -1).finished(), MatrixXd::Zero(2, 1), (MatrixXd(1, 2) << 0, 1).finished(),
                          MatrixXd::Zero(1, 1));
  try {
    lqe(hidden, MatrixXd(), MatrixXd::Identity(2, 2), MatrixXd::Ones(1, 1));
    FAIL("no error");
  } catch (const ControlError& e) {
    CHECK(e.reason() == ControlFailure::not_stabilizable);
    CHECK(std::string(e.what()).find("(C, A) is not detectable") != std::string::npos);
    CHECK(std::string(e.what()).rfind("lqe:", 0) == 0);
  }
  CHECK(failure_of([&] { lqe(hidden, MatrixXd(), MatrixXd::Identity(2, 2), -MatrixXd::Ones(1, 1)); }) ==
        ControlFailure::not_positive_definite);
}

TEST_CASE("place: the cart pendulum agrees with python-control and Octave", "[control][place]") {
  const PlacementResult p = place(with_states(cart_A(), cart_B()), {-2.0, -3.0, {-1.0, 2.0}, {-1.0, -2.0}});
  const Eigen::RowVectorXd ref = (Eigen::RowVectorXd(4) << -1.2135333236250825, -1.5966910991375955, -48.111933323625216,
                                  -8.4966910991376245).finished();
  CHECK(rel(p.K, ref) <= 1e-12);
  CHECK(p.max_error <= 1e-12);
  CHECK(p.iterations == 0);
}

TEST_CASE("place: single- and multi-input, complex pairs, repeated poles, within the conditioning", "[control][place]") {
  Random rnd(99);
  int placed = 0;
  for (int trial = 0; trial < 80; ++trial) {
    const Eigen::Index n = 1 + trial % 8, m = 1 + trial % 3;
    const MatrixXd A = rnd.matrix(n, n), B = rnd.matrix(n, m);
    std::vector<cd> poles;
    std::uniform_real_distribution<double> u(0.2, 3.0);
    while (static_cast<Eigen::Index>(poles.size()) < n) {
      const Eigen::Index left = n - static_cast<Eigen::Index>(poles.size());
      if (left >= 2 && trial % 2) {
        const cd z(-u(rnd.gen), u(rnd.gen));
        poles.push_back(z);
        poles.push_back(std::conj(z));
      } else if (m >= 2 && left >= 2 && trial % 3 == 0) {
        const double z = -u(rnd.gen);  // a double pole: m >= 2 allows it
        poles.push_back(z);
        poles.push_back(z);
      } else {
        poles.push_back(-u(rnd.gen));
      }
    }
    INFO("trial " << trial << " n = " << n << " m = " << m);
    const PlacementResult p = place(with_states(A, B), poles);
    const double tol = 1e3 * static_cast<double>(n) * 2.2e-16 * p.eigenvector_condition * (A.norm() + (B * p.K).norm());
    CHECK(p.max_error <= tol);
    CHECK(p.eigenvector_condition >= 1.0);
    // Real K, and the eigenvalues of A - B K are the poles.
    const Eigen::VectorXcd ev = MatrixXd(A - B * p.K).eigenvalues();
    for (const cd& z : poles) CHECK((ev.array() - z).abs().minCoeff() <= std::sqrt(tol) + tol);  // repeated poles split as sqrt
    ++placed;
  }
  CHECK(placed == 80);
}

TEST_CASE("place: as many independent inputs as states, with conjugate pairs", "[control][place]") {
  // With B of full row rank every eigenvector is allowed (A - B K is any matrix), and the robust
  // method must keep a pair's vectors x and conj(x) apart: it used to take the normal of the
  // others for x, which can be real, and refused 3 x 3 problems with a pair and a real pole
  // ("the closed-loop eigenvectors are linearly dependent"). The best choice is orthonormal.
  Random rnd(41);
  std::uniform_real_distribution<double> u(0.2, 3.0);
  for (int trial = 0; trial < 40; ++trial) {
    const Eigen::Index n = 2 + trial % 4;
    const MatrixXd A = rnd.matrix(n, n);
    const MatrixXd B = trial % 2 ? rnd.matrix(n, n) : MatrixXd(MatrixXd::Identity(n, n));
    std::vector<cd> poles;
    while (static_cast<Eigen::Index>(poles.size()) < n) {
      if (n - static_cast<Eigen::Index>(poles.size()) >= 2 && (poles.empty() || trial % 3)) {
        const cd z(-u(rnd.gen), u(rnd.gen));
        poles.push_back(z);
        poles.push_back(std::conj(z));
      } else {
        poles.push_back(-u(rnd.gen));
      }
    }
    INFO("trial " << trial << " n = " << n);
    const PlacementResult p = place(with_states(A, B), poles);
    CHECK(p.max_error <= 1e-12 * (A.norm() + (B * p.K).norm()));
    if (trial % 2 == 0) CHECK(p.eigenvector_condition <= 1.0 + 1e-9);  // B = I: orthonormal eigenvectors
    CHECK(p.eigenvector_condition <= 1e3);
  }
}

TEST_CASE("place: one input gives Ackermann's gain (an identity between two methods)", "[control][place]") {
  // K = e_n' C^-1 p(A), C = [B AB ... A^(n-1) B], p the monic polynomial with the poles as roots:
  // exact in exact arithmetic; compared where C is well conditioned.
  Random rnd(17);
  int compared = 0;
  for (int trial = 0; trial < 60; ++trial) {
    const Eigen::Index n = 1 + trial % 5;
    const MatrixXd A = rnd.matrix(n, n), B = rnd.matrix(n, 1);
    MatrixXd C(n, n);
    C.col(0) = B;
    for (Eigen::Index k = 1; k < n; ++k) C.col(k) = A * C.col(k - 1);
    const Eigen::JacobiSVD<MatrixXd> svd(C);
    if (svd.singularValues()(n - 1) < 1e-3 * svd.singularValues()(0)) continue;
    std::vector<cd> poles;
    for (Eigen::Index k = 0; k + 1 < n; k += 2) {
      const double d = static_cast<double>(k);
      poles.insert(poles.end(), {cd(-1.0 - 0.5 * d, 1.0 + d), cd(-1.0 - 0.5 * d, -1.0 - d)});
    }
    if (poles.size() < static_cast<std::size_t>(n)) poles.push_back(-0.7);
    MatrixXd pA = MatrixXd::Identity(n, n);
    for (const cd& z : poles) {
      if (z.imag() < 0) continue;
      if (z.imag() == 0) pA = pA * (A - z.real() * MatrixXd::Identity(n, n));
      else pA = pA * (A * A - 2 * z.real() * A + std::norm(z) * MatrixXd::Identity(n, n));
    }
    const Eigen::RowVectorXd ack = C.transpose().partialPivLu().solve(Eigen::VectorXd::Unit(n, n - 1)).transpose() * pA;
    const PlacementResult p = place(with_states(A, B), poles);
    INFO("trial " << trial << " n = " << n);
    CHECK(rel(p.K, ack) <= 1e-9 * p.eigenvector_condition);
    CHECK(p.iterations == 0);
    ++compared;
  }
  CHECK(compared >= 40);
}

TEST_CASE("place: the robust method conditions the eigenvectors better than the first choice", "[control][place]") {
  // Several inputs leave freedom in the eigenvectors; KNV uses it: the conditioning it reports is
  // at most that of an arbitrary choice (a single-input-like gain through the first input).
  Random rnd(3);
  for (int trial = 0; trial < 10; ++trial) {
    const MatrixXd A = rnd.matrix(5, 5), B = rnd.matrix(5, 2);
    const std::vector<cd> poles{-1.0, -2.0, -3.0, {-1.0, 1.0}, {-1.0, -1.0}};
    const PlacementResult multi = place(with_states(A, B), poles);
    const PlacementResult single = place(with_states(A, MatrixXd(B.col(0))), poles);
    CHECK(multi.eigenvector_condition <= single.eigenvector_condition * 1.0000001);
    CHECK(multi.iterations >= 1);
  }
}

TEST_CASE("place: one input, repeated poles (a Jordan block): the unique gain", "[control][place]") {
  // python-control's test suite (place_varga): A = [1 -2; 3 -4], B = [5; 7], poles -2, -2 gives
  // K = [3, -2]; A = diag(1, 0.5) with 0.5 twice gives K = [0.1, 0].
  const PlacementResult a = place(with_states((MatrixXd(2, 2) << 1, -2, 3, -4).finished(), (MatrixXd(2, 1) << 5, 7).finished()),
                                  {-2.0, -2.0});
  CHECK(a.K(0, 0) == Approx(3.0).epsilon(1e-13));
  CHECK(a.K(0, 1) == Approx(-2.0).epsilon(1e-13));
  const PlacementResult b = place(with_states((MatrixXd(2, 2) << 1, 0, 0, 0.5).finished(), (MatrixXd(2, 1) << 5, 7).finished()),
                                  {0.5, 0.5});
  CHECK(b.K(0, 0) == Approx(0.1).epsilon(1e-13));
  CHECK(std::abs(b.K(0, 1)) <= 1e-15);
  // The cart: the characteristic polynomial of A - B K is prod (s - p_i), checked through its
  // coefficients (the eigenvalues of a Jordan block split by eps^(1/k)), for a double, a triple
  // and a quadruple pole, a repeated pair, and in other units (the same K after the change).
  const MatrixXd A = cart_A(), B = cart_B();
  const std::vector<std::vector<cd>> sets = {{-1.0, -1.0, -2.0, -3.0},
                                             {-2.0, -2.0, -2.0, -5.0},
                                             {-3.0, -3.0, -3.0, -3.0},
                                             {cd(-2, 1), cd(-2, -1), cd(-2, 1), cd(-2, -1)}};
  const Eigen::Vector4d t(1e-4, 1e3, 1e-2, 10.0);
  for (const auto& poles : sets) {
    const PlacementResult p = place(with_states(A, B), poles);
    // det(sI - (A - B K)) against prod (s - p_i) at a few s: relative to prod (|s| + |p_i|).
    for (const cd s : {cd(0.0, 0.0), cd(1.0, 0.0), cd(-0.5, 2.0), cd(3.0, -1.0)}) {
      const cd det = (s * Eigen::MatrixXcd::Identity(4, 4) - (A - B * p.K).cast<cd>()).determinant();
      cd want = 1.0;
      double size = 1.0;
      for (const cd& z : poles) want *= s - z, size *= std::abs(s) + std::abs(z);
      CHECK(std::abs(det - want) <= 1e-10 * size * (1.0 + (B * p.K).norm()));
    }
    CHECK(std::isfinite(p.eigenvector_condition));
    const PlacementResult q = place(with_states(t.cwiseInverse().asDiagonal() * A * t.asDiagonal(), t.cwiseInverse().asDiagonal() * B * 100.0), poles);
    const MatrixXd back = q.K * t.cwiseInverse().asDiagonal() * 100.0;  // K in the original units
    CHECK((back - p.K).norm() <= 1e-9 * p.K.norm());
  }
}

TEST_CASE("place: several inputs in one direction (rank B = 1) and a repeated pole: the one input's unique gain", "[control][place]") {
  // ControlSystems.jl's test ("Rank deficient multi-input B"): refused as multiplicity_above_rank
  // until 2026-12-24. B K = b k for the one direction b, so the closed loop is that of the
  // single-input placement, with the least-norm split of k between the inputs.
  const MatrixXd A = (MatrixXd(2, 2) << 0, 1, -4, -1.2).finished(), B = (MatrixXd(2, 2) << 0, 0, 4, 4).finished();
  const PlacementResult p = place(with_states(A, B), {-2.0, -2.0});
  CHECK(rel(p.K, (MatrixXd(2, 2) << 0, 0.35, 0, 0.35).finished()) <= 1e-13);
  const PlacementResult one = place(with_states(A, (MatrixXd(2, 1) << 0, 8).finished()), {-2.0, -2.0});
  CHECK(rel(B * p.K, (MatrixXd(2, 1) << 0, 8).finished() * one.K) <= 1e-13);
  // The cart with three inputs along its force, in other units of the states and the inputs:
  // det(sI - (A - B K)) = prod (s - p_i) (through its values: a Jordan block's eigenvalues split
  // by eps^(1/k)), and the closed loop carried over. The split of B K between the inputs is not
  // unique: it is the least-norm one in the balanced units, so that input units in powers of 2
  // (which the balancing takes back exactly) carry K over, K' = S^-1 K T; others move the split
  // but not B K.
  const MatrixXd Bc = cart_B() * (MatrixXd(1, 3) << 1.0, -2.0, 0.5).finished();
  const Eigen::Vector4d t(1e-4, 1e3, 1e-2, 10.0);
  const Eigen::Vector3d u(1024.0, 1.0, 0x1p-17), v(1e3, 1.0, 1e-5);
  for (const std::vector<cd>& poles : std::vector<std::vector<cd>>{{-2.0, -2.0, -2.0, -5.0}, {cd(-2, 1), cd(-2, -1), cd(-2, 1), cd(-2, -1)}}) {
    const PlacementResult q = place(with_states(cart_A(), Bc), poles);
    for (const cd s : {cd(0.0, 0.0), cd(1.0, 0.0), cd(-0.5, 2.0)}) {
      const cd det = (s * Eigen::MatrixXcd::Identity(4, 4) - (cart_A() - Bc * q.K).cast<cd>()).determinant();
      cd want = 1.0;
      double size = 1.0;
      for (const cd& z : poles) want *= s - z, size *= std::abs(s) + std::abs(z);
      CHECK(std::abs(det - want) <= 1e-10 * size * (1.0 + (Bc * q.K).norm()));
    }
    const PlacementResult w = place(with_states(t.cwiseInverse().asDiagonal() * cart_A() * t.asDiagonal(),
                                                t.cwiseInverse().asDiagonal() * Bc * u.asDiagonal()),
                                    poles);
    CHECK(rel(u.asDiagonal() * w.K * t.cwiseInverse().asDiagonal(), q.K) <= 1e-9);
    const PlacementResult x = place(with_states(t.cwiseInverse().asDiagonal() * cart_A() * t.asDiagonal(),
                                                t.cwiseInverse().asDiagonal() * Bc * v.asDiagonal()),
                                    poles);
    CHECK(rel(Bc * v.asDiagonal() * x.K * t.cwiseInverse().asDiagonal(), Bc * q.K) <= 1e-9);
  }
}

TEST_CASE("place: refusals", "[control][place]") {
  const StateSpace cart = with_states(cart_A(), cart_B());
  CHECK(failure_of([&] { place(cart, {-1.0, -2.0, -3.0}); }) == ControlFailure::mis_sized);
  CHECK(failure_of([&] { place(cart, {-1.0, -2.0, {-1.0, 2.0}, {-1.0, -3.0}}); }) == ControlFailure::invalid_poles);
  CHECK(failure_of([&] { place(cart, {-1.0, -2.0, NAN, -3.0}); }) == ControlFailure::invalid_poles);
  // Inputs in two directions (rank B = 2) and a pole three times: no third eigenvector. (With
  // inputs in one direction the one input's Jordan block places it: the test above.)
  MatrixXd B3 = MatrixXd::Zero(4, 3);
  B3.col(0) = cart_B();
  B3.col(1) = Eigen::Vector4d(1, 0, 0, 0);
  B3.col(2) = B3.col(0) + B3.col(1);
  CHECK(failure_of([&] { place(with_states(cart_A(), B3), {-1.0, -1.0, -1.0, -2.0}); }) == ControlFailure::multiplicity_above_rank);
  // An uncontrollable mode at -1: it must be among the poles, and then it stays.
  const MatrixXd A = (MatrixXd(2, 2) << -1, 0, 0, 2).finished(), B = (MatrixXd(2, 1) << 0, 1).finished();
  CHECK(failure_of([&] { place(with_states(A, B), {-3.0, -4.0}); }) == ControlFailure::uncontrollable_mode);
  const PlacementResult p = place(with_states(A, B), {-1.0, -4.0});
  CHECK(p.max_error <= 1e-12);
  CHECK(p.K(0, 1) == Approx(6.0).epsilon(1e-13));
  CHECK(std::abs(p.K(0, 0)) <= 1e-13);
}

TEST_CASE("place: a gain that misses the poles by more than a tenth of the problem's scale is refused, whatever |B K| is", "[control][place]") {
  // The inputs barely reach the mode at 3 (B is 1e-8 along its left eigenvector e3), so the unique
  // gain is about 8e9, and the rounding of A - B K alone moves the closed-loop poles by tens. The
  // acceptance bound of the rounding (1e3 n eps kappa(X) (|A| + |B K|)) grows with |B K| and let
  // such a gain through: 61 off the poles -1, -2, -3, returned as a success.
  const MatrixXd A = (MatrixXd(3, 3) << 1, 1, 0, 0, 2, 1, 0, 0, 3).finished();
  const std::vector<std::complex<double>> poles{-1.0, -2.0, -3.0};
  for (const double d : {1e-8, 1e-9}) {
    const StateSpace sys = with_states(A, (MatrixXd(3, 1) << 1, 1, -d).finished());
    try {
      const PlacementResult p = place(sys, poles);
      FAIL_CHECK("placed with max_error " << p.max_error << " and |K| = " << p.K.norm());
    } catch (const ControlError& e) {
      CHECK(e.reason() == ControlFailure::placement_failed);
      CHECK_THAT(std::string(e.what()), Catch::Contains("more than a tenth of the problem's scale"));
    }
  }
  // Reached well enough, the same model is placed, within the tenth.
  const PlacementResult p = place(with_states(A, (MatrixXd(3, 1) << 1, 1, -1e-4).finished()), poles);
  CHECK(p.max_error <= 1e-3);
}

TEST_CASE("place: a mode the inputs cannot move, requested, stays where it is and the others are placed (scipy's place_poles gives the same)", "[control][place]") {
  // Placed on the whole pair, the robust method's eigenvectors came out dependent: these were
  // refused (placement_failed), and the 3-state one was given K = [-2 -1.8e16 -1.8e16], which
  // missed the poles by 4 and was returned as a success.
  struct Case {
    MatrixXd A, B;
    std::vector<std::complex<double>> poles;
    MatrixXd K;  // the gain that vanishes on the modes that stay (their columns of K are free); empty: not unique
  };
  const MatrixXd e1 = (MatrixXd(2, 1) << 1, 0).finished();
  const std::vector<Case> cases{
      {(MatrixXd(2, 2) << 1, 0, 0, 2).finished(), e1, {2.0, -1.0}, (MatrixXd(1, 2) << 2, 0).finished()},
      {(MatrixXd(2, 2) << 1, 0, 0, 2).finished(), e1, {-1.0, 2.0}, (MatrixXd(1, 2) << 2, 0).finished()},
      {(MatrixXd(2, 2) << 1, 1, 0, 2).finished(), e1, {2.0, -1.0}, (MatrixXd(1, 2) << 2, 0).finished()},  // (scipy: [2 1])
      {(MatrixXd(3, 3) << 1, 0, 0, 0, 2, 0, 0, 1, 3).finished(), (MatrixXd(3, 1) << 1, 0, 0).finished(), {2.0, 3.0, -1.0},
       (MatrixXd(1, 3) << 2, 0, 0).finished()},
      {(MatrixXd(3, 3) << 0, 1, 0, -2, -3, 0, 0, 0, -5).finished(), (MatrixXd(3, 1) << 0, 1, 0).finished(),
       {-5.0, {-1.0, 1.0}, {-1.0, -1.0}}, (MatrixXd(1, 3) << 0, -1, 0).finished()},
      {VectorXd((VectorXd(4) << 1, 2, 3, 4).finished()).asDiagonal(), (MatrixXd(4, 2) << 1, 0, 0, 1, 0, 0, 0, 0).finished(),
       {3.0, 4.0, -1.0, -2.0}, MatrixXd()},  // two inputs on two states: K1 = diag(2, 4) or 3 I
  };
  for (const Case& c : cases) {
    const PlacementResult p = place(with_states(c.A, c.B), c.poles);
    if (c.K.size() > 0) CHECK(rel(p.K, c.K) <= 1e-12);
    CHECK(p.max_error <= 1e-12);
    const Eigen::VectorXcd cl = Eigen::EigenSolver<MatrixXd>(c.A - c.B * p.K).eigenvalues();
    for (const auto& want : c.poles) CHECK((cl.array() - want).abs().minCoeff() <= 1e-12);
  }
}
