#include "plantkit/transfer_function.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>

#include <Eigen/Eigenvalues>
#include <Eigen/LU>

#include "eigen_clusters.hpp"
#include "plantkit/analysis.hpp"

namespace plantkit {

using Eigen::Index;
using Eigen::MatrixXd;

Eigen::VectorXd poly_from_roots(const Eigen::Ref<const Eigen::VectorXcd>& roots, double leading) {
  Eigen::VectorXcd c = Eigen::VectorXcd::Zero(roots.size() + 1);
  c(0) = leading;
  for (Index k = 0; k < roots.size(); ++k) {  // multiply by (s - root_k)
    for (Index j = k + 1; j >= 1; --j) c(j) -= roots(k) * c(j - 1);
  }
  // Complex roots come in conjugate pairs: the imaginary parts cancel. Coefficients below 1e-12
  // of the largest are the rounding residue of an exact 0 (a pair +-z gives 0 s, not 1e-16 s).
  Eigen::VectorXd r = c.real();
  const double top = r.cwiseAbs().maxCoeff();
  for (auto& v : r) v = std::abs(v) <= 1e-12 * top ? 0.0 : v;
  return r;
}

Eigen::VectorXcd invariant_zeros(const StateSpace& sys, std::optional<Index> expected) {
  const Index n = sys.nx(), m = sys.nu(), p = sys.ny();
  if (m != p) {
    throw std::invalid_argument("invariant_zeros: the system must be square, got " + std::to_string(p) +
                                " outputs and " + std::to_string(m) + " inputs");
  }
  if (n == 0) return {};
  MatrixXd M(n + p, n + m), N = MatrixXd::Zero(n + p, n + m);
  M << sys.A(), sys.B(), sys.C(), sys.D();
  N.topLeftCorner(n, n).setIdentity();
  Eigen::GeneralizedEigenSolver<MatrixXd> ges(M, N, /*computeEigenvectors=*/false);
  if (ges.info() != Eigen::Success) throw std::runtime_error("invariant_zeros: the QZ iteration did not converge");
  const Eigen::VectorXcd alpha = ges.alphas();
  const Eigen::VectorXd beta = ges.betas();
  // How finite each generalised eigenvalue alpha/beta is: |beta| / |alpha| (infinite ones have beta ~ 0).
  std::vector<Index> order(static_cast<std::size_t>(alpha.size()));
  std::iota(order.begin(), order.end(), Index{0});
  const auto finiteness = [&](Index i) {
    const double a = std::abs(alpha(i)), b = std::abs(beta(i));
    return a == 0.0 ? (b == 0.0 ? 0.0 : HUGE_VAL) : b / a;
  };
  std::stable_sort(order.begin(), order.end(), [&](Index i, Index j) { return finiteness(i) > finiteness(j); });
  Index count = 0;
  if (expected) {
    count = std::min<Index>(*expected, alpha.size());
  } else {
    // Without a count: finite when |alpha / beta| < 1e10 * max(1, |[A B; C D]|_F).
    const double bound = 1e10 * std::max(1.0, M.norm());
    for (Index i : order) count += std::abs(alpha(i)) < bound * std::abs(beta(i)) ? 1 : 0;
  }
  Eigen::VectorXcd z(count);
  for (Index k = 0; k < count; ++k) z(k) = alpha(order[static_cast<std::size_t>(k)]) / beta(order[static_cast<std::size_t>(k)]);
  detail::sort_roots(z);
  return z;
}

std::complex<double> TransferFunction::operator()(std::complex<double> s) const {
  const auto horner = [s](const Eigen::VectorXd& c) {
    std::complex<double> v = 0.0;
    for (Index i = 0; i < c.size(); ++i) v = v * s + c(i);
    return v;
  };
  return horner(num) / horner(den);
}

TransferFunction transfer_function(const StateSpace& sys, Index output, Index input, const StructureOptions& opt) {
  const MinimalRealization mr = minimal_realization(sys.channel(output, input), opt);
  const StateSpace& m = mr.system;
  const Index n = m.nx();
  const double d = m.D()(0, 0);
  const double snap = 1e-12 * std::max(1.0, sys.A().norm());

  TransferFunction tf;
  tf.output = output;
  tf.input = input;
  tf.cancelled.resize(mr.uncontrollable.size() + mr.unobservable.size());
  tf.cancelled << mr.uncontrollable, mr.unobservable;
  detail::snap_small(tf.cancelled, snap);
  detail::sort_roots(tf.cancelled);

  // Relative degree and gain: the first Markov parameter D, C B, C A B, ... that is not zero to
  // rank_tolerance relative to |C| |A^(k-1) B|.
  std::optional<Index> degree;
  if (d != 0.0) {
    degree = 0;
    tf.gain = d;
  } else {
    Eigen::VectorXd v = m.B().col(0);
    const double c_norm = m.C().norm();
    for (Index k = 1; k <= n; ++k) {
      const double markov = m.C().row(0).dot(v);
      if (std::abs(markov) > opt.rank_tolerance * c_norm * v.norm()) {
        degree = k;
        tf.gain = markov;
        break;
      }
      v = m.A() * v;
    }
  }
  if (!degree) {  // no transfer: every mode is cancelled
    tf.num = Eigen::VectorXd::Zero(1);
    tf.den = Eigen::VectorXd::Ones(1);
    tf.gain = 0.0;
    tf.dc_gain = 0.0;
    if (n > 0) {  // numerically minimal but with zero Markov parameters: report its modes as cancelled
      Eigen::VectorXcd all(tf.cancelled.size() + n);
      all << tf.cancelled, eigenvalues(m.A());
      tf.cancelled = all;
      detail::sort_roots(tf.cancelled);
    }
    return tf;
  }
  tf.relative_degree = static_cast<int>(*degree);
  tf.poles = eigenvalues(m.A());
  tf.zeros = invariant_zeros(m, n - *degree);
  detail::snap_small(tf.poles, snap);
  detail::snap_small(tf.zeros, snap);
  detail::sort_roots(tf.poles);
  detail::sort_roots(tf.zeros);
  tf.num = poly_from_roots(tf.zeros, tf.gain);
  tf.den = poly_from_roots(tf.poles);

  const bool pole_at_origin = (tf.poles.array().abs() == 0.0).any();
  if (!pole_at_origin) {
    tf.dc_gain = n == 0 ? d : d - m.C().row(0).dot(Eigen::FullPivLU<MatrixXd>(m.A()).solve(m.B().col(0)));
  }
  for (const auto& p : tf.poles) {
    const double wn = std::abs(p);
    tf.pole_info.push_back({p, wn, wn > 0 ? std::optional<double>(-p.real() / wn) : std::nullopt});
  }
  return tf;
}

std::vector<TransferFunction> transfer_functions(const StateSpace& sys, const StructureOptions& opt) {
  std::vector<TransferFunction> out;
  for (Index i = 0; i < sys.ny(); ++i)
    for (Index j = 0; j < sys.nu(); ++j) out.push_back(transfer_function(sys, i, j, opt));
  return out;
}

}  // namespace plantkit
