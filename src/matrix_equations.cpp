#include "plantkit/matrix_equations.hpp"

#include <algorithm>
#include <limits>
#include <optional>
#include <cmath>
#include <complex>
#include <string>
#include <utility>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <Eigen/QR>
#include <Eigen/SVD>

#include "analysis_parts.hpp"
#include "control_checks.hpp"
#include "lapack.hpp"
#include "numeric.hpp"
#include "plantkit/balance.hpp"
#include "plantkit/eigenvalues.hpp"
#include "plantkit/format.hpp"
#include "plantkit/structure.hpp"

namespace plantkit {

using Eigen::Index;
using Eigen::MatrixXcd;
using Eigen::MatrixXd;
using Eigen::VectorXcd;
using cd = std::complex<double>;

const char* to_string(ControlFailure f) {
  switch (f) {
    case ControlFailure::mis_sized: return "mis_sized";
    case ControlFailure::not_finite: return "not_finite";
    case ControlFailure::not_symmetric: return "not_symmetric";
    case ControlFailure::not_positive_definite: return "not_positive_definite";
    case ControlFailure::not_positive_semidefinite: return "not_positive_semidefinite";
    case ControlFailure::not_stabilizable: return "not_stabilizable";
    case ControlFailure::mode_on_boundary: return "mode_on_boundary";
    case ControlFailure::no_stabilizing_solution: return "no_stabilizing_solution";
    case ControlFailure::singular_equation: return "singular_equation";
    case ControlFailure::invalid_poles: return "invalid_poles";
    case ControlFailure::multiplicity_above_rank: return "multiplicity_above_rank";
    case ControlFailure::uncontrollable_mode: return "uncontrollable_mode";
    case ControlFailure::placement_failed: return "placement_failed";
    case ControlFailure::not_stable: return "not_stable";
    case ControlFailure::wrong_time_domain: return "wrong_time_domain";
    case ControlFailure::infinite_norm: return "infinite_norm";
  }
  return "unknown";
}

bool ControlError::bad_input() const {
  switch (reason_) {
    case ControlFailure::mis_sized:
    case ControlFailure::not_finite:
    case ControlFailure::not_symmetric:
    case ControlFailure::not_positive_definite:
    case ControlFailure::not_positive_semidefinite:
    case ControlFailure::invalid_poles:
    case ControlFailure::multiplicity_above_rank:
    case ControlFailure::wrong_time_domain: return true;
    default: return false;
  }
}

namespace detail {

void require_shape(const char* fn, const char* name, const Eigen::Ref<const MatrixXd>& M, Index rows, Index cols) {
  if (M.rows() != rows || M.cols() != cols) {
    throw ControlError(ControlFailure::mis_sized, std::string(fn) + ": " + name + " is " + std::to_string(M.rows()) +
                                                      "x" + std::to_string(M.cols()) + ", expected " +
                                                      std::to_string(rows) + "x" + std::to_string(cols));
  }
  for (Index j = 0; j < M.cols(); ++j)
    for (Index i = 0; i < M.rows(); ++i)
      if (!std::isfinite(M(i, j))) {
        throw ControlError(ControlFailure::not_finite, std::string(fn) + ": " + name + "(" + std::to_string(i) + "," +
                                                           std::to_string(j) + ") = " + format_double(M(i, j)) +
                                                           " is not finite");
      }
}

void require_symmetric(const char* fn, const char* name, const Eigen::Ref<const MatrixXd>& M) {
  if (M.size() == 0) return;  // (maxCoeff of an empty matrix is undefined: lyap of a model without states)
  const double asym = (M - M.transpose()).cwiseAbs().maxCoeff();
  if (asym > 1e-10 * M.cwiseAbs().maxCoeff()) {
    Index bi = 0, bj = 0;
    (M - M.transpose()).cwiseAbs().maxCoeff(&bi, &bj);
    throw ControlError(ControlFailure::not_symmetric,
                       std::string(fn) + ": " + name + " is not symmetric: " + name + "(" + std::to_string(bi) + "," +
                           std::to_string(bj) + ") = " + format_double(M(bi, bj)) + " but " + name + "(" +
                           std::to_string(bj) + "," + std::to_string(bi) + ") = " + format_double(M(bj, bi)));
  }
}

namespace {

double smallest_eigenvalue(const MatrixXd& S) {
  return S.size() == 0 ? 0.0 : Eigen::SelfAdjointEigenSolver<MatrixXd>(S, Eigen::EigenvaluesOnly).eigenvalues()(0);
}

// D W D with D = diag(1 / sqrt(W_ii)) where W_ii > 0 (1 elsewhere), W symmetrised: a unit diagonal.
// A change of units of the states, inputs or measurements is a diagonal change of variables,
// W -> T W T, and leaves D W D as it is: the definiteness verdicts are made on it, so that the
// units do not change them (in units 10^-5 and 10^5, R = diag(1e-10, 1e10) is as definite as I).
MatrixXd unit_diagonal(const MatrixXd& W) {
  Eigen::VectorXd d(W.rows());
  for (Index i = 0; i < W.rows(); ++i) d(i) = W(i, i) > 0.0 ? 1.0 / std::sqrt(W(i, i)) : 1.0;
  return d.asDiagonal() * (0.5 * (W + W.transpose())) * d.asDiagonal();
}

// " (its smallest eigenvalue is x)", and when unit_diagonal changed W, the same of D W D, the
// matrix the verdict was made on.
std::string smallest_eigenvalues(const MatrixXd& W, const MatrixXd& Wd) {
  std::string out = " (its smallest eigenvalue is " + format_short(smallest_eigenvalue(0.5 * (W + W.transpose())));
  if (Wd.allFinite() && !(W.diagonal().array() == 1.0 || W.diagonal().array() <= 0.0).all())
    out += "; scaled to a unit diagonal, " + format_short(smallest_eigenvalue(Wd));
  return out + ")";
}

}  // namespace

void require_weights(const char* fn, const char* qname, const char* rname, const char* nname, const MatrixXd& Q,
                     const MatrixXd& R, const MatrixXd& N, bool semidefinite, bool singular_r) {
  require_symmetric(fn, qname, Q);
  require_symmetric(fn, rname, R);
  // Definiteness from pivoted LDL' factorisations of the weights scaled to a unit diagonal (cheap;
  // the eigenvalue solves only name a failure): R > 0 when every pivot exceeds 100 m eps times the
  // largest; [Q N; N' R] >= 0 when none is below -1e-10 times the largest. A scaled matrix that is
  // not finite has an entry far above sqrt(W_ii W_jj): it is not semidefinite.
  const MatrixXd Rd = unit_diagonal(R);
  const Eigen::LDLT<MatrixXd> rl(Rd);
  const Eigen::VectorXd rd = rl.vectorD();
  const double rtop = rd.cwiseAbs().maxCoeff();
  if (singular_r) {
    // Semidefinite: no pivot below -1e-10 of the largest (R = 0 included); the eigenvalues decide
    // where the pivots do not.
    bool fails = !Rd.allFinite();
    if (!fails && !(rl.info() == Eigen::Success && rd.minCoeff() >= -1e-10 * rtop)) {
      const Eigen::VectorXd ev = Eigen::SelfAdjointEigenSolver<MatrixXd>(Rd, Eigen::EigenvaluesOnly).eigenvalues();
      fails = ev(0) < -1e-10 * ev.cwiseAbs().maxCoeff();
    }
    if (fails) {
      throw ControlError(ControlFailure::not_positive_definite,
                         std::string(fn) + ": " + rname + " is not symmetric positive semidefinite" + smallest_eigenvalues(R, Rd));
    }
  } else if (!(Rd.allFinite() && rl.info() == Eigen::Success && rd.minCoeff() > 1e2 * eps * static_cast<double>(R.rows()) * rtop)) {
    throw ControlError(ControlFailure::not_positive_definite,
                       std::string(fn) + ": " + rname + " is not symmetric positive definite" + smallest_eigenvalues(R, Rd));
  }
  if (!semidefinite) return;
  const Index n = Q.rows(), m = R.rows();
  MatrixXd W(n + m, n + m);
  W << Q, N, N.transpose(), R;
  const MatrixXd Wd = unit_diagonal(W);
  const Eigen::LDLT<MatrixXd> wl(Wd);
  const Eigen::VectorXd wd = wl.vectorD();
  if (!(Wd.allFinite() && wl.info() == Eigen::Success && wd.minCoeff() >= -1e-10 * wd.cwiseAbs().maxCoeff())) {
    bool fails = !Wd.allFinite();
    if (!fails) {
      const Eigen::VectorXd ev = Eigen::SelfAdjointEigenSolver<MatrixXd>(Wd, Eigen::EigenvaluesOnly).eigenvalues();
      fails = ev(0) < -1e-10 * ev.cwiseAbs().maxCoeff();
    }
    if (fails) {
      throw ControlError(ControlFailure::not_positive_semidefinite,
                         std::string(fn) + ": [" + qname + " " + nname + "; " + nname + "' " + rname +
                             "] is not positive semidefinite" + smallest_eigenvalues(W, Wd));
    }
  }
}

VectorXcd sorted(VectorXcd v) {
  std::sort(v.data(), v.data() + v.size(), [](cd a, cd b) { return a.real() != b.real() ? a.real() > b.real() : a.imag() < b.imag(); });
  return v;
}

VectorXcd eigenvalues_of_schur(const Eigen::VectorXd& wr, const Eigen::VectorXd& wi) {
  VectorXcd v(wr.size());
  for (Index i = 0; i < wr.size(); ++i) v(i) = cd(wr(i), wi(i));
  return sorted(v);
}

}  // namespace detail

namespace {

using detail::eps;

// |M|_F: Eigen's norm() where its sum of squares neither overflows nor underflows, stableNorm()
// beyond (norm() of an entry of 1e300 is Inf, which made every Sylvester equation with such an
// entry "singular", and every residual NaN).
double fro(const MatrixXd& M) {
  if (M.size() == 0) return 0.0;
  const double v = M.norm();
  return v >= 0x1p-500 && v <= 0x1p+500 ? v : M.stableNorm();
}

// The balanced problem does not fit in double precision (LAPACK refuses Inf and NaN).
[[noreturn]] void throw_overflow(const char* fn) {
  throw ControlError(ControlFailure::not_finite,
                     std::string(fn) + ": the problem overflows in double precision (an entry of its balanced pencil is beyond 1.8e308)");
}

// The symplectic part of a balancing D = diag(D1, D2, ...) (powers of 2) of a matrix whose first
// two blocks of n are the states and their duals: a = (log2 D1 - log2 D2) / 2 rounded, so that
// diag(2^a, 2^-a) is the nearest scaling that keeps the structure.
Eigen::VectorXi symplectic_exponents(const Eigen::VectorXd& d, Index n) {
  Eigen::VectorXi a(n);
  for (Index i = 0; i < n; ++i) {
    int e1 = 0, e2 = 0;
    std::frexp(d(i), &e1);  // d is a power of 2: d(i) = 2^(e1 - 1)
    std::frexp(d(n + i), &e2);
    a(i) = static_cast<int>(std::lround(0.5 * (e1 - e2)));
  }
  return a;
}

// The state units of Benner's symplectic balancing of the Riccati pencil (P. Benner, "Symplectic
// balancing of Hamiltonian matrices", SIAM J. Sci. Comput. 22(5), 2000), the scaling scipy's
// solve_continuous_are and solve_discrete_are apply: the extended pencil's |H| + |J| without its
// diagonal, balanced by dgebal (D^-1 M D, D = diag(D1, D2, D3)), then made symplectic:
// diag(2^a, 2^-a) with a = (log2 D1 - log2 D2) / 2 rounded, which is the change of state units
// x = 2^a x'. The balancing of (A, B) alone leaves Q as the units make it: with Q = I in units
// that differ by 10^5, its entries differ by 10^10 in the balanced units, the stable subspace of
// the pencil is computed to no accuracy, and its graph is a solution that does not stabilise.
// Returns the exponents a (all 0: nothing to do).
Eigen::VectorXi symplectic_units(const MatrixXd& A, const MatrixXd& B, const MatrixXd& Q, const MatrixXd& R,
                                 const MatrixXd& N, bool discrete) {
  const Index n = A.rows(), m = B.cols(), s = 2 * n + m;
  MatrixXd M = MatrixXd::Zero(s, s);
  M.topLeftCorner(n, n) = A.cwiseAbs();
  M.topRightCorner(n, m) = B.cwiseAbs();
  M.block(n, 0, n, n) = Q.cwiseAbs();
  M.block(n, 2 * n, n, m) = N.cwiseAbs();
  M.block(2 * n, 0, m, n) = N.transpose().cwiseAbs();
  M.bottomRightCorner(m, m) = R.cwiseAbs();
  if (discrete) {
    M.block(n, n, n, n) = MatrixXd::Identity(n, n);
    M.block(n, n, n, n) += A.transpose().cwiseAbs();  // J's A'
    M.block(2 * n, n, m, n) = B.transpose().cwiseAbs();  // J's -B'
  } else {
    M.block(n, n, n, n) = A.transpose().cwiseAbs();
    M.block(2 * n, n, m, n) = B.transpose().cwiseAbs();
  }
  M.diagonal().setZero();
  return symplectic_exponents(detail::balance_by_loop(M), n);
}

// The step length of the exact line search along a Newton step D of the continuous Riccati
// equation, whose residual at X + t D is (1 - t) Res - t^2 V, V = D G D = (D B) R^-1 (B' D):
// the t in [0, 2] that minimises f(t) = |(1 - t) Res - t^2 V|_F^2 = a (1 - t)^2 - 2 b (1 - t) t^2
// + c t^4 (a = <Res, Res>, b = <Res, V>, c = <V, V>). f is a quartic: its minimum on a fine grid,
// refined by golden-section search in the cells beside it.
double line_search(const MatrixXd& res, const MatrixXd& DB, const Eigen::LDLT<MatrixXd>& rfac) {
  const MatrixXd V = DB * rfac.solve(DB.transpose());
  const double a = res.squaredNorm(), b = (res.array() * V.array()).sum(), c = V.squaredNorm();
  if (!std::isfinite(a + b + c)) return 0.0;
  const auto f = [&](double t) { return a * (1 - t) * (1 - t) - 2 * b * (1 - t) * t * t + c * t * t * t * t; };
  constexpr int cells = 64;
  double best = 1.0;  // the full Newton step where it is as good
  for (int k = 0; k <= cells; ++k) {
    const double t = 2.0 * k / cells;
    if (f(t) < f(best)) best = t;
  }
  double lo = std::max(0.0, best - 2.0 / cells), hi = std::min(2.0, best + 2.0 / cells);
  const double g = 0.5 * (std::sqrt(5.0) - 1.0);
  for (int k = 0; k < 40; ++k) {
    const double t1 = hi - g * (hi - lo), t2 = lo + g * (hi - lo);
    if (f(t1) < f(t2)) hi = t2; else lo = t1;
  }
  const double t = 0.5 * (lo + hi);
  return f(t) < f(best) ? t : best;
}

// Units of a Riccati problem (powers of 2): x = state .* xb, u = input .* ub, the cost times 2^cost,
// and for the continuous equation the time unit 2^-time (A and B divided by 2^time).
struct RiccatiUnits {
  Eigen::VectorXd state, input;
  int cost = 0;
  int time = 0;
};

// The units of a Riccati problem that weigh Q, N and R with A and B, as Curtis and Reid scaled a
// matrix (balance.cpp's log_balance does it for a system): the exponents (s, v, c) of the
// balanced entries
//   A_ij 2^(s_j - s_i), B_ij 2^(v_j - s_i), Q_ij 2^(s_i + s_j + c), N_ij 2^(s_i + v_j + c),
//   R_ij 2^(v_i + v_j + c)
// minimise the sum of the squares of their log2 over the nonzero entries (A's diagonal does not
// move), rounded. A change of units shifts the minimum by exactly that change, so the balanced
// problem does not depend on the units it is given in, up to the rounding. None (nullopt) if a
// factor or a balanced entry would leave the normal doubles.
std::optional<RiccatiUnits> riccati_units(const Eigen::Ref<const MatrixXd>& A, const Eigen::Ref<const MatrixXd>& B,
                                          const Eigen::Ref<const MatrixXd>& Q, const Eigen::Ref<const MatrixXd>& R,
                                          const MatrixXd& N) {
  const Index n = A.rows(), m = B.cols(), q = n + m + 1, c = n + m;
  // One nonzero entry: log2 of its size and the exponents it moves by (a +-1 b +-1 c).
  struct Term {
    Index a, b;
    double sa, sb, sc, log2;
  };
  std::vector<Term> terms;
  terms.reserve(static_cast<std::size_t>((n + m) * (n + m)));
  const auto add = [&](double v, Index a, double sa, Index b, double sb, double sc) {
    if (v != 0.0) terms.push_back({a, b, sa, sb, sc, std::log2(std::abs(v))});
  };
  for (Index j = 0; j < n; ++j)
    for (Index i = 0; i < n; ++i) {
      if (i != j) add(A(i, j), j, 1.0, i, -1.0, 0.0);
      add(0.5 * (Q(i, j) + Q(j, i)), i, 1.0, j, 1.0, 1.0);
    }
  for (Index j = 0; j < m; ++j)
    for (Index i = 0; i < n; ++i) {
      add(B(i, j), n + j, 1.0, i, -1.0, 0.0);
      add(N(i, j), i, 1.0, n + j, 1.0, 1.0);
    }
  for (Index j = 0; j < m; ++j)
    for (Index i = 0; i < m; ++i) add(0.5 * (R(i, j) + R(j, i)), n + i, 1.0, n + j, 1.0, 1.0);
  // The normal equations M k = rhs: M is singular (every state and input unit times 2^d with the
  // cost times 2^-2d changes nothing), so M + lambda I gives the solution of least norm, as in
  // log_balance.
  MatrixXd M = MatrixXd::Zero(q, q);
  Eigen::VectorXd rhs = Eigen::VectorXd::Zero(q);
  for (const Term& t : terms) {
    const Index at[3] = {t.a, t.b, c};
    const double sign[3] = {t.sa, t.sb, t.sc};
    for (int i = 0; i < 3; ++i) {
      rhs(at[i]) -= sign[i] * t.log2;
      for (int j = 0; j < 3; ++j) M(at[i], at[j]) += sign[i] * sign[j];
    }
  }
  M.diagonal().array() += 1e-9 * std::max(1.0, M.diagonal().maxCoeff());
  const Eigen::LLT<MatrixXd> llt(M);
  if (llt.info() != Eigen::Success) return std::nullopt;
  const Eigen::VectorXd x = llt.solve(rhs);
  Eigen::VectorXi k(q);
  for (Index i = 0; i < q; ++i) {
    if (!(std::abs(x(i)) <= 1000.0)) return std::nullopt;
    k(i) = static_cast<int>(std::lround(x(i)));
  }
  for (const Term& t : terms)
    if (std::abs(t.log2 + t.sa * k(t.a) + t.sb * k(t.b) + t.sc * k(c)) > 1000.0) return std::nullopt;
  RiccatiUnits u{Eigen::VectorXd(n), Eigen::VectorXd(m), k(c)};
  for (Index i = 0; i < n; ++i) u.state(i) = std::ldexp(1.0, k(i));
  for (Index j = 0; j < m; ++j) u.input(j) = std::ldexp(1.0, k(n + j));
  return u;
}

// The Riccati problem of care() and dare(): the checks, the balancing, the pencil and the
// diagnosis of a failure are the same, the pencil's second matrix and the region differ.
RiccatiSolution solve_riccati(const char* fn, bool discrete, const Eigen::Ref<const MatrixXd>& A,
                              const Eigen::Ref<const MatrixXd>& B, const Eigen::Ref<const MatrixXd>& Q,
                              const Eigen::Ref<const MatrixXd>& R, const Eigen::Ref<const MatrixXd>& Nin) {
  const Index n = A.rows();
  detail::require_shape(fn, "A", A, n, n);
  if (n == 0) throw ControlError(ControlFailure::mis_sized, std::string(fn) + ": A is empty");
  const Index m = B.cols();
  if (m == 0) throw ControlError(ControlFailure::mis_sized, std::string(fn) + ": B has no columns");
  detail::require_shape(fn, "B", B, n, m);
  detail::require_shape(fn, "Q", Q, n, n);
  detail::require_shape(fn, "R", R, m, m);
  const MatrixXd N = Nin.size() == 0 ? MatrixXd::Zero(n, m) : MatrixXd(Nin);
  detail::require_shape(fn, "N", N, n, m);
  // The discrete equation takes a singular R: its pencil does not invert R, and R + B'X B is
  // definite at the solution where B reaches what R does not weigh (checked there).
  detail::require_weights(fn, "Q", "R", "N", Q, R, N, false, discrete);
  const bool singular_r = discrete && [&] {
    const Eigen::LDLT<MatrixXd> rl(detail::unit_diagonal(R));
    const Eigen::VectorXd rd = rl.vectorD().cwiseAbs();
    return !(rl.info() == Eigen::Success && rd.minCoeff() > 1e2 * eps * static_cast<double>(m) * rd.maxCoeff());
  }();
  if (singular_r) {
    // With R singular, R + B'X B is singular for every X if some combination v of the inputs
    // neither acts nor costs (B v = 0, N v = 0, R v = 0): [B; N; R], its columns scaled to unit
    // norm (so that the inputs' units do not matter), is of full column rank, or the gain is not
    // unique.
    MatrixXd W(2 * n + m, m);
    W << B, N, 0.5 * (R + R.transpose());
    for (Index j = 0; j < m; ++j) {
      const double c = W.col(j).norm();
      if (c > 0.0) W.col(j) /= c;
    }
    const Eigen::VectorXd sv = Eigen::JacobiSVD<MatrixXd>(W).singularValues();
    if (!(sv(m - 1) > 1e2 * eps * static_cast<double>(m))) {
      throw ControlError(ControlFailure::not_positive_definite,
                         std::string(fn) + ": R + B'X B is singular for every X: a combination of the inputs neither acts on a state nor costs ([B; N; R] has a null vector, smallest singular value " +
                             format_short(sv(m - 1)) + " with its columns of unit norm)");
    }
  }

  // The equation solved in the units `units`: the states and inputs scaled by powers of 2
  // (x = Tx xb, u = Tu ub), the cost by 2^c and, continuous, A and B divided by 2^t (the equation
  // is then 2^c Tx (the given one) Tx with Xb = 2^(c + t) Tx X Tx): exact, and the solution back
  // is X = Tx^-1 Xb Tx^-1 / 2^(c + t), K = Tu Kb Tx^-1, the pencil's eigenvalues 2^t times. Then the states' units once more, by the
  // symplectic balancing of the whole pencil, which weighs Q and R against A and B
  // (symplectic_units).
  const auto solve_in = [&](const RiccatiUnits& units) -> RiccatiSolution {
    Eigen::VectorXd tx = units.state;
    const Eigen::VectorXd& tu = units.input;
    const int ce = units.cost, te = discrete ? 0 : units.time;
    const double time_unit = detail::ldexp(1.0, te);  // an eigenvalue of the balanced pencil to the given units
    MatrixXd Rb = tu.asDiagonal() * (0.5 * (R + R.transpose())) * tu.asDiagonal();
    detail::ldexp_in_place(Rb, ce);
    MatrixXd Ab, Bb, Qb, Nb;
    const auto to_balanced_units = [&] {
      Ab = tx.cwiseInverse().asDiagonal() * A * tx.asDiagonal();
      Bb = tx.cwiseInverse().asDiagonal() * B * tu.asDiagonal();
      detail::ldexp_in_place(Ab, -te);
      detail::ldexp_in_place(Bb, -te);
      Qb = tx.asDiagonal() * (0.5 * (Q + Q.transpose())) * tx.asDiagonal();
      Nb = tx.asDiagonal() * N * tu.asDiagonal();
      detail::ldexp_in_place(Qb, ce);
      detail::ldexp_in_place(Nb, ce);
    };
    to_balanced_units();
    const auto finite = [&] { return Ab.allFinite() && Bb.allFinite() && Qb.allFinite() && Nb.allFinite(); };
    if (finite() && Rb.allFinite()) {
      const Eigen::VectorXi a = symplectic_units(Ab, Bb, Qb, Rb, Nb, discrete);
      if ((a.array() != 0).any()) {
        const Eigen::VectorXd before = tx;
        for (Index i = 0; i < n; ++i) tx(i) = detail::ldexp(tx(i), a(i));
        to_balanced_units();
        if (!finite() || !tx.array().isFinite().all() || (tx.array() == 0.0).any()) {  // units beyond the double range: kept
          tx = before;
          to_balanced_units();
        }
      }
    }

    const Eigen::LDLT<MatrixXd> rfac(Rb);
    const Eigen::VectorXd rd = rfac.vectorD().cwiseAbs();
    // The extended pencil (H, J) of order 2n + m, compressed to order 2n by the orthogonal
    // complement of its last block column [B; -N; R] (which removes the m infinite eigenvalues):
    // no inverse of R is formed.
    const auto compressed_pencil = [&]() -> std::pair<MatrixXd, MatrixXd> {
      const Index s = 2 * n + m;
      MatrixXd H = MatrixXd::Zero(s, s), J = MatrixXd::Zero(s, s);
      H.topLeftCorner(n, n) = Ab;
      H.topRightCorner(n, m) = Bb;
      H.block(n, 0, n, n) = -Qb;
      H.block(n, 2 * n, n, m) = -Nb;
      H.block(2 * n, 0, m, n) = Nb.transpose();
      H.bottomRightCorner(m, m) = Rb;
      J.topLeftCorner(n, n).setIdentity();
      if (discrete) {
        H.block(n, n, n, n).setIdentity();
        J.block(n, n, n, n) = Ab.transpose();
        J.block(2 * n, n, m, n) = -Bb.transpose();
      } else {
        H.block(n, n, n, n) = -Ab.transpose();
        H.block(2 * n, n, m, n) = Bb.transpose();
        J.block(n, n, n, n).setIdentity();
      }
      const Eigen::HouseholderQR<MatrixXd> qr(H.rightCols(m));
      const MatrixXd W = (qr.householderQ() * MatrixXd::Identity(s, s)).rightCols(2 * n);
      std::pair<MatrixXd, MatrixXd> p{W.transpose() * H.leftCols(2 * n), W.transpose() * J.leftCols(2 * n)};
      if (!p.first.allFinite() || !p.second.allFinite()) throw_overflow(fn);
      return p;
    };
    // With R well conditioned, Laub's Schur method on the Hamiltonian first (hamiltonian = true);
    // where it fails, such as a stable subspace lost to rounding in a badly scaled problem, QZ on
    // the extended pencil, which does not form R^-1 (and is scipy's method): on random badly scaled
    // problems it solves some that the Schur method does not.
    const auto solve = [&](bool hamiltonian) -> RiccatiSolution {
      // The stable invariant (deflating) subspace, 2n x n, and the 2n eigenvalues in the order of
      // the Schur form, the selected (stable) ones first.
      MatrixXd Z;
      VectorXcd lambda(2 * n);
      int selected = 0;
      bool reordering_failed = false;
      if (hamiltonian) {
        // R well conditioned: the Hamiltonian [A^ -G; -Q^ -A^'] with A^ = A - B R^-1 N', G = B R^-1 B',
        // Q^ = Q - N R^-1 N' (Laub's Schur method), ordered real Schur form (dgees): a third of the
        // work of QZ on the pencil, and as accurate when R is well conditioned (but see above).
        const MatrixXd RiBt = rfac.solve(Bb.transpose()), RiNt = rfac.solve(Nb.transpose());
        MatrixXd H(2 * n, 2 * n);
        H.topLeftCorner(n, n) = Ab - Bb * RiNt;
        H.topRightCorner(n, n) = -(Bb * RiBt);
        H.bottomLeftCorner(n, n) = -(Qb - Nb * RiNt);
        H.bottomRightCorner(n, n) = -H.topLeftCorner(n, n).transpose();
        if (!H.allFinite()) throw_overflow(fn);
        const detail::LapackOrderedSchur sch = detail::lapack_ordered_schur(std::move(H));
        Z = sch.U;
        for (Index i = 0; i < 2 * n; ++i) lambda(i) = cd(sch.wr(i), sch.wi(i));
        selected = sch.selected;
        reordering_failed = sch.reordering_failed;
      } else {
        // QZ on the compressed extended pencil (compressed_pencil).
        auto [Hc, Jc] = compressed_pencil();
        const detail::LapackOrderedQz qz = detail::lapack_ordered_qz(
            std::move(Hc), std::move(Jc), discrete ? detail::Region::open_unit_disc : detail::Region::open_left_half_plane);
        Z = qz.Z;
        for (Index i = 0; i < 2 * n; ++i) {
          const double b = qz.beta(i);
          lambda(i) = b == 0.0 ? cd(std::numeric_limits<double>::infinity(), 0.0) : cd(qz.alphar(i) / b, qz.alphai(i) / b);
        }
        selected = qz.selected;
        reordering_failed = qz.reordering_failed;
      }

      // The stable subspace [U1; U2] gives Xb = U2 U1^-1.
      const double scale = Ab.norm();
      const auto on_boundary = [&](cd z) {
        if (!detail::is_finite(z)) return false;
        return discrete ? std::abs(std::abs(z) - 1.0) <= 1e-7 * std::max(1.0, std::abs(z))
                        : std::abs(z.real()) <= 1e-7 * (std::abs(z) + scale);
      };
      // `at` and `bound`: the eigenvalue found on the boundary and its error bound, when known.
      const auto fail = [&](const std::string& why, std::optional<cd> at = std::nullopt, double bound = -1.0) -> ControlError {
        // Stabilizable about the unit circle for the discrete equation (any Ts > 0 says discrete).
        const Structure st =
            detail::stabilizability_verdict(StateSpace(A, B, MatrixXd::Zero(0, n), MatrixXd::Zero(0, m), discrete ? 1.0 : 0.0));
        if (!st.holds) return ControlError(ControlFailure::not_stabilizable, std::string(fn) + ": (A, B) is not stabilizable: " + st.reason);
        if (!at) {
          for (Index i = 0; i < 2 * n && !at; ++i)
            if (on_boundary(lambda(i))) at = lambda(i);
        }
        if (!at) return ControlError(ControlFailure::no_stabilizing_solution, std::string(fn) + ": no stabilising solution: " + why);
        // A generalised eigenvalue on the boundary, or within what rounding can move it (1e-7 of
        // |z| + |A|, or its own error bound): with a semidefinite weight, a mode on the boundary that
        // the weight does not see puts it there, but so does one merely close to it (CAREX 4.4, a
        // stiff A, has 0.216 within 1e-7 |A|); with an indefinite one (care and dare take it), the
        // cost's negative part can put any mode there. Either way no stabilising solution can be
        // told apart in double precision, and the message gives the distance, not a verdict.
        const cd z = *at * time_unit;  // in the given units, as the distances below
        const double distance = discrete ? std::abs(std::abs(z) - 1.0) : std::abs(z.real());
        const double reach = discrete ? 1e-7 * std::max(1.0, std::abs(z)) : 1e-7 * (std::abs(z) + scale * time_unit);
        bool semidefinite = true;
        try {
          detail::require_weights(fn, "Q", "R", "N", Q, R, N, true, discrete);
        } catch (const ControlError&) {
          semidefinite = false;
        }
        return ControlError(
            ControlFailure::mode_on_boundary,
            detail::cat({fn, ": the Hamiltonian pencil has the eigenvalue ", format_short(z), ", ", format_short(distance), " from the ",
                         discrete ? "unit circle" : "imaginary axis", ", within ",
                         bound >= 0.0 ? detail::cat({"10 times its error bound ", format_short(bound * time_unit)})
                                      : detail::cat({discrete ? "1e-7 max(1, |z|) = " : "1e-7 (|z| + |A|) = ", format_short(reach)}),
                         ", where rounding cannot tell it from one on the boundary, so no stabilising solution can be found ",
                         semidefinite ? "(as where a mode of A there is not weighted by Q: an unobservable mode of (Q, A))"
                                      : "([Q N; N' R] is indefinite)"}));
      };
      if (reordering_failed) {
        throw fail("the stable and unstable eigenvalues of the pencil are too close to be separated to working accuracy");
      }
      if (selected != n) {
        throw fail("the pencil has " + std::to_string(selected) + " stable eigenvalues, not " + std::to_string(n));
      }
      // QZ counts an infinite eigenvalue (beta = 0) as stable when alpha is: a pencil whose balanced
      // entries span beyond double precision (fuzz_statespace: B with 2^423 and 2^928 beside A's
      // 2^516, so that R's balanced diagonal spans 1e-152 to 1) loses finite ones to it, and the
      // graph of that subspace is no solution (NaN residual, infinite closed-loop eigenvalues).
      for (Index i = 0; i < n; ++i)
        if (!detail::is_finite(lambda(i))) throw fail("a stable eigenvalue of the pencil comes out infinite (its entries span beyond double precision)");
      // An eigenvalue within 1e-7 of the boundary is one on it moved there by rounding (a mode that
      // the weight does not see is a double eigenvalue on the boundary, which rounding splits by
      // about sqrt(eps)), or one a little off it: CAREX 2.4 (Abels and Benner's benchmarks) has a
      // stabilising solution whose closed loop is at -1.4e-7, and CAREX 2.7, stiff, at
      // -0.25 +- 0.07i beside modes of 1e8 (1e-7 of the norm is 10). The pencil's eigenvalue
      // condition numbers (LAPACK dggevx) tell them apart: an eigenvalue further from the boundary
      // than 10 times its error bound is off it. Then the closed loop is checked whatever the residual.
      bool near_boundary = false;
      if (std::any_of(lambda.begin(), lambda.end(), on_boundary)) {
        near_boundary = true;
        auto [Hp, Jp] = compressed_pencil();
        const detail::LapackPencilEigenvalueBounds e = detail::lapack_pencil_eigenvalue_bounds(std::move(Hp), std::move(Jp));
        for (Index i = 0; i < e.values.size(); ++i) {
          const cd z = e.values(i);
          if (!on_boundary(z)) continue;
          const double distance = discrete ? std::abs(std::abs(z) - 1.0) : std::abs(z.real());
          if (!(distance > 10.0 * e.bounds(i))) throw fail("an eigenvalue of the pencil is on the boundary", z, e.bounds(i));
        }
      }
      const MatrixXd U1 = Z.topLeftCorner(n, n), U2 = Z.block(n, 0, n, n);
      const Eigen::PartialPivLU<MatrixXd> lu(U1.transpose());
      if (!(lu.rcond() > 1e2 * eps)) {
        throw fail("the stable deflating subspace is not a graph (U1 singular, rcond " + format_short(lu.rcond()) + ")");
      }
      MatrixXd Xb = lu.solve(U2.transpose()).transpose();
      Xb = (0.5 * (Xb + Xb.transpose())).eval();

      // The gain and the residual in balanced units; where the residual is above the rounding of
      // the terms, Newton steps (Kleinman; Hewer for the discrete equation) refine X: each solves the
      // Lyapunov equation of the closed loop for the correction.
      // (`singular`: R + B'X B, the matrix the discrete gain is solved with, is singular to
      // working accuracy, as it is for every X when an input neither acts nor costs.)
      struct Balanced {
        MatrixXd K, res;
        double relative = 0.0;
        bool singular = false;
      };
      const auto evaluate = [&](const MatrixXd& Xc) {
        Balanced b;
        const MatrixXd G = discrete ? MatrixXd(Rb + Bb.transpose() * Xc * Bb) : Rb;
        const MatrixXd F = discrete ? MatrixXd(Bb.transpose() * Xc * Ab + Nb.transpose()) : MatrixXd(Bb.transpose() * Xc + Nb.transpose());
        const Eigen::LDLT<MatrixXd> gfac(G);
        if (discrete) {  // decided on G scaled to a unit diagonal, which the inputs' units leave as it is
          const Eigen::LDLT<MatrixXd> gd(detail::unit_diagonal(G));
          const Eigen::VectorXd d = gd.vectorD().cwiseAbs();
          b.singular = !(gd.info() == Eigen::Success && d.minCoeff() > 1e2 * eps * static_cast<double>(m) * d.maxCoeff());
        }
        b.K = gfac.solve(F);
        const MatrixXd cross = F.transpose() * b.K;
        double terms = 0.0;
        if (discrete) {
          const MatrixXd AXA = Ab.transpose() * Xc * Ab;
          b.res = AXA - Xc - cross + Qb;
          terms = fro(AXA) + fro(Xc) + fro(cross) + fro(Qb);
        } else {
          const MatrixXd AX = Ab.transpose() * Xc;
          b.res = AX + AX.transpose() - cross + Qb;
          terms = 2.0 * fro(AX) + fro(cross) + fro(Qb);
        }
        b.res = (0.5 * (b.res + b.res.transpose())).eval();
        b.relative = terms > 0.0 ? fro(b.res) / terms : 0.0;
        return b;
      };
      // The graph of the computed subspace is the stabilising solution only if A - B K is stable: where
      // the subspace is lost to rounding it is another solution, or none. The first eigenvalue of the
      // closed loop on the wrong side of the boundary, if any (Ab - Bb Kb is similar to A - B K).
      // (Its eigenvalues only, balanced by dgebal, then Eigen's Francis QR without vectors: for the
      // cart pendulum 18k instructions, against spectrum()'s 48k with its uncertainties and LAPACK
      // dgees's 34k.)
      const auto unstable_mode = [&](const MatrixXd& K) -> std::optional<cd> {
        MatrixXd Acl = Ab - Bb * K;
        if (!Acl.allFinite()) return cd(std::numeric_limits<double>::infinity(), 0.0);
        detail::lapack_balance_in_place(Acl);
        const Eigen::EigenSolver<MatrixXd> es(Acl, false);
        if (es.info() != Eigen::Success) return cd(std::numeric_limits<double>::quiet_NaN(), 0.0);
        for (const cd& z : es.eigenvalues())
          if (!(discrete ? std::abs(z) < 1.0 : z.real() < 0.0)) return z;
        return std::nullopt;
      };
      // A start whose residual is at the rounding of the terms is the graph of the stable subspace
      // computed to working accuracy: the stabilising solution (of 2084 solves, lqr and dlqr of 1200
      // random models, a quarter of them in badly scaled units, none of the 1440 such starts had an
      // unstable closed loop; 8 of the others did). Above that rounding, its closed loop is checked,
      // and so is every Newton step's.
      const double rounding = 16.0 * static_cast<double>(n) * eps;
      Balanced cur = evaluate(Xb);
      std::optional<cd> unstable;
      if (cur.relative > rounding || near_boundary) unstable = unstable_mode(cur.K);
      const bool stabilising_start = !unstable;
      // Continuous time: Newton with Benner and Byers' exact line search ("An exact line search
      // method for solving generalized continuous-time algebraic Riccati equations", IEEE TAC 43(1),
      // 1998): along the Newton step D the residual is (1 - t) Res - t^2 D G D (G = B R^-1 B'), and t
      // in [0, 2] minimises its norm, so that the residual decreases at every step even from a
      // start far from the solution, where a full step can raise it (random models with R from
      // 1e-11 to 1e10 stopped at residuals of 6e-3, K off by 25 %). Discrete time: Hewer's full
      // steps while each halves the residual.
      const int max_steps = discrete ? 3 : 30;
      for (int step = 0; step < max_steps && cur.relative > rounding; ++step) {
        const MatrixXd Acl = Ab - Bb * cur.K;
        MatrixXd dX;
        try {
          dX = discrete ? dlyap(Acl.transpose(), cur.res).X : lyap(Acl.transpose(), cur.res).X;
        } catch (const ControlError&) {
          break;
        }
        const double t = discrete ? 1.0 : line_search(cur.res, MatrixXd(dX * Bb), rfac);
        if (!(t > 0.0)) break;
        const MatrixXd Xn = Xb + t * dX;
        Balanced next = evaluate(Xn);
        if (next.singular || !(next.relative < (discrete ? 0.5 : 0.99) * cur.relative)) break;
        const std::optional<cd> next_unstable = unstable_mode(next.K);
        if (stabilising_start && next_unstable) break;  // (Kleinman's steps keep it so, up to rounding)
        Xb = Xn;
        cur = std::move(next);
        unstable = next_unstable;
      }
      const MatrixXd& Kb = cur.K;
      if (cur.singular) {
        throw fail("R + B'X B is singular at the solution (an input that the cost does not weigh acts on no state), so the gain is not unique");
      }
      if (unstable) {
        throw fail("the solution computed in double precision does not stabilise the closed loop (A - B K has the eigenvalue " +
                   format_short(unstable.value_or(cd(0.0)) * time_unit) + "): the stable subspace of the pencil is lost to rounding");
      }

      RiccatiSolution sol;
      sol.X = tx.cwiseInverse().asDiagonal() * Xb * tx.cwiseInverse().asDiagonal();
      detail::ldexp_in_place(sol.X, -ce - te);
      sol.K = tu.asDiagonal() * Kb * tx.cwiseInverse().asDiagonal();
      if (!sol.X.allFinite() || !sol.K.allFinite()) throw fail("the solution overflows");

      // The closed-loop eigenvalues: the stable eigenvalues of the pencil (those of A - B K, computed
      // in balanced units, so that units do not move them), checked above to be off the boundary.
      sol.closed_loop_eigenvalues = detail::sorted(lambda.head(n) * time_unit);

      // The residual, relative to the terms of the equation, in the original units.
      const MatrixXd& X = sol.X;
      const MatrixXd XB = discrete ? MatrixXd(A.transpose() * X * B + N) : MatrixXd(X * B + N);
      const MatrixXd cross = XB * sol.K;
      MatrixXd res;
      double terms = 0.0;
      if (discrete) {
        const MatrixXd AXA = A.transpose() * X * A;
        res = AXA - X - cross + Q;
        terms = fro(AXA) + fro(X) + fro(cross) + fro(Q);
      } else {
        const MatrixXd AX = A.transpose() * X;
        res = AX + AX.transpose() - cross + Q;
        terms = 2.0 * fro(AX) + fro(cross) + fro(Q);
      }
      sol.residual = terms > 0.0 ? fro(res) / terms : 0.0;
      if (!std::isfinite(sol.residual)) throw fail("the residual of the solution overflows");
      // With R singular, R + B'X B can be nearly singular at the solution, and the gain then
      // known to no accuracy (random problems with more inputs than states and R of rank 1 came
      // out with residuals up to 3e-2): such a solution is refused rather than returned.
      if (singular_r && sol.residual > 1e-8) {
        throw fail("R is singular and R + B'X B nearly so at the solution: the equation is solved only to a residual of " +
                   format_short(sol.residual));
      }
      return sol;
    };
    if (!discrete && rd.minCoeff() >= 1e-6 * rd.maxCoeff()) {
      try {
        return solve(true);
      } catch (const ControlError& first) {
        // Not for what the problem itself lacks (stabilizability, a weight on a boundary mode),
        // which QZ finds as well; where both fail, the Schur method's reason is the one given.
        if (first.reason() != ControlFailure::no_stabilizing_solution) throw;
        try {
          return solve(false);
        } catch (const ControlError&) {
          throw first;
        }
      }
    }
    return solve(false);
  };

  // First the units of the balancing of (A, B) (balance(): the states' and inputs' couplings),
  // the cost's power of 2 putting R's largest entry in [1, 2). Where that leaves the residual
  // above 16 n eps in the given units, or finds no stabilising solution, the Riccati problem's
  // own units (riccati_units) are tried too, and the smaller residual kept (the first error if
  // both fail). Either set of units depends only on the problem, not on its units, and neither
  // is the better on every problem: on scipy's test cases the first lost carex #6 (n = 30: a
  // state barely coupled to the others, whose unit the balancing of (A, B) left free, put Q's
  // entries 2^80 apart) and solved carex #3 to 1e-13 where 1e-15 is possible; the second lost
  // carex #17 (n = 100) and two DAREX problems to 1e-13.
  RiccatiUnits first;
  {
    const BalancedSystem bal = balance(StateSpace(A, B, MatrixXd::Zero(0, n), MatrixXd::Zero(0, m)));
    first.state = bal.scaling.state;
    first.input = bal.scaling.input;
    first.time = bal.scaling.frequency_exponent;  // 0 for the discrete equation
    first.cost = -detail::exponent_of(MatrixXd(first.input.asDiagonal() * (0.5 * (R + R.transpose())) * first.input.asDiagonal()));
  }
  std::optional<RiccatiSolution> kept;
  std::optional<ControlError> failure;
  try {
    kept = solve_in(first);
  } catch (const ControlError& e) {
    if (e.reason() != ControlFailure::no_stabilizing_solution) throw;
    failure = e;
  }
  if (kept && kept->residual <= 16.0 * static_cast<double>(n) * eps) return std::move(*kept);
  if (const std::optional<RiccatiUnits> second = riccati_units(A, B, Q, R, N)) {
    try {
      RiccatiSolution s = solve_in(*second);
      if (!kept || s.residual < kept->residual) return s;
    } catch (const ControlError&) {
    }
  }
  if (!kept) throw *failure;
  return std::move(*kept);
}

// Lyapunov and Sylvester: the singular cases, named.
[[noreturn]] void throw_singular(const char* fn, const std::string& why) {
  throw ControlError(ControlFailure::singular_equation, std::string(fn) + ": the equation has no unique solution: " + why);
}

double lyapunov_residual(const MatrixXd& res, double terms) { return terms > 0.0 ? fro(res) / terms : 0.0; }

// The Sylvester and Lyapunov equations are solved in balanced units: A X + X B = C is, with
// A = Dl Ab Dl^-1, B = Dr Bb Dr^-1, X = Dl Xb Dr^-1 and C = Dl Cb Dr^-1, the same equation for Xb,
// and every factor is a power of 2 (exact). In badly scaled units the entries of A, and so of its
// Schur form, can be 10^10 apart: dtrsyl's test for a near-singular equation compares each
// diagonal entry with eps times the largest entry, and so does the eigenvalue test below, and a
// well-posed equation was refused or solved to a few digits. The units are dgebal's scaling of
// [|A| |C|; 0 |B|] (diagonal left out), whose diagonal similarity by diag(Dl, Dr) is exactly that
// change, so that C is weighed against A and B. For a Lyapunov equation (B = A', C = Q symmetric)
// Dr = Dl^-1, so that Xb stays symmetric: Dl = (D1 / D2)^(1/2) rounded to a power of 2, as
// Benner's symplectic balancing does (see symplectic_units); for the Stein equation
// A X A' - X + Q = 0 the same scaling of [A Q; 0 A'].
// Balancing is not always better: for a nearly triangular A it spreads the entries of Q and X,
// and a well-conditioned equation lost six digits. So in_best_units() below solves in the model's
// units as well whenever the balanced solution's residual is above the rounding level.
struct EquationUnits {
  Eigen::VectorXd left, right;  // Dl, Dr
};
EquationUnits equation_units(const MatrixXd& A, const MatrixXd& B, const MatrixXd& C, bool lyapunov) {
  const Index n = A.rows(), m = B.rows();
  EquationUnits u{Eigen::VectorXd::Ones(n), Eigen::VectorXd::Ones(m)};
  if (n == 0 || m == 0) return u;
  MatrixXd M = MatrixXd::Zero(n + m, n + m);
  M.topLeftCorner(n, n) = A.cwiseAbs();
  M.topRightCorner(n, m) = C.cwiseAbs();
  M.bottomRightCorner(m, m) = B.cwiseAbs();
  M.diagonal().setZero();
  if (!M.allFinite()) return u;  // B B' of lyap_cholesky beyond the doubles
  const Eigen::VectorXd d = detail::balance_by_loop(M);
  if (lyapunov) {
    const Eigen::VectorXi a = symplectic_exponents(d, n);
    for (Index i = 0; i < n; ++i) u.left(i) = detail::ldexp(1.0, a(i));
    u.right = u.left.cwiseInverse();
  } else {
    u.left = d.head(n);
    u.right = d.tail(m);
  }
  return u;
}

// Dl^-1 M Dr. Far outside the normal range the balanced equation could overflow: then it is
// refused (as singular_equation), and in_best_units() solves it in the model's units.
MatrixXd in_units(const char* fn, const MatrixXd& M, const Eigen::VectorXd& left, const Eigen::VectorXd& right) {
  MatrixXd S = left.cwiseInverse().asDiagonal() * M * right.asDiagonal();
  if (!S.allFinite()) throw_singular(fn, "the balanced equation overflows");
  return S;
}

// solve(u), the equation solved in the units u; where its residual is above 16 n eps (or it
// throws) and u is not the identity, solve in the model's units too and keep the smaller residual
// (the error of the balanced attempt if both fail).
template <class Solve>
auto in_best_units(const EquationUnits& u, Index n, Solve&& solve) -> decltype(solve(u)) {
  const EquationUnits none{Eigen::VectorXd::Ones(u.left.size()), Eigen::VectorXd::Ones(u.right.size())};
  if ((u.left.array() == 1.0).all() && (u.right.array() == 1.0).all()) return solve(none);
  std::optional<decltype(solve(u))> balanced;
  std::optional<ControlError> failure;
  try {
    balanced = solve(u);
  } catch (const ControlError& e) {
    failure = e;
  }
  if (balanced && balanced->residual <= 16.0 * static_cast<double>(std::max<Index>(n, 1)) * eps) return std::move(*balanced);
  try {
    auto plain = solve(none);
    if (!balanced || plain.residual < balanced->residual) return plain;
  } catch (const ControlError&) {
    if (!balanced) throw *failure;
  }
  return std::move(*balanced);
}

}  // namespace

RiccatiSolution care(const Eigen::Ref<const MatrixXd>& A, const Eigen::Ref<const MatrixXd>& B,
                     const Eigen::Ref<const MatrixXd>& Q, const Eigen::Ref<const MatrixXd>& R,
                     const Eigen::Ref<const MatrixXd>& N) {
  return solve_riccati("care", false, A, B, Q, R, N);
}

RiccatiSolution dare(const Eigen::Ref<const MatrixXd>& A, const Eigen::Ref<const MatrixXd>& B,
                     const Eigen::Ref<const MatrixXd>& Q, const Eigen::Ref<const MatrixXd>& R,
                     const Eigen::Ref<const MatrixXd>& N) {
  return solve_riccati("dare", true, A, B, Q, R, N);
}

MatrixEquationSolution sylvester(const Eigen::Ref<const MatrixXd>& A, const Eigen::Ref<const MatrixXd>& B,
                                 const Eigen::Ref<const MatrixXd>& C) {
  const char* fn = "sylvester";
  detail::require_shape(fn, "A", A, A.rows(), A.rows());
  detail::require_shape(fn, "B", B, B.rows(), B.rows());
  detail::require_shape(fn, "C", C, A.rows(), B.rows());
  return in_best_units(equation_units(A, B, C, false), std::max(A.rows(), B.rows()), [&](const EquationUnits& u) {
    const MatrixXd Ab = in_units(fn, A, u.left, u.left), Bb = in_units(fn, B, u.right, u.right);
    const detail::LapackRealSchur sa = detail::lapack_real_schur(Ab), sb = detail::lapack_real_schur(Bb);
    const double scale = std::max(fro(Ab), fro(Bb));
    for (Index i = 0; i < A.rows(); ++i)
      for (Index j = 0; j < B.rows(); ++j) {
        const cd s = cd(sa.wr(i), sa.wi(i)) + cd(sb.wr(j), sb.wi(j));
        if (std::abs(s) <= 1e2 * eps * static_cast<double>(A.rows() + B.rows()) * scale) {
          throw_singular(fn, "A and -B share the eigenvalue " + format_short(cd(sa.wr(i), sa.wi(i))));
        }
      }
    MatrixXd Y = sa.U.transpose() * in_units(fn, C, u.left, u.right) * sb.U;
    if (!Y.allFinite()) throw_singular(fn, "the transformed right-hand side overflows");
    const detail::TrsylResult t = detail::lapack_trsyl('N', 'N', 1, sa.T, sb.T, Y);
    if (t.perturbed) throw_singular(fn, "A and -B have nearly equal eigenvalues");
    MatrixEquationSolution sol;
    sol.X = u.left.asDiagonal() * (sa.U * Y * sb.U.transpose() / t.scale) * u.right.cwiseInverse().asDiagonal();
    if (!sol.X.allFinite()) throw_singular(fn, "the solution overflows");
    const MatrixXd AX = A * sol.X, XB = sol.X * B;
    sol.residual = lyapunov_residual(AX + XB - C, fro(AX) + fro(XB) + fro(C));
    return sol;
  });
}

LyapunovSolution lyap(const Eigen::Ref<const MatrixXd>& A, const Eigen::Ref<const MatrixXd>& Q) {
  const char* fn = "lyap";
  const Index n = A.rows();
  detail::require_shape(fn, "A", A, n, n);
  detail::require_shape(fn, "Q", Q, n, n);
  detail::require_symmetric(fn, "Q", Q);
  // A = D Ab D^-1: Ab Xb + Xb Ab' + D^-1 Q D^-1 = 0, X = D Xb D.
  return in_best_units(equation_units(A, A.transpose(), Q, true), n, [&](const EquationUnits& u) {
    const Eigen::VectorXd& d = u.left;
    const MatrixXd Ab = in_units(fn, A, d, d);
    const detail::LapackRealSchur s = detail::lapack_real_schur(Ab);
    LyapunovSolution sol;
    sol.eigenvalues = detail::eigenvalues_of_schur(s.wr, s.wi);
    const double scale = fro(Ab);
    for (Index i = 0; i < n; ++i)
      for (Index j = i; j < n; ++j) {
        const cd sum = cd(s.wr(i), s.wi(i)) + cd(s.wr(j), s.wi(j));
        if (std::abs(sum) <= 1e2 * eps * static_cast<double>(n) * scale) {
          throw_singular(fn, "the eigenvalues " + format_short(cd(s.wr(i), s.wi(i))) + " and " +
                                 format_short(cd(s.wr(j), s.wi(j))) + " of A add up to 0");
        }
      }
    MatrixXd Y = -(s.U.transpose() * in_units(fn, Q, d, u.right) * s.U);
    if (!Y.allFinite()) throw_singular(fn, "the transformed right-hand side overflows");
    const detail::TrsylResult t = detail::lapack_trsyl('N', 'T', 1, s.T, s.T, Y);
    if (t.perturbed) throw_singular(fn, "two eigenvalues of A nearly add up to 0");
    MatrixXd X = d.asDiagonal() * (s.U * Y * s.U.transpose() / t.scale) * d.asDiagonal();
    sol.X = 0.5 * (X + X.transpose());
    if (!sol.X.allFinite()) throw_singular(fn, "the solution overflows");
    const MatrixXd AX = A * sol.X;
    sol.residual = lyapunov_residual(AX + AX.transpose() + Q, 2.0 * fro(AX) + fro(Q));
    return sol;
  });
}

LyapunovFactor lyap_cholesky(const Eigen::Ref<const MatrixXd>& A, const Eigen::Ref<const MatrixXd>& B) {
  const char* fn = "lyap_cholesky";
  const Index n = A.rows();
  detail::require_shape(fn, "A", A, n, n);
  detail::require_shape(fn, "B", B, n, B.cols());
  // A = D Ab D^-1: Ab Xb + Xb Ab' + (D^-1 B)(D^-1 B)' = 0, and L = D Lb (lower triangular).
  return in_best_units(equation_units(A, A.transpose(), B * B.transpose(), true), n, [&](const EquationUnits& u) {
    const Eigen::VectorXd& d = u.left;
    const MatrixXd Ab = in_units(fn, A, d, d);
    const detail::LapackComplexSchur s = detail::lapack_complex_schur(Ab);
    for (Index k = 0; k < n; ++k) {
      if (!(s.T(k, k).real() < 0.0)) {
        throw ControlError(ControlFailure::not_stable, std::string(fn) + ": A has the eigenvalue " + format_short(s.T(k, k)) +
                                                           ", not in the open left half-plane: the solution has no Cholesky factor");
      }
    }
    // T Y + Y T^H + C C^H = 0 with Y = U U^H, C = Q^H B. With T = [T1 t; 0 tau], U = [U1 u; 0 nu],
    // C = [C1; beta]: nu = |beta| / sqrt(-2 Re tau), and with g = beta / nu,
    // (T1 + conj(tau) I) u = -t nu - C1 g^H, and the leading part is the same equation with
    // C1 - u g. The update keeps the leading equation exact for any g with |g|^2 = -2 Re tau, which
    // it takes whatever |beta| is: g is beta's direction times sqrt(-2 Re tau), from beta scaled by
    // a power of 2. (|beta| from the squares of its entries underflowed below 1e-154, where the rows
    // of C of a long, spread spectrum end up: A = -diag(1, ..., 400), B = ones, whose X is
    // 1 / (i + j), came out 1.4e-2 off entries of 0.5 with a relative residual of 3e-6, as a
    // success; MatrixEquations.jl's test of the FOM benchmark, n = 408, 27 % off.)
    MatrixXcd C = s.U.adjoint() * in_units(fn, B, d, Eigen::VectorXd::Ones(B.cols())).cast<cd>();
    MatrixXcd U = MatrixXcd::Zero(n, n);
    for (Index k = n - 1; k >= 0; --k) {
      const cd tau = s.T(k, k);
      const double big = C.row(k).cwiseAbs().maxCoeff();
      if (big == 0.0) continue;  // nu = 0: u = 0 and C1 as it is solve the leading part
      const int ex = std::ilogb(big);
      // beta scaled exactly by 2^-ex, entry by entry (2^-ex itself overflows for a subnormal row)
      const Eigen::RowVectorXcd beta = C.row(k).unaryExpr([ex](const cd& z) { return cd(std::ldexp(z.real(), -ex), std::ldexp(z.imag(), -ex)); });
      const double alpha = beta.norm(), root = std::sqrt(-2.0 * tau.real());
      const double nu = std::ldexp(alpha / root, ex);
      U(k, k) = nu;
      if (k == 0) continue;
      const Eigen::RowVectorXcd g = beta * (root / alpha);
      MatrixXcd M = s.T.topLeftCorner(k, k);
      M.diagonal().array() += std::conj(tau);
      const Eigen::VectorXcd rhs = -s.T.col(k).head(k) * nu - C.topRows(k) * g.adjoint();
      const Eigen::VectorXcd uk = M.triangularView<Eigen::Upper>().solve(rhs);
      U.col(k).head(k) = uk;
      C.topRows(k) -= uk * g;
    }
    // X = (Q U)(Q U)^H = W^H W with W = (Q U)^H = Wr + i Wi, and X real: X = Wr' Wr + Wi' Wi, so
    // the real QR [Wr; Wi] = Z R gives X = R' R, each row's sign then making the diagonal
    // nonnegative. (Until 2026-12-24 R came from the QR of the complex W, with each row's phase
    // removed and the imaginary part dropped: that R is real up to the rows' phases only where X
    // is well conditioned, and a lightly damped pair beside A = -diag(1, ..., 20), B = ones, whose X
    // has condition 1e21, came out 3e-6 off X, 50 % with the pair first: both as a success.)
    const MatrixXcd W = (s.U * U).adjoint();
    MatrixXd S(2 * n, n);
    S.topRows(n) = W.real();
    S.bottomRows(n) = W.imag();
    const Eigen::HouseholderQR<MatrixXd> qr(S);
    MatrixXd R = qr.matrixQR().topRows(n).triangularView<Eigen::Upper>();
    for (Index i = 0; i < n; ++i)
      if (R(i, i) < 0.0) R.row(i) *= -1.0;
    LyapunovFactor f;
    f.L = d.asDiagonal() * R.transpose();
    if (!f.L.allFinite()) throw_singular(fn, "the factor overflows");
    const MatrixXd X = f.L * f.L.transpose(), AX = A * X, BB = B * B.transpose();
    f.residual = lyapunov_residual(AX + AX.transpose() + BB, 2.0 * fro(AX) + fro(BB));
    return f;
  });
}

LyapunovSolution dlyap(const Eigen::Ref<const MatrixXd>& A, const Eigen::Ref<const MatrixXd>& Q) {
  const char* fn = "dlyap";
  const Index n = A.rows();
  detail::require_shape(fn, "A", A, n, n);
  detail::require_shape(fn, "Q", Q, n, n);
  detail::require_symmetric(fn, "Q", Q);
  // A = D Ab D^-1: Ab Xb Ab' - Xb + D^-1 Q D^-1 = 0, X = D Xb D.
  return in_best_units(equation_units(A, A.transpose(), Q, true), n, [&](const EquationUnits& u) {
    const Eigen::VectorXd& d = u.left;
    const MatrixXd Ab = in_units(fn, A, d, d);
    const detail::LapackComplexSchur s = detail::lapack_complex_schur(Ab);
    LyapunovSolution sol;
    sol.eigenvalues = detail::sorted(s.T.diagonal());
    const double scale = std::max(1.0, Ab.size() ? Ab.cwiseAbs().maxCoeff() : 0.0);
    for (Index i = 0; i < n; ++i)
      for (Index j = i; j < n; ++j) {
        if (std::abs(1.0 - s.T(i, i) * std::conj(s.T(j, j))) <= 1e2 * eps * static_cast<double>(n) * scale * scale) {
          throw_singular(fn, "the eigenvalues " + format_short(s.T(i, i)) + " and " + format_short(s.T(j, j)) +
                                 " of A have lambda_i conj(lambda_j) = 1");
        }
      }
    // A X A' - X + Q = 0 for a right-hand side Q in the given units: on the Schur form,
    // T Y T^H - Y = -C column by column from the last: with r = sum_{l > j} y_l conj(T_jl),
    // (conj(T_jj) T - I) y_j = -c_j - T r, an upper triangular system.
    const auto solve = [&](const MatrixXd& rhs_q) -> MatrixXd {
      const MatrixXcd C = s.U.adjoint() * in_units(fn, rhs_q, d, u.right).cast<cd>() * s.U;
      MatrixXcd Y = MatrixXcd::Zero(n, n);
      for (Index j = n - 1; j >= 0; --j) {
        Eigen::VectorXcd r = Eigen::VectorXcd::Zero(n);
        for (Index l = j + 1; l < n; ++l) r += Y.col(l) * std::conj(s.T(j, l));
        Eigen::VectorXcd rhs = -C.col(j) - s.T * r;
        MatrixXcd M = std::conj(s.T(j, j)) * s.T;
        M.diagonal().array() -= 1.0;
        Y.col(j) = M.triangularView<Eigen::Upper>().solve(rhs);
      }
      const MatrixXd X = d.asDiagonal() * (s.U * Y * s.U.adjoint()).real() * d.asDiagonal();
      return 0.5 * (X + X.transpose());
    };
    const auto residual_of = [&](const MatrixXd& X, MatrixXd* R) {
      const MatrixXd AXA = A * X * A.transpose();
      if (R) *R = AXA - X + Q;
      return lyapunov_residual(AXA - X + Q, fro(AXA) + fro(X) + fro(Q));
    };
    sol.X = solve(Q);
    if (!sol.X.allFinite()) throw_singular(fn, "the solution overflows");
    MatrixXd R;
    sol.residual = residual_of(sol.X, &R);
    // One step of iterative refinement on the same Schur form, kept where it lowers the residual:
    // the complex Schur form's rounding left residuals 20 times scipy's (drake's 3 x 3 test:
    // 8.2e-14 against its bound of 7.2e-14 and scipy's 1.1e-14).
    if (R.allFinite() && sol.residual > 0.0) {
      const MatrixXd X1 = sol.X + solve(R);
      const double r1 = X1.allFinite() ? residual_of(X1, nullptr) : std::numeric_limits<double>::infinity();
      if (r1 < sol.residual) sol.X = X1, sol.residual = r1;
    }
    return sol;
  });
}

}  // namespace plantkit
