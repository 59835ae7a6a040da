#include "plantkit/eigenvalues.hpp"

#include <cmath>
#include <limits>
#include <numeric>
#include <span>
#include <string>
#include <utility>

#include "lapack.hpp"
#include "numeric.hpp"
#include "plantkit/polynomial.hpp"
#include "small_vector.hpp"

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

// The strongly connected components of the graph with an edge i -> j where A(i, j) != 0, as one
// list of vertices grouped by component (each group sorted) and where each group starts.
// Permuted to the components' order A is block triangular, so its eigenvalues are those of the
// diagonal blocks, exactly.
struct ComponentList {
  detail::SmallVector<Index, 16> vertices;
  detail::SmallVector<std::size_t, 17> starts;  // group c is vertices[starts[c], starts[c + 1])
  std::size_t count() const { return starts.size() - 1; }
};

// Tarjan's algorithm.
class Components {
 public:
  Components(const Eigen::Ref<const MatrixXd>& A, ComponentList& out) : A_(A), out_(out) {
    const auto n = static_cast<std::size_t>(A.rows());
    index_.assign(n, -1);
    low_.assign(n, 0);
    on_stack_.assign(n, 0);
    stack_.reserve(n);
    out_.vertices.reserve(n);
    out_.starts.reserve(n + 1);
    out_.starts.push_back(0);
    for (Index v = 0; v < A.rows(); ++v)
      if (index_[v] < 0) visit(v);
  }

 private:
  void visit(Index v) {
    const Index n = A_.rows();
    index_[v] = low_[v] = counter_++;
    stack_.push_back(v);
    on_stack_[v] = 1;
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
      const std::size_t first = out_.vertices.size();
      Index w = -1;
      do {
        w = stack_.back();
        stack_.pop_back();
        on_stack_[w] = 0;
        out_.vertices.push_back(w);
      } while (w != v);
      std::sort(out_.vertices.begin() + first, out_.vertices.end());
      out_.starts.push_back(out_.vertices.size());
    }
  }

  const Eigen::Ref<const MatrixXd>& A_;
  ComponentList& out_;
  detail::SmallVector<Index, 16> index_, low_, stack_;
  detail::SmallVector<char, 16> on_stack_;
  Index counter_ = 0;
};

constexpr std::size_t no_block = static_cast<std::size_t>(-1);

struct Copy {
  cd value;
  double error;       // LAPACK's bound eps |A_k|_1 / rcond, absolute; 0 for a 1x1 block
  std::size_t block;  // into the blocks of more than one vertex, or no_block
};

struct Block {
  std::size_t at = 0;  // its balanced matrix 2^-exponent D^-1 A_k D (k x k) in the spectrum's arena
  Index k = 0;
  int exponent = 0;
};

struct UnionFind {
  detail::SmallVector<std::size_t, 16> parent;
  explicit UnionFind(std::size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), std::size_t{0}); }
  std::size_t find(std::size_t i) { return parent[i] == i ? i : parent[i] = find(parent[i]); }
  void join(std::size_t a, std::size_t b) { parent[find(a)] = find(b); }
};

struct ValueUncertainty {
  cd value;
  double uncertainty;
};

}  // namespace

