#pragma once
/// @file
/// Discretisation of linear models, c2d, and its inverse, d2c. A discrete model is a StateSpace
/// with its sample time (StateSpace::sample_time() > 0); every analysis function reads it
/// (stability about the unit circle, transfer functions in z, DC gain at z = 1), so a continuous
/// and a discrete model cannot be mixed by accident: c2d refuses a discrete model, d2c a
/// continuous one, lqr a discrete one, dlqr a continuous one.
///
/// Each method works on the balanced model (powers of 2 in the state, input and output units and
/// in the time unit, with the sample time in that unit), so that badly scaled units lose nothing.

#include <string_view>

#include "plantkit/linear_model.hpp"

namespace plantkit {

enum class Discretization {
  zoh,      ///< zero-order hold: exact for piecewise-constant input (matrix exponential)
  foh,      ///< first-order hold (triangle): exact for piecewise-linear input
  tustin,   ///< bilinear s = (2/Ts) (z - 1) / (z + 1), optionally pre-warped at one frequency
  matched,  ///< pole-zero matching z = exp(s Ts), single channel, the low-frequency gain kept
  impulse,  ///< impulse invariance: the discrete impulse response is Ts times the sampled one
};

/// "zoh", "foh", "tustin", "matched", "impulse".
std::string_view to_string(Discretization m);

/// The method named `name` (as to_string spells it). @throws std::invalid_argument naming the choices.
Discretization discretization_from_string(std::string_view name);

/// The discrete model of `sys` at sample time `Ts` [s] (same states for zoh, foh, tustin and
/// impulse; a controllable canonical realisation of the matched transfer function).
///   zoh:     Ad = exp(A Ts), Bd = int_0^Ts exp(A t) dt B, from exp([A B; 0 0] Ts); C, D kept.
///   foh:     from E = exp([A Ts, B Ts, 0; 0, 0, I; 0, 0, 0]) with blocks Phi = E11, G1 = E12,
///            G2 = E13: Ad = Phi, Bd = G1 - G2 + Phi G2, Cd = C, Dd = D + C G2 (the state shifted
///            by G2 u[k] so that the model is causal).
///   tustin:  Ad = (I - A h/2)^-1 (I + A h/2), Bd = (I - A h/2)^-1 B h, Cd = C (I - A h/2)^-1,
///            Dd = D + Cd B h/2, with h = Ts, or h = 2 tan(w Ts / 2) / w pre-warped at `prewarp` = w
///            [rad/s] (then G(j w) is matched exactly at w; needs 0 < w < pi / Ts).
///   matched: poles and finite zeros mapped by exp(s Ts), the zeros at infinity but one to z = -1,
///            the gain matched at low frequency (at s = 0 and z = 1, the factors there excluded).
///   impulse: Ad = exp(A Ts), Bd = Ad B Ts, Cd = C, Dd = C B Ts (strictly proper models only).
/// @throws std::invalid_argument if Ts is not finite and > 0, if `sys` is already discrete, if the
///         pre-warp frequency is not in (0, pi / Ts) or is given for another method, for matched
///         with more than one input or output, for impulse with D != 0;
///         std::domain_error if tustin's I - A h/2 is singular (an eigenvalue of A at 2/h) or the
///         result is not finite.
StateSpace c2d(const StateSpace& sys, double Ts, Discretization method = Discretization::zoh, double prewarp = 0.0);

/// The continuous model whose c2d at the model's sample time is `sys` (zoh, foh or tustin).
///   zoh:    [A B; 0 0] = log([Ad Bd; 0 I]) / Ts (principal matrix logarithm); C, D kept.
///   foh:    A = log(Ad) / Ts; B from Bd = (P1 - P2 + Ad P2) B and D = Dd - C P2 B, where
///           [Phi P1 P2] is the first block row of exp([A Ts, Ts I, 0; 0 0 I; 0 0 0]).
///   tustin: the inverse of c2d's tustin, with W = I + Ad: A = (2/h)(I - 2 W^-1), B = 2 W^-1 Bd / h,
///           C = 2 Cd W^-1, D = Dd - C Bd / 2.
/// @throws std::invalid_argument if `sys` is continuous or the method is not zoh, foh or tustin;
///         std::domain_error for zoh and foh when Ad has an eigenvalue at 0 or on the negative real axis
///         (no real logarithm: the model is not the zoh sampling of a real continuous one), for
///         tustin when Ad has an eigenvalue at -1.
StateSpace d2c(const StateSpace& sys, Discretization method = Discretization::zoh, double prewarp = 0.0);

}  // namespace plantkit
