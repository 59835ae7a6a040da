#include "plantkit/balance.hpp"

#include <cmath>

#include "numeric.hpp"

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
    using detail::scaled_norm;
    // (No block is taken of an empty B or C: its data pointer is null.)
    const bool use_b = with_b && B.cols() > 0, use_c = with_c && C.rows() > 0;
    double c = use_c ? detail::hypot(scaled_norm(A.col(i)), scaled_norm(C.col(i))) : scaled_norm(A.col(i));
    double r = use_b ? detail::hypot(scaled_norm(A.row(i)), scaled_norm(B.row(i))) : scaled_norm(A.row(i));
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

// The largest |entry| of two blocks, as a 1x1 matrix for exponent_of (0 if both are empty or zero).
template <class X, class Y>
Eigen::Matrix<double, 1, 1> largest(const X& x, const Y& y) {
  const double a = x.size() ? x.cwiseAbs().maxCoeff() : 0.0, b = y.size() ? y.cwiseAbs().maxCoeff() : 0.0;
  return Eigen::Matrix<double, 1, 1>(std::max(a, b));
}

}  // namespace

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
  return {StateSpace(std::move(A), std::move(B), std::move(C), std::move(D), sys.sample_time()), sc};
}

}  // namespace plantkit
