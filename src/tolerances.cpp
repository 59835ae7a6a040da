#include "plantkit/tolerances.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include "plantkit/format.hpp"

namespace plantkit {

void validate(const Tolerances& tol) {
  if (!(tol.rank > 0.0 && tol.rank < 1.0)) {
    throw std::invalid_argument("Tolerances: rank = " + format_double(tol.rank) + " must be in (0, 1)");
  }
  if (!(tol.eigenvalue_margin >= 1.0) || !std::isfinite(tol.eigenvalue_margin)) {
    throw std::invalid_argument("Tolerances: eigenvalue_margin = " + format_double(tol.eigenvalue_margin) +
                                " must be finite and >= 1");
  }
}

}  // namespace plantkit
