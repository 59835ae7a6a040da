#pragma once
// Argument checks shared by the generic algorithms. Not API.

#include <array>
#include <cmath>
#include <cstddef>
#include <stdexcept>
#include <string>
#include <string_view>

#include <Eigen/Core>

#include "plantkit/detail/format.hpp"
#include "plantkit/plant.hpp"

namespace plantkit::detail {

/// Throws std::invalid_argument naming the first non-finite entry of v, e.g.
/// "linearize: x0[2] (x) = nan is not finite".
template <class Vector, std::size_t N>
void require_finite(const Vector& v, const std::array<SignalInfo, N>& names, std::string_view what) {
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    if (!std::isfinite(v(i))) {
      throw std::invalid_argument(std::string(what) + "[" + std::to_string(i) + "] (" +
                                  std::string(names[static_cast<std::size_t>(i)].name) + ") = " +
                                  format_double(v(i)) + " is not finite");
    }
  }
}

}  // namespace plantkit::detail
