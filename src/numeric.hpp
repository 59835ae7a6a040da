#pragma once
// Small numeric helpers shared by src/. Internal.

#include <algorithm>
#include <bit>
#include <cstdint>
#include <cmath>
#include <complex>
#include <functional>
#include <iterator>
#include <type_traits>
#include <limits>
#include <stdexcept>
#include <initializer_list>
#include <string>
#include <string_view>

#include <Eigen/Core>

namespace plantkit::detail {

// Complex products and reciprocals written out: std::complex's operators guard against NaN and
// infinities through library calls (__muldc3, __divdc3) that cost more than the arithmetic here,
// where every operand is finite. The reciprocal is conj(a) / |a|^2 (one division) where |a|^2 is
// a normal double, else Smith's, which neither overflows nor underflows where the result is
// representable.
inline std::complex<double> mul(std::complex<double> a, std::complex<double> b) {
  return {a.real() * b.real() - a.imag() * b.imag(), a.real() * b.imag() + a.imag() * b.real()};
}
inline std::complex<double> recip(std::complex<double> a) {
  const double ar = a.real(), ai = a.imag();
  const double n2 = ar * ar + ai * ai;
  if (n2 >= 0x1p-1000 && n2 <= 0x1p+1000) {
    const double inv = 1.0 / n2;
    return {ar * inv, -ai * inv};
  }
  if (std::abs(ar) >= std::abs(ai)) {
    const double r = ai / ar, d = ar + ai * r;
    return {1.0 / d, -r / d};
  }
  const double r = ar / ai, d = ai + ar * r;
  return {r / d, -1.0 / d};
}
inline double abs1(std::complex<double> a) { return std::abs(a.real()) + std::abs(a.imag()); }

/// The element of `range` whose value(element) is nearest to z; null for an empty range.
template <class Range, class Value = std::identity>
auto nearest(const Range& range, std::complex<double> z, Value value = {}) {
  const auto* best = static_cast<std::remove_reference_t<decltype(*std::begin(range))>*>(nullptr);
  for (const auto& x : range)
    if (!best || std::abs(value(x) - z) < std::abs(value(*best) - z)) best = &x;
  return best;
}

inline constexpr double eps = std::numeric_limits<double>::epsilon();

/// e with the largest |entry| of M in [2^e, 2^(e+1)); 0 for a zero or empty matrix.
template <class Derived>
int exponent_of(const Eigen::MatrixBase<Derived>& M) {
  const double top = M.size() ? M.cwiseAbs().maxCoeff() : 0.0;
  if (top == 0.0) return 0;
  int e = 0;
  std::frexp(top, &e);
  return e - 1;
}

/// The concatenation of `parts`, in one allocation (a chain of + allocates as the string grows).
inline std::string cat(std::initializer_list<std::string_view> parts) {
  std::size_t size = 0;
  for (std::string_view p : parts) size += p.size();
  std::string out;
  out.reserve(size);
  for (std::string_view p : parts) out += p;
  return out;
}

/// 2^e as a double, for e in [-1022, 1023] (the normal powers of two).
inline double pow2(int e) { return std::bit_cast<double>(static_cast<std::uint64_t>(e + 1023) << 52); }

/// x 2^e: std::ldexp's result, bit for bit, at the cost of one multiplication. For e in the normal
/// range 2^e is exact, so the product is x 2^e rounded once, which is what ldexp returns (the same
/// overflow to infinity, the same rounding of a subnormal result, signs and NaNs kept); glibc's
/// ldexp is a library call of some twenty instructions, and the analysis makes hundreds of them.
inline double ldexp(double x, int e) { return e >= -1022 && e <= 1023 ? x * pow2(e) : std::ldexp(x, e); }

/// z 2^e, exactly (unless it overflows or underflows).
inline std::complex<double> ldexp(std::complex<double> z, int e) {
  return {ldexp(z.real(), e), ldexp(z.imag(), e)};
}

/// M 2^e entry by entry, exactly.
template <class Derived>
void ldexp_in_place(Eigen::MatrixBase<Derived>& M, int e) {
  if (e >= -1022 && e <= 1023) {
    M.derived() *= pow2(e);
    return;
  }
  for (Eigen::Index j = 0; j < M.cols(); ++j)
    for (Eigen::Index i = 0; i < M.rows(); ++i) M(i, j) = std::ldexp(M(i, j), e);
}

/// The Frobenius norm of M (the 2-norm of a vector): the plain sum of squares where it is safely
/// inside the normal doubles (the common case, within rounding of Eigen's stableNorm at a fraction
/// of its work), else the sum scaled by the largest |entry|, so that it neither overflows nor
/// underflows (stableNorm's answer without the temporaries it makes for a strided block, a row).
/// A NaN entry gives NaN.
template <class Derived>
double frobenius_norm(const Eigen::MatrixBase<Derived>& M) {
  double plain = 0.0;
  for (Eigen::Index j = 0; j < M.cols(); ++j)
    for (Eigen::Index i = 0; i < M.rows(); ++i) plain += M(i, j) * M(i, j);
  if (plain >= 0x1p-900 && plain <= 0x1p+900) return std::sqrt(plain);
  if (std::isnan(plain)) return plain;  // a NaN entry (a sum of squares has no inf - inf)
  double big = 0.0;
  for (Eigen::Index j = 0; j < M.cols(); ++j)
    for (Eigen::Index i = 0; i < M.rows(); ++i) big = std::max(big, std::abs(M(i, j)));
  if (!(big > 0.0) || !std::isfinite(big)) return big;  // a zero block, or an infinite entry
  double sum = 0.0;
  for (Eigen::Index j = 0; j < M.cols(); ++j)
    for (Eigen::Index i = 0; i < M.rows(); ++i) {
      const double x = M(i, j) / big;
      sum += x * x;
    }
  return big * std::sqrt(sum);
}

/// sqrt(x^2 + y^2) without overflow or underflow: the plain formula where the sum of squares is
/// safely inside the normal doubles (within rounding of std::hypot, a library call of some fifty
/// instructions), std::hypot elsewhere.
inline double hypot(double x, double y) {
  const double s = x * x + y * y;
  return s >= 0x1p-900 && s <= 0x1p+900 ? std::sqrt(s) : std::hypot(x, y);
}

/// M balanced in place by a diagonal similarity of powers of 2 (LAPACK dgebal's scaling, 'S'),
/// so that its eigenvalues are the same. Defined in balance.cpp.
void balance_matrix(Eigen::MatrixXd& M);

/// M scaled in place by the diagonal similarity of powers of 2 nearest Curtis and Reid's: the one
/// that minimises the sum of the squared log2 of M's nonzero off-diagonal entries (balance.cpp's
/// starting point, for the states alone). A diagonal similarity of M given to it shifts that
/// solution by exactly its own logarithms, so the result does not depend on the units M's states
/// are given in, up to the rounding to powers of 2 (none for units that are powers of 2).
void curtis_reid(Eigen::MatrixXd& M);

inline bool is_finite(std::complex<double> z) { return std::isfinite(z.real()) && std::isfinite(z.imag()); }

/// Roots of a balanced model back in the original frequency unit: v 2^e.
/// @throws std::overflow_error naming `what` if one leaves the double range.
inline Eigen::VectorXcd unscaled(Eigen::VectorXcd v, int e, const char* what) {
  for (auto& z : v) {
    z = ldexp(z, e);
    if (!is_finite(z)) throw std::overflow_error(std::string(what) + " is outside the double range");
  }
  return v;
}

}  // namespace plantkit::detail
