#include "plantkit/analysis.hpp"

#include "analysis_parts.hpp"

namespace plantkit {

// Each result is what its own function gives (stability(sys), controllability(sys), ...), but the
// model is balanced once and its eigenvalue problem solved once: the spectrum of A serves the
// stability verdict and, in the balanced units, the four PBH tests; each pair's staircase and
// PBH figures serve both of its properties.
Analysis analyze(const StateSpace& sys, const Tolerances& tol) {
  validate(tol);
  const BalancedSystem b = balance(sys);
  const Spectrum sp = spectrum(sys.A(), tol);
  const Spectrum balanced = detail::scaled_spectrum(sp, -b.scaling.frequency_exponent);
  detail::PairStructure c = detail::structure_pair(b, balanced, false, tol);
  detail::PairStructure o = detail::structure_pair(b, balanced, true, tol);
  return {detail::stability_of(sys.A(), sp, tol, sys.is_discrete()),
          std::move(c.full),
          std::move(o.full),
          std::move(c.stabilizable),
          std::move(o.stabilizable),
          detail::transfer_functions(b, tol),
          b.scaling};
}

}  // namespace plantkit
