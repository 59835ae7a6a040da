#include "plantkit/control_design.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <string>
#include <vector>

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <Eigen/QR>

#include "control_checks.hpp"
#include "numeric.hpp"
#include "plantkit/balance.hpp"
#include "plantkit/eigenvalues.hpp"
#include "plantkit/format.hpp"
#include "plantkit/structure.hpp"
#include "staircase.hpp"

namespace plantkit {

using Eigen::Index;
using Eigen::MatrixXcd;
using Eigen::MatrixXd;
using Eigen::VectorXcd;
using cd = std::complex<double>;
using detail::eps;

namespace {

// An error of care/dare, renamed for the function the user called ("care: ..." becomes
// "lqr: ..."). The estimator problems are the regulator problems of the dual system (dual =
// true): an error about (A, B) is one about (C, A), and says so.
[[noreturn]] void rethrow_as(const ControlError& e, const char* fn, bool dual = false) {
  std::string what = e.what();
  const std::size_t colon = what.find(": ");
  what = std::string(fn) + (colon == std::string::npos ? ": " + what : what.substr(colon));
  if (dual && e.reason() == ControlFailure::not_stabilizable) {
    const std::size_t at = what.find("(A, B) is not stabilizable");
    if (at != std::string::npos) what.replace(at, 26, "(C, A) is not detectable");
  }
  throw ControlError(e.reason(), what);
}

// A continuous-time design refuses a discrete model and a discrete one a continuous model.
void require_time_domain(const char* fn, const StateSpace& sys, bool discrete) {
  if (sys.is_discrete() == discrete) return;
  throw ControlError(ControlFailure::wrong_time_domain,
                     std::string(fn) + (discrete ? ": the model is continuous-time; discretise it first (c2d) or use " +
                                                       std::string(fn).substr(1)
                                                 : ": the model is discrete-time (sample time " + format_short(sys.sample_time()) +
                                                       " s); use d" + std::string(fn)));
}

MatrixXd or_zero(const Eigen::Ref<const MatrixXd>& M, Index rows, Index cols) {
  return M.size() == 0 ? MatrixXd::Zero(rows, cols) : MatrixXd(M);
}

}  // namespace

LqrResult lqr(const StateSpace& sys, const Eigen::Ref<const MatrixXd>& Q, const Eigen::Ref<const MatrixXd>& R,
              const Eigen::Ref<const MatrixXd>& N) {
  require_time_domain("lqr", sys, false);
  detail::require_weights("lqr", "Q", "R", "N", Q, R, or_zero(N, sys.nx(), sys.nu()));
  RiccatiSolution s = [&] {
    try {
      return care(sys.A(), sys.B(), Q, R, N);
    } catch (const ControlError& e) {
      rethrow_as(e, "lqr");
    }
  }();
  LqrResult r;
  r.K = std::move(s.K);
  r.S = std::move(s.X);
  r.closed_loop_eigenvalues = std::move(s.closed_loop_eigenvalues);
  // The stabilising solution: the closed loop is asymptotically stable (its eigenvalues were
  // checked off the imaginary axis), or care() has thrown.
  r.closed_loop_stability = Stability::asymptotically_stable;
  r.residual = s.residual;
  return r;
}

LqrResult dlqr(const Eigen::Ref<const MatrixXd>& A, const Eigen::Ref<const MatrixXd>& B, const Eigen::Ref<const MatrixXd>& Q,
               const Eigen::Ref<const MatrixXd>& R, const Eigen::Ref<const MatrixXd>& N) {
  RiccatiSolution s = [&] {
    try {
      detail::require_weights("dlqr", "Q", "R", "N", Q, R, or_zero(N, A.rows(), B.cols()));
      return dare(A, B, Q, R, N);
    } catch (const ControlError& e) {
      rethrow_as(e, "dlqr");
    }
  }();
  return LqrResult{std::move(s.K), std::move(s.X), std::move(s.closed_loop_eigenvalues), Stability::asymptotically_stable,
                   s.residual};
}

LqrResult dlqr(const StateSpace& sys, const Eigen::Ref<const MatrixXd>& Q, const Eigen::Ref<const MatrixXd>& R,
               const Eigen::Ref<const MatrixXd>& N) {
  require_time_domain("dlqr", sys, true);
  return dlqr(sys.A(), sys.B(), Q, R, N);
}

namespace {

EstimatorResult estimator(const char* fn, bool discrete, const MatrixXd& A, const MatrixXd& C,
                          const Eigen::Ref<const MatrixXd>& Gin, const Eigen::Ref<const MatrixXd>& Qn,
                          const Eigen::Ref<const MatrixXd>& Rn, const Eigen::Ref<const MatrixXd>& Nnin) {
  const Index n = A.rows(), p = C.rows();
  if (n == 0 || p == 0) throw ControlError(ControlFailure::mis_sized, std::string(fn) + ": the model needs states and outputs");
  const MatrixXd G = Gin.size() == 0 ? MatrixXd::Identity(n, n) : MatrixXd(Gin);
  detail::require_shape(fn, "G", G, n, G.cols());
  const Index w = G.cols();
  detail::require_shape(fn, "Qn", Qn, w, w);
  detail::require_shape(fn, "Rn", Rn, p, p);
  const MatrixXd Nn = or_zero(Nnin, w, p);
  detail::require_shape(fn, "Nn", Nn, w, p);
  detail::require_weights(fn, "Qn", "Rn", "Nn", Qn, Rn, Nn);
  RiccatiSolution s = [&] {
    const MatrixXd Qx = G * (0.5 * (Qn + Qn.transpose())) * G.transpose();
    try {
      return discrete ? dare(A.transpose(), C.transpose(), 0.5 * (Qx + Qx.transpose()), Rn, G * Nn)
                      : care(A.transpose(), C.transpose(), 0.5 * (Qx + Qx.transpose()), Rn, G * Nn);
    } catch (const ControlError& e) {
      rethrow_as(e, fn, true);
    }
  }();
  EstimatorResult r;
  r.L = s.K.transpose();
  r.P = std::move(s.X);
  r.estimator_eigenvalues = std::move(s.closed_loop_eigenvalues);
  r.residual = s.residual;
  return r;
}

}  // namespace

EstimatorResult lqe(const StateSpace& sys, const Eigen::Ref<const MatrixXd>& G, const Eigen::Ref<const MatrixXd>& Qn,
                    const Eigen::Ref<const MatrixXd>& Rn, const Eigen::Ref<const MatrixXd>& Nn) {
  require_time_domain("lqe", sys, false);
  return estimator("lqe", false, sys.A(), sys.C(), G, Qn, Rn, Nn);
}

EstimatorResult dlqe(const Eigen::Ref<const MatrixXd>& A, const Eigen::Ref<const MatrixXd>& C,
                     const Eigen::Ref<const MatrixXd>& G, const Eigen::Ref<const MatrixXd>& Qn,
                     const Eigen::Ref<const MatrixXd>& Rn, const Eigen::Ref<const MatrixXd>& Nn) {
  detail::require_shape("dlqe", "A", A, A.rows(), A.rows());
  detail::require_shape("dlqe", "C", C, C.rows(), A.rows());
  return estimator("dlqe", true, A, C, G, Qn, Rn, Nn);
}

// ---- pole placement ---------------------------------------------------------------------------

namespace {

// One requested pole: its value (balanced units), the basis of the eigenvectors allowed for it,
// and its conjugate partner (the partner's eigenvector is the conjugate of this one's).
struct Slot {
  cd lambda;
  MatrixXcd S;  // orthonormal columns: the vectors x with (A - lambda I) x in range(B)
  bool real = true;
  Index partner = -1;
  bool leader = true;  // the first of a pair (or a real pole): the sweep updates it
};

// The orthonormal null space of M (rows x n) from a column-pivoted QR of M^H: real for a real M.
template <class Matrix>
MatrixXcd null_space(const Matrix& M, Index n) {
  if (M.rows() == 0) return MatrixXcd::Identity(n, n);
  Eigen::ColPivHouseholderQR<Matrix> qr(M.adjoint());
  qr.setThreshold(1e-10);
  const Index rank = qr.rank();
  const Matrix Qf = qr.householderQ() * Matrix::Identity(n, n);
  return Qf.rightCols(n - rank).template cast<cd>();
}

// The eigenvector of a single-input controllable pair in staircase form (At upper Hessenberg
// with a nonzero subdiagonal, Bt = beta e1) for the pole lambda: rows 2..n of
// (At - lambda I) x = 0 fix it up to scale, by back substitution from x_n = 1. Unit norm.
Eigen::VectorXcd hessenberg_eigenvector(const MatrixXd& At, cd lambda) {
  const Index n = At.rows();
  Eigen::VectorXcd x = Eigen::VectorXcd::Zero(n);
  x(n - 1) = 1.0;
  for (Index k = n - 1; k >= 1; --k) {
    cd sum = (At(k, k) - lambda) * x(k);
    for (Index j = k + 1; j < n; ++j) sum += At(k, j) * x(j);
    x(k - 1) = -sum / At(k, k - 1);
    // Keep the entries representable when the subdiagonal is small (only the direction matters).
    if (std::abs(x(k - 1)) > 1e150) x.tail(n - k + 1) *= 1e-150;
  }
  return x / x.norm();
}

double abs_det(const MatrixXcd& X) { return std::abs(X.partialPivLu().determinant()); }

// The eigenvector x = S c (|c| = 1) of a conjugate pair (i, partner), whose partner's is conj(x),
// chosen as one: the x that maximises |det X| with the other columns fixed. They are closed under
// conjugation, so the complement of their span has a real orthonormal basis N = [n1 n2] (the last
// two of it), and |det X| is proportional to |det [N'x, N'conj(x)]| = 2 |Im(w1 conj(w2))| with
// w = N'x = G c, G = N'S: a Hermitian form c^H G^H H G c (H = [0 i/2; -i/2 0]), largest in
// modulus at an eigenvector of G^H H G. (The normal of the other n - 1 columns, which a real pole
// takes, can come out real for a complex pole, and then x = conj(x): with B of full row rank,
// where S is all of C^n, 3 x 3 problems with a pair and a real pole ended with dependent
// eigenvectors and were refused.)
Eigen::VectorXcd pair_vector(const MatrixXcd& X, Index i, Index partner, const MatrixXcd& S) {
  const Index n = X.rows();
  MatrixXd others(n, 2 * (n - 2));
  for (Index j = 0, k = 0; j < n; ++j) {
    if (j == i || j == partner) continue;
    others.col(k++) = X.col(j).real();
    others.col(k++) = X.col(j).imag();
  }
  MatrixXd Q = MatrixXd::Identity(n, n);
  if (others.cols() > 0) {
    Eigen::ColPivHouseholderQR<MatrixXd> qr(others);
    Q = qr.householderQ() * MatrixXd::Identity(n, n);
  }
  const MatrixXcd G = Q.rightCols(2).transpose().cast<cd>() * S;
  MatrixXcd H = MatrixXcd::Zero(2, 2);
  H(0, 1) = cd(0.0, 0.5);
  H(1, 0) = cd(0.0, -0.5);
  const Eigen::SelfAdjointEigenSolver<MatrixXcd> es(MatrixXcd(G.adjoint() * H * G));
  const Eigen::Index last = es.eigenvalues().size() - 1;
  const Eigen::Index best = std::abs(es.eigenvalues()(0)) >= std::abs(es.eigenvalues()(last)) ? 0 : last;
  return S * es.eigenvectors().col(best);
}

// Kautsky-Nichols-Van Dooren method 0 for the balanced pair (A, B) with B = U0 Z, U = [U0 U1]
// orthogonal and r = rank B: the eigenvector of each pole lies in the null space of
// U1' (A - lambda I); each eigenvector in turn is replaced by the allowed direction closest to
// the normal of the others, which increases |det X| (unit columns). Real poles keep real
// vectors; a conjugate pair keeps conjugate ones, updated together (pair_vector). Writes X,
// returns the number of sweeps.
int robust_eigenvectors(const MatrixXd& A, const MatrixXd& U1, Index r, const std::vector<cd>& lam,
                        const std::vector<bool>& is_real, const std::vector<Index>& partner, double scale,
                        const std::vector<cd>& want, MatrixXcd& X) {
  const Index n = A.rows();
  // The allowed eigenvectors of each pole, and a first choice: the copies of a repeated pole
  // start from different basis vectors.
  std::vector<Slot> slots(static_cast<std::size_t>(n));
  for (Index i = 0; i < n; ++i) {
    auto& s = slots[static_cast<std::size_t>(i)];
    s.lambda = lam[static_cast<std::size_t>(i)];
    s.real = is_real[static_cast<std::size_t>(i)];
    s.partner = partner[static_cast<std::size_t>(i)];
    s.leader = s.real || s.partner > i;
  }
  for (Index i = 0; i < n; ++i) {
    auto& s = slots[static_cast<std::size_t>(i)];
    if (!s.leader) continue;
    MatrixXcd M = U1.transpose().cast<cd>() * A.cast<cd>();
    M -= s.lambda * U1.transpose().cast<cd>();
    // A real basis for a real pole, so that its eigenvector stays real.
    s.S = s.real ? null_space(MatrixXd(M.real()), n) : null_space(M, n);
    if (s.S.cols() == 0) {
      throw ControlError(ControlFailure::placement_failed, "place: no eigenvector can be assigned to the pole " +
                                                               format_short(want[static_cast<std::size_t>(i)]));
    }
    int copy = 0;
    for (Index j = 0; j < i; ++j) copy += slots[static_cast<std::size_t>(j)].leader && std::abs(slots[static_cast<std::size_t>(j)].lambda - s.lambda) <= 1e-10 * scale;
    // A complex pole needs a complex vector (its conjugate is its partner's): mix two basis vectors.
    X.col(i) = s.S.col(copy % s.S.cols());
    if (!s.real && s.S.cols() >= 2) X.col(i) = (s.S.col(copy % s.S.cols()) + cd(0.0, 1.0) * s.S.col((copy + 1) % s.S.cols())) / std::sqrt(2.0);
    if (s.partner >= 0) {
      auto& t = slots[static_cast<std::size_t>(s.partner)];
      t.S = s.S.conjugate();
      X.col(s.partner) = X.col(i).conjugate();
    }
  }
  if (r <= 1) return 0;
  int sweeps = 0;
  double det = abs_det(X);
  for (int sweep = 0; sweep < 100; ++sweep) {
    for (Index i = 0; i < n; ++i) {
      auto& s = slots[static_cast<std::size_t>(i)];
      if (!s.leader || s.S.cols() == 1) continue;
      Eigen::VectorXcd x;
      if (s.real) {
        // The allowed real direction closest to the normal y of the other n - 1 columns.
        MatrixXcd others(n, n - 1);
        for (Index j = 0, k = 0; j < n; ++j)
          if (j != i) others.col(k++) = X.col(j);
        const Eigen::HouseholderQR<MatrixXcd> qr(others);
        const Eigen::VectorXcd y = (qr.householderQ() * MatrixXcd::Identity(n, n)).col(n - 1);
        const Eigen::VectorXcd a = s.S * (s.S.adjoint() * Eigen::VectorXcd(y.real().cast<cd>()));
        const Eigen::VectorXcd b = s.S * (s.S.adjoint() * Eigen::VectorXcd(y.imag().cast<cd>()));
        x = a.norm() >= b.norm() ? a : b;
      } else {
        x = pair_vector(X, i, s.partner, s.S);  // every complex pole has its partner (checked in place())
      }
      if (!(x.norm() > 1e-12)) continue;
      X.col(i) = x / x.norm();
      if (s.partner >= 0) X.col(s.partner) = X.col(i).conjugate();
    }
    ++sweeps;
    const double next = abs_det(X);
    const bool done = next - det <= 1e-6 * next;
    det = next;
    if (done) break;
  }
  return sweeps;
}

// Nearest-neighbour matching of b to a: max |a_i - b_j| over the matched pairs, and the
// matched b per a. The distances are moduli, not their squares: poles of 1e200 placed to
// rounding are 1e185 apart, whose square overflowed and refused the gain ("miss the requested
// ones by inf").
double match_error(const VectorXcd& a, const VectorXcd& b, std::vector<Index>* which = nullptr) {
  std::vector<bool> used(static_cast<std::size_t>(b.size()), false);
  double worst = 0.0;
  if (which) which->assign(static_cast<std::size_t>(a.size()), -1);
  for (Index i = 0; i < a.size(); ++i) {
    Index best = -1;
    double d = 0.0;
    for (Index j = 0; j < b.size(); ++j) {
      if (used[static_cast<std::size_t>(j)]) continue;
      const double dj = std::abs(a(i) - b(j));
      if (best < 0 || dj < d) best = j, d = dj;
    }
    if (best < 0) break;
    used[static_cast<std::size_t>(best)] = true;
    if (which) (*which)[static_cast<std::size_t>(i)] = best;
    worst = std::max(worst, d);
  }
  return worst;
}

// The achieved poles' check, in the model's units. A gain is refused when its closed loop misses
// the requested poles by more than the rounding of A - B K can explain (`allowed`: first order,
// through the eigenvector conditioning) or, whatever the rounding explains, by more than a tenth
// of the problem's scale (the largest requested pole or |A| in balanced units: MATLAB's `place`
// warns at 10 %). The first bound grows with |B K|, so a nearly uncontrollable pair's huge gain
// passed it while missing poles of size 6 by 512 (a random 6-state model, |K| = 5e10).
void require_placed(const PlacementResult& res, double allowed, const std::vector<cd>& lam, const MatrixXd& Ab, int e,
                    const std::string& conditioning) {
  if (!(res.max_error <= allowed)) {
    throw ControlError(ControlFailure::placement_failed, "place: the closed-loop poles miss the requested ones by " +
                                                             format_short(res.max_error) + " (" + conditioning + ")");
  }
  double reach = Ab.norm();
  for (const cd& l : lam) reach = std::max(reach, std::abs(l));
  reach = detail::ldexp(reach, e);
  if (!(res.max_error <= 0.1 * reach)) {
    throw ControlError(ControlFailure::placement_failed,
                       detail::cat({"place: the closed-loop poles miss the requested ones by ", format_short(res.max_error),
                                    ", more than a tenth of the problem's scale ", format_short(reach), " (", conditioning,
                                    ", |K| = ", format_short(res.K.norm()),
                                    "): the inputs barely reach a mode, and no gain in double precision places these poles"}));
  }
}

}  // namespace

// One input with a repeated pole: the closed loop has a Jordan block and no eigenvector basis, so
// the gain comes from Ackermann's formula in the staircase coordinates, where it is well posed:
// the controllability matrix of (A_t, beta e1) is upper triangular with last entry
// beta h_21 h_32 ... h_n,n-1, so K_t = e_n' p(A_t) / (beta prod h_k+1,k) with
// p(s) = prod (s - lambda_i), applied to the row e_n' one real factor (or the real quadratic of
// a conjugate pair) at a time. The closed loop's eigenvector condition is reported as that of its
// computed eigenvectors (a Jordan block of size k spreads its eigenvalues by about eps^(1/k), and
// the check of the achieved poles allows for that).
PlacementResult place_repeated(const detail::Staircase& st, const std::vector<cd>& lam, const std::vector<Index>& partner,
                               const MatrixXd& Ab, const MatrixXd& Bb, const Eigen::VectorXd& tx, const Eigen::VectorXd& tu,
                               int e, int multiplicity, PlacementResult res) {
  const Index n = Ab.rows();
  const MatrixXd& H = st.At;
  Eigen::RowVectorXd row = Eigen::RowVectorXd::Zero(n);
  row(n - 1) = 1.0;
  double denominator = st.Bt(0, 0);
  for (Index k = 1; k < n; ++k) denominator *= H(k, k - 1);
  for (Index i = 0; i < n; ++i) {
    const auto ui = static_cast<std::size_t>(i);
    const Index j = partner[ui];
    if (j >= 0 && j < i) continue;  // the pair's quadratic was applied at its first member
    const Eigen::RowVectorXd rh = row * H;
    if (j < 0) {
      row = rh - lam[ui].real() * row;
    } else {
      row = rh * H - 2.0 * lam[ui].real() * rh + std::norm(lam[ui]) * row;
    }
  }
  const Eigen::RowVectorXd kt = row / denominator;
  const MatrixXd Kb = kt * st.Q().transpose();
  res.K = tu.asDiagonal() * Kb * tx.cwiseInverse().asDiagonal();
  if (!res.K.allFinite()) throw ControlError(ControlFailure::placement_failed, "place: the gain overflows");
  const MatrixXd closed = Ab - Bb * Kb;
  const Eigen::EigenSolver<MatrixXd> es(closed, true);
  if (es.info() != Eigen::Success) throw ControlError(ControlFailure::placement_failed, "place: the closed-loop eigenvalues did not converge");
  MatrixXcd X = es.eigenvectors();
  for (Index i = 0; i < n; ++i) X.col(i).normalize();
  const Eigen::SelfAdjointEigenSolver<MatrixXcd> gram(MatrixXcd(X.adjoint() * X), Eigen::EigenvaluesOnly);
  const double lo = gram.eigenvalues()(0), hi = gram.eigenvalues()(n - 1);
  res.eigenvector_condition = lo > 0.0 ? std::min(std::max(1.0, std::sqrt(hi / lo)), 1.0 / eps) : 1.0 / eps;
  VectorXcd achieved = es.eigenvalues();
  for (Index i = 0; i < n; ++i) achieved(i) = detail::ldexp(achieved(i), e);
  res.achieved = detail::sorted(achieved);
  res.max_error = match_error(res.requested, res.achieved);
  // A perturbation d of A - B K moves a k-fold eigenvalue of a Jordan block by about d^(1/k).
  const double size = Ab.norm() + (Bb * Kb).norm();
  const double allowed = detail::ldexp(std::pow(1e3 * static_cast<double>(n) * eps, 1.0 / multiplicity) * size, e);
  require_placed(res, allowed, lam, Ab, e, "a pole repeated " + std::to_string(multiplicity) + " times");
  return res;
}

PlacementResult place(const StateSpace& sys, const std::vector<cd>& poles) {
  const Index n = sys.nx(), m = sys.nu();
  if (n == 0) throw ControlError(ControlFailure::mis_sized, "place: the model has no states");
  if (m == 0) throw ControlError(ControlFailure::mis_sized, "place: the model has no inputs");
  if (static_cast<Index>(poles.size()) != n) {
    throw ControlError(ControlFailure::mis_sized, "place: " + std::to_string(poles.size()) + " poles for " +
                                                      std::to_string(n) + " states (give one per state)");
  }
  for (const cd& p : poles) {
    if (!detail::is_finite(p)) throw ControlError(ControlFailure::invalid_poles, "place: the pole " + format_short(p) + " is not finite");
  }
  // Conjugate pairs: each complex pole needs its conjugate (to 1e-12 relative), used once.
  std::vector<cd> want = poles;
  std::vector<Index> partner(static_cast<std::size_t>(n), -1);
  std::vector<bool> is_real(static_cast<std::size_t>(n), false);
  for (Index i = 0; i < n; ++i) {
    const cd p = want[static_cast<std::size_t>(i)];
    if (std::abs(p.imag()) <= 1e-14 * std::abs(p)) {
      want[static_cast<std::size_t>(i)] = cd(p.real(), 0.0);
      is_real[static_cast<std::size_t>(i)] = true;
    }
  }
  for (Index i = 0; i < n; ++i) {
    const auto ui = static_cast<std::size_t>(i);
    if (is_real[ui] || partner[ui] >= 0) continue;
    for (Index j = i + 1; j < n; ++j) {
      const auto uj = static_cast<std::size_t>(j);
      if (is_real[uj] || partner[uj] >= 0) continue;
      if (std::abs(want[uj] - std::conj(want[ui])) <= 1e-12 * std::abs(want[ui])) {
        partner[ui] = j;
        partner[uj] = i;
        want[uj] = std::conj(want[ui]);
        break;
      }
    }
    if (partner[ui] < 0) {
      throw ControlError(ControlFailure::invalid_poles, "place: the poles are not closed under conjugation: " +
                                                            format_short(want[ui]) + " has no partner " +
                                                            format_short(std::conj(want[ui])));
    }
  }

  // Balanced units: A_b = 2^-e Tx^-1 A Tx, B_b = 2^-e Tx^-1 B Tu; poles 2^-e p; K = Tu K_b Tx^-1.
  const BalancedSystem bal = balance(StateSpace(sys.A(), sys.B(), MatrixXd::Zero(0, n), MatrixXd::Zero(0, m)));
  const MatrixXd& Ab = bal.system.A();
  const MatrixXd& Bb = bal.system.B();
  const int e = bal.scaling.frequency_exponent;
  std::vector<cd> lam(want.size());
  for (std::size_t i = 0; i < want.size(); ++i) lam[i] = detail::ldexp(want[i], -e);

  // The controllability staircase of the balanced pair: its order says which modes the inputs
  // move; for one input and a controllable pair its A is Hessenberg and gives the gain directly.
  const detail::Staircase st = detail::staircase(Ab, Bb, Tolerances{});
  const bool single_input = m == 1 && st.order == n;
  // Otherwise B_b = U0 Z with U0 orthonormal n x r, r = rank B.
  MatrixXd U0, U1, Z;
  Index r = 1;
  if (!single_input) {
    Eigen::ColPivHouseholderQR<MatrixXd> bqr;
    bqr.setThreshold(1e-10);
    bqr.compute(Bb);
    r = bqr.rank();
    const MatrixXd U = bqr.householderQ() * MatrixXd::Identity(n, n);
    U0 = U.leftCols(r);
    U1 = U.rightCols(n - r);
    Z = MatrixXd(bqr.matrixR().topRows(r).triangularView<Eigen::Upper>()) * bqr.colsPermutation().transpose();
  }

  const double scale = Ab.norm() + 1.0;
  int multiplicity = 1;  // the most copies of one pole
  for (Index i = 0; i < n; ++i) {
    int copies = 0;
    for (Index j = 0; j < n; ++j) copies += std::norm(lam[static_cast<std::size_t>(i)] - lam[static_cast<std::size_t>(j)]) <= 1e-20 * scale * scale;
    multiplicity = std::max(multiplicity, copies);
    // One input places any multiplicity (a Jordan block: below), and so do inputs that act in
    // one direction only (rank B = 1: below); the robust method needs a direction of its own for
    // each copy. (With modes the inputs cannot move, the placement on the controllable part below
    // checks its own poles.)
    if (copies > r && !single_input && st.order == n && r > 1) {
      throw ControlError(ControlFailure::multiplicity_above_rank,
                         "place: the pole " + format_short(want[static_cast<std::size_t>(i)]) + " is repeated " +
                             std::to_string(copies) + " times, more than rank B = " + std::to_string(r));
    }
  }
  // Modes the inputs cannot move must be among the poles (they stay where they are).
  std::vector<bool> hidden_match(static_cast<std::size_t>(n), false);
  if (st.order < n) {
    const VectorXcd hidden = eigenvalues(st.At.bottomRightCorner(n - st.order, n - st.order));
    for (Index k = 0; k < hidden.size(); ++k) {
      Index best = -1;
      for (Index i = 0; i < n; ++i) {
        if (hidden_match[static_cast<std::size_t>(i)]) continue;
        if (std::abs(lam[static_cast<std::size_t>(i)] - hidden(k)) <= 1e-6 * scale) {
          best = i;
          break;
        }
      }
      if (best < 0) {
        throw ControlError(ControlFailure::uncontrollable_mode,
                           "place: the mode " + format_short(detail::ldexp(hidden(k), e)) +
                               " of A is uncontrollable and not among the poles: no gain moves it");
      }
      hidden_match[static_cast<std::size_t>(best)] = true;
    }
  }

  // The closed-loop eigenvectors X (unit columns): unique for one input, chosen by the robust
  // method for several.
  PlacementResult res;
  const Eigen::VectorXd& tx = bal.scaling.state;
  const Eigen::VectorXd& tu = bal.scaling.input;
  VectorXcd req(n);
  for (Index i = 0; i < n; ++i) req(i) = want[static_cast<std::size_t>(i)];
  res.requested = detail::sorted(req);
  if (single_input && multiplicity > 1) return place_repeated(st, lam, partner, Ab, Bb, tx, tu, e, multiplicity, std::move(res));
  // The gain in balanced units: K and the achieved poles, checked against the requested ones.
  const auto finish = [&](const MatrixXd& Kb, double allowed_extra) -> PlacementResult {
    res.K = tu.asDiagonal() * Kb * tx.cwiseInverse().asDiagonal();
    if (!res.K.allFinite()) throw ControlError(ControlFailure::placement_failed, "place: the gain overflows");
    // The achieved poles from the balanced closed loop (so that units do not move them), back in
    // the original time unit.
    const Eigen::EigenSolver<MatrixXd> es(MatrixXd(Ab - Bb * Kb), false);
    if (es.info() != Eigen::Success) throw ControlError(ControlFailure::placement_failed, "place: the closed-loop eigenvalues did not converge");
    VectorXcd achieved = es.eigenvalues();
    for (Index i = 0; i < n; ++i) achieved(i) = detail::ldexp(achieved(i), e);
    res.achieved = detail::sorted(achieved);
    res.max_error = match_error(res.requested, res.achieved);
    // First-order bound: the rounding of A - B K (about n eps (|A_b| + |B_b K_b|) in balanced
    // units) times the eigenvector conditioning.
    const double allowed = detail::ldexp(1e3 * static_cast<double>(n) * eps * res.eigenvector_condition *
                                             (Ab.norm() + (Bb * Kb).norm()) + allowed_extra,
                                         e);
    require_placed(res, allowed, lam, Ab, e, "eigenvector condition number " + format_short(res.eigenvector_condition));
    return std::move(res);
  };
  if (st.order < n) {
    // Only the controllable part moves. In the staircase coordinates At = Q' A_b Q =
    // [A11 A12; 0 A22], Bt = [B1; 0] with (A11, B1) controllable, the gain [K1 0] leaves A22's
    // modes where they are (the requested poles matched to them above) and places the others on
    // (A11, B1), by this function (in the model's time unit, so that its messages are). Placing
    // on the whole pair instead, the robust method's eigenvectors at a mode that does not move
    // came out dependent: A = diag(1, 2), B = e1 and the poles {2, -1} were refused, and a
    // 3-state model was given a gain of 1.8e16 that missed the poles by 4.
    const Index nc = st.order;
    std::vector<cd> moved;
    for (Index i = 0; i < n; ++i)
      if (!hidden_match[static_cast<std::size_t>(i)]) moved.push_back(want[static_cast<std::size_t>(i)]);
    MatrixXd Kt = MatrixXd::Zero(m, n);
    if (nc > 0) {
      MatrixXd A11 = st.At.topLeftCorner(nc, nc), B1 = st.Bt.topRows(nc);
      detail::ldexp_in_place(A11, e);
      detail::ldexp_in_place(B1, e);
      const PlacementResult part = place(StateSpace(std::move(A11), std::move(B1), MatrixXd::Zero(0, nc), MatrixXd::Zero(0, m)), moved);
      Kt.leftCols(nc) = part.K;  // (A11 - B1 K1 scaled by 2^e: the same K1)
      res.iterations = part.iterations;
      res.eigenvector_condition = part.eigenvector_condition;
    }
    // The modes that stay are where A has them, to the staircase's rounding (up to 1e-6 of |A|
    // for the matching above).
    return finish(Kt * st.Q().transpose(), 1e-6 * scale);
  }
  if (!single_input && r == 1 && multiplicity > 1) {
    // Several inputs acting in one direction, B_b = U0 Z (U0 a unit column, Z a row), and a
    // repeated pole: the closed loop has a Jordan block, which the robust method cannot give (it
    // needs an eigenvector of its own for each copy; refused as multiplicity_above_rank until
    // 2026-12-24, where ControlSystems.jl's test places A = [0 1; -4 -1.2], B = [0 0; 4 4] at
    // -2, -2). The gain of the one input U0 is unique: k from `place` on (A_b, U0), in the model's
    // time unit, and K_b = Z^+ k gives B_b K_b = U0 k, the least-norm gain of B_b doing so.
    MatrixXd A1 = Ab, b1 = U0;
    detail::ldexp_in_place(A1, e);
    detail::ldexp_in_place(b1, e);
    const PlacementResult one = place(StateSpace(std::move(A1), std::move(b1), MatrixXd::Zero(0, n), MatrixXd::Zero(0, 1)), want);
    res.eigenvector_condition = one.eigenvector_condition;
    res.iterations = one.iterations;
    const MatrixXd Kb = Z.transpose() * (one.K / Z.squaredNorm());
    // A k-fold pole of a Jordan block moves by about (rounding)^(1/k), as place_repeated allows.
    return finish(Kb, std::pow(1e3 * static_cast<double>(n) * eps, 1.0 / multiplicity) * (Ab.norm() + (U0 * one.K).norm()));
  }
  MatrixXcd X(n, n);
  if (single_input) {
    for (Index i = 0; i < n; ++i) {
      const Index j = partner[static_cast<std::size_t>(i)];
      X.col(i) = j >= 0 && j < i ? Eigen::VectorXcd(X.col(j).conjugate()) : hessenberg_eigenvector(st.At, lam[static_cast<std::size_t>(i)]);
    }
  } else {
    res.iterations = robust_eigenvectors(Ab, U1, r, lam, is_real, partner, scale, want, X);
  }

  // kappa_2(X) = sqrt(lambda_max / lambda_min) of X^H X (X has unit columns): the conditioning
  // reported, and the test for independent eigenvectors.
  const Eigen::SelfAdjointEigenSolver<MatrixXcd> gram(MatrixXcd(X.adjoint() * X), Eigen::EigenvaluesOnly);
  const double lo = gram.eigenvalues()(0), hi = gram.eigenvalues()(n - 1);
  res.eigenvector_condition = lo > 0.0 ? std::max(1.0, std::sqrt(hi / lo)) : std::numeric_limits<double>::infinity();
  if (!(res.eigenvector_condition < 1e-2 / eps)) {
    throw ControlError(ControlFailure::placement_failed, "place: the closed-loop eigenvectors are linearly dependent (the poles cannot be placed with a diagonalisable closed loop)");
  }
  const Eigen::PartialPivLU<MatrixXcd> xlu(X.transpose());
  Eigen::VectorXcd lv(n);
  for (Index i = 0; i < n; ++i) lv(i) = lam[static_cast<std::size_t>(i)];
  MatrixXd Kb;
  if (single_input) {
    // In staircase coordinates only the first row of A_t - B_t K_t is moved: with
    // B_t = beta e1, beta (K_t x_i) = ((A_t - lambda_i I) x_i)_1 for every pole, so
    // K_t = rho X^-1 / beta, and K_b = K_t Q^T.
    const Eigen::VectorXcd rho = (st.At.row(0).cast<cd>() * X).transpose() - lv.cwiseProduct(X.row(0).transpose());
    const Eigen::VectorXd kt = xlu.solve(rho).real() / st.Bt(0, 0);
    Kb = kt.transpose() * st.Q().transpose();
  } else {
    // A_b - B_b K_b = X diag(lambda) X^-1, so K_b = Z^+ U0' (A_b - X diag(lambda) X^-1).
    const MatrixXcd XL = X * lv.asDiagonal();
    const MatrixXd Mcl = xlu.solve(XL.transpose()).transpose().real();
    const MatrixXd Zp = Z.transpose() * (Z * Z.transpose()).inverse();
    Kb = Zp * (U0.transpose() * (Ab - Mcl));
  }
  return finish(Kb, 0.0);
}

EstimatorResult dlqe(const StateSpace& sys, const Eigen::Ref<const MatrixXd>& G, const Eigen::Ref<const MatrixXd>& Qn,
                     const Eigen::Ref<const MatrixXd>& Rn, const Eigen::Ref<const MatrixXd>& Nn) {
  require_time_domain("dlqe", sys, true);
  return dlqe(sys.A(), sys.C(), G, Qn, Rn, Nn);
}

}  // namespace plantkit
