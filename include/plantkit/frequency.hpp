#pragma once
/// @file
/// Frequency response, margins and norms of linear models, continuous or discrete, computed from
/// the state space (never from transfer-function polynomials):
///
/// - the response G(jw), or G(exp(jw Ts)) for a discrete model, of every channel: the model is
///   balanced and reduced to Hessenberg form once, then each frequency costs one Hessenberg solve;
/// - automatic frequency grids that resolve every resonance and the decades around every pole
///   and zero;
/// - the H-infinity norm by the level-set method on the Hamiltonian (Boyd-Balakrishnan,
///   Bruinsma-Steinbuch), to a stated relative accuracy, and the H2 norm through the Lyapunov
///   solver;
/// - for a single loop: every gain crossover (from the Hamiltonian's imaginary eigenvalues, exact)
///   and every phase crossover, the gain, phase and delay margins, the bandwidth, and the
///   sensitivity peak Ms.
///
/// A discrete model's norms and crossings are those of its bilinear (Tustin) image, which maps
/// the unit circle onto the imaginary axis exactly (w_c = (2/Ts) tan(w Ts / 2)); the frequencies
/// are reported back in rad/s of the discrete model, from 0 to the Nyquist frequency pi/Ts.
/// Every function returns finite numbers or throws: an infinite quantity (a gain margin without a
/// phase crossover, a peak at infinite frequency) is an empty std::optional. Compiled
/// (src/frequency.cpp); docs/frequency.md has the methods and conventions.

#include <complex>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "plantkit/balance.hpp"
#include "plantkit/linear_model.hpp"

namespace plantkit {

/// Evaluates G at many frequencies after one reduction: the model balanced (powers of 2, so
/// exactly), A = Q H Q' with H upper Hessenberg, then for each point one solve with sI - H
/// (Gaussian elimination with partial pivoting on the Hessenberg form, O(n^2) per input column).
class FrequencyEvaluator {
 public:
  explicit FrequencyEvaluator(const StateSpace& sys);

  /// G(jw) of a continuous model, G(exp(jw Ts)) of a discrete one, ny x nu, at w [rad/s].
  /// @throws std::invalid_argument if w is not finite; std::domain_error if the point is a pole
  ///         of the model (to working precision) or the response overflows.
  Eigen::MatrixXcd operator()(double w) const;

  /// G at a complex point s (z for a discrete model). @throws as operator().
  Eigen::MatrixXcd at(std::complex<double> s) const;

  /// G(jw) written into `out` (ny x nu), with `work` as scratch: no allocation once both have
  /// their size. @throws as operator().
  void evaluate(double w, Eigen::MatrixXcd& out, Eigen::MatrixXcd& work) const;

  /// As evaluate, but false (instead of an exception) at a pole or where G overflows; `out` is
  /// then unspecified. For searches that step over poles. @throws std::invalid_argument if w is
  /// not finite.
  bool try_evaluate(double w, Eigen::MatrixXcd& out, Eigen::MatrixXcd& work) const;

  /// G at every frequency of w: column k of `values` (ny * nu rows, entry output + ny * input)
  /// is G(w[k]), the same numbers as evaluate gives, computed several frequencies at a time (the
  /// solves are chains of dependent divisions and products; side by side they overlap).
  /// @throws as operator(), for the first bad frequency.
  void evaluate_many(const std::vector<double>& w, Eigen::MatrixXcd& values) const;

  /// As evaluate_many, but a point that is a pole (or where G overflows) gets a column of NaN
  /// instead of an exception; false if there is one. @throws std::invalid_argument if a
  /// frequency is not finite.
  bool try_evaluate_many(const std::vector<double>& w, Eigen::MatrixXcd& values) const;

  const StateSpace& system() const { return sys_; }

 private:
  // From balanced = balance(sys), for the functions here that need that balancing as well.
  FrequencyEvaluator(const StateSpace& sys, const BalancedSystem& balanced);
  friend struct BodeDiagram bode(const StateSpace& sys, int points);
  friend struct LoopMargins margins(const StateSpace& loop);

  enum class Outcome { ok, pole, overflow };
  Outcome solve_at(std::complex<double> s, Eigen::MatrixXcd& out, Eigen::MatrixXcd& work) const;
  void evaluate_at(std::complex<double> s, Eigen::MatrixXcd& out, Eigen::MatrixXcd& work) const;

