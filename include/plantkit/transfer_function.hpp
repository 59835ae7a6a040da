#pragma once
/// @file
/// Minimal single-input single-output transfer functions of a linear model, computed the careful
/// way: the model is balanced, each channel reduced to a minimal realisation (so that cancelled
/// pole-zero pairs are removed and reported, not left as spurious zeros), then poles =
/// eigenvalues, zeros and gain from the reduced system pencil (zeros.hpp). The polynomial form is
/// built from those, never the other way round.

#include <complex>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "plantkit/linear_model.hpp"
#include "plantkit/tolerances.hpp"

namespace plantkit {

/// One pole with its natural frequency and damping ratio. For a discrete model they are those of
/// the equivalent continuous pole s = ln(z) / Ts (principal logarithm), as MATLAB's `damp` gives.
struct PoleInfo {
  std::complex<double> pole;
  /// |s| [rad/s]; absent for a discrete pole at z = 0 (a pure delay: infinitely fast, damping 1)
  std::optional<double> natural_frequency;
  std::optional<double> damping;  ///< -Re(s) / |s|; absent for s = 0 (z = 1)
};

/// G(s) = gain * prod (s - zeros) / prod (s - poles) = num(s) / den(s), minimal; for a discrete
/// model (sample_time > 0) the same in z.
struct TransferFunction {
  Eigen::Index output = 0;     ///< output index of the channel
  Eigen::Index input = 0;      ///< input index of the channel
  Eigen::VectorXcd zeros;      ///< finite zeros (invariant zeros of the minimal realisation)
  Eigen::VectorXcd poles;      ///< eigenvalues of the minimal realisation
  double gain = 0.0;           ///< leading coefficient of num: D, or C A^(r-1) B
  int relative_degree = 0;     ///< r: deg den - deg num (0 when D != 0)
  Eigen::VectorXd num;         ///< gain * prod (s - z), highest power first
  Eigen::VectorXd den;         ///< prod (s - p), monic, highest power first
  Eigen::VectorXcd cancelled;  ///< modes removed: uncontrollable from the input or unobservable from the output
  std::optional<double> dc_gain;    ///< G(0), or G(1) in z; absent when there is a pole there
  double sample_time = 0.0;         ///< the model's: 0 for G(s), Ts > 0 for G(z)
  std::vector<PoleInfo> pole_info;  ///< natural frequency and damping per pole

  /// num(s) / den(s) at the complex point s (z for a discrete model).
  std::complex<double> operator()(std::complex<double> s) const;
  bool is_zero() const { return gain == 0.0; }  ///< no transfer at all
};

/// The minimal transfer function from input `input` to output `output` (a LinearModel converts).
/// The gain is the product of the pivots the reduction of the pencil removes, times the final
/// feedthrough: no Markov parameter C A^(r-1) B is formed, so that no cancellation can hide it.
/// @throws std::out_of_range for an index out of range; std::overflow_error if a pole, zero,
///         gain or coefficient is outside the double range.
TransferFunction transfer_function(const StateSpace& sys, Eigen::Index output, Eigen::Index input,
                                   const Tolerances& tol = {});

/// Every channel, output-major: (0, 0), (0, 1), ..., (1, 0), ...
std::vector<TransferFunction> transfer_functions(const StateSpace& sys, const Tolerances& tol = {});

}  // namespace plantkit
