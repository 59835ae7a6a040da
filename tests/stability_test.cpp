#include "plantkit/stability.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <string>
#include <vector>

#include <Eigen/QR>
#include <catch2/catch.hpp>

#include "test_utils.hpp"

using namespace plantkit;
using plantkit::test::Random;
using Eigen::Index;
using Eigen::MatrixXd;
using cd = std::complex<double>;

// Random matrices and bases come from test_utils.hpp.
namespace {

MatrixXd rotated(Random& rng, const MatrixXd& M) {
  const Index n = M.rows();
  const MatrixXd Q = Eigen::HouseholderQR<MatrixXd>(plantkit::test::random_matrix(rng, n, n)).householderQ() * MatrixXd::Identity(n, n);
  return Q * M * Q.transpose();
}

MatrixXd block_diag(const MatrixXd& X, const MatrixXd& Y) {
  MatrixXd M = MatrixXd::Zero(X.rows() + Y.rows(), X.cols() + Y.cols());
  M.topLeftCorner(X.rows(), X.cols()) = X;
  M.bottomRightCorner(Y.rows(), Y.cols()) = Y;
  return M;
}

// The real Jordan block of a +- bi (b = 0: J_m(a), m x m; b != 0: 2m x 2m, [a b; -b a] blocks);
// coupled = false leaves out the superdiagonal identities (the semisimple matrix).
MatrixXd jordan(double a, double b, int m, bool coupled = true) {
  const Index k = b == 0.0 ? 1 : 2, n = k * m;
  MatrixXd J = MatrixXd::Zero(n, n);
  for (Index i = 0; i < n; i += k) {
    J(i, i) = a;
    if (k == 2) J.block<2, 2>(i, i) << a, b, -b, a;
    if (coupled && i + k < n) J.block(i, i + k, k, k).setIdentity();
  }
  return J;
}

std::string describe(const StabilityReport& r) {
  std::string s = std::string(to_string(r.verdict)) + ": " + r.reason + "\naxis:";
  for (const auto& c : r.imaginary_axis)
    s += " " + std::to_string(c.value.imag()) + "i (alg " + std::to_string(c.algebraic) + ", geo " + std::to_string(c.geometric) + ")";
  return s;
}

// Whether the rounding of Q J Q^T moved the mean of an axis cluster off the axis: its mean is
// trace / m of the stored matrix, which that rounding may make 1e-16 instead of 0 (one basis in
// a few thousand). The stored matrix then has Re > 0 for real, and "on the axis" is not decidable;
// the verdict must still be unstable.
bool rounded_off_axis(const StabilityReport& r) {
  return !r.right_half_plane.empty() &&
         std::all_of(r.right_half_plane.begin(), r.right_half_plane.end(), [](cd v) { return v.real() <= 1e-14; });
}

// The verdict on A, with the evidence printed if a check on it fails.
#define CHECK_VERDICT(A, expected)                                   \
  do {                                                               \
    const StabilityReport r_ = stability(A);                         \
    INFO(describe(r_) << "\neigenvalues " << r_.eigenvalues.transpose()); \
    CHECK(r_.verdict == (expected));                                 \
  } while (false)

}  // namespace

// Each structure is tried in `bases` random orthogonal bases: whether rounding makes the computed
// copies of a multiple eigenvalue nearly equal or well apart depends on the basis.
constexpr int bases = 20;

TEST_CASE("stability: semisimple eigenvalues on the imaginary axis (0 and +-2i, rotated) are marginally stable", "[stability]") {
  Random rng(10);
  for (int m = 1; m <= 6; ++m) {
    for (int b = 0; b < bases; ++b) {
      // 0 (x m) beside -1 and -2: all m eigenvectors found.
      const StabilityReport s = stability(rotated(rng, block_diag(MatrixXd::Zero(m, m), Eigen::Vector2d(-1, -2).asDiagonal())));
      INFO("0 (x" << m << ") semisimple, basis " << b << ": " << describe(s));
      CHECK(s.verdict == Stability::marginally_stable);
      REQUIRE(s.imaginary_axis.size() == 1);
      CHECK(s.imaginary_axis[0].value == cd(0.0, 0.0));
      CHECK(s.imaginary_axis[0].algebraic == m);
      CHECK(s.imaginary_axis[0].geometric == m);
      if (m > 3) continue;
      const StabilityReport r = stability(rotated(rng, jordan(0.0, 2.0, m, /*coupled=*/false)));
      INFO("+-2i (x" << m << ") semisimple: " << describe(r));
      CHECK(r.verdict == Stability::marginally_stable);
      REQUIRE(r.imaginary_axis.size() == 2);
      for (const AxisEigenvalue& c : r.imaginary_axis) {
        CHECK(c.value.real() == 0.0);
        CHECK(std::abs(std::abs(c.value.imag()) - 2.0) <= 1e-12);
        CHECK(c.algebraic == m);
        CHECK(c.geometric == m);
      }
    }
  }
}

