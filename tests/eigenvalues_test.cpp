#include "plantkit/eigenvalues.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>
#include <random>
#include <vector>

#include <Eigen/QR>
#include <catch2/catch.hpp>

#include "test_utils.hpp"

#define lapack_complex_float std::complex<float>
#define lapack_complex_double std::complex<double>
#include <lapacke.h>

using namespace plantkit;
using plantkit::test::Random;
using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXcd;
using cd = std::complex<double>;

// Random matrices and bases come from test_utils.hpp.
namespace {

MatrixXd block_diag(const MatrixXd& X, const MatrixXd& Y) {
  MatrixXd M = MatrixXd::Zero(X.rows() + Y.rows(), X.cols() + Y.cols());
  M.topLeftCorner(X.rows(), X.cols()) = X;
  M.bottomRightCorner(Y.rows(), Y.cols()) = Y;
  return M;
}

// The real Jordan block of a +- bi (b = 0: J_m(a), m x m; b != 0: 2m x 2m, [a b; -b a] blocks).
MatrixXd jordan(double a, double b, int m) {
  const Index k = b == 0.0 ? 1 : 2, n = k * m;
  MatrixXd J = MatrixXd::Zero(n, n);
  for (Index i = 0; i < n; i += k) {
    J(i, i) = a;
    if (k == 2) J.block<2, 2>(i, i) << a, b, -b, a;
    if (i + k < n) J.block(i, i + k, k, k).setIdentity();
  }
  return J;
}

MatrixXd rotated(Random& rng, const MatrixXd& M) {
  const MatrixXd Q = plantkit::test::random_orthogonal(rng, M.rows());
  return Q * M * Q.transpose();
}

bool before(cd a, cd b) { return a.real() != b.real() ? a.real() > b.real() : a.imag() < b.imag(); }

// What every spectrum promises: sorted values, each the value of its cluster with its
// uncertainty, nonnegative finite uncertainties, multiplicities adding up to n.
void check_consistent(const Spectrum& sp, Index n) {
  INFO("values " << sp.values.transpose() << "\nuncertainty " << sp.uncertainty.transpose());
  REQUIRE(sp.values.size() == n);
  REQUIRE(sp.uncertainty.size() == n);
  for (Index i = 0; i + 1 < n; ++i) CHECK_FALSE(before(sp.values(i + 1), sp.values(i)));
  for (Index i = 0; i < n; ++i) CHECK((std::isfinite(sp.uncertainty(i)) && sp.uncertainty(i) >= 0.0));
  int total = 0;
  Index next = 0;
  for (std::size_t k = 0; k < sp.clusters.size(); ++k) {
    const EigenvalueCluster& c = sp.clusters[k];
    if (k > 0) CHECK(before(sp.clusters[k - 1].value, c.value));
    CHECK(c.multiplicity >= 1);
    CHECK(c.uncertainty >= 0.0);
    CHECK(c.radius >= 0.0);
    // A part within the cluster's uncertainty of 0 is exactly 0. (Whether the exact part is 0 is
    // not decidable: the rounding of Q J Q^T may move the mean of a rotated J_2(0) by 1.7e-16.)
    CHECK((c.value.real() == 0.0 || std::abs(c.value.real()) > c.uncertainty));
    CHECK((c.value.imag() == 0.0 || std::abs(c.value.imag()) > c.uncertainty));
    total += c.multiplicity;
    for (int j = 0; j < c.multiplicity && next < n; ++j, ++next) {
      CHECK(sp.values(next) == c.value);
      CHECK(sp.uncertainty(next) == c.uncertainty);
    }
  }
  CHECK(total == n);
}

// The clusters of A, checked for consistency.
std::vector<EigenvalueCluster> clusters_of(const MatrixXd& A) {
  const Spectrum sp = spectrum(A);
  check_consistent(sp, A.rows());
  return sp.clusters;
}

}  // namespace

