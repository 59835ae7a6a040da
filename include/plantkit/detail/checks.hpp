#pragma once
// Argument checks shared by the generic algorithms. Not API.

#include <array>
#include <cmath>
#include <cstddef>
#include <stdexcept>
#include <string>
#include <string_view>

#include <Eigen/Core>

#include "plantkit/format.hpp"
#include "plantkit/plant.hpp"

namespace plantkit::detail {

/// The cold path of require_finite: builds the message and throws. Kept out of line so that the
/// callers stay small enough to inline.
template <class Vector, std::size_t N>
[[noreturn, gnu::noinline, gnu::cold]] void throw_not_finite(const Vector& v, const std::array<SignalInfo, N>& names,
                                                             std::string_view what) {
  Eigen::Index i = 0;
  while (i + 1 < v.size() && std::isfinite(v(i))) ++i;
  throw std::invalid_argument(std::string(what) + "[" + std::to_string(i) + "] (" +
                              std::string(names[static_cast<std::size_t>(i)].name) + ") = " +
                              format_double(v(i)) + " is not finite");
}

/// 0 if every entry of the (fixed-size, dense) matrix is finite, NaN otherwise: x * 0 is 0 for
/// finite x and NaN for NaN or Inf, so one comparison tests them all.
template <class Matrix>
inline double finite_probe(const Matrix& m) {
  double probe = 0.0;
  const double* d = m.data();
  for (Eigen::Index i = 0; i < m.size(); ++i) probe += d[i] * 0.0;
  return probe;
}

/// Throws std::invalid_argument naming the first non-finite entry of v, e.g.
/// "linearize: x0[2] (x) = nan is not finite".
template <class Vector, std::size_t N>
inline void require_finite(const Vector& v, const std::array<SignalInfo, N>& names, std::string_view what) {
  // No branch per entry: x * 0 is 0 for finite x and NaN for NaN or Inf.
  double probe = 0.0;
  for (Eigen::Index i = 0; i < v.size(); ++i) probe += v(i) * 0.0;
  if (probe != 0.0) throw_not_finite(v, names, what);
}

}  // namespace plantkit::detail
