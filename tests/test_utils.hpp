#pragma once
// Helpers shared by the tests: entry-by-entry matrix comparison and seeded random points.

#include <cmath>
#include <random>
#include <sstream>
#include <string>

#include <Eigen/Core>
#include <Eigen/QR>
#include <algorithm>
#include <complex>
#include <vector>
#include <catch2/catch.hpp>

namespace plantkit::test {

/// Max over entries of |a - b| / max(|b|, floor); INFO prints both matrices on failure.
template <class A, class B>
double max_rel_diff(const A& a, const B& b, double floor = 1.0) {
  REQUIRE(a.rows() == b.rows());
  REQUIRE(a.cols() == b.cols());
  double worst = 0.0;
  for (Eigen::Index i = 0; i < a.rows(); ++i)
    for (Eigen::Index j = 0; j < a.cols(); ++j)
      worst = std::max(worst, std::abs(a(i, j) - b(i, j)) / std::max(std::abs(b(i, j)), floor));
  return worst;
}

template <class A, class B>
std::string show(const A& a, const B& b) {
  std::ostringstream os;
  os.precision(17);
  os << "actual:\n" << a << "\nexpected:\n" << b;
  return os.str();
}

#define PLANTKIT_CHECK_CLOSE(a, b, tol)                                   \
  do {                                                                     \
    INFO(::plantkit::test::show((a), (b)));                                \
    CHECK(::plantkit::test::max_rel_diff((a), (b)) <= (tol));              \
  } while (false)

/// Deterministic random numbers: std::mt19937 with a literal seed.
class Random {
 public:
  explicit Random(unsigned seed) : gen_(seed) {}
  double uniform(double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(gen_); }

 private:
  std::mt19937 gen_;
};

constexpr double two_pi = 6.283185307179586;

/// Entries uniform in [-1, 1].
inline Eigen::MatrixXd random_matrix(Random& rng, Eigen::Index r, Eigen::Index c) {
  Eigen::MatrixXd M(r, c);
  for (Eigen::Index i = 0; i < r; ++i)
    for (Eigen::Index j = 0; j < c; ++j) M(i, j) = rng.uniform(-1, 1);
  return M;
}

/// A random orthogonal matrix (Q of the QR of a random matrix).
inline Eigen::MatrixXd random_orthogonal(Random& rng, Eigen::Index n) {
  return Eigen::HouseholderQR<Eigen::MatrixXd>(random_matrix(rng, n, n)).householderQ() * Eigen::MatrixXd::Identity(n, n);
}

/// Diagonal entries 10^U(lo, hi).
inline Eigen::VectorXd random_scales(Random& rng, Eigen::Index n, double lo, double hi) {
  Eigen::VectorXd d(n);
  for (Eigen::Index i = 0; i < n; ++i) d(i) = std::pow(10.0, rng.uniform(lo, hi));
  return d;
}

/// Every value of `expected` appears in `actual` to tol * max(1, |value|) (greedy matching), and
/// the counts agree.
inline void check_same_roots(const Eigen::VectorXcd& actual, std::vector<std::complex<double>> expected, double tol,
                             double floor = 1.0) {
  INFO("actual roots " << actual.transpose());
  REQUIRE(actual.size() == static_cast<Eigen::Index>(expected.size()));
  for (const std::complex<double>& a : actual) {
    const auto it = std::min_element(expected.begin(), expected.end(), [&](auto x, auto y) {
      return std::abs(x - a) < std::abs(y - a);
    });
    INFO("root " << a << ", nearest expected " << *it);
    CHECK(std::abs(*it - a) <= tol * std::max(floor, std::abs(*it)));
    expected.erase(it);
  }
}

inline std::vector<std::complex<double>> to_vector(const Eigen::VectorXcd& v) { return {v.data(), v.data() + v.size()}; }

}  // namespace plantkit::test