TEST_CASE("eigenvalues: the 1x1 diagonal blocks of a permuted block-triangular matrix are its eigenvalues, exactly", "[eigenvalues]") {
  Random rng(101);
  for (Index n = 2; n <= 9; ++n) {
    // U upper triangular but for a 2x2 block [a b; -c a] at (k, k): a P U P^T whose 1x1 blocks
    // the permutation hides.
    MatrixXd U = plantkit::test::random_matrix(rng, n, n).triangularView<Eigen::Upper>();
    const Index k = n / 2 - 1;
    U(k + 1, k + 1) = U(k, k);
    U(k + 1, k) = -0.5 - rng.uniform(0, 1);
    U(k, k + 1) = 0.5 + rng.uniform(0, 1);
    Eigen::PermutationMatrix<Eigen::Dynamic> P(n);
    P.setIdentity();
    std::shuffle(P.indices().data(), P.indices().data() + n, std::mt19937(static_cast<unsigned>(n)));
    const MatrixXd A = P * U * P.transpose();
    const Spectrum sp = spectrum(A);
    check_consistent(sp, n);
    const double w = std::sqrt(-U(k, k + 1) * U(k + 1, k));
    for (Index i = 0; i < n; ++i) {
      INFO("n = " << n << ", diagonal entry " << i << " = " << U(i, i) << "\nA =\n" << A << "\nvalues " << sp.values.transpose());
      if (i == k || i == k + 1) {  // the pair from the 2x2 block: to rounding
        const cd pair(U(k, k), i == k ? w : -w);
        CHECK(std::abs((sp.values.array() - pair).abs().minCoeff()) <= 1e-13 * std::abs(pair));
      } else {  // a 1x1 block: bit for bit
        CHECK((sp.values.array() == cd(U(i, i), 0.0)).any());
      }
    }
  }
  {  // a diagonal from -1e-6 to -1e10, with and without a triangular coupling
    Eigen::VectorXd d(17);
    for (Index i = 0; i < 17; ++i) d(i) = -std::pow(10.0, static_cast<double>(i) - 6.0);
    for (const bool coupled : {false, true}) {
      MatrixXd A = d.asDiagonal();
      if (coupled) A += MatrixXd(plantkit::test::random_matrix(rng, 17, 17).triangularView<Eigen::StrictlyLower>()) * 1e4;
      const VectorXcd ev = eigenvalues(A);
      INFO("coupled " << coupled << ": " << ev.transpose());
      REQUIRE(ev.size() == 17);
      for (Index i = 0; i < 17; ++i) CHECK(ev(i) == cd(d(i), 0.0));  // sorted: -1e-6 first
    }
  }
}

// Each Jordan structure is tried in `bases` random orthogonal bases: whether rounding makes the
// computed copies of a multiple eigenvalue nearly equal or well apart depends on the basis.
constexpr int bases = 10;

struct JordanCase {
  double a, b;  // the eigenvalue a + bi
  int max_m;    // multiplicities 1 to max_m (a pair takes 2m rows)
};
constexpr JordanCase jordan_cases[] = {{0.0, 0.0, 6}, {-1.0, 0.0, 6}, {0.0, 2.0, 3}, {-1.0, 2.0, 3}};

// Not decidable in every basis: in a few bases in a thousand the rounding of Q J Q^T splits the
// eigenvalue for real (rotated J_2(-0.05): the stored matrix has -0.05 +- 4.08e-9 exactly, as
// computed), and two clusters are then right. These seeds avoid such bases.
TEST_CASE("eigenvalues: a Jordan block of size 1 to 6 in a random orthogonal basis is one cluster at the eigenvalue", "[eigenvalues]") {
  Random rng(202);
  for (const JordanCase& c : jordan_cases) {
    for (int m = 1; m <= c.max_m; ++m) {
      for (int basis = 0; basis < 2 * bases; ++basis) {
        // Alone, then beside the semisimple double eigenvalue -4 (its own cluster).
        const bool beside = basis % 2 == 1;
        const MatrixXd J = jordan(c.a, c.b, m);
        const MatrixXd A = rotated(rng, beside ? block_diag(J, -4.0 * MatrixXd::Identity(2, 2)) : J);
        const auto cl = clusters_of(A);
        INFO("lambda = " << cd(c.a, c.b) << ", m = " << m << ", beside -4 (x2): " << beside << "\nA =\n" << A);
        std::vector<cd> expected{cd(c.a, -c.b)};
        if (c.b != 0.0) expected.emplace_back(c.a, c.b);
        if (beside) expected.push_back(-4.0);
        std::sort(expected.begin(), expected.end(), before);
        REQUIRE(cl.size() == expected.size());
        for (std::size_t k = 0; k < cl.size(); ++k) {
          INFO("cluster " << cl[k].value << " (x" << cl[k].multiplicity << ", uncertainty " << cl[k].uncertainty
                          << ", radius " << cl[k].radius << "), expected " << expected[k]);
          CHECK(cl[k].multiplicity == (expected[k] == -4.0 ? 2 : m));
          CHECK(std::abs(cl[k].value - expected[k]) <= 1e-10 * std::max(1.0, std::abs(expected[k])));
        }
      }
    }
  }
}