// A regression test: in some bases the cluster's radius came out about 10 |A|
// (LAPACK's condition number of two nearly equal copies below eps, their error bound capped at
// |A|); every singular value of A - lambda I was below it and the Jordan block judged semisimple.
TEST_CASE("stability: a Jordan block on the imaginary axis (at 0, at +-2i, beside a semisimple 0) is unstable", "[stability]") {
  Random rng(11);
  SECTION("a rotated double integrator, one of the bases that fail") {
    MatrixXd A(2, 2);
    A << -0.47963287305395153, -0.64125263567810686, 0.35874736432189314, 0.47963287305395158;
    const StabilityReport r = stability(A);
    INFO(describe(r));
    CHECK(r.verdict == Stability::unstable);
    REQUIRE(r.imaginary_axis.size() == 1);
    CHECK(r.imaginary_axis[0].geometric == 1);
  }
  SECTION("at 0, size 1 to 6 (size 1 is semisimple: marginally stable)") {
    for (int m = 1; m <= 6; ++m) {
      for (int b = 0; b < bases; ++b) {
        const StabilityReport r = stability(rotated(rng, jordan(0.0, 0.0, m)));
        INFO("J_" << m << "(0), basis " << b << ": " << describe(r));
        if (rounded_off_axis(r)) {
          CHECK(r.verdict == Stability::unstable);
          continue;
        }
        REQUIRE(r.imaginary_axis.size() == 1);
        CHECK(r.imaginary_axis[0].value == cd(0.0, 0.0));
        CHECK(r.imaginary_axis[0].algebraic == m);
        CHECK(r.imaginary_axis[0].geometric == 1);
        CHECK(r.right_half_plane.empty());
        CHECK(r.verdict == (m == 1 ? Stability::marginally_stable : Stability::unstable));
        if (m > 1) CHECK_THAT(r.reason, Catch::Contains("Jordan block"));
      }
    }
  }
  SECTION("at +-2i, a real Jordan structure of multiplicity 1 to 3") {
    for (int m = 1; m <= 3; ++m) {
      for (int b = 0; b < bases; ++b) {
        const StabilityReport r = stability(rotated(rng, jordan(0.0, 2.0, m)));
        INFO("+-2i (x" << m << "), basis " << b << ": " << describe(r));
        if (rounded_off_axis(r)) {
          CHECK(r.verdict == Stability::unstable);
          continue;
        }
        REQUIRE(r.imaginary_axis.size() == 2);
        for (const AxisEigenvalue& c : r.imaginary_axis) {
          CHECK(c.value.real() == 0.0);
          CHECK(c.algebraic == m);
          CHECK(c.geometric == 1);
        }
        CHECK(r.verdict == (m == 1 ? Stability::marginally_stable : Stability::unstable));
        if (m > 1) CHECK_THAT(r.reason, Catch::Contains("Jordan block"));
      }
    }
  }
  SECTION("a Jordan block at 0 beside a separate semisimple 0: one cluster, still unstable") {
    for (int m = 2; m <= 5; ++m) {
      for (int b = 0; b < bases; ++b) {
        const StabilityReport r = stability(rotated(rng, block_diag(jordan(0.0, 0.0, m), MatrixXd::Zero(1, 1))));
        INFO("J_" << m << "(0) + 0, basis " << b << ": " << describe(r));
        if (rounded_off_axis(r)) {
          CHECK(r.verdict == Stability::unstable);
          continue;
        }
        CHECK(r.verdict == Stability::unstable);
        REQUIRE(r.imaginary_axis.size() == 1);
        CHECK(r.imaginary_axis[0].algebraic == m + 1);
        CHECK(r.imaginary_axis[0].geometric == 2);
        CHECK_THAT(r.reason, Catch::Contains("Jordan block"));
      }
    }
  }
}

