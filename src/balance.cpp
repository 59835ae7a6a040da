#include "plantkit/balance.hpp"

#include <bit>
#include <cmath>
#include <cstdint>
#include <initializer_list>
#include <utility>

#include "numeric.hpp"
#include "small_vector.hpp"

namespace plantkit {
using Eigen::Index;
using Eigen::MatrixXd;

namespace {

// One TB01ID-style sweep over the states (radix 2, 2-norms as in LAPACK's dgebal). Returns true
// if a state was rescaled. With `free_units`, only the states that nothing reads or nothing
// drives are rescaled, once: their unit is free (done after the sweeps, which it would disturb).
bool balance_states(MatrixXd& A, MatrixXd& B, MatrixXd& C, Eigen::VectorXd& tx, bool with_b, bool with_c,
                    bool free_units = false) {
  bool changed = false;
  const Index n = A.rows();
  for (Index i = 0; i < n; ++i) {
    const double aii = A(i, i);
    A(i, i) = 0.0;
    using detail::frobenius_norm;
    // (No block is taken of an empty B or C: its data pointer is null.)
    const bool use_b = with_b && B.cols() > 0, use_c = with_c && C.rows() > 0;
    double c = use_c ? detail::hypot(frobenius_norm(A.col(i)), frobenius_norm(C.col(i))) : frobenius_norm(A.col(i));
    double r = use_b ? detail::hypot(frobenius_norm(A.row(i)), frobenius_norm(B.row(i))) : frobenius_norm(A.row(i));
    A(i, i) = aii;
    if (!std::isfinite(c) || !std::isfinite(r) || (c == 0.0 && r == 0.0)) continue;
    int k = 0;  // the factor d_i = 2^k
    if ((c == 0.0 || r == 0.0) != free_units) continue;
    if (free_units) {
      // A state that nothing reads (c = 0) or that nothing drives (r = 0): its unit is free, and
      // the one that gives its row (column) a norm in [1, 2) is as good as any.
      std::frexp(c == 0.0 ? r : 1.0 / c, &k);
      k -= 1;
      if (k == 0) continue;
    } else {
      const double s = c + r;
      double g = r / 2.0;
      while (c < g && k < 1000) {
        ++k;
        c *= 2.0;
        r /= 2.0;
        g /= 2.0;
      }
      g = c / 2.0;
      while (g >= r && k > -1000) {
        --k;
        c /= 2.0;
        g /= 2.0;
        r *= 2.0;
      }
      if (k == 0 || c + r >= 0.95 * s) continue;
    }
    // D^-1 A D with d_i = 2^k: row i of [A B] divided by it, column i of [A; C] multiplied.
    auto row_a = A.row(i);
    auto col_a = A.col(i);
    detail::ldexp_in_place(row_a, -k);
    detail::ldexp_in_place(col_a, k);
    if (B.cols() > 0) {
      auto row_b = B.row(i);
      detail::ldexp_in_place(row_b, -k);
    }
    if (C.rows() > 0) {
      auto col_c = C.col(i);
      detail::ldexp_in_place(col_c, k);
    }
    tx(i) = detail::ldexp(tx(i), k);
    changed = true;
  }
  return changed;
}

// The starting point of the balancing, which does not depend on the units the model is given in:
// the powers of 2 of Curtis and Reid's scaling ("On the automatic scaling of matrices for Gaussian
// elimination", J. Inst. Maths Applics 10, 1972), applied to the system matrix. With Tx = 2^s,
// Tu = 2^u, Ty = 2^w and the frequency exponent e (none for a discrete model), the balanced
// entries are
//   A_ij 2^(s_j - s_i - e), B_ij 2^(u_j - s_i - e), C_ki 2^(s_i - w_k), D_kj 2^(u_j - w_k),
// and (s, u, w, e) minimises the sum of the squares of their log2 over the nonzero entries: a
// linear least-squares problem, solved on its normal equations. A change of units shifts the
// solution by exactly that change, so the scaled model is the same whatever the units, up to the
// rounding to powers of 2. Without it, the
// balancing below can stop anywhere on a family of equally balanced models when A alone does
// not fix the time unit (a chain of integrators), and end at one where an exact coefficient of
// the transfer function is below the rank tolerance: G(s) = (0.3 s + 1) / s^2 with the velocity
// in units of 1e-8 lost its zero.
void log_balance(MatrixXd& A, MatrixXd& B, MatrixXd& C, MatrixXd& D, SystemScaling& sc, bool discrete) {
  const Index n = A.rows(), m = B.cols(), p = C.rows();
  const Index q = n + m + p + (discrete ? 0 : 1);
  const Index u0 = n, w0 = n + m, ie = n + m + p;  // where u, w and e are in the unknowns
  // One nonzero entry: up to three unknowns with coefficients +-1, and log2 |entry|.
  struct Term {
    Index at[3];
    double sign[3];
    int count;
    double log2;
  };
  detail::SmallVector<Term, 48> terms;
  terms.reserve(static_cast<std::size_t>((n + p) * (n + m)));
  const auto add = [&](double v, std::initializer_list<std::pair<Index, double>> unknowns) {
    if (v == 0.0) return;
    Term t{{0, 0, 0}, {0.0, 0.0, 0.0}, 0, std::log2(std::abs(v))};
    for (const auto& [at, sign] : unknowns) {
      if (at < 0) continue;  // e of a discrete model: not an unknown
      t.at[t.count] = at;
      t.sign[t.count] = sign;
      ++t.count;
    }
    if (t.count > 0) terms.push_back(t);
  };
  const Index e_at = discrete ? -1 : ie;
  for (Index j = 0; j < n; ++j)
    for (Index i = 0; i < n; ++i) {
      if (i == j) add(A(i, i), {{e_at, -1.0}});
      else add(A(i, j), {{j, 1.0}, {i, -1.0}, {e_at, -1.0}});
    }
  for (Index j = 0; j < m; ++j)
    for (Index i = 0; i < n; ++i) add(B(i, j), {{u0 + j, 1.0}, {i, -1.0}, {e_at, -1.0}});
  for (Index i = 0; i < n; ++i)
    for (Index k = 0; k < p; ++k) add(C(k, i), {{i, 1.0}, {w0 + k, -1.0}});
  for (Index j = 0; j < m; ++j)
    for (Index k = 0; k < p; ++k) add(D(k, j), {{u0 + j, 1.0}, {w0 + k, -1.0}});
  if (terms.empty()) return;
  // The normal equations N x = -M^T l, N = M^T M, on the stack for small models.
  detail::SmallVector<double, 16 * 16 + 2 * 16> work(static_cast<std::size_t>(q * q + 2 * q), 0.0);
  using Map = Eigen::Map<MatrixXd>;
  using VectorMap = Eigen::Map<Eigen::VectorXd>;
  Map N(work.begin(), q, q);
  VectorMap rhs(work.begin() + q * q, q), x(work.begin() + q * q + q, q);
  for (const Term& t : terms)
    for (int a = 0; a < t.count; ++a) {
      rhs(t.at[a]) -= t.sign[a] * t.log2;
      for (int b = 0; b < t.count; ++b) N(t.at[a], t.at[b]) += t.sign[a] * t.sign[b];
    }
  // N is singular (a common shift of every unit changes nothing; so does the unit of a state that
  // nothing touches), and any solution gives the same scaled model: N + lambda I, lambda a 1e-9
  // of N's largest diagonal entry, by Cholesky's method, gives the one of least norm to far
  // better than the rounding to whole binary orders below needs.
  double lambda = 0.0;
  for (Index i = 0; i < q; ++i) lambda = std::max(lambda, N(i, i));
  lambda *= 1e-9;
  for (Index j = 0; j < q; ++j) {  // N = L L^T in its lower triangle
    double djj = N(j, j) + lambda;
    for (Index l = 0; l < j; ++l) djj -= N(j, l) * N(j, l);
    if (!(djj > 0.0)) return;
    const double ljj = std::sqrt(djj);
    N(j, j) = ljj;
    for (Index i = j + 1; i < q; ++i) {
      double v = N(i, j);
      for (Index l = 0; l < j; ++l) v -= N(i, l) * N(j, l);
      N(i, j) = v / ljj;
    }
  }
  for (Index i = 0; i < q; ++i) {  // L y = rhs, then L^T x = y
    double v = rhs(i);
    for (Index l = 0; l < i; ++l) v -= N(i, l) * x(l);
    x(i) = v / N(i, i);
  }
  for (Index i = q - 1; i >= 0; --i) {
    double v = x(i);
    for (Index l = i + 1; l < q; ++l) v -= N(l, i) * x(l);
    x(i) = v / N(i, i);
  }
  detail::SmallVector<int, 32> shift(static_cast<std::size_t>(q));
  const auto k = [&](Index i) { return shift[static_cast<std::size_t>(i)]; };
  for (Index i = 0; i < q; ++i) {  // every factor 2^k a normal double
    if (!(std::abs(x(i)) <= 1000.0)) return;
    shift[static_cast<std::size_t>(i)] = static_cast<int>(std::lround(x(i)));
  }
  // Every scaled entry must stay a normal double: its exponent moves by the sum of its shifts.
  for (const Term& t : terms) {
    double moved = t.log2;
    for (int a = 0; a < t.count; ++a) moved += t.sign[a] * k(t.at[a]);
    if (std::abs(moved) > 1000.0) return;
  }
  const int e = discrete ? 0 : k(ie);
  for (Index j = 0; j < n; ++j)
    for (Index i = 0; i < n; ++i) A(i, j) = detail::ldexp(A(i, j), (i == j ? 0 : k(j) - k(i)) - e);
  for (Index j = 0; j < m; ++j)
    for (Index i = 0; i < n; ++i) B(i, j) = detail::ldexp(B(i, j), k(u0 + j) - k(i) - e);
  for (Index i = 0; i < n; ++i)
    for (Index l = 0; l < p; ++l) C(l, i) = detail::ldexp(C(l, i), k(i) - k(w0 + l));
  for (Index j = 0; j < m; ++j)
    for (Index l = 0; l < p; ++l) D(l, j) = detail::ldexp(D(l, j), k(u0 + j) - k(w0 + l));
  for (Index i = 0; i < n; ++i) sc.state(i) = detail::ldexp(sc.state(i), k(i));
  for (Index j = 0; j < m; ++j) sc.input(j) = detail::ldexp(sc.input(j), k(u0 + j));
  for (Index l = 0; l < p; ++l) sc.output(l) = detail::ldexp(sc.output(l), k(w0 + l));
  sc.frequency_exponent += e;
}

// The largest |entry| of two blocks, as a 1x1 matrix for exponent_of (0 if both are empty or zero).
template <class X, class Y>
Eigen::Matrix<double, 1, 1> largest(const X& x, const Y& y) {
  const double a = x.size() ? x.cwiseAbs().maxCoeff() : 0.0, b = y.size() ? y.cwiseAbs().maxCoeff() : 0.0;
  return Eigen::Matrix<double, 1, 1>(std::max(a, b));
}

}  // namespace

void detail::curtis_reid(MatrixXd& M) {
  MatrixXd none_b(M.rows(), 0), none_c(0, M.cols()), none_d(0, 0);
  SystemScaling sc{Eigen::VectorXd::Ones(M.rows()), Eigen::VectorXd(0), Eigen::VectorXd(0), 0};
  log_balance(M, none_b, none_c, none_d, sc, true);  // "discrete": no time unit, the states only
}

void detail::balance_matrix(MatrixXd& M) {
  MatrixXd none_b(M.rows(), 0), none_c(0, M.cols());
  Eigen::VectorXd t = Eigen::VectorXd::Ones(M.rows());
  for (int sweep = 0; sweep < 100 && balance_states(M, none_b, none_c, t, false, false); ++sweep) {
  }
}

BalancedSystem balance(const StateSpace& sys) {
  MatrixXd A = sys.A(), B = sys.B(), C = sys.C(), D = sys.D();
  const Index n = A.rows(), m = B.cols(), p = C.rows();
  SystemScaling sc{Eigen::VectorXd::Ones(n), Eigen::VectorXd::Ones(m), Eigen::VectorXd::Ones(p), 0};
  // Time unit: the largest entry of A in [1, 2). B carries the same factor (x' = A x + B u).
  // A discrete model has no time unit to choose: its A maps one sample to the next, and scaling
  // it would move the unit circle.
  const auto time_unit = [&] {
    if (sys.is_discrete()) return false;
    const int e = detail::exponent_of(A);
    if (e == 0) return false;
    detail::ldexp_in_place(A, -e);
    detail::ldexp_in_place(B, -e);
    sc.frequency_exponent += e;
    return true;
  };
  // Input units: each column of [B; D] with its largest entry in [1, 2).
  const auto input_units = [&] {
    bool changed = false;
    for (Index j = 0; j < m; ++j) {
      const int e = detail::exponent_of(largest(B.col(j), D.col(j)));
      if (e == 0) continue;
      auto b = B.col(j);
      auto d = D.col(j);
      detail::ldexp_in_place(b, -e);
      detail::ldexp_in_place(d, -e);
      sc.input(j) = detail::ldexp(sc.input(j), -e);
      changed = true;
    }
    return changed;
  };
  // Output units: each row of [C D] with its largest entry in [1, 2).
  const auto output_units = [&] {
    bool changed = false;
    for (Index i = 0; i < p; ++i) {
      // Entry by entry: a row block of C or D without columns would offset a null pointer.
      double top = 0.0;
      for (Index j = 0; j < n; ++j) top = std::max(top, std::abs(C(i, j)));
      for (Index j = 0; j < m; ++j) top = std::max(top, std::abs(D(i, j)));
      const int e = detail::exponent_of(Eigen::Matrix<double, 1, 1>(top));
      if (e == 0) continue;
      for (Index j = 0; j < n; ++j) C(i, j) = detail::ldexp(C(i, j), -e);
      for (Index j = 0; j < m; ++j) D(i, j) = detail::ldexp(D(i, j), -e);
      sc.output(i) = detail::ldexp(sc.output(i), e);
      changed = true;
    }
    return changed;
  };
  log_balance(A, B, C, D, sc, sys.is_discrete());
  // The binary orders between the smallest and the largest nonzero entry of the system matrix.
  const auto spread = [&] {
    int lo = 100000, hi = -100000;
    for (const MatrixXd* M : {&A, &B, &C, &D})
      for (Index i = 0; i < M->size(); ++i) {
        const double v = M->data()[i];
        if (v == 0.0) continue;
        const int e = static_cast<int>((std::bit_cast<std::uint64_t>(v) >> 52) & 0x7ff);  // biased exponent
        lo = std::min(lo, e);
        hi = std::max(hi, e);
      }
    return hi - lo;
  };
  const int start_spread = spread();
  // First A alone (LAPACK dgebal's balancing): its couplings, not the sizes of B and C, say how
  // fast the states interact, and so what the time unit is. Then the whole system matrix.
  for (int sweep = 0; sweep < 20; ++sweep) {
    const bool states = balance_states(A, B, C, sc.state, false, false);
    if (!(time_unit() | states)) break;
  }
  for (int sweep = 0; sweep < 20; ++sweep) {
    const bool inputs = input_units(), outputs = output_units();
    const bool states = balance_states(A, B, C, sc.state, true, true);
    if (!(time_unit() | inputs | outputs | states)) break;
  }
  if (balance_states(A, B, C, sc.state, true, true, true)) {
    time_unit();
    input_units();
    output_units();
  }
  // The sweeps refine the conditioning of Curtis and Reid's start. Where a state's row or column
  // is nearly empty, their criterion is flat along its unit, and from a start that differs only by
  // the rounding to powers of 2 (the model in other units) they can drift to an end point whose
  // entries spread over 2^20 more than the start's: a coupling of 2^-40 beside entries of 1, which
  // the rank tests then read as zero (a nilpotent chain observed in decimal units up to 10^+-9 lost
  // an observable state). Such an end point is not a refinement: the start is kept, with its time,
  // input and output units normalised as above.
  const auto restart = [&] {
    A = sys.A();
    B = sys.B();
    C = sys.C();
    D = sys.D();
    sc = {Eigen::VectorXd::Ones(n), Eigen::VectorXd::Ones(m), Eigen::VectorXd::Ones(p), 0};
  };
  // The balancing must be exact: every factor a normal power of 2, and every entry recovered bit
  // for bit from the balanced one. A model whose entries span most of the double range (2^-1070
  // to 2^1009) can drive a factor past it, or an entry into the subnormals: an output unit went
  // beyond 2^1023 (infinite) and D = 1 was balanced to 0. Then the start alone is tried, and if
  // that too is not exact, the model is kept as it is.
  const bool discrete = sys.is_discrete();
  const auto exact = [&] {
    const auto normal = [](const Eigen::VectorXd& t) {
      for (Index i = 0; i < t.size(); ++i)
        if (!std::isnormal(t(i))) return false;
      return true;
    };
    if (!normal(sc.state) || !normal(sc.input) || !normal(sc.output)) return false;
    if (sc.frequency_exponent < -1022 || sc.frequency_exponent > 1023) return false;
    const auto log2_of = [](double t) {  // of a normal power of 2
      return static_cast<int>((std::bit_cast<std::uint64_t>(t) >> 52) & 0x7ff) - 1023;
    };
    const auto same = [](double original, double balanced, int shift) {
      return !std::isfinite(original) || detail::ldexp(balanced, shift) == original;
    };
    const int e = sc.frequency_exponent;
    for (Index j = 0; j < n; ++j)
      for (Index i = 0; i < n; ++i)
        if (!same(sys.A()(i, j), A(i, j), e + log2_of(sc.state(i)) - log2_of(sc.state(j)))) return false;
    for (Index j = 0; j < m; ++j)
      for (Index i = 0; i < n; ++i)
        if (!same(sys.B()(i, j), B(i, j), e + log2_of(sc.state(i)) - log2_of(sc.input(j)))) return false;
    for (Index i = 0; i < n; ++i)
      for (Index l = 0; l < p; ++l)
        if (!same(sys.C()(l, i), C(l, i), log2_of(sc.output(l)) - log2_of(sc.state(i)))) return false;
    for (Index j = 0; j < m; ++j)
      for (Index l = 0; l < p; ++l)
        if (!same(sys.D()(l, j), D(l, j), log2_of(sc.output(l)) - log2_of(sc.input(j)))) return false;
    return true;
  };
  if (spread() > start_spread + 20 || !exact()) {
    restart();
    log_balance(A, B, C, D, sc, discrete);
    time_unit();
    input_units();
    output_units();
    if (!exact()) restart();
  }
  return {StateSpace(std::move(A), std::move(B), std::move(C), std::move(D), sys.sample_time()), std::move(sc)};
}

}  // namespace plantkit