// Regression tests for the next two: in some bases LAPACK's condition
// number of the two nearly equal copies of a defective eigenvalue is below eps, their error bound
// was capped at |A|, and the radius (and the cluster) became about 10 |A|. It is now capped at
// eps^(1/k) |A_k| for a k x k block.
TEST_CASE("eigenvalues: the radius of an m-fold defective cluster is about eps^(1/m) |A|", "[eigenvalues]") {
  // Documented for EigenvalueCluster::radius. Allowed: 100 eps^(1/m) |A|_F, which leaves the
  // margin (10) and the spread of the copies a factor 10 more. stability() counts the singular
  // values of A - lambda I below the radius as zero: a radius of |A| makes a Jordan block look
  // semisimple (stability_test.cpp).
  Random rng(203);
  for (const JordanCase& c : jordan_cases) {
    for (int m = 2; m <= c.max_m; ++m) {
      for (int basis = 0; basis < bases; ++basis) {
        const MatrixXd A = rotated(rng, jordan(c.a, c.b, m));
        const double allowed = 100.0 * std::pow(std::numeric_limits<double>::epsilon(), 1.0 / m) * A.norm();
        for (const EigenvalueCluster& cl : clusters_of(A)) {
          INFO("lambda = " << cd(c.a, c.b) << ", m = " << m << ", basis " << basis << ": cluster " << cl.value << " (x"
                           << cl.multiplicity << "), radius " << cl.radius << ", allowed " << allowed << "\nA =\n" << A);
          CHECK(cl.radius <= allowed);
        }
      }
    }
  }
}

TEST_CASE("eigenvalues: a defective double eigenvalue does not swallow the eigenvalues 3 or 4 away", "[eigenvalues]") {
  // Rotated diag(J_2(lambda), -4, -4), lambda = 0 and -1: once the cluster of lambda took
  // in -4 (x2), and eigenvalues() gave four copies of the mean, -2 or -2.5.
  MatrixXd A0(4, 4), A1(4, 4);
  A0 << -2.1556060990283727, 2.0320726501218829, 0.30856887105602748, 0.89639578122629582,  //
      2.1574045032613851, -1.4867993987252639, -0.13216612854904941, 0.57303211381813024,     //
      -0.1449642146139174, -0.6528172146538217, -2.2398853569187644, 1.6501823688595285,      //
      0.45906114852575552, 0.030283252014780992, 1.7974379472974626, -2.1177091453276002;
  A1 << -3.043028941155288, 0.94132353645101063, -0.22380095371712894, -1.2383830226442967,  //
      1.0113168940882891, -2.9591450890496214, -0.54361260638456288, -1.1592030988303643,    //
      -0.69033386808778474, -0.98614828049821024, -1.7916009055349928, -0.10318501548950369,  //
      -1.0112601132105585, -0.8452179230656669, -0.76002490484049912, -2.2062250642600958;
  for (const auto& [A, lambda] : {std::pair{A0, 0.0}, std::pair{A1, -1.0}}) {
    const VectorXcd ev = eigenvalues(A);
    INFO("lambda = " << lambda << ": eigenvalues " << ev.transpose());
    REQUIRE(ev.size() == 4);
    for (Index i = 0; i < 4; ++i) CHECK(std::abs(ev(i) - (i < 2 ? lambda : -4.0)) <= 1e-6);
  }
}

