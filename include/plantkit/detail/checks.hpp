#pragma once
// Argument checks shared by the generic algorithms. Not API.

#include <array>
#include <cmath>
#include <cstddef>
#include <stdexcept>
#include <string>
#include <string_view>
#include <type_traits>

#include <Eigen/Core>

#include "plantkit/format.hpp"
#include "plantkit/plant.hpp"

namespace plantkit::detail {

/// The cold path of require_finite: finds the first entry that is not finite and throws naming
/// it; returns if there is none (the screen's sum overflowed on finite entries). Kept out of line
/// so that the callers stay small enough to inline.
template <class Vector, std::size_t N>
[[gnu::noinline, gnu::cold]] void throw_if_not_finite(const Vector& v, const std::array<SignalInfo, N>& names,
                                                      std::string_view what) {
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    if (std::isfinite(v(i))) continue;
    throw std::invalid_argument(std::string(what) + "[" + std::to_string(i) + "] (" +
                                std::string(names[static_cast<std::size_t>(i)].name) + ") = " +
                                format_double(v(i)) + " is not finite");
  }
}

/// The screen of the finiteness checks: s - s is 0 for a finite sum s and NaN for an infinite or
/// NaN one. A sum of entries is finite when they all are, unless it overflows (then the caller's
/// exact check decides), so one vectorised sum and one comparison screen a whole matrix.
inline bool screen_fails(double sum) { return !(sum - sum == 0.0); }

/// The sum of d[0], ..., d[N-1] as a balanced tree of scalar additions: a short dependency chain,
/// and no wide load of entries just stored one by one (which would stall store forwarding).
template <int N>
inline double tree_sum(const double* d) {
  if constexpr (N <= 0) {
    return 0.0;
  } else if constexpr (N == 1) {
    return d[0];
  } else {
    return tree_sum<N / 2>(d) + tree_sum<N - N / 2>(d + N / 2);
  }
}

/// The sum of a matrix's entries for the screen: a tree for a fixed-size plain matrix (contiguous),
/// Eigen's sum for anything else.
template <class Matrix>
inline double entry_sum(const Matrix& m) {
  if constexpr (std::is_base_of_v<Eigen::PlainObjectBase<Matrix>, Matrix> && Matrix::SizeAtCompileTime != Eigen::Dynamic) {
    return tree_sum<Matrix::SizeAtCompileTime>(m.data());
  } else {
    return m.sum();
  }
}

/// Throws std::invalid_argument naming the first non-finite entry of v, e.g.
/// "linearize: x0[2] (x) = nan is not finite".
template <class Vector, std::size_t N>
inline void require_finite(const Vector& v, const std::array<SignalInfo, N>& names, std::string_view what) {
  if (screen_fails(entry_sum(v))) [[unlikely]] throw_if_not_finite(v, names, what);
}

}  // namespace plantkit::detail
