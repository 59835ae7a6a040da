#pragma once
// The pieces of the analysis that analyze() computes once and shares: each public function
// (stability, controllability, ..., transfer_functions) is one of these on its own balancing
// and spectrum; analyze() balances once, computes one spectrum, and hands both to all of them.

#include <optional>
#include <vector>

#include <Eigen/Core>

#include "plantkit/balance.hpp"
#include "plantkit/eigenvalues.hpp"
#include "plantkit/stability.hpp"
#include "plantkit/structure.hpp"
#include "plantkit/transfer_function.hpp"
#include "staircase.hpp"

namespace plantkit::detail {

/// The stability verdict on A from its spectrum `sp` (as spectrum(A, tol) gives it).
StabilityReport stability_of(const Eigen::Ref<const Eigen::MatrixXd>& A, const Spectrum& sp, const Tolerances& tol, bool discrete);

/// `sp` in units 2^e times larger (every value, uncertainty and radius times 2^e: exact).
Spectrum scaled_spectrum(Spectrum sp, int e);

/// The spectrum of a model's own A (in its units), as spectrum(A, tol) gives it: `known` when the
/// caller has it, else computed on first use (only a pair with hidden modes needs it).
struct ModelSpectrum {
  const Eigen::Ref<const Eigen::MatrixXd> A;
  const Tolerances& tol;
  const Spectrum* known = nullptr;
  std::optional<Spectrum> computed;
  const Spectrum& get();
};

/// A pair's two verdicts, which share the staircase and the PBH figures.
struct PairStructure {
  Structure full;          ///< controllability (observability of the dual pair)
  Structure stabilizable;  ///< stabilizability (detectability)
};
/// The structure of (A, B) of the balanced model `b` (of (A^T, C^T) when dual). `model` gives the
/// spectrum of the model's own A (its units), against which the hidden modes are judged stable;
/// `sp` the spectrum of the balanced A, for the Kalman and PBH evidence: without it (null), the
/// verdicts only (Structure::kalman and ::pbh absent). `controllable`, when given, is
/// controllable_part(A, B) of the balanced model (not used for the dual pair).
PairStructure structure_pair(const BalancedSystem& b, ModelSpectrum& model, const Spectrum* sp, bool dual, const Tolerances& tol,
                             const ControllablePart* controllable = nullptr);

/// stabilizability(sys)'s verdict and reason without its evidence (no Kalman or PBH figures): the
/// diagnosis of a Riccati solver's failure, which must not cost more than the solve.
Structure stabilizability_verdict(const StateSpace& sys, const Tolerances& tol = {});

/// The eigenvalues of a model's A as spectrum(A).values gives them (in the model's units): `known`
/// when the caller has them, else computed on first use. They are the poles of every channel of
/// full order.
struct ModelPoles {
  const Eigen::Ref<const Eigen::MatrixXd> A;
  const Eigen::VectorXcd* known = nullptr;
  std::optional<Eigen::VectorXcd> computed;
  const Eigen::VectorXcd& get();
};

/// Every channel's minimal transfer function, from the balanced model `b` (`model_poles`: the
/// unbalanced model's A); the channels of one input share its controllable part. `controllable`,
/// when given and the model has one input, is controllable_part(A, B) of the balanced model.
std::vector<TransferFunction> transfer_functions(const BalancedSystem& b, ModelPoles& model_poles, const Tolerances& tol,
                                                 const ControllablePart* controllable = nullptr);

}  // namespace plantkit::detail
