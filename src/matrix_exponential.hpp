#pragma once
// The matrix exponential and logarithm, accurate for stiff matrices too. Internal to src/ (c2d,
// d2c and the time responses).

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

/// The principal logarithm of a real square M with no eigenvalue on the closed negative real axis
/// (the caller checks), by the inverse scaling and squaring on its complex Schur form T (zgees):
/// s square roots of T until T^(1/2^s) - I is small, the [7/7] Pade approximant of log(I + X) (as
/// 7-point Gauss-Legendre quadrature of X (I + t X)^-1), times 2^s (Al-Mohy and Higham, SIAM J.
/// Sci. Comput. 34, 2012, Algorithm 4.1, with the norm of X in place of their estimates). The
/// diagonal of T^(1/2^s) - I, its first superdiagonal, and those of the logarithm are computed
/// exactly from T's: Eigen's log() (Schur-Parlett) puts eigenvalues within 0.1 of each other in
/// one block and takes its roots without them, and on a stiff model's samples (eigenvalues
/// e^-30 .. 1) it lost up to 8 digits.
/// @throws std::domain_error, starting with what(), if the square roots do not bring T near I
///         (entries beyond ~1e100 against its eigenvalues).
Eigen::MatrixXd logm(const Eigen::MatrixXd& M, const std::function<std::string()>& what);

}  // namespace plantkit::detail