TEST_CASE("eigenvalues: uncertainties are nonnegative, values sorted and within their uncertainty of Eigen's", "[eigenvalues]") {
  Random rng(303);
  CHECK(spectrum(MatrixXd(0, 0)).clusters.empty());
  for (Index n = 1; n <= 12; ++n) {
    for (int trial = 0; trial < 4; ++trial) {
      MatrixXd A = plantkit::test::random_matrix(rng, n, n);
      if (trial == 1) A = A.array().round();  // small integers: exact ties in the real parts
      if (trial == 2) A = block_diag(A, A);   // every eigenvalue twice, semisimple
      if (trial == 3) A *= 1e-200;
      INFO("n = " << n << ", trial " << trial << "\nA =\n" << A);
      const Spectrum sp = spectrum(A);
      check_consistent(sp, A.rows());
      if (trial != 0) continue;
      // A dense random matrix has simple eigenvalues: each is within its uncertainty of Eigen's.
      VectorXcd other = Eigen::EigenSolver<MatrixXd>(A, false).eigenvalues();
      for (Index i = 0; i < n; ++i) {
        const double gap = (other.array() - sp.values(i)).abs().minCoeff();
        INFO("value " << sp.values(i) << ", uncertainty " << sp.uncertainty(i) << ", Eigen's " << other.transpose());
        CHECK(gap <= sp.uncertainty(i));
      }
    }
  }
  // The fixed-size path sorts the same way and agrees with the dynamic one.
  const Eigen::Matrix4d A4 = plantkit::test::random_matrix(rng, 4, 4);
  const Eigen::Vector4cd fixed = eigenvalues(A4);
  const VectorXcd dynamic = eigenvalues(MatrixXd(A4));
  for (Index i = 0; i < 4; ++i) CHECK(std::abs(fixed(i) - dynamic(i)) <= 1e-13);
}

TEST_CASE("eigenvalues: a matrix that is not square or not finite is refused with the documented message", "[eigenvalues]") {
  CHECK_THROWS_WITH(spectrum(MatrixXd::Zero(2, 3)), Catch::Contains("must be square, got 2x3"));
  CHECK_THROWS_AS(eigenvalues(MatrixXd::Zero(3, 2)), std::invalid_argument);
  CHECK_THROWS_WITH(eigenvalues(MatrixXd::Zero(3, 2)), Catch::Contains("must be square, got 3x2"));
  CHECK_THROWS_WITH(characteristic_polynomial(MatrixXd::Zero(1, 4)), Catch::Contains("must be square, got 1x4"));
  for (const double bad : {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity(),
                           -std::numeric_limits<double>::infinity()}) {
    MatrixXd A = MatrixXd::Identity(3, 3);
    A(2, 1) = bad;
    INFO("entry " << bad);
    CHECK_THROWS_AS(spectrum(A), std::invalid_argument);
    CHECK_THROWS_WITH(eigenvalues(A), Catch::Contains("non-finite"));
    CHECK_THROWS_WITH(eigenvalues(Eigen::Matrix3d(A)), Catch::Contains("non-finite"));  // the fixed-size path
    CHECK_THROWS_WITH(balance_matrix(A), Catch::Contains("balance_matrix: A has a non-finite entry"));
  }
  CHECK_THROWS_WITH(balance_matrix(MatrixXd::Zero(2, 3)), Catch::Contains("balance_matrix: A must be square, got 2x3"));
  Tolerances bad;
  bad.eigenvalue_margin = 0.5;
  CHECK_THROWS_WITH(spectrum(MatrixXd::Identity(2, 2), bad), Catch::Contains("eigenvalue_margin"));
}