BalancedMatrix balance_matrix(const Eigen::Ref<const MatrixXd>& A) {
  require_square_finite(A, "balance_matrix");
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
  ComponentList comps;
  Components(A, comps);
  detail::SmallVector<Copy, 16> copies;
  copies.reserve(static_cast<std::size_t>(n));
  // The blocks of more than one vertex, balanced, one after another in an arena on the stack (each
  // at an offset that keeps it aligned as a MatrixXd's storage), and their eigenvalue results.
  detail::SmallVector<Block, 8> blocks;
  detail::SmallVector<double, 16 * 16 + 16> arena(static_cast<std::size_t>(n * n + n));
  detail::SmallVector<double, 3 * 16> results(static_cast<std::size_t>(3 * n));
  std::size_t used = 0;
  using Work = Eigen::Map<MatrixXd, Eigen::Aligned16>;
  const auto balanced = [&](const Block& b) { return Work(arena.begin() + b.at, b.k, b.k); };
  for (std::size_t g = 0; g < comps.count(); ++g) {
    const Index* comp = comps.vertices.begin() + comps.starts[g];
    const auto k = static_cast<Index>(comps.starts[g + 1] - comps.starts[g]);
    if (k == 1) {
      // The entry itself, with the first-order bound of every other block, eps |A_k| / s, which
      // for a 1 x 1 block (s = 1) is the entry's own rounding: the same model in other units, whose
      // entry rounds differently, must find the same cluster.
      const double a = A(comp[0], comp[0]);
      copies.push_back({cd(a, 0.0), eps * std::abs(a), no_block});
      continue;
    }
    const std::size_t b = blocks.size();
    Work Ak(arena.begin() + used, k, k);
    for (Index i = 0; i < k; ++i)
      for (Index j = 0; j < k; ++j) Ak(i, j) = A(comp[i], comp[j]);
    // balance_matrix(Ak), in place and without the scaling, which only the public function returns.
    detail::lapack_balance_in_place(Ak);
    const int exponent = exponent_of(Ak);
    detail::ldexp_in_place(Ak, -exponent);
    detail::LapackEigen e{Eigen::Map<Eigen::VectorXd>(results.begin(), k), Eigen::Map<Eigen::VectorXd>(results.begin() + k, k),
                          Eigen::Map<Eigen::VectorXd>(results.begin() + 2 * k, k)};
    detail::lapack_eigen(Ak, e);
    for (Index i = 0; i < k; ++i) {
      // The first-order bound eps |A_k| / rcond blows up for the copies of a defective eigenvalue
      // (rcond ~ 0); no eigenvalue of a k x k block moves by more than about eps^(1/k) |A_k|
      // under a perturbation of eps |A_k| (the k x k Jordan block is the worst case), so cap it there.
      const double first_order = eps * e.norm1 / std::max(e.rconde(i), eps * eps);
      const double worst = 2.0 * std::pow(eps, 1.0 / static_cast<double>(k)) * e.norm1;
      copies.push_back({detail::ldexp(cd(e.wr(i), e.wi(i)), exponent), detail::ldexp(std::min(first_order, worst), exponent), b});
    }
    blocks.push_back({used, k, exponent});
    used += static_cast<std::size_t>(detail::aligned_size(k * k));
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

  // The copies grouped by cluster, the clusters in the order of their representatives.
  detail::SmallVector<std::size_t, 16> root(copies.size()), order(copies.size());
  for (std::size_t i = 0; i < copies.size(); ++i) root[i] = uf.find(i), order[i] = i;
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return root[a] != root[b] ? root[a] < root[b] : a < b; });
  detail::SmallVector<ValueUncertainty, 16> values;  // per copy
  values.reserve(copies.size());
  detail::SmallVector<char, 16> seen;
  out.clusters.reserve(copies.size());
  for (std::size_t first = 0, last = 0; first < order.size(); first = last) {
    while (last < order.size() && root[order[last]] == root[order[first]]) ++last;
    const std::span<const std::size_t> group(order.begin() + first, order.begin() + last);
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
      // The mean of 1 x 1 blocks' entries is as uncertain as they are; a block's copies give the
      // mean's own condition below.
      for (std::size_t i : group)
        if (copies[i].block == no_block) c.uncertainty = std::max(c.uncertainty, margin * copies[i].error);
      // The mean is far better determined than the copies: its condition number per block.
      seen.assign(blocks.size(), 0);
      for (std::size_t i : group) {
        const std::size_t b = copies[i].block;
        if (b == no_block || seen[b]) continue;
        seen[b] = 1;
        const int e = blocks[b].exponent;
        const cd mean = c.value;
        const double radius = c.radius;
        const double s = detail::lapack_mean_rcond(MatrixXd(balanced(blocks[b])), [&](double re, double im) {
          const cd z = detail::ldexp(cd(re, im), e);
          return std::abs(z - mean) <= radius || std::abs(z - std::conj(mean)) <= radius;
        });
        const double norm1 = balanced(blocks[b]).cwiseAbs().colwise().sum().maxCoeff();
        c.uncertainty = std::max(c.uncertainty, margin * detail::ldexp(eps * norm1 / std::max(s, eps), e));
      }
    }
    if (!std::isfinite(c.uncertainty) || !std::isfinite(c.radius)) {
      throw std::overflow_error("eigenvalues: the uncertainty of an eigenvalue of A is outside the double range");
    }
    if (std::abs(c.value.real()) <= c.uncertainty) c.value.real(0.0);
    if (std::abs(c.value.imag()) <= c.uncertainty) c.value.imag(0.0);
    for (std::size_t k = 0; k < group.size(); ++k) values.push_back({c.value, c.uncertainty});
    out.clusters.push_back(c);
  }
  const auto before = [](cd a, cd b) { return a.real() != b.real() ? a.real() > b.real() : a.imag() < b.imag(); };
  std::sort(values.begin(), values.end(), [&](const auto& a, const auto& b) { return before(a.value, b.value); });
  std::sort(out.clusters.begin(), out.clusters.end(),
            [&](const EigenvalueCluster& a, const EigenvalueCluster& b) { return before(a.value, b.value); });
  out.values.resize(n);
  out.uncertainty.resize(n);
  for (Index i = 0; i < n; ++i) {
    out.values(i) = values[static_cast<std::size_t>(i)].value;
    out.uncertainty(i) = values[static_cast<std::size_t>(i)].uncertainty;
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
