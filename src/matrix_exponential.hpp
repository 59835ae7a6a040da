#pragma once
// The matrix exponential, accurate for stiff matrices too. Internal to src/ (c2d and the time
// responses).

#include <functional>
#include <string>

#include <Eigen/Core>

namespace plantkit::detail {

/// exp(M) for a real square M. Eigen's scaling and squaring (Pade 13, Higham 2005) where it
/// squares at most 8 times. Beyond, where every squaring doubles the relative error of the slow
/// components (a mode of rate 1 beside one of 1e12 lost 5 digits, and [-a 1; 0 0] came out as 0
/// for a >= 1e20), the same on the complex Schur form T of M (LAPACK's zgees), with T's diagonal
/// and first superdiagonal recomputed exactly after every squaring (Al-Mohy and Higham, SIAM J.
/// Matrix Anal. Appl. 31, 2009, code fragment 2.1), then U exp(T) U^H.
/// @throws std::domain_error, starting with what(), if |M|_1 is beyond 1e300 or not finite: the
///         exponential is not representable (and the count of squarings would come from an
///         infinite norm).
Eigen::MatrixXd expm(const Eigen::MatrixXd& M, const std::function<std::string()>& what);

}  // namespace plantkit::detail