TEST_CASE("eigenvalues: spectrum(alpha A) is alpha spectrum(A), exactly for alpha = 2^k", "[eigenvalues]") {
  Random rng(404);
  for (Index n = 1; n <= 8; ++n) {
    // A dense matrix, and one holding a Jordan block of size 3 at -1 (a cluster) beside a random
    // block shifted well away from -1 (a random eigenvalue within ~1e-4 of the copies of -1 would
    // make the clustering a borderline decision that the rounding of alpha A may flip).
    const MatrixXd side = plantkit::test::random_matrix(rng, n, n) + 4.0 * MatrixXd::Identity(n, n);
    for (const MatrixXd& A : {plantkit::test::random_matrix(rng, n, n), rotated(rng, block_diag(jordan(-1.0, 0.0, 3), side))}) {
      const Spectrum ref = spectrum(A);
      for (const int k : {-60, -20, -1, 1, 3, 20, 60}) {
        const Spectrum sp = spectrum(std::ldexp(1.0, k) * A);
        INFO("n = " << n << ", alpha = 2^" << k << "\nA =\n" << A);
        REQUIRE(sp.values.size() == ref.values.size());
        REQUIRE(sp.clusters.size() == ref.clusters.size());
        for (Index i = 0; i < sp.values.size(); ++i) {
          CHECK(sp.values(i) == std::ldexp(1.0, k) * ref.values(i));
          CHECK(sp.uncertainty(i) == std::ldexp(ref.uncertainty(i), k));
        }
      }
      const double size = std::max(ref.values.cwiseAbs().maxCoeff(), 1e-300);
      for (const double alpha : {1e-6, 1e-3, 1e3, 1e6}) {
        const Spectrum sp = spectrum(alpha * A);
        INFO("n = " << n << ", alpha = " << alpha << "\nA =\n" << A);
        REQUIRE(sp.clusters.size() == ref.clusters.size());
        for (std::size_t c = 0; c < sp.clusters.size(); ++c) CHECK(sp.clusters[c].multiplicity == ref.clusters[c].multiplicity);
        // Relative to |lambda|, with a floor of 1e-3 of the spectral radius: alpha A is A rounded,
        // which moves an eigenvalue by about eps |A|, not eps |lambda|.
        for (Index i = 0; i < sp.values.size(); ++i)
          CHECK(std::abs(sp.values(i) - alpha * ref.values(i)) <= 1e-12 * alpha * std::max(std::abs(ref.values(i)), 1e-3 * size));
      }
    }
  }
}

TEST_CASE("eigenvalues: the characteristic polynomial comes from the eigenvalues, accurate where the matrix is defective", "[eigenvalues]") {
  Random rng(505);
  CHECK(characteristic_polynomial(MatrixXd(0, 0)) == Eigen::VectorXd::Ones(1));
  // diag(1, 2, 3) behind a permutation-free triangular coupling: (s - 1)(s - 2)(s - 3), exactly.
  MatrixXd T = plantkit::test::random_matrix(rng, 3, 3).triangularView<Eigen::StrictlyUpper>();
  T.diagonal() << 1, 2, 3;
  CHECK(characteristic_polynomial(T) == (Eigen::VectorXd(4) << 1, -6, 11, -6).finished());
  // +-2i in a rotated basis: s^2 + 4 with an exact 0 for the s term.
  const Eigen::VectorXd osc = characteristic_polynomial(rotated(rng, jordan(0.0, 2.0, 1)));
  INFO("s^2 + 4: " << osc.transpose());
  REQUIRE(osc.size() == 3);
  CHECK(osc(0) == 1.0);
  CHECK(osc(1) == 0.0);
  CHECK(std::abs(osc(2) - 4.0) <= 1e-14 * 4.0);
  // (s + 1)^4 from a rotated Jordan block: the copies of -1 are eps^(1/4) apart, their mean is not.
  const Eigen::VectorXd j4 = characteristic_polynomial(rotated(rng, jordan(-1.0, 0.0, 4)));
  INFO("(s + 1)^4: " << j4.transpose());
  PLANTKIT_CHECK_CLOSE(j4, (Eigen::VectorXd(5) << 1, 4, 6, 4, 1).finished(), 1e-12);
}

