#include "plantkit/eigenvalues.hpp"

#include <cmath>
#include <limits>
#include <numeric>
#include <string>

#include "lapack.hpp"
#include "numeric.hpp"
#include "plantkit/polynomial.hpp"

namespace plantkit {
namespace {

using Eigen::Index;
using Eigen::MatrixXd;
using cd = std::complex<double>;
using detail::eps;
using detail::exponent_of;

void require_square_finite(const Eigen::Ref<const MatrixXd>& A, const char* who) {
  if (A.rows() != A.cols()) {
    throw std::invalid_argument(std::string(who) + ": A must be square, got " + std::to_string(A.rows()) + "x" +
                                std::to_string(A.cols()));
  }
  if (!A.allFinite()) throw std::invalid_argument(std::string(who) + ": A has a non-finite entry");
}

class Components {
 public:
  explicit Components(const Eigen::Ref<const MatrixXd>& A)
      : A_(A), index_(static_cast<std::size_t>(A.rows()), -1), low_(static_cast<std::size_t>(A.rows()), 0),
        on_stack_(static_cast<std::size_t>(A.rows()), false) {
    for (Index v = 0; v < A.rows(); ++v)
      if (index_[v] < 0) visit(v);
  }
  std::vector<std::vector<Index>> result() && { return std::move(out_); }

 private:
  void visit(Index v) {
    const Index n = A_.rows();
    index_[v] = low_[v] = counter_++;
    stack_.push_back(v);
    on_stack_[v] = true;
    for (Index w = 0; w < n; ++w) {
      if (w == v || A_(v, w) == 0.0) continue;
      if (index_[w] < 0) {
        visit(w);
        low_[v] = std::min(low_[v], low_[w]);
      } else if (on_stack_[w]) {
        low_[v] = std::min(low_[v], index_[w]);
      }
    }
    if (low_[v] == index_[v]) {
      std::vector<Index> comp;
      Index w = -1;
      do {
        w = stack_.back();
        stack_.pop_back();
        on_stack_[w] = false;
        comp.push_back(w);
      } while (w != v);
      std::sort(comp.begin(), comp.end());
      out_.push_back(std::move(comp));
    }
  }

  const Eigen::Ref<const MatrixXd>& A_;
  std::vector<Index> index_, low_, stack_;
  std::vector<bool> on_stack_;
  std::vector<std::vector<Index>> out_;
  Index counter_ = 0;
};

// The strongly connected components of the graph with an edge i -> j where A(i, j) != 0 (Tarjan).
// Permuted to the components' order A is block triangular, so its eigenvalues are those of the
// diagonal blocks, exactly.
std::vector<std::vector<Index>> components(const Eigen::Ref<const MatrixXd>& A) { return Components(A).result(); }

struct Copy {
  cd value;
  double error;  // LAPACK's bound eps |A_k|_1 / rcond, absolute; 0 for a 1x1 block
  std::size_t block;
};

struct Block {
  MatrixXd balanced;  // 2^-exponent D^-1 A_k D (empty for a 1x1 block)
  int exponent = 0;
};

struct UnionFind {
  std::vector<std::size_t> parent;
  explicit UnionFind(std::size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), std::size_t{0}); }
  std::size_t find(std::size_t i) { return parent[i] == i ? i : parent[i] = find(parent[i]); }
  void join(std::size_t a, std::size_t b) { parent[find(a)] = find(b); }
};

}  // namespace

BalancedMatrix balance_matrix(const Eigen::Ref<const MatrixXd>& A) {
  BalancedMatrix b;
  b.matrix = A;
  b.scale = detail::lapack_balance(b.matrix);
  b.exponent = exponent_of(b.matrix);
  detail::ldexp_in_place(b.matrix, -b.exponent);
  return b;
}