TEST_CASE("stability: Jordan blocks off the axis, at -1 and at -0.05, are asymptotically stable", "[stability]") {
  Random rng(12);
  for (const double lambda : {-1.0, -0.05}) {
    for (int k = 0; k < 6 * bases; ++k) {
      const int m = 1 + k % 6;
      const StabilityReport r = stability(rotated(rng, jordan(lambda, 0.0, m)));
      INFO("J_" << m << "(" << lambda << "): " << describe(r) << "\neigenvalues " << r.eigenvalues.transpose());
      CHECK(r.verdict == Stability::asymptotically_stable);
      CHECK(r.imaginary_axis.empty());
      CHECK(r.right_half_plane.empty());
      // Their mean is trace(A) / m, well conditioned (each copy alone is not: the rounding of the
      // rotation may split the eigenvalue for real, by up to ~eps^(1/m)).
      CHECK(std::abs(r.eigenvalues.mean() - lambda) <= 1e-10);
    }
  }
}

TEST_CASE("stability: a slow stable eigenvalue next to a fast one is asymptotically stable", "[stability]") {
  Random rng(13);
  const StabilityReport d = stability(MatrixXd(Eigen::Vector2d(-1e-6, -1e10).asDiagonal()));
  INFO(describe(d));
  CHECK(d.verdict == Stability::asymptotically_stable);
  CHECK(d.eigenvalues(0) == cd(-1e-6, 0.0));  // a 1x1 block: exact
  CHECK(d.eigenvalues(1) == cd(-1e10, 0.0));
  // -1 beside -1e10 (and a few in between) in a random orthogonal basis: the rounding of the
  // rotation moves -1 by about eps 1e10 = 2e-6, far from the axis. (-1e-6 rotated beside -1e10
  // is not decidable in double precision: that rounding is larger than the eigenvalue.)
  for (Index n = 2; n <= 6; ++n) {
    Eigen::VectorXd diag = Eigen::VectorXd::LinSpaced(n, -1.0, -1e10);
    const StabilityReport r = stability(rotated(rng, MatrixXd(diag.asDiagonal())));
    INFO("n = " << n << ": " << describe(r) << "\neigenvalues " << r.eigenvalues.transpose());
    CHECK(r.verdict == Stability::asymptotically_stable);
    CHECK(std::abs(r.eigenvalues(0) - cd(-1.0, 0.0)) <= 1e-4);
  }
}

namespace {

// Seeded matrices with known verdicts: shifted random ones (stable, unstable), a rotated
// semisimple spectrum with 0 and +-1.5i (marginal), and a rotated Jordan block at 0 (unstable).
struct Known {
  MatrixXd A;
  Stability verdict;
};

std::vector<Known> known_matrices(Random& rng) {
  std::vector<Known> out;
  for (Index n = 1; n <= 7; ++n) {
    const MatrixXd M = plantkit::test::random_matrix(rng, n, n);
    const double top = eigenvalues(M)(0).real();
    const MatrixXd I = MatrixXd::Identity(n, n);
    out.push_back({M - (top + 1.0) * I, Stability::asymptotically_stable});
    out.push_back({M - (top - 0.5) * I, Stability::unstable});
    MatrixXd stable = plantkit::test::random_matrix(rng, n, n);
    stable -= (eigenvalues(stable)(0).real() + 1.0) * I;
    out.push_back({rotated(rng, block_diag(block_diag(MatrixXd::Zero(1, 1), jordan(0.0, 1.5, 1)), stable)),
                   Stability::marginally_stable});
    out.push_back({rotated(rng, block_diag(jordan(0.0, 0.0, 1 + static_cast<int>(n % 3) + 1), stable)), Stability::unstable});
  }
  return out;
}

}  // namespace