  StateSpace sys_;
  Eigen::MatrixXd H_;           // Hessenberg form of the balanced A
  Eigen::MatrixXcd B_, C_, D_;  // Q' B_b, C_b Q and D_b, with the input and output scales folded in
  Eigen::MatrixXcd start_;      // [-H | B_]: each solve starts from a copy
  double frequency_scale_ = 1.0;  // 2^e: s_b = s / 2^e (1 for a discrete model)
  double norm_ = 0.0;             // of H, for the singularity test
};

/// The response of every channel at a set of frequencies.
struct FrequencyResponse {
  std::vector<double> frequencies;  ///< w [rad/s], as given (ascending for a grid)
  /// Column k holds G at frequencies[k], column-major: entry (output + ny * input).
  Eigen::MatrixXcd values;
  Eigen::Index ny = 0, nu = 0;
  double sample_time = 0.0;

  /// G_{output,input} at every frequency.
  Eigen::VectorXcd channel(Eigen::Index output, Eigen::Index input) const;
  /// 20 log10 |G_{output,input}| [dB] at every frequency (-inf where G is exactly 0 is refused:
  /// such a point is reported as the lowest finite double).
  Eigen::VectorXd magnitude_db(Eigen::Index output, Eigen::Index input) const;
  /// The phase [deg], unwrapped continuously along the frequencies, starting in (-180, 180].
  Eigen::VectorXd phase_deg(Eigen::Index output, Eigen::Index input) const;