Spectrum spectrum(const Eigen::Ref<const MatrixXd>& A, const Tolerances& tol) {
  validate(tol);
  require_square_finite(A, "eigenvalues");
  Spectrum out;
  const Index n = A.rows();
  if (n == 0) return out;

  // 1-2: eigenvalues and error bounds per irreducible diagonal block.
  std::vector<Copy> copies;
  std::vector<Block> blocks;
  for (const auto& comp : components(A)) {
    const std::size_t b = blocks.size();
    blocks.emplace_back();
    if (comp.size() == 1) {
      copies.push_back({cd(A(comp[0], comp[0]), 0.0), 0.0, b});
      continue;
    }
    const auto k = static_cast<Index>(comp.size());
    MatrixXd Ak(k, k);
    for (Index i = 0; i < k; ++i)
      for (Index j = 0; j < k; ++j) Ak(i, j) = A(comp[i], comp[j]);
    const BalancedMatrix bal = balance_matrix(Ak);
    const detail::LapackEigen e = detail::lapack_eigen(bal.matrix);
    for (Index i = 0; i < k; ++i) {
      // The first-order bound eps |A_k| / rcond blows up for the copies of a defective eigenvalue
      // (rcond ~ 0); no eigenvalue of a k x k block moves by more than about eps^(1/k) |A_k|
      // under a perturbation of eps |A_k| (the k x k Jordan block is the worst case), so cap it there.
      const double first_order = eps * e.norm1 / std::max(e.rconde(i), eps * eps);
      const double worst = 2.0 * std::pow(eps, 1.0 / static_cast<double>(k)) * e.norm1;
      copies.push_back({detail::ldexp(cd(e.wr(i), e.wi(i)), bal.exponent), std::ldexp(std::min(first_order, worst), bal.exponent), b});
    }
    blocks[b] = {bal.matrix, bal.exponent};
  }
  for (const Copy& c : copies) {
    if (!std::isfinite(c.value.real()) || !std::isfinite(c.value.imag()) || !std::isfinite(c.error)) {
      throw std::overflow_error("eigenvalues: an eigenvalue of A is outside the double range");
    }
  }

  // 3: clusters of copies whose uncertainty discs overlap.
  const double margin = tol.eigenvalue_margin;
  UnionFind uf(copies.size());
  for (std::size_t i = 0; i < copies.size(); ++i)
    for (std::size_t j = i + 1; j < copies.size(); ++j)
      if (std::abs(copies[i].value - copies[j].value) <= margin * (copies[i].error + copies[j].error)) uf.join(i, j);

  std::vector<std::vector<std::size_t>> members(copies.size());
  for (std::size_t i = 0; i < copies.size(); ++i) members[uf.find(i)].push_back(i);
  std::vector<std::pair<cd, double>> values;  // (value, uncertainty) per copy
  for (const auto& group : members) {
    if (group.empty()) continue;
    EigenvalueCluster c;
    cd sum = 0.0;
    double worst = 0.0;
    for (std::size_t i : group) {
      sum += copies[i].value;
      worst = std::max(worst, copies[i].error);
    }
    c.multiplicity = static_cast<int>(group.size());
    c.value = sum / static_cast<double>(group.size());
    if (group.size() == 1) {
      c.uncertainty = c.radius = margin * worst;
    } else {
      for (std::size_t i : group) c.radius = std::max(c.radius, std::abs(copies[i].value - c.value));
      c.radius += margin * worst;
      // The mean is far better determined than the copies: its condition number per block.
      std::vector<bool> seen(blocks.size(), false);
      for (std::size_t i : group) {
        const std::size_t b = copies[i].block;
        if (seen[b] || blocks[b].balanced.size() == 0) continue;
        seen[b] = true;
        const int e = blocks[b].exponent;
        const cd mean = c.value;
        const double radius = c.radius;
        const double s = detail::lapack_mean_rcond(blocks[b].balanced, [&](double re, double im) {
          const cd z = detail::ldexp(cd(re, im), e);
          return std::abs(z - mean) <= radius || std::abs(z - std::conj(mean)) <= radius;
        });
        const double norm1 = blocks[b].balanced.cwiseAbs().colwise().sum().maxCoeff();
        c.uncertainty = std::max(c.uncertainty, margin * std::ldexp(eps * norm1 / std::max(s, eps), e));
      }
    }
    if (!std::isfinite(c.uncertainty) || !std::isfinite(c.radius)) {
      throw std::overflow_error("eigenvalues: the uncertainty of an eigenvalue of A is outside the double range");
    }
    if (std::abs(c.value.real()) <= c.uncertainty) c.value.real(0.0);
    if (std::abs(c.value.imag()) <= c.uncertainty) c.value.imag(0.0);
    for (std::size_t k = 0; k < group.size(); ++k) values.emplace_back(c.value, c.uncertainty);
    out.clusters.push_back(c);
  }
  const auto before = [](cd a, cd b) { return a.real() != b.real() ? a.real() > b.real() : a.imag() < b.imag(); };
  std::sort(values.begin(), values.end(), [&](const auto& a, const auto& b) { return before(a.first, b.first); });
  std::sort(out.clusters.begin(), out.clusters.end(),
            [&](const EigenvalueCluster& a, const EigenvalueCluster& b) { return before(a.value, b.value); });
  out.values.resize(n);
  out.uncertainty.resize(n);
  for (Index i = 0; i < n; ++i) {
    out.values(i) = values[static_cast<std::size_t>(i)].first;
    out.uncertainty(i) = values[static_cast<std::size_t>(i)].second;
  }
  return out;
}

Eigen::VectorXcd eigenvalues(const Eigen::Ref<const MatrixXd>& A) { return spectrum(A).values; }

Eigen::VectorXd characteristic_polynomial(const Eigen::Ref<const MatrixXd>& A) {
  return poly_from_roots(eigenvalues(A));
}

template Eigen::Matrix<std::complex<double>, 2, 1> eigenvalues<2>(const Eigen::Matrix<double, 2, 2>&);
template Eigen::Matrix<std::complex<double>, 3, 1> eigenvalues<3>(const Eigen::Matrix<double, 3, 3>&);
template Eigen::Matrix<std::complex<double>, 4, 1> eigenvalues<4>(const Eigen::Matrix<double, 4, 4>&);

}  // namespace plantkit