TEST_CASE("stability: verdicts are invariant under a badly scaled diagonal similarity and a change of time unit", "[stability]") {
  Random rng(14);
  for (const Known& k : known_matrices(rng)) {
    const Index n = k.A.rows();
    INFO("A =\n" << k.A << "\nexpected " << to_string(k.verdict));
    CHECK_VERDICT(k.A, k.verdict);
    for (int trial = 0; trial < 4; ++trial) {
      Eigen::VectorXd s(n);
      for (Index i = 0; i < n; ++i) s(i) = std::pow(10.0, rng.uniform(-8, 8));
      const double alpha = std::pow(10.0, rng.uniform(-6, 6));
      const MatrixXd S = s.asDiagonal() * k.A * s.cwiseInverse().asDiagonal();
      INFO("similarity diag " << s.transpose() << ", time scale alpha = " << alpha);
      CHECK_VERDICT(S, k.verdict);
      CHECK_VERDICT(alpha * k.A, k.verdict);
      CHECK_VERDICT(alpha * S, k.verdict);
    }
  }
}

TEST_CASE("stability: huge (1e300) and tiny (1e-300) entries give the verdict of the unscaled matrix", "[stability]") {
  Random rng(15);
  for (const Known& k : known_matrices(rng)) {
    INFO("A =\n" << k.A << "\nexpected " << to_string(k.verdict));
    for (const double scale : {1e300, 1e-300}) {
      const MatrixXd A = scale * k.A;
      REQUIRE(A.allFinite());
      INFO("scale " << scale);
      CHECK_VERDICT(A, k.verdict);
    }
  }
  // Zero and no states at all.
  CHECK(stability(MatrixXd(0, 0)).verdict == Stability::asymptotically_stable);
  CHECK(stability(MatrixXd::Zero(3, 3)).verdict == Stability::marginally_stable);
}

// P J P^-1 with P unit upper triangular, a third of its entries above the diagonal small integers:
// exactly invertible, so that J's Jordan structure is kept, but hidden.
MatrixXd hidden_by_similarity(const MatrixXd& J, std::mt19937& g) {
  std::uniform_int_distribution<int> small(-2, 2);
  const Eigen::Index n = J.rows();
  MatrixXd P = MatrixXd::Identity(n, n);
  for (Eigen::Index r = 0; r < n; ++r)
    for (Eigen::Index c = r + 1; c < n; ++c)
      if (g() % 3 == 0) P(r, c) = small(g);
  return P * J * P.inverse();
}

// Random units of n states: decimal ones up to 10^+-decimal_range, or powers of 2 up to 2^+-150.
Eigen::VectorXd random_units(Eigen::Index n, bool decimal, double decimal_range, std::mt19937& g) {
  Eigen::VectorXd d(n);
  for (Eigen::Index r = 0; r < n; ++r) {
    d(r) = decimal ? std::pow(10.0, std::uniform_real_distribution<double>(-decimal_range, decimal_range)(g))
                   : std::ldexp(1.0, std::uniform_int_distribution<int>(-150, 150)(g));
  }
  return d;
}

TEST_CASE("stability: Jordan blocks on the axis keep their verdict in any state units, however extreme", "[stability][units]") {
  // Sparse models with known structure: Jordan blocks at 0 and at +-i, semisimple 0s and +-1.5i,
  // stable modes, under a sparse integer similarity, then with every state in a random unit: powers
  // of 2 up to 2^+-150 and decimal ones up to 10^+-30. A coupling the units make tiny must not read
  // as semisimple (dgebal alone left some at 2^-60 beside entries of 1: 29 of 3000 such models at
  // 2^+-30 changed their verdict, 443 at 2^+-150).
  std::mt19937 g(23);
  std::uniform_int_distribution<int> kind(0, 5), size(2, 6);
  int checked = 0;
  for (int trial = 0; trial < 400; ++trial) {
    const int n = size(g);
    MatrixXd J = MatrixXd::Zero(n, n);
    bool jordan = false, axis = false;
    for (int i = 0; i < n;) {
      const int k = kind(g);
      if (k == 0 && i + 1 < n) {  // Jordan block at 0
        J(i, i + 1) = 1;
        i += 2;
        jordan = true;
      } else if (k == 1 && i + 1 < n) {  // +-1.5i, semisimple
        J(i, i + 1) = 1.5;
        J(i + 1, i) = -1.5;
        i += 2;
        axis = true;
      } else if (k == 2) {  // stable
        J(i, i) = -1.0 - trial % 3;
        i += 1;
      } else if (k == 3 && i + 3 < n) {  // Jordan block at +-i
        J(i, i + 1) = J(i + 2, i + 3) = J(i, i + 2) = J(i + 1, i + 3) = 1;
        J(i + 1, i) = J(i + 3, i + 2) = -1;
        i += 4;
        jordan = true;
      } else {  // a zero eigenvalue
        i += 1;
        axis = true;
      }
    }
    const MatrixXd A = hidden_by_similarity(J, g);
    const Stability truth = jordan ? Stability::unstable : axis ? Stability::marginally_stable : Stability::asymptotically_stable;
    INFO("A =\n" << A);
    CHECK_VERDICT(A, truth);
    for (const bool decimal : {false, true}) {
      const Eigen::VectorXd d = random_units(n, decimal, 30, g);
      INFO("states in units " << d.transpose());
      CHECK_VERDICT(MatrixXd(d.cwiseInverse().asDiagonal() * A * d.asDiagonal()), truth);
      ++checked;
    }
  }
  CHECK(checked == 800);
}