TEST_CASE("eigenvalues: balance_matrix is exact: 2^-e D^-1 A D with powers of 2, its largest entry between 1 and 2", "[eigenvalues]") {
  Random rng(606);
  const auto is_power_of_2 = [](double x) {
    int e = 0;
    return x > 0.0 && std::frexp(x, &e) == 0.5;
  };
  for (Index n = 1; n <= 7; ++n) {
    Eigen::VectorXd s(n);
    for (Index i = 0; i < n; ++i) s(i) = std::pow(10.0, rng.uniform(-8, 8));
    const MatrixXd A = s.asDiagonal() * plantkit::test::random_matrix(rng, n, n) * s.cwiseInverse().asDiagonal() * 1e5;
    const BalancedMatrix b = balance_matrix(A);
    INFO("n = " << n << "\nA =\n" << A << "\nbalanced =\n" << b.matrix << "\nD = " << b.scale.transpose() << ", e = " << b.exponent);
    REQUIRE(b.matrix.rows() == n);
    REQUIRE(b.scale.size() == n);
    for (Index i = 0; i < n; ++i) CHECK(is_power_of_2(b.scale(i)));
    for (Index i = 0; i < n; ++i)
      for (Index j = 0; j < n; ++j) CHECK(b.matrix(i, j) == std::ldexp(A(i, j) * (b.scale(j) / b.scale(i)), -b.exponent));
    const double top = b.matrix.cwiseAbs().maxCoeff();
    CHECK((top >= 1.0 && top < 2.0));
    CHECK(std::ldexp(b.matrix.norm(), b.exponent) <= A.norm());
  }
  const BalancedMatrix z = balance_matrix(MatrixXd::Zero(2, 2));
  CHECK(z.exponent == 0);
  CHECK(z.matrix == MatrixXd::Zero(2, 2));
}

TEST_CASE("eigenvalues: a 2x2 block's uncertainty is eps |A|_1 / s, s from its left and right eigenvectors", "[eigenvalues]") {
  // Order 2 takes a closed form for the condition numbers (src/lapack.cpp); here s comes from
  // Eigen's eigenvectors of the same balanced matrix instead: s_i = 1 / (|x_i| |row i of X^-1|).
  Random rng(2112);
  const Tolerances tol;
  constexpr double eps = std::numeric_limits<double>::epsilon();
  int checked = 0, complex_pairs = 0;
  for (int trial = 0; trial < 400; ++trial) {
    MatrixXd A = plantkit::test::random_matrix(rng, 2, 2);
    if (trial % 4 == 1) A(1, 0) *= 1e-6;                       // nearly triangular: ill-conditioned
    if (trial % 4 == 2) A *= std::ldexp(1.0, trial % 61 - 30);  // any scale
    if (trial % 4 == 3) A(0, 1) *= 1e8;                       // badly scaled: dgebal evens it
    if (A(0, 1) == 0.0 || A(1, 0) == 0.0) continue;           // one block of order 2
    INFO("A =\n" << A);
    const Spectrum sp = spectrum(A, tol);
    if (sp.clusters.size() != 2) continue;  // two simple eigenvalues
    const BalancedMatrix b = balance_matrix(A);
    const Eigen::EigenSolver<MatrixXd> es(b.matrix);
    const Eigen::MatrixXcd X = es.eigenvectors(), Y = X.inverse();
    const double norm1 = b.matrix.cwiseAbs().colwise().sum().maxCoeff();
    for (Index i = 0; i < 2; ++i) {
      const double s = 1.0 / (X.col(i).norm() * Y.row(i).norm());
      const double expected = std::ldexp(tol.eigenvalue_margin * eps * norm1 / s, b.exponent);
      if (s < 1e-6) continue;  // near the cap on the first-order bound
      const cd value = std::ldexp(1.0, b.exponent) * es.eigenvalues()(i);
      Index k = 0;  // the same eigenvalue in the spectrum
      for (Index j = 1; j < 2; ++j)
        if (std::abs(sp.values(j) - value) < std::abs(sp.values(k) - value)) k = j;
      INFO("eigenvalue " << value << ": s = " << s);
      CHECK(sp.uncertainty(k) == Approx(expected).epsilon(1e-8));
      ++checked;
      if (value.imag() != 0.0) ++complex_pairs;
    }
  }
  CHECK(checked > 400);
  CHECK(complex_pairs > 100);
}

