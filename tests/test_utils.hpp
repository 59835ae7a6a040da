#pragma once
// Helpers shared by the tests: entry-by-entry matrix comparison and seeded random points.

#include <cmath>
#include <random>
#include <sstream>
#include <string>

#include <Eigen/Core>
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

}  // namespace plantkit::test