TEST_CASE("stability: discrete Jordan blocks on the unit circle keep their verdict in decimal state units", "[stability][units][discrete]") {
  // Jordan blocks at z = 1 or -1 and at 0.6 +- 0.8i, semisimple ones, stable modes, under a sparse
  // integer similarity, then every state in a random unit. A decimal unit rounds the diagonal of a
  // triangular model (1 becomes 0.99999999999999989): the eigenvalue of such a 1x1 block must
  // carry that rounding as its uncertainty, or the copies of a Jordan block at -1 split into a
  // stable one and one on the circle (309 of 3000 such models in units up to 10^+-20 read as
  // marginally stable, or as stable, when each isolated entry was taken as exact).
  std::mt19937 g(5);
  std::uniform_int_distribution<int> kind(0, 5), size(2, 7);
  const double c = 0.6, s = 0.8;
  int checked = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const int n = size(g);
    MatrixXd J = MatrixXd::Zero(n, n);
    bool jordan = false, circle = false;
    for (int i = 0; i < n;) {
      const int k = kind(g);
      if (k == 0 && i + 1 < n) {  // Jordan block at 1 or -1
        J(i, i) = J(i + 1, i + 1) = trial % 2 ? 1.0 : -1.0;
        J(i, i + 1) = 1;
        i += 2;
        jordan = true;
      } else if (k == 1 && i + 1 < n) {  // 0.6 +- 0.8i, semisimple
        J(i, i) = J(i + 1, i + 1) = c;
        J(i, i + 1) = s;
        J(i + 1, i) = -s;
        i += 2;
        circle = true;
      } else if (k == 2) {  // stable
        J(i, i) = 0.5 - 0.2 * (trial % 3);
        i += 1;
      } else if (k == 3 && i + 3 < n) {  // Jordan block at 0.6 +- 0.8i
        for (const int b : {0, 2}) {
          J(i + b, i + b) = J(i + b + 1, i + b + 1) = c;
          J(i + b, i + b + 1) = s;
          J(i + b + 1, i + b) = -s;
        }
        J(i, i + 2) = J(i + 1, i + 3) = 1;
        i += 4;
        jordan = true;
      } else {  // z = 1, semisimple
        J(i, i) = 1.0;
        i += 1;
        circle = true;
      }
    }
    const MatrixXd A = hidden_by_similarity(J, g);
    const Stability truth = jordan ? Stability::unstable : circle ? Stability::marginally_stable : Stability::asymptotically_stable;
    for (const bool decimal : {false, true}) {
      const Eigen::VectorXd d = random_units(n, decimal, 20, g);
      const MatrixXd As = d.cwiseInverse().asDiagonal() * A * d.asDiagonal();
      const StabilityReport r = discrete_stability(As);
      INFO("trial " << trial << ", A =\n" << A << "\nstates in units " << d.transpose() << "\n" << describe(r));
      CHECK(r.verdict == truth);
      ++checked;
    }
  }
  CHECK(checked == 600);
}
