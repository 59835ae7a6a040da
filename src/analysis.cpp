#include "plantkit/analysis.hpp"

#include <optional>

#include "analysis_parts.hpp"

namespace plantkit {

// Each result is what its own function gives (stability(sys), controllability(sys), ...), but the
// model is balanced once and its eigenvalue problem solved once: the spectrum of A serves the
// stability verdict, the poles of every channel of full order and, in the balanced units, the
// four PBH tests; each pair's staircase and PBH figures serve both of its properties, and with
// one input the staircase of (A, B) is also the first half of every channel's minimal realisation.
//
// Without evidence (options.evidence false), the Kalman and PBH figures are not computed: the
// spectrum in the balanced units is their only use.
Analysis analyze(const StateSpace& sys, const Tolerances& tol, const AnalysisOptions& options) {
  validate(tol);
  BalancedSystem b = balance(sys);
  const Spectrum sp = spectrum(sys.A(), tol);
  const std::optional<Spectrum> balanced =
      options.evidence ? std::optional(detail::scaled_spectrum(sp, -b.scaling.frequency_exponent)) : std::nullopt;
  const Spectrum* evidence = balanced ? &*balanced : nullptr;
  const std::optional<detail::ControllablePart> reach =
      sys.nu() == 1 ? std::optional(detail::controllable_part(b.system.A(), b.system.B(), tol)) : std::nullopt;
  const detail::ControllablePart* shared = reach ? &*reach : nullptr;
  detail::ModelSpectrum model{sys.A(), tol, &sp, {}};
  detail::PairStructure c = detail::structure_pair(b, model, evidence, false, tol, shared);
  detail::PairStructure o = detail::structure_pair(b, model, evidence, true, tol);
  detail::ModelPoles poles{sys.A(), &sp.values, {}};
  return {detail::stability_of(sys.A(), sp, tol, sys.is_discrete()),
          std::move(c.full),
          std::move(o.full),
          std::move(c.stabilizable),
          std::move(o.stabilizable),
          detail::transfer_functions(b, poles, tol, shared),
          std::move(b.scaling)};  // last: a braced list is evaluated in order, after every use of b
}

}  // namespace plantkit