TEST_CASE("eigenvalues: balance_matrix is LAPACK's dgebal ('S') bit for bit, below order 8 and above", "[eigenvalues]") {
  // Below order 8 plantkit runs dgebal's loop itself (src/lapack.cpp); the scaling and the matrix
  // must be LAPACK's exactly, on graded, sparse and badly scaled matrices.
  Random rng(31337);
  int scaled = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    const Index n = 1 + trial % 10;
    MatrixXd A = plantkit::test::random_matrix(rng, n, n);
    for (Index j = 0; j < n; ++j)
      for (Index i = 0; i < n; ++i) {
        if (trial % 5 == 1) A(i, j) = std::ldexp(A(i, j), static_cast<int>(8 * (i - j)));  // graded
        if (trial % 5 == 2 && (i * 7 + j * 3 + trial) % 3 == 0) A(i, j) = 0.0;            // sparse
        if (trial % 5 == 3) A(i, j) = std::ldexp(A(i, j), static_cast<int>((i * 37 + j * 11 + trial) % 120) - 60);
        if (trial % 5 == 4) A(i, j) = std::round(3.0 * A(i, j));  // small integers: exact ties
      }
    INFO("trial " << trial << ", A =\n" << A);
    MatrixXd L = A;
    Eigen::VectorXd scale(n);
    lapack_int ilo = 0, ihi = 0;
    REQUIRE(LAPACKE_dgebal_work(LAPACK_COL_MAJOR, 'S', static_cast<lapack_int>(n), L.data(), static_cast<lapack_int>(n),
                                &ilo, &ihi, scale.data()) == 0);
    const BalancedMatrix b = balance_matrix(A);
    CHECK(b.scale == scale);
    MatrixXd unscaled = b.matrix;
    for (Index k = 0; k < unscaled.size(); ++k) unscaled(k) = std::ldexp(unscaled(k), b.exponent);
    CHECK(unscaled == L);
    if ((scale.array() != 1.0).any()) ++scaled;
  }
  CHECK(scaled > 1000);
}

TEST_CASE("eigenvalues: a 1x1 block's uncertainty is its entry's rounding, so entries a few ulps apart are one cluster", "[eigenvalues][units]") {
  // eps |A_k| / s for a 1x1 block is eps |entry|, times the margin.
  const Tolerances tol;
  for (const double a : {-2.5, 1e-300, 7e250, 0.0}) {
    const Spectrum sp = spectrum(MatrixXd::Constant(1, 1, a), tol);
    INFO("a = " << a);
    CHECK(sp.values(0) == cd(a, 0.0));
    CHECK(sp.uncertainty(0) == tol.eigenvalue_margin * (std::numeric_limits<double>::epsilon() * std::abs(a)));
  }
  // A Jordan block at -1 whose diagonal a decimal unit has rounded: one cluster of two, on the
  // unit circle, whatever the rounding did to its copies.
  for (int ulps = 0; ulps <= 4; ++ulps) {
    double z = -1.0;
    for (int k = 0; k < ulps; ++k) z = std::nextafter(z, 0.0);
    MatrixXd A(2, 2);
    A << z, 3.7e4, 0.0, -1.0;
    const Spectrum sp = spectrum(A, tol);
    INFO(ulps << " ulps: values " << sp.values.transpose() << ", uncertainty " << sp.uncertainty.transpose());
    REQUIRE(sp.clusters.size() == 1);
    CHECK(sp.clusters[0].multiplicity == 2);
    CHECK(std::abs(std::abs(sp.clusters[0].value) - 1.0) <= sp.clusters[0].uncertainty);
  }
  // Entries well apart stay apart, with the exact entries as the values.
  MatrixXd B(2, 2);
  B << -1.0, 1.0, 0.0, -1.0 + 1e-12;
  const Spectrum sp = spectrum(B, tol);
  CHECK(sp.clusters.size() == 2);
  CHECK(sp.values(0) == cd(-1.0 + 1e-12, 0.0));
}
