#pragma once
/// @file
/// Balancing a state-space model before any decision is taken on it: diagonal changes of state,
/// input and output units and of the time unit, all by powers of 2 (so that balancing itself
/// adds no rounding), which make the entries of the system matrix [A B; C D] comparable.
/// Transfer functions, zeros, orders and verdicts are invariant under it; the analysis reports
/// them for the original model.

#include <Eigen/Core>

#include "plantkit/linear_model.hpp"

namespace plantkit {

/// The scaling of a balanced model:
///   A_b = 2^-e Tx^-1 A Tx,  B_b = 2^-e Tx^-1 B Tu,  C_b = Ty^-1 C Tx,  D_b = Ty^-1 D Tu,
/// with Tx = diag(state), Tu = diag(input), Ty = diag(output), e = frequency_exponent: the model
/// in the units x = Tx x_b, u = Tu u_b, y = Ty y_b and the frequency s = 2^e s_b, so that
/// G(s) = Ty G_b(s / 2^e) Tu^-1, poles and zeros are 2^e times those of the balanced model.
struct SystemScaling {
  Eigen::VectorXd state, input, output;  ///< powers of 2
  int frequency_exponent = 0;           ///< e
};

/// A balanced model and the scaling that relates it to the original.
struct BalancedSystem {
  StateSpace system;
  SystemScaling scaling;
};

/// Balances `sys`: the states as SLICOT TB01ID does (the rows of [A B] and the columns of [A; C]
/// equilibrated by a diagonal similarity, the diagonal of A excluded), each input column of
/// [B; D] and output row of [C D] brought to a largest entry in [1, 2), and the time unit chosen
/// so that the largest entry of A is in [1, 2) (continuous time only: a discrete model keeps
/// e = 0 and its sample time); repeated until nothing changes (at most 20 sweeps), from Curtis
/// and Reid's scaling of the system matrix (which does not depend on the units given), kept
/// instead where the sweeps would spread the entries over 2^20 more (docs/transfer-functions.md,
/// section 1). Exact: every factor is a normal power of 2 and every entry of `sys` is recovered
/// bit for bit from the balanced model; where the sweeps (or the start) would break that, which
/// only entries spanning most of the double range do, the start (or the model as given) is kept.
BalancedSystem balance(const StateSpace& sys);

}  // namespace plantkit