 private:
  Eigen::Index channel_row(Eigen::Index output, Eigen::Index input) const;  // checked
};

/// The response of every channel at the frequencies w [rad/s] (each finite and >= 0; for a
/// discrete model at most the Nyquist frequency pi/Ts).
/// @throws std::invalid_argument naming a bad frequency; std::domain_error as FrequencyEvaluator.
FrequencyResponse frequency_response(const StateSpace& sys, const std::vector<double>& w);

/// An ascending grid for Bode and Nyquist diagrams: `points` frequencies spaced logarithmically
/// from a decade below the smallest non-zero pole or zero magnitude to a decade above the largest
/// (to the Nyquist frequency for a discrete model), plus, around each lightly damped pole or zero
/// (damping < 0.5), nine frequencies within a few half-power bandwidths of its natural frequency,
/// so that no resonance falls between two points. A model without poles or zeros gets 0.1 to
/// 10 rad/s (times the time unit of its balancing). @throws std::invalid_argument if points < 2.
std::vector<double> frequency_grid(const StateSpace& sys, int points = 200);

/// The peak gain over frequency: the H-infinity norm of a stable model, the L-infinity norm of any.
struct PeakGain {
  double gain = 0.0;  ///< sup_w sigma_max(G(jw)), to `relative_accuracy`
  /// where it is reached [rad/s]; empty if only approached as w -> infinity (the gain is
  /// sigma_max(D) there).
  std::optional<double> frequency;
  double relative_accuracy = 0.0;  ///< the gain is within this relative distance of the norm
  int iterations = 0;              ///< level-set iterations (Hamiltonian eigenproblems)
};

/// The H-infinity norm: Bruinsma-Steinbuch's level-set iteration on the Hamiltonian of the
/// balanced model, from a lower bound at 0, infinity and the poles' frequencies, until the
/// Hamiltonian at (1 + 2 rtol) times the bound has no imaginary eigenvalue. The gain returned is
/// sigma_max at the peak found by iterative refinement with residuals in twice the working
/// precision, so that it holds whatever the conditioning of the realisation (below 1/eps); where
/// the plain solve was off by more than rtol / 10 there, the search is run on refined values.
/// The frequency returned is where the slope of sigma_max (from G and dG/dw, refined the same
/// way) changes sign, to the resolution of doubles, where the peak is smooth and not at w = 0.
/// @throws ControlError: not_stable (a pole on or beyond the imaginary axis or unit circle: the
///         norm is infinite or not the peak of a stable system); std::invalid_argument if rtol is
///         not in [1e-14, 0.1]; std::overflow_error if the norm is outside the range of doubles.
PeakGain hinf_norm(const StateSpace& sys, double rtol = 1e-9);

/// The L-infinity norm: the peak gain sup_w sigma_max(G(jw)) (G(e^{jwTs})) of a model that may
/// be unstable, by the same iteration as hinf_norm (MATLAB's norm(sys, Inf) and getPeakGain,
/// python-control's norm(sys, inf)). Equal to hinf_norm for a stable model.
/// @throws ControlError: infinite_norm if a pole of A lies on the imaginary axis (unit circle) to
///         within its uncertainty (Spectrum), cancelled or not; otherwise as hinf_norm.
PeakGain linf_norm(const StateSpace& sys, double rtol = 1e-9);

/// The H2 norm: sqrt(trace(C P C')) with A P + P A' + B B' = 0 (continuous; D must be 0) or
/// sqrt(trace(C P C' + D D')) with A P A' - P + B B' = 0 (discrete).
/// @throws ControlError: not_stable; infinite_norm for a continuous model with D != 0;
///         std::overflow_error if the norm is outside the range of doubles.
double h2_norm(const StateSpace& sys);

/// Where |G| of a single channel equals `level`: the frequencies w >= 0 [rad/s], ascending, from
/// the imaginary eigenvalues of the Hamiltonian at that level, each refined on G itself.
/// @throws std::invalid_argument if the model is not single-input single-output or level is not
///         finite and > 0; std::domain_error if the level, beside the model's gains, is outside
///         the range of doubles.
std::vector<double> gain_crossings(const StateSpace& sys, double level = 1.0);

/// A frequency where the loop's gain is 1.
struct GainCrossover {
  double frequency = 0.0;         ///< w_c [rad/s]
  double phase_margin_deg = 0.0;  ///< 180 + arg L(jw_c), in (-180, 180]
  /// [s]: the delay that brings the phase to -180 at w_c, >= 0; empty if it is beyond the range
  /// of doubles (w_c near 0)
  std::optional<double> delay_margin;
};

/// A frequency where the loop is real and negative.
struct PhaseCrossover {
  double frequency = 0.0;       ///< w_180 [rad/s] (may be 0, or pi/Ts for a discrete loop)
  double gain_margin = 0.0;     ///< 1 / |L(jw_180)|
  double gain_margin_db = 0.0;  ///< 20 log10 of it
};

/// The margins of the negative-feedback loop u = -y around an open loop L (single channel).
struct LoopMargins {
  std::vector<GainCrossover> gain_crossovers;    ///< every one, ascending
  std::vector<PhaseCrossover> phase_crossovers;  ///< every one, ascending
  std::optional<PhaseCrossover> gain_margin;     ///< the one closest to 0 dB (empty: none)
  std::optional<GainCrossover> phase_margin;     ///< the smallest |phase margin| (empty: none)
  std::optional<GainCrossover> delay_margin;     ///< the smallest delay margin (empty: none)
  bool closed_loop_stable = false;  ///< eigenvalues of A - B (1 + D)^-1 C
};

/// Every crossover of a single loop and its margins. Gain crossovers come from the Hamiltonian at
/// level 1 (every one, exact); phase crossovers from a sign change of Im L on a dense grid
/// (10 points a decade, refined wherever the phase turns by more than 20 degrees between
/// neighbours, and the resonances), and from the real negative zeros -w^2 of (A^2, B, C, 0)
/// (Im L(jw) = w C (-w^2 - A^2)^-1 B: the crossings a grid can miss, two between neighbours),
/// each refined on L itself.
/// @throws std::invalid_argument if L is not single-input single-output; std::domain_error if
///         1 + D = 0 (the loop is not well posed) or as gain_crossings.
LoopMargins margins(const StateSpace& loop);

/// A Bode diagram with the margins of every channel taken as a loop (u = -y): what a Bode plot
/// with its margins marked needs, computed with one balancing and one Hessenberg reduction for
/// the response of every channel, which also serves as the margins' phase-crossover grid.
struct BodeDiagram {
  FrequencyResponse response;  ///< on frequency_grid(sys, points)
  /// Per channel, output-major (as transfer_functions): as margins(sys.channel(i, j)), to the
  /// margins' tolerances; empty where 1 + D = 0 (the loop is not well posed).
  std::vector<std::optional<LoopMargins>> margins;
};

/// @throws std::invalid_argument if points < 2; std::domain_error as frequency_response (a grid
///         point on a pole) or as gain_crossings.
BodeDiagram bode(const StateSpace& sys, int points = 200);

/// The bandwidth of a single channel: the first frequency where |G| falls `dbdrop` dB below |G(0)|,
/// to |G(0)| 10^(dbdrop / 20) (MATLAB's, Octave's and python-control's definition: -3 dB is
/// 0.70795 |G(0)|; the half-power point |G(0)| / sqrt 2 is dbdrop = -10 log10 2 = -3.0103).
/// Empty if it never does. @throws std::invalid_argument if not single-input single-output, or if
/// dbdrop is not finite and < 0; std::domain_error if G(0) is zero or infinite (a zero or a pole
/// at s = 0, z = 1).
std::optional<double> bandwidth(const StateSpace& sys, double dbdrop = -3.0);

/// The sensitivity peak Ms = max_w |1 / (1 + L(jw))| of the loop u = -y around L: the inverse of
/// the smallest distance of the Nyquist curve to -1. @throws ControlError not_stable if the
/// closed loop is not stable; otherwise as margins().
PeakGain sensitivity_peak(const StateSpace& loop, double rtol = 1e-9);

}  // namespace plantkit
