#include "plantkit/structure.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <optional>
#include <utility>

#include <Eigen/Householder>

#include "bidiagonal_svd.hpp"
#include "jacobi_svd.hpp"
#include "small_blas.hpp"
#include "small_vector.hpp"
#include "numeric.hpp"
#include "plantkit/balance.hpp"
#include "plantkit/eigenvalues.hpp"
#include "plantkit/format.hpp"
#include "plantkit/stability.hpp"
#include "staircase.hpp"
#include "analysis_parts.hpp"

namespace plantkit {

using Eigen::Index;
using Eigen::MatrixXd;
using cd = std::complex<double>;

namespace detail {

Index compress_rows(const Eigen::Ref<const MatrixXd>& M, double threshold, Eigen::Ref<MatrixXd> U) {
  const Index r = M.rows(), c = M.cols(), ldm = M.outerStride(), ldu = U.outerStride();
  assert(U.rows() == r && U.cols() == r);
  const double* m = M.data();
  double* u = U.data();
  U.setZero();
  // The rows with a nonzero entry, in order, then the zero rows, which go to the bottom as they are.
  SmallVector<Index, 16> rows(static_cast<std::size_t>(r));
  Index k = 0, z = r;
  for (Index i = 0; i < r; ++i) {
    bool nonzero = false;
    for (Index j = 0; j < c && !nonzero; ++j) nonzero = m[i + j * ldm] != 0.0;
    if (nonzero) rows[static_cast<std::size_t>(k++)] = i;
    else rows[static_cast<std::size_t>(--z)] = i;
  }
  std::reverse(rows.begin() + k, rows.end());  // the zero rows in their order
  for (Index j = k; j < r; ++j) u[rows[static_cast<std::size_t>(j)] + j * ldu] = 1.0;
  if (k == 0) return 0;
  const auto row = [&](Index i) { return rows[static_cast<std::size_t>(i)]; };
  if (k == 1) {  // one row: no rotation at all
    u[row(0)] = 1.0;
    return M.row(row(0)).norm() > threshold ? 1 : 0;
  }
  if (c == 1) {
    // One column (every step of a single-input staircase): Eigen's Householder reflection
    // H = I - tau v v^T, v = (1, essential), that maps it onto the first axis, formed entry by
    // entry; its one singular value is its norm |beta|.
    SmallVector<double, 2 * 16> work(static_cast<std::size_t>(2 * k));
    Eigen::Map<Eigen::VectorXd> column(work.begin(), k), v(work.begin() + k, k);
    for (Index i = 0; i < k; ++i) column(i) = m[row(i)];
    auto essential = v.tail(k - 1);
    double tau = 0.0, beta = 0.0;
    column.makeHouseholder(essential, tau, beta);
    v(0) = 1.0;
    for (Index j = 0; j < k; ++j)
      for (Index i = 0; i < k; ++i) u[row(i) + j * ldu] = (i == j ? 1.0 : 0.0) - tau * v(i) * v(j);
    return std::abs(beta) > threshold ? 1 : 0;
  }
  // The nonzero rows' SVD, its U into their rows of U.
  SmallVector<double, 16 * 16> store(static_cast<std::size_t>(k * c));
  Eigen::Map<MatrixXd> sub(store.begin(), k, c);
  for (Index i = 0; i < k; ++i) sub.row(i) = M.row(row(i));
  return left_svd(sub, threshold, [&](Index i, Index j, double value) { u[row(i) + j * ldu] = value; });
}

namespace {

// Whether the modes of the trailing block At(k.., k..) are unreachable to rounding, when the
// block At(k.., pk..k) that reaches them is weak (below sqrt(eps) |[A B]|_F): then it can be the
// rounding of the steps before, amplified where one of them was weak (a mode reached through a
// coupling of 1e-3 amplified it by about |A| / 1e-3, and an exactly unobservable mode at 0 came
// out observable, above the floor). The PBH figures, the singular values of [At - mu I, Bt], are
// computed on the whole pair by a backward-stable SVD, to eps |[A B]| whatever the steps did: a
// figure at or below the floor at some mu is a pair within the floor of one with a mode at mu
// that nothing reaches. Where the mu is matters: the trailing block's eigenvalue is off by the
// amplified rounding, and so are the whole At's where the hidden mode is one of a Jordan block
// (a hidden mode 0 in a block with a reached mode 0: the whole At's split by +-4e-10i, the
// trailing block's came out -6e-11, and the figure at each was 1e-11 against a floor of 6e-14).
// - A simple eigenvalue of the trailing block is hidden if Newton's method on the smallest
//   figure, from it, brings that figure to the floor within 8 steps and without leaving the
//   eigenvalue's rounding: 100 times the block (`close`), or as far as the whole At's nearest
//   eigenvalue and its uncertainty from spectrum() (a copy's own, large where a Jordan block's
//   copies are split by rounding and not clustered; a cluster's mean and that mean's). The figure
//   falls linearly to 0 towards a hidden mode (one step took -6e-11 to 3e-15, and the figure to
//   9e-16); a reached mode's is bounded away from 0, and the steps leave.
// - c eigenvalues of the trailing block within `close` of one of them (that one included) need c
//   figures at or below the floor (c independent hidden directions), at it or at the whole At's
//   nearest eigenvalue if that is within `close`: one would also be there for a reached mode with
//   a hidden twin, which is then not taken for hidden (a weakly observed -1e-6 beside a hidden
//   copy was). A hidden Jordan block of c modes that close has one, and is kept (the order is too
//   high); so are two distinct hidden modes that close, whose second figure is their distance.
// Left alone: nothing checks that two candidates are not confirmed by the same hidden mode. Where
// the uncertainty is large, a mode the staircase reached could be; one model of 1200 in a basis
// of condition 5e7 came out with too low an order (docs/transfer-functions.md).
// `weak` is sqrt(eps) |[A B]|_F, `floor` the staircase's.
bool hidden_to_rounding(const MatrixXd& At, const MatrixXd& Bt, Index k, Index pk, double weak, double floor, const Tolerances& tol) {
  const Index n = At.rows(), m = Bt.cols(), r = n - k;
  const double block = frobenius_norm(At.block(k, pk, r, k - pk));
  if (block > weak) return false;
  const double close = 100.0 * std::max(block, floor);
  Eigen::MatrixXcd M(n, n + m);
  const auto pencil = [&](const cd& mu) {
    M << At.cast<cd>(), Bt.cast<cd>();
    M.leftCols(n).diagonal().array() -= mu;
    return M;
  };
  // Newton's method, from the candidate and at most 8 steps, no further from it than `reach`:
  // with the smallest figure's singular vectors u and v = (vx, vb), u' [At - mu I, Bt] v = sigma,
  // and at mu + d that is sigma - d u' vx, zero at d = sigma / u' vx. The singular vectors by
  // one-sided Jacobi on X = [At - mu I, Bt]' (jacobi_svd.hpp): X G = W with orthogonal columns,
  // so the pencil is G W', u = G's column and v = W's over its norm sigma, and d = sigma^2 / u' wx.
  const auto newton = [&](const cd& start, double reach) {
    cd mu = start;
    for (int step = 0; step < 8 && std::abs(mu - start) <= reach; ++step) {
      Eigen::MatrixXcd X = pencil(mu).adjoint(), G = Eigen::MatrixXcd::Identity(n, n);
      const Eigen::VectorXd norms = jacobi::orthogonal_column_norms(X, &G);  // (X comes back scaled)
      Index j = 0;
      norms.minCoeff(&j);
      const double sigma = norms(j);
      if (sigma <= floor) return true;
      const Eigen::VectorXcd w = M.adjoint() * G.col(j);  // M: the pencil at mu
      mu += sigma * sigma / G.col(j).dot(w.head(n));
    }
    return false;
  };
  // The c-th smallest figure at mu at or below the floor.
  const auto hidden_at = [&](const cd& mu, Index c) {
    return with_singular_values_absolute(pencil(mu), [&](const auto& sv) { return sv(n - c); }) <= floor;
  };
  const Eigen::VectorXcd trailing = eigenvalues(At.bottomRightCorner(r, r));
  const Spectrum whole = spectrum(At, tol);
  for (const cd& candidate : trailing) {
    const Index c = std::count_if(trailing.begin(), trailing.end(), [&](const cd& z) { return std::abs(z - candidate) <= close; });
    const Index w = std::distance(whole.values.data(), detail::nearest(whole.values, candidate));
    const double offset = std::abs(whole.values(w) - candidate);
    if (c == 1) {
      if (!newton(candidate, std::max(close, offset + whole.uncertainty(w)))) return false;
      continue;
    }
    if (!(hidden_at(candidate, c) || (offset <= close && hidden_at(whole.values(w), c)))) return false;
  }
  return true;
}

}  // namespace

Staircase staircase(MatrixXd A, MatrixXd B, const Tolerances& tol) {
  const Index n = A.rows();
  const Index m = B.cols();
  const double norm = detail::hypot(frobenius_norm(A), frobenius_norm(B));
  const double noise = 16.0 * static_cast<double>(n) * eps * norm, weak = std::sqrt(eps) * norm;
  Staircase s{std::move(A), std::move(B), 0, {}, {}, 0, noise};
  s.blocks.reserve(static_cast<std::size_t>(n));
  Index stored = 0;  // every step's U fits: r = n, n - 1, ..., 1 at most
  for (Index r = 1; r <= n; ++r) stored += r * r;
  s.rotations.resize(static_cast<std::size_t>(stored));
  // Work storage on the stack for small systems: the step's U, its transpose, and the block a
  // product overwrites.
  SmallVector<double, 2 * 16 * 16 + 16 * 24> work(static_cast<std::size_t>(2 * n * n + n * std::max(n, m)));
  double* const u = work.begin();
  double* const ut = u + n * n;
  double* const tmp = ut + n * n;
  double* const at = s.At.data();
  double* const bt = s.Bt.data();
  Index k = 0, pk = 0, at_rotation = 0;
  bool first = true;
  while (k < n) {
    const Index w = first ? m : k - pk;
    if (w == 0) break;
    const Index r = n - k;
    const double scale = first ? frobenius_norm(s.Bt) : frobenius_norm(s.At.block(k, pk, r, n - pk));
    const double threshold = std::max(tol.rank * scale, noise);
    Eigen::Map<MatrixXd> U(u, r, r);
    const Index rank = first ? compress_rows(s.Bt, threshold, U) : compress_rows(s.At.block(k, pk, r, w), threshold, U);
    if (!first && rank > 0 && hidden_to_rounding(s.At, s.Bt, k, pk, weak, noise, tol)) {
      s.At.block(k, pk, r, w).setZero();
      break;
    }
    // At's rows k.. <- U^T At's rows (their first pk columns are zero already, and stay so),
    // At's columns k.. <- At's columns U, Bt's rows k.. <- U^T Bt's rows.
    blas::transpose(r, r, u, r, ut, r);
    blas::multiply_left(r, n - pk, ut, at + k + pk * n, n, tmp);
    blas::multiply_right(n, r, u, at + k * n, n, tmp);
    blas::multiply_left(r, m, ut, bt + k, n, tmp);
    std::copy(u, u + r * r, s.rotations.data() + at_rotation);
    at_rotation += r * r;
    ++s.steps;
    // What the compression left below the significant rows is zero to the tolerance: make it exact.
    if (first) s.Bt.bottomRows(r - rank).setZero();
    else s.At.block(k + rank, pk, r - rank, w).setZero();
    if (rank == 0) break;
    s.blocks.push_back(rank);
    pk = k;
    k += rank;
    first = false;
  }
  s.order = k;
  return s;
}

MatrixXd Staircase::Q() const {
  const Index n = At.rows();
  MatrixXd q = MatrixXd::Identity(n, n);
  // Q's columns k.. <- those columns times each step's U.
  SmallVector<double, 16 * 16> work(static_cast<std::size_t>(n * n));
  Index k = 0, at = 0;
  for (Index j = 0; j < steps; ++j) {
    const Index r = n - k;
    blas::multiply_right(n, r, rotations.data() + at, q.data() + k * n, n, work.begin());
    at += r * r;
    if (j < static_cast<Index>(blocks.size())) k += blocks[static_cast<std::size_t>(j)];
  }
  return q;
}

ControllablePart controllable_part(const MatrixXd& A, const MatrixXd& B, const Tolerances& tol) {
  ControllablePart c{staircase(A, B, tol), {}};
  const Index n = A.rows(), nc = c.stair.order;
  if (nc < n) c.uncontrollable = eigenvalues(c.stair.At.bottomRightCorner(n - nc, n - nc));
  return c;
}

Minimal minimal(const MatrixXd& A, const MatrixXd& B, const MatrixXd& C, const MatrixXd& D, const Tolerances& tol) {
  return minimal(controllable_part(A, B, tol), A, B, C, D, tol);
}

Minimal minimal(const ControllablePart& cp, const MatrixXd& A, MatrixXd B, MatrixXd C, MatrixXd D, const Tolerances& tol) {
  const Index n = A.rows();
  Minimal m{A, std::move(B), std::move(C), std::move(D), {}, {}, cp.stair.noise};
  const Staircase& c = cp.stair;
  const Index nc = c.order;
  if (nc < n) {  // when nothing is removed the coordinates are kept
    m.uncontrollable = cp.uncontrollable;
    m.C = m.C * c.Q().leftCols(nc);
    m.A = c.At.topLeftCorner(nc, nc);
    m.B = c.Bt.topRows(nc);
  }
  const Staircase o = staircase(m.A.transpose(), m.C.transpose(), tol);
  m.noise = std::max(m.noise, o.noise);
  const Index no = o.order;
  if (no < nc) {
    m.unobservable = eigenvalues(o.At.bottomRightCorner(nc - no, nc - no));
    m.B = o.Q().leftCols(no).transpose() * m.B;
    m.C = o.Bt.topRows(no).transpose();
    m.A = o.At.topLeftCorner(no, no).transpose();
  }
  return m;
}

}  // namespace detail

namespace {

// The largest models whose structure tests report the Kalman and the PBH evidence (decide()).
constexpr Index kMaxKalmanStates = 32, kMaxPbhStates = 64;

// Kalman rank of [B, aB, a^2 B, ...] with a = A / max(1, |A|_F) (A balanced).
RankTest kalman_test(const MatrixXd& A, const MatrixXd& B, const Tolerances& tol, const char* method) {
  const Index n = A.rows(), m = B.cols();
  RankTest t;
  t.method = method;
  t.tolerance = tol.rank;
  t.required = static_cast<int>(n);
  if (n == 0) return t;
  // As and the two blocks A^k B, A^(k+1) B on the stack, aligned as MatrixXd's (the same kernels).
  const Index nn = detail::aligned_size(n * n), nm = detail::aligned_size(n * m);
  detail::SmallVector<double, 16 * 16 + 2 * 16 * 4> work(static_cast<std::size_t>(nn + 2 * nm));
  using Work = Eigen::Map<MatrixXd, Eigen::Aligned16>;
  Work As(work.begin(), n, n);
  As = A / std::max(1.0, detail::frobenius_norm(A));
  double* cur = work.begin() + nn;
  double* next = cur + nm;
  Work{cur, n, m} = B;
  detail::SmallVector<double, 256> kwork(static_cast<std::size_t>(n * n * m));
  Work K(kwork.begin(), n, n * m);
  for (Index k = 0; k < n; ++k) {
    const Work block{cur, n, m};
    K.middleCols(k * m, m) = block;
    Work{next, n, m}.noalias() = As * block;
    std::swap(cur, next);
  }
  detail::with_singular_values(K, [&](const auto& sv) {
    const double top = sv.size() ? sv(0) : 0.0;
    t.rank = top > 0 ? static_cast<int>((sv.array() > tol.rank * top).count()) : 0;
    t.smallest_singular_value = top > 0 && sv.size() >= n ? sv(n - 1) / top : 0.0;
  });
  return t;
}

// The PBH figure of (A, B) (balanced) at one eigenvalue cluster: the n-th singular value of
// [A - lambda I, B] over |[A B]|_F, and the rank to the tolerance.
struct PbhPoint {
  EigenvalueCluster cluster;
  double smallest = 1.0;
  int rank = 0;
};

// The PBH figures at every cluster of `sp` (A's spectrum, in the balanced units). None when
// [A B] is zero: then every rank test passes trivially.
std::vector<PbhPoint> pbh_points(const MatrixXd& A, const MatrixXd& B, const Spectrum& sp, const Tolerances& tol) {
  const Index n = A.rows(), m = B.cols();
  std::vector<PbhPoint> out;
  if (n == 0) return out;
  out.reserve(sp.clusters.size());
  // [A B], then the real pencil R, on the stack and aligned as MatrixXd's (the same kernels).
  const Index size = n * (n + m);
  detail::SmallVector<double, 2 * 16 * 20> work(static_cast<std::size_t>(2 * detail::aligned_size(size)));
  using Work = Eigen::Map<MatrixXd, Eigen::Aligned16>;
  Work AB(work.begin(), n, n + m);
  AB << A, B;
  const double scale = detail::frobenius_norm(AB);
  if (scale == 0.0) return out;
  // At a real eigenvalue the pencil is real: a real SVD, about half the work of a complex one. The
  // singular values are computed to absolute accuracy (bidiagonal_svd.hpp): the pencil is known to
  // no better.
  Work R(work.begin() + detail::aligned_size(size), n, n + m);
  R.rightCols(m) = B;
  Eigen::MatrixXcd M;
  const auto add = [&](const EigenvalueCluster& c, const auto& sv) {
    out.push_back({c, sv(n - 1) / scale, static_cast<int>((sv.array() > tol.rank * scale).count())});
  };
  for (const EigenvalueCluster& c : sp.clusters) {
    if (c.value.imag() == 0.0) {
      R.leftCols(n) = A;
      R.leftCols(n).diagonal().array() -= c.value.real();
      detail::with_singular_values_absolute(R, [&](const auto& sv) { add(c, sv); });
    } else {
      // [A - conj(lambda) I, B] is the conjugate of [A - lambda I, B] (A, B real): the same
      // singular values, so a conjugate pair takes one SVD.
      const auto twin = std::find_if(out.begin(), out.end(), [&](const PbhPoint& q) { return q.cluster.value == std::conj(c.value); });
      if (twin != out.end()) {
        out.push_back({c, twin->smallest, twin->rank});
        continue;
      }
      if (M.size() == 0) {
        M.resize(n, n + m);
        M.rightCols(m) = B.cast<cd>();
      }
      M.leftCols(n) = A.cast<cd>();
      M.leftCols(n).diagonal().array() -= c.value;
      detail::with_singular_values_absolute(M, [&](const auto& sv) { add(c, sv); });
    }
  }
  return out;
}

// The PBH rank test over the points `select` picks (frequency exponent e for the weakest mode).
template <class Select>
RankTest pbh_test(const std::vector<PbhPoint>& points, Index n, int e, const Tolerances& tol, Select select, const char* method) {
  RankTest t;
  t.method = method;
  t.tolerance = tol.rank;
  t.required = static_cast<int>(n);
  t.rank = static_cast<int>(n);
  for (const PbhPoint& p : points) {
    if (!select(p.cluster)) continue;
    if (p.smallest < t.smallest_singular_value) {
      t.smallest_singular_value = p.smallest;
      t.weakest_mode = detail::ldexp(p.cluster.value, e);
    }
    t.rank = std::min(t.rank, p.rank);
  }
  return t;
}

std::string list_modes(const Eigen::VectorXcd& v) {
  std::string out;
  for (const auto& z : v) {
    if (!out.empty()) out += ", ";
    out += format_short(z);
  }
  return out;
}

// The staircase verdicts on (A, B) (balanced, frequency exponent e), with their evidence: the
// pair's controllability (observability when `dual`) and stabilizability (detectability), which
// share the staircase and the PBH figures. `sp` is A's spectrum in the balanced units, used for
// the Kalman and PBH evidence only: without it (null), none is computed.
// `discrete`: the unstable modes are those on or outside the unit circle, not in the closed
// right half-plane.
detail::PairStructure decide(const MatrixXd& A, const MatrixXd& B, int e, const Tolerances& tol, bool dual, bool discrete,
                             detail::ModelSpectrum& model, const Spectrum* sp, const detail::ControllablePart& cp) {
  const Index n = A.rows();
  const detail::Staircase& st = cp.stair;
  detail::PairStructure out;
  Structure& full = out.full;
  Structure& stab = out.stabilizable;
  full.order = stab.order = st.order;
  full.required = stab.required = n;
  const char* verb = dual ? "observable from the outputs" : "reachable from the inputs";
  const std::string_view space = dual ? "observable" : "controllable";
  if (st.order < n) {
    const MatrixXd hidden = st.At.bottomRightCorner(n - st.order, n - st.order);
    full.hidden_modes = detail::unscaled(cp.uncontrollable, e, "structure: a mode");
    stab.hidden_modes = full.hidden_modes;
    full.holds = false;
    // The hidden block comes out of the staircase's rotations, whose rounding (the staircase's
    // floor, 16 n eps |[A B]|_F) the block's own uncertainties do not include: a mode that is
    // exactly 0, or on the unit circle, can come out a rounding error inside. Within that floor of
    // the boundary it is not taken as asymptotically stable.
    const double floor = st.noise;
    const bool clear = discrete ? (cp.uncontrollable.array().abs() < 1.0 - floor).all()
                                : (cp.uncontrollable.array().real() < -floor).all();
    // Each hidden mode is an eigenvalue of the model's A, known to its uncertainty there: one that
    // stability() puts on the boundary is not taken as asymptotically stable either. (The hidden
    // block's rounding grows where a weakly reached mode precedes it: an integrator came out at
    // -2e-13 or +2e-13 with the units, above the floor.)
    const auto on_boundary = [&](const cd& h) {
      const EigenvalueCluster* c = detail::nearest(model.get().clusters, h, [](const EigenvalueCluster& x) { return x.value; });
      return c && (discrete ? std::abs(c->value) - 1.0 : c->value.real()) >= -c->uncertainty;
    };
    stab.holds = clear && std::none_of(full.hidden_modes.begin(), full.hidden_modes.end(), on_boundary) &&
                 (discrete ? discrete_stability(hidden, tol) : stability(hidden, tol)).verdict == Stability::asymptotically_stable;
    full.reason = detail::cat({"the ", space, " subspace has dimension ", std::to_string(st.order), " of ", std::to_string(n),
                               "; the modes not ", verb, " are ", list_modes(full.hidden_modes)});
    stab.reason = detail::cat({full.reason, stab.holds ? ", all asymptotically stable" : ", not all asymptotically stable"});
  } else {
    full.reason = n == 0 ? std::string("no states") : detail::cat({"all ", std::to_string(n), " states are ", verb});
    stab.reason = full.reason;
  }
  if (sp == nullptr) return out;
  // The Kalman matrix of a larger model is no rank test in double precision (its blocks A^k B
  // grow or decay as the powers of A's spectrum), and its SVD alone would take minutes (CAREX 4.4,
  // n = 421 and m = 211: a 421 x 88831 matrix): beyond kMaxKalmanStates, it is left out.
  if (n <= kMaxKalmanStates && B.cols() <= kMaxKalmanStates)
    full.kalman = kalman_test(A, B, tol, dual ? "Kalman rank of [C; CA; ...; CA^(n-1)]" : "Kalman rank of [B AB ... A^(n-1) B]");
  // The PBH figures are an SVD of [A - lambda I, B] at every cluster, O(n^4) in all: beyond
  // kMaxPbhStates they are left out too (a random model of 100 states took 2.5 s, of 421 minutes).
  if (n > kMaxPbhStates) return out;
  const std::vector<PbhPoint> points = pbh_points(A, B, *sp, tol);
  full.pbh = pbh_test(points, n, e, tol, [](const EigenvalueCluster&) { return true; },
                      dual ? "PBH: rank [A - lambda I; C] at every eigenvalue" : "PBH: rank [A - lambda I, B] at every eigenvalue");
  stab.pbh = pbh_test(points, n, e, tol,
                      [discrete](const EigenvalueCluster& c) {
                        return (discrete ? std::abs(c.value) - 1.0 : c.value.real()) >= -c.uncertainty;
                      },
                      dual ? (discrete ? "PBH: rank [A - lambda I; C] at every eigenvalue with |lambda| >= 1"
                                       : "PBH: rank [A - lambda I; C] at every eigenvalue with Re >= 0")
                           : (discrete ? "PBH: rank [A - lambda I, B] at every eigenvalue with |lambda| >= 1"
                                       : "PBH: rank [A - lambda I, B] at every eigenvalue with Re >= 0"));
  return out;
}

detail::PairStructure test_pair(const StateSpace& sys, bool dual, const Tolerances& tol) {
  validate(tol);
  const BalancedSystem b = balance(sys);
  const MatrixXd A = dual ? MatrixXd(b.system.A().transpose()) : b.system.A();
  const Spectrum sp = spectrum(A, tol);
  detail::ModelSpectrum model{sys.A(), tol, nullptr, {}};
  return detail::structure_pair(b, model, &sp, dual, tol);
}

}  // namespace

bool Structure::tests_agree() const {
  if (!pbh) return true;
  const bool pbh_says = pbh->rank == pbh->required;
  if (kalman) return pbh_says == holds && (kalman->rank == order);
  return pbh_says == holds;
}

detail::PairStructure detail::structure_pair(const BalancedSystem& b, ModelSpectrum& model, const Spectrum* sp, bool dual,
                                             const Tolerances& tol,
                                             const ControllablePart* controllable) {
  const StateSpace& s = b.system;
  const int e = b.scaling.frequency_exponent;
  if (dual) {
    const MatrixXd At = s.A().transpose(), Ct = s.C().transpose();
    return decide(At, Ct, e, tol, true, s.is_discrete(), model, sp, controllable_part(At, Ct, tol));
  }
  if (controllable) return decide(s.A(), s.B(), e, tol, false, s.is_discrete(), model, sp, *controllable);
  return decide(s.A(), s.B(), e, tol, false, s.is_discrete(), model, sp, controllable_part(s.A(), s.B(), tol));
}

const Spectrum& detail::ModelSpectrum::get() {
  if (known) return *known;
  if (!computed) computed = spectrum(A, tol);
  return *computed;
}

Structure controllability(const StateSpace& sys, const Tolerances& tol) { return test_pair(sys, false, tol).full; }
Structure observability(const StateSpace& sys, const Tolerances& tol) { return test_pair(sys, true, tol).full; }
Structure stabilizability(const StateSpace& sys, const Tolerances& tol) { return test_pair(sys, false, tol).stabilizable; }
Structure detectability(const StateSpace& sys, const Tolerances& tol) { return test_pair(sys, true, tol).stabilizable; }

Structure detail::stabilizability_verdict(const StateSpace& sys, const Tolerances& tol) {
  validate(tol);
  const BalancedSystem b = balance(sys);
  detail::ModelSpectrum model{sys.A(), tol, nullptr, {}};
  return detail::structure_pair(b, model, nullptr, false, tol).stabilizable;
}

ControllabilityStaircase controllability_staircase(const Eigen::Ref<const MatrixXd>& A,
                                                   const Eigen::Ref<const MatrixXd>& B, const Tolerances& tol) {
  validate(tol);
  const Index n = A.rows();
  if (A.cols() != n || B.rows() != n) {
    throw std::invalid_argument("controllability_staircase: A must be square and B have as many rows");
  }
  if (!A.allFinite() || !B.allFinite()) throw std::invalid_argument("controllability_staircase: a non-finite entry");
  detail::Staircase s = detail::staircase(A, B, tol);
  return {s.Q(), s.order, std::move(s.blocks)};
}

MinimalRealization minimal_realization(const StateSpace& sys, const Tolerances& tol) {
  validate(tol);
  const BalancedSystem b = balance(sys);
  const SystemScaling& sc = b.scaling;
  detail::Minimal m = detail::minimal(b.system.A(), b.system.B(), b.system.C(), b.system.D(), tol);
  // Back to the original input, output and time units (the state basis is free).
  detail::ldexp_in_place(m.A, sc.frequency_exponent);
  detail::ldexp_in_place(m.B, sc.frequency_exponent);
  m.B = m.B * sc.input.cwiseInverse().asDiagonal();
  m.C = sc.output.asDiagonal() * m.C;
  const int e = sc.frequency_exponent;
  return {StateSpace(std::move(m.A), std::move(m.B), std::move(m.C), sys.D(), sys.sample_time()),
          detail::unscaled(m.uncontrollable, e, "minimal_realization: a mode"),
          detail::unscaled(m.unobservable, e, "minimal_realization: a mode")};
}

}  // namespace plantkit
