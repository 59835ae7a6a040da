#pragma once
/// @file
/// Everything plantkit says about a linear model, in one call: the top of the analysis layer.
/// The pieces have their own headers: eigenvalues.hpp, stability.hpp, structure.hpp, zeros.hpp,
/// transfer_function.hpp (all included here).

#include <vector>

#include "plantkit/balance.hpp"
#include "plantkit/eigenvalues.hpp"
#include "plantkit/linear_model.hpp"
#include "plantkit/polynomial.hpp"
#include "plantkit/stability.hpp"
#include "plantkit/structure.hpp"
#include "plantkit/tolerances.hpp"
#include "plantkit/transfer_function.hpp"
#include "plantkit/zeros.hpp"

namespace plantkit {

/// The analysis of a linear model, every result in the model's own units.
struct Analysis {
  StabilityReport stability;
  Structure controllability, observability, stabilizability, detectability;
  std::vector<TransferFunction> transfer_functions;  ///< every channel, output-major
  SystemScaling scaling;  ///< the balancing the decisions were taken on (for the curious)
};

/// What analyze() computes beyond the verdicts, the transfer functions and their reasons.
struct AnalysisOptions {
  /// The Kalman and PBH rank figures beside each structural verdict (Structure::kalman and
  /// Structure::pbh). They are evidence, never the verdict, and about a quarter of the work: for
  /// a loop that needs the verdicts and the transfer functions only (a tuning loop, a parameter
  /// sweep), `false` leaves them out, as an SVD routine leaves out the singular vectors when
  /// asked for the values only. Every other result is the same, bit for bit.
  bool evidence = true;
};

/// Stability, the four structural properties and every minimal transfer function of `sys`
/// (a LinearModel converts).
Analysis analyze(const StateSpace& sys, const Tolerances& tol = {}, const AnalysisOptions& options = {});

}  // namespace plantkit
