#include "plantkit/frequency.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <memory>
#include <numbers>
#include <optional>
#include <stdexcept>
#include <string>

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <Eigen/QR>
#include <Eigen/SVD>

#include "jacobi_svd.hpp"
#include "lapack.hpp"
#include "plantkit/balance.hpp"
#include "plantkit/discrete.hpp"
#include "plantkit/eigenvalues.hpp"
#include "plantkit/format.hpp"
#include "plantkit/matrix_equations.hpp"
#include "numeric.hpp"
#include "refined_response.hpp"
#include "zeros.hpp"

namespace plantkit {
namespace {

using cd = std::complex<double>;
constexpr double kEps = std::numeric_limits<double>::epsilon();
constexpr double kPi = std::numbers::pi;

std::string format_complex(cd z) {
  return format_double(z.real()) + (std::signbit(z.imag()) ? " - " : " + ") + format_double(std::abs(z.imag())) + "j";
}

void require_siso(const StateSpace& sys, const char* who) {
  if (sys.nu() != 1 || sys.ny() != 1) {
    throw std::invalid_argument(std::string(who) + ": the model must have one input and one output, it has " +
                                std::to_string(sys.nu()) + " and " + std::to_string(sys.ny()));
  }
}

double nyquist(const StateSpace& sys) { return kPi / sys.sample_time(); }

/// A single channel's response at a frequency [rad/s], empty at a pole (or where it overflows).
using LoopResponse = std::function<std::optional<cd>(double)>;

/// The point of the frequency w: jw, or exp(jw Ts).
cd point_of(const StateSpace& sys, double w) {
  return sys.is_discrete() ? std::polar(1.0, w * sys.sample_time()) : cd(0.0, w);
}

bool is_stable(const StateSpace& sys, const Eigen::VectorXcd& poles) {
  for (const cd& p : poles) {
    if (sys.is_discrete() ? !(std::abs(p) < 1.0) : !(p.real() < 0.0)) return false;
  }
  return true;
}

void require_stable(const StateSpace& sys, const char* who) {
  if (sys.nx() == 0) return;
  const Eigen::VectorXcd poles = eigenvalues(sys.A());
  if (is_stable(sys, poles)) return;
  const cd* worst = &poles[0];
  for (const cd& p : poles) {
    if (sys.is_discrete() ? std::abs(p) > std::abs(*worst) : p.real() > worst->real()) worst = &p;
  }
  throw ControlError(ControlFailure::not_stable,
                     std::string(who) + ": the model is not stable (pole " + format_complex(*worst) +
                         (sys.is_discrete() ? ", |z| >= 1)" : ", Re >= 0)"));
}

/// Calls f on each eigenvalue of M from Eigen's real Schur form (no eigenvectors and no
/// uncertainty: for placing and screening only), with no heap allocation up to 16 x 16. False if
/// the QR iteration did not converge.
template <class F>
bool for_each_eigenvalue(const Eigen::MatrixXd& M, F&& f) {
  constexpr int kSmall = 16;
  const auto run = [&](const auto& es) {
    if (es.info() != Eigen::Success) return false;
    for (const cd& l : es.eigenvalues()) f(l);
    return true;
  };
  if (M.rows() <= kSmall) {
    using Small = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kSmall, kSmall>;
    return run(Eigen::EigenSolver<Small>(Small(M), false));
  }
  return run(Eigen::EigenSolver<Eigen::MatrixXd>(M, false));
}

/// A continuous model whose response at w_b is the given model's at frequency(w_b): the model
/// itself, or for a discrete model its Tustin image (s = (2/Ts)(z - 1)/(z + 1), which maps the
/// unit circle onto the imaginary axis exactly), then balanced in the state and time units, and
/// B and C each divided by one power of 2 near its largest entry (so that the Hamiltonian's blocks
/// are comparable whatever the input and output units): G(jw) = gain * G_b(jw_b) with the same
/// singular-value ratios, because one factor scales all inputs and one all outputs.
struct ContinuousImage {
  Eigen::MatrixXd A, B, C, D;
  double scale = 1.0;  // 2^e of the balancing: w_c = scale * w_b
  double gain = 1.0;   // G = gain * G_b
  double Ts = 0.0;

  explicit ContinuousImage(const StateSpace& sys) : Ts(sys.sample_time()) {
    const StateSpace c = sys.is_discrete() ? d2c(sys, Discretization::tustin) : sys;
    const BalancedSystem b = balance(c);
    const Eigen::VectorXd& tu = b.scaling.input;
    const Eigen::VectorXd& ty = b.scaling.output;
    A = b.system.A();
    B = b.system.B() * tu.cwiseInverse().asDiagonal();
    C = ty.asDiagonal() * b.system.C();
    D = c.D();
    scale = detail::ldexp(1.0, b.scaling.frequency_exponent);
    const auto power_of_2 = [](const Eigen::MatrixXd& X) {
      const double m = X.size() > 0 ? X.cwiseAbs().maxCoeff() : 0.0;
      return m > 0.0 && std::isfinite(m) ? std::exp2(std::round(std::log2(m))) : 1.0;
    };
    const double beta = power_of_2(B), zeta = power_of_2(C);
    B /= beta;
    C /= zeta;
    gain = beta * zeta;
    D /= gain;
  }

  /// The frequency [rad/s] of the original model at w_b (w_b = inf is the Nyquist frequency).
  double frequency(double wb) const {
    const double wc = scale * wb;
    if (Ts > 0.0) return std::isinf(wc) ? kPi / Ts : 2.0 / Ts * std::atan(wc * Ts / 2.0);
    return wc;
  }
  StateSpace system() const { return StateSpace(A, B, C, D); }
};

/// The w_b >= 0 where gamma is a singular value of the image's G(jw_b): the imaginary eigenvalues
/// of its Hamiltonian (Boyd, Balakrishnan and Kabamba 1989), with R = D'D - g^2 I, S = DD' - g^2 I,
///     [ A - B R^-1 D'C       -g B R^-1 B'      ]
///     [ g C' S^-1 C          -A' + C'D R^-1 B' ].
/// An eigenvalue is a candidate when its real part is within 1e-3 of its modulus or at the rounding
/// floor of H, and comes with that real part as `spread`: where sigma_max is flat the crossings
/// are ill-conditioned (a tangent one splits into a pair about sqrt(eps) apart, and those of a
/// closed loop whose gain varies by 7e-6 over a decade came out 1.7e-5 off the axis), and only
/// G itself can tell a crossing from a mode off the axis. The callers check each on G.
struct Crossing {
  double w, spread;
  bool on_axis;  // within 1e-7 of its modulus (or the floor): imaginary to rounding where well-conditioned
  bool operator<(const Crossing& o) const { return w < o.w; }
};
constexpr double kCandidate = 1e-3, kOnAxis = 1e-7;

/// Appends the eigenvalue l to `w` if it is a candidate crossing (see Crossing).
void add_candidate(cd l, double floor, std::vector<Crossing>& w) {
  const double re = std::abs(l.real());
  if (l.imag() >= 0.0 && re <= kCandidate * std::abs(l) + floor) w.push_back({l.imag(), re, re <= kOnAxis * std::abs(l) + floor});
}

std::vector<Crossing> hamiltonian_crossings(const ContinuousImage& im, double gamma) {
  const Eigen::Index n = im.A.rows(), m = im.B.cols(), p = im.C.rows();
  if (n == 0) return {};
  Eigen::MatrixXd H(2 * n, 2 * n);
  if (m == 1 && p == 1) {  // a single loop: R = S = d^2 - g^2, a number
    const double d = im.D(0, 0), r = d * d - gamma * gamma;
    const auto b = im.B.col(0);
    const auto c = im.C.row(0);
    H.topLeftCorner(n, n) = im.A - b * ((d / r) * c);
    H.topRightCorner(n, n) = (-gamma / r) * (b * b.transpose());
    H.bottomLeftCorner(n, n) = (gamma / r) * (c.transpose() * c);
  } else {
    const Eigen::MatrixXd R = im.D.transpose() * im.D - gamma * gamma * Eigen::MatrixXd::Identity(m, m);
    const Eigen::MatrixXd S = im.D * im.D.transpose() - gamma * gamma * Eigen::MatrixXd::Identity(p, p);
    const Eigen::PartialPivLU<Eigen::MatrixXd> Rlu(R), Slu(S);
    H.topLeftCorner(n, n) = im.A - im.B * Rlu.solve(im.D.transpose() * im.C);
    H.topRightCorner(n, n) = -gamma * im.B * Rlu.solve(im.B.transpose());
    H.bottomLeftCorner(n, n) = gamma * im.C.transpose() * Slu.solve(im.C);
  }
  H.bottomRightCorner(n, n) = -H.topLeftCorner(n, n).transpose();
  if (!H.allFinite()) return {};
  detail::balance_matrix(H);  // a similarity by powers of 2: the same eigenvalues
  const double floor = 1e3 * kEps * H.cwiseAbs().rowwise().sum().maxCoeff();
  std::vector<Crossing> w;
  if (!for_each_eigenvalue(H, [&](cd l) { add_candidate(l, floor, w); })) {
    throw std::runtime_error("the Hamiltonian eigenvalue problem did not converge");
  }
  std::sort(w.begin(), w.end());
  return w;
}

/// The same crossings from the pencil whose finite eigenvalues are the Hamiltonian's, without
/// R^-1 and S^-1 (Benner, Byers, Mehrmann and Xu 2002): with (jw - A) x = B u, y = C x + D u,
/// G(jw) u = g v and G(jw)^H v = g u,
///     [ A    0    B    0  ]        [ I          ]
///     [ 0   -A'   0   -C' ]  - jw  [    I       ]   applied to (x, z, u, v) is singular.
///     [ 0    B'  -gI   D' ]        [       0    ]
///     [ C    0    D   -gI ]        [          0 ]
/// Where g is near the largest singular value of D, R is nearly singular and the Hamiltonian's
/// entries of order 1 / (g^2 - |D|^2) bury its imaginary eigenvalues in rounding (a peak 1e-5
/// above |D| was read as none at all); the pencil's entries are the model's own.
std::vector<Crossing> pencil_crossings(const ContinuousImage& im, double gamma) {
  const Eigen::Index n = im.A.rows(), m = im.B.cols(), p = im.C.rows(), N = 2 * n + m + p;
  if (n == 0) return {};
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(N, N), J = Eigen::MatrixXd::Zero(N, N);
  M.block(0, 0, n, n) = im.A;
  M.block(0, 2 * n, n, m) = im.B;
  M.block(n, n, n, n) = -im.A.transpose();
  M.block(n, 2 * n + m, n, p) = -im.C.transpose();
  M.block(2 * n, n, m, n) = im.B.transpose();
  M.block(2 * n, 2 * n, m, m).diagonal().setConstant(-gamma);
  M.block(2 * n, 2 * n + m, m, p) = im.D.transpose();
  M.block(2 * n + m, 0, p, n) = im.C;
  M.block(2 * n + m, 2 * n, p, m) = im.D;
  M.block(2 * n + m, 2 * n + m, p, p).diagonal().setConstant(-gamma);
  J.topLeftCorner(2 * n, 2 * n).setIdentity();
  const double floor = 1e3 * kEps * M.cwiseAbs().rowwise().sum().maxCoeff();
  const detail::LapackPencilEigenvalues e = detail::lapack_pencil_eigenvalues(std::move(M), std::move(J));
  std::vector<Crossing> w;
  for (Eigen::Index k = 0; k < N; ++k) {
    if (!(e.beta(k) > 0.0)) continue;  // infinite
    const cd l(e.alphar(k) / e.beta(k), e.alphai(k) / e.beta(k));
    if (detail::is_finite(l)) add_candidate(l, floor, w);
  }
  std::sort(w.begin(), w.end());
  return w;
}

/// The crossings at level gamma from the Hamiltonian, or from the pencil where gamma is within
/// 1 % of `d_gain` = sigma_max(D), the gain at infinity, and the Hamiltonian is ill-conditioned.
std::vector<Crossing> level_set_crossings(const ContinuousImage& im, double gamma, double d_gain) {
  const bool near_d = std::abs(gamma * gamma - d_gain * d_gain) < 1e-2 * gamma * gamma;
  return near_d ? pencil_crossings(im, gamma) : hamiltonian_crossings(im, gamma);
}

double sigma_max(const Eigen::MatrixXcd& G) {
  if (G.size() == 1) return std::abs(G(0, 0));
  return detail::largest_singular_value(G);
}

/// A root of g in [a, b] where g changes sign (g(a) = ga, g(b) = gb): the Illinois variant of
/// regula falsi (superlinear, and never leaves the bracket), to the resolution of doubles. A NaN
/// of g (a pole met inside) ends the search at the bracket's midpoint.
template <class G>
double bisect(G&& g, double a, double b, double ga, double gb) {
  if (ga == 0.0) return a;
  if (gb == 0.0) return b;
  for (int i = 0; i < 100 && std::abs(b - a) > 4 * kEps * std::max(std::abs(a), std::abs(b)); ++i) {
    double c = (a * gb - b * ga) / (gb - ga);
    if (!(c > std::min(a, b) && c < std::max(a, b))) c = 0.5 * (a + b);
    const double gc = g(c);
    if (std::isnan(gc)) return 0.5 * (a + b);
    if (gc == 0.0) return c;
    if ((gc < 0.0) != (gb < 0.0)) {
      a = b, ga = gb;
    } else {
      ga *= 0.5;
    }
    b = c, gb = gc;
  }
  return b;
}

/// Natural frequencies [rad/s] and dampings of the poles and of every channel's zeros (a discrete
/// model's mapped by s = log(z) / Ts), those at the origin left out: where a frequency grid needs
/// its points. They place points only, so the cheap way is enough: the eigenvalues of the balanced
/// A, and each channel's zeros as the eigenvalues of its zero dynamics
/// A - b (c A^(r-1) b)^-1 c A^r (r the relative degree; A - b c / d when d != 0) restricted to
/// the kernel of c, c A, ..., c A^(r-1), which it leaves invariant (its r other eigenvalues are at
/// the origin: a defective cluster, which rounding spreads by eps^(1/r) of the model's scale, 6e-6
/// for r = 3, beyond the origin's threshold below: the grid of 1 / (s + 1)^3 began at 8.4e-7 rad/s
/// instead of 0.1).
struct Feature {
  double wn, zeta;
  bool pole;  ///< else a zero
};
std::vector<Feature> features(const StateSpace& sys, const BalancedSystem& bs) {
  std::vector<cd> roots;
  std::size_t poles = 0;  // the first roots
  const Eigen::Index n = sys.nx();
  if (n > 0) {
    const Eigen::MatrixXd& A = bs.system.A();
    const double scale = sys.is_discrete() ? 1.0 : detail::ldexp(1.0, bs.scaling.frequency_exponent);
    const auto add = [&](const Eigen::MatrixXd& M) {
      if (!M.allFinite()) return;
      for_each_eigenvalue(M, [&](cd l) { roots.push_back(sys.is_discrete() ? l : l * scale); });
    };
    add(A);
    poles = roots.size();
    const double normA = A.cwiseAbs().rowwise().sum().maxCoeff();
    // Work shared by the channels: the rows c A^(k-1), each of norm 1, their QR and its Q.
    Eigen::MatrixXd O(n, n), Q;
    Eigen::HouseholderQR<Eigen::MatrixXd> qr(n, n);
    Eigen::RowVectorXd cAk(n);  // c A^(k-1)
    for (Eigen::Index i = 0; i < sys.ny(); ++i) {
      for (Eigen::Index j = 0; j < sys.nu(); ++j) {
        const auto c = bs.system.C().row(i);
        const auto b = bs.system.B().col(j);
        const double d = bs.system.D()(i, j), cb = c.norm() * b.norm();
        if (!(cb > 0.0)) continue;
        if (std::abs(d) > 1e-10 * cb / std::max(normA, 1e-300)) {
          add(A - b * c / d);
          continue;
        }
        cAk = c;
        for (Eigen::Index k = 1; k <= n; ++k) {
          const double v = cAk.dot(b), norm = cAk.norm();
          if (!(norm > 0.0)) break;  // c A^(k-1) = 0: G = 0
          O.row(k - 1) = cAk / norm;
          if (std::abs(v) > 1e-10 * norm * b.norm()) {
            // r = k: the zero dynamics on the kernel of O's first k rows, Q's last n - k columns.
            if (k < n) {
              qr.compute(O.topRows(k).transpose());
              Q = qr.householderQ();
              add(Q.rightCols(n - k).transpose() * (A - b * (cAk * A) / v) * Q.rightCols(n - k));
            }
            break;
          }
          cAk = cAk * A;
        }
      }
    }
  }
  std::vector<Feature> out;
  double largest = 0.0;
  for (cd& r : roots) {
    if (sys.is_discrete()) r = std::abs(r) == 0.0 ? cd(0.0) : std::log(r) / sys.sample_time();
    if (std::isfinite(std::abs(r))) largest = std::max(largest, std::abs(r));
  }
  // A root within rounding of the origin (1e3 eps of the model's frequency scale: 1 / Ts, or the
  // balancing's 2^e) is at it: the zero 1 - 2.2e-16 of a pole-zero pair at z = 1 that cancels
  // (harold's test of (z - 1) / (z - 1)^2, Ts = 0.1) put every point but Nyquist's between 1e-16
  // and 2e-14 rad/s, where the grid's first point is a pole of the model.
  const double ref = n == 0 ? 0.0
                     : sys.is_discrete() ? 1.0 / sys.sample_time()
                                         : detail::ldexp(1.0, bs.scaling.frequency_exponent);
  const double origin = std::max(1e-8 * largest, 1e3 * std::numeric_limits<double>::epsilon() * ref);
  for (std::size_t k = 0; k < roots.size(); ++k) {
    const double wn = std::abs(roots[k]);
    if (!(wn > origin) || !std::isfinite(wn)) continue;
    out.push_back({wn, -roots[k].real() / wn, k < poles});
  }
  return out;
}

/// The grid of frequency_grid, with `per_decade` points a decade and `extra` decades beyond the
/// features on each side.
std::vector<double> make_grid(const StateSpace& sys, const BalancedSystem& balanced, int points, double per_decade,
                              double extra) {
  const std::vector<Feature> fs = features(sys, balanced);
  double lo = 0.0, hi = 0.0;
  for (const Feature& f : fs) {
    lo = lo == 0.0 ? f.wn : std::min(lo, f.wn);
    hi = std::max(hi, f.wn);
  }
  if (lo == 0.0) {  // no poles or zeros away from the origin
    const double scale = sys.is_discrete() ? 1.0 : detail::ldexp(1.0, balanced.scaling.frequency_exponent);
    lo = scale, hi = scale;
  }
  // Keep the grid inside the doubles (a time unit of 2^±1000 would put it outside), with room for
  // the `extra` decades (at most 2) above: 1e300 cut the grid of a model in a time unit of 1e300.
  lo = std::clamp(lo, 1e-300, 1e305);
  hi = std::clamp(hi, lo, 1e305);
  double a = std::log10(lo) - extra, b = std::log10(hi) + extra;
  if (sys.is_discrete()) {
    // Up to the Nyquist frequency, however slow the model: the grid ended a decade above the
    // features and jumped from there to Nyquist's point (1 / (z - 1 + 1e-9), Ts = 1: from
    // 9.8e-9 to 3.14 rad/s; 1 / (z - 1), Ts = 1e-3: from 9.8 to 3142).
    b = std::log10(nyquist(sys));
    a = std::min(a, b - 2.0);
  }
  const int n = per_decade > 0.0 ? std::max(points, static_cast<int>(std::ceil((b - a) * per_decade)) + 1) : points;
  std::vector<double> w;
  w.reserve(static_cast<std::size_t>(n) + 9 * fs.size() + 1);
  for (int k = 0; k < n; ++k) w.push_back(std::pow(10.0, a + (b - a) * k / (n - 1)));
  if (sys.is_discrete()) w.back() = nyquist(sys);
  const double first = w.front(), last = w.back();
  // The natural frequency itself is a point, but not where a pole is on the axis (jw or the unit
  // circle): an undamped zero's notch is in the grid (|G| = 0 to rounding there; harold's test of
  // 0.2 (s^2 + 1) / s^2 wants min |G| < 1e-6 in a band around 1 rad/s, and the points 5e-5 to
  // either side gave 2e-5), unless it shares its frequency with such a pole.
  const auto on_axis_pole_at = [&](double wn) {
    return std::any_of(fs.begin(), fs.end(), [&](const Feature& p) {
      return p.pole && std::abs(p.zeta) <= 1e-8 && std::abs(p.wn - wn) <= 1e-8 * wn;
    });
  };
  for (const Feature& f : fs) {
    if (!(f.zeta < 0.5) || f.zeta < -0.5) continue;
    const double z = std::max(std::abs(f.zeta), 1e-4);
    const bool centre = f.pole ? f.zeta != 0.0 : !on_axis_pole_at(f.wn);
    for (const double k : {-4.0, -2.0, -1.0, -0.5, 0.0, 0.5, 1.0, 2.0, 4.0}) {
      if (k == 0.0 && !centre) continue;
      const double wk = f.wn * (1.0 + k * z);
      if (wk > 0.0 && wk >= first && wk <= last) w.push_back(wk);
    }
  }
  // The logarithmic points are in order: only the few added are sorted, then merged with them
  // (a sort of the whole was 8.6k of the 83k instructions of the cart's grid).
  const auto added = w.begin() + n;
  std::sort(added, w.end());
  std::inplace_merge(w.begin(), added, w.end());
  if (!std::is_sorted(w.begin(), w.end())) std::sort(w.begin(), w.end());  // never seen: pow is monotone
  w.erase(std::unique(w.begin(), w.end()), w.end());
  return w;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// FrequencyEvaluator

FrequencyEvaluator::FrequencyEvaluator(const StateSpace& sys) : FrequencyEvaluator(sys, balance(sys)) {}

FrequencyEvaluator::FrequencyEvaluator(const StateSpace& sys, const BalancedSystem& b) : sys_(sys) {
  const StateSpace& s = b.system;
  frequency_scale_ = sys.is_discrete() ? 1.0 : detail::ldexp(1.0, b.scaling.frequency_exponent);
  const Eigen::VectorXd& tu = b.scaling.input;
  const Eigen::VectorXd& ty = b.scaling.output;
  const Eigen::MatrixXd Bb = s.B() * tu.cwiseInverse().asDiagonal();
  const Eigen::MatrixXd Cb = ty.asDiagonal() * s.C();
  D_ = sys.D().cast<cd>();
  const Eigen::Index n = s.nx();
  if (n == 0) {
    B_.resize(0, sys.nu());
    C_.resize(sys.ny(), 0);
    return;
  }
  Eigen::HessenbergDecomposition<Eigen::MatrixXd> hd(s.A());
  H_ = hd.matrixH();
  const Eigen::MatrixXd Q = hd.matrixQ();
  B_ = (Q.transpose() * Bb).cast<cd>();
  C_ = (Cb * Q).cast<cd>();
  norm_ = H_.cwiseAbs().rowwise().sum().maxCoeff();
  start_.resize(n, n + sys.nu());
  start_.leftCols(n) = (-H_).cast<cd>();
  start_.rightCols(sys.nu()) = B_;
}

namespace {
using detail::abs1;
using detail::mul;
using detail::recip;
}  // namespace

FrequencyEvaluator::Outcome FrequencyEvaluator::solve_at(cd s, Eigen::MatrixXcd& out, Eigen::MatrixXcd& work) const {
  const Eigen::Index n = H_.rows(), m = D_.cols(), p = D_.rows();
  out = D_;
  if (n == 0) return Outcome::ok;
  const cd sb = s / frequency_scale_;
  // out += C X where (sb I - H) X = B: [sI - H | B] reduced by elimination with partial pivoting
  // between neighbouring rows (H is upper Hessenberg: one entry below the diagonal in each
  // column), the reciprocal of each pivot kept (in the last column of `work`) for the back
  // substitution.
  work.resize(n, n + m + 1);
  cd* W = work.data();
  std::copy(start_.data(), start_.data() + n * (n + m), W);  // [-H | B]
  cd* inv = W + (n + m) * n;
  const cd* c = C_.data();
  cd* o = out.data();
  for (Eigen::Index j = 0; j < n; ++j) W[j + j * n] += sb;
  // A pivot below this (in the 1-norm of its parts, within sqrt 2 of its modulus) is a pole.
  const double tiny = 4.0 * kEps * (norm_ + abs1(sb));
  const Eigen::Index cols = n + m;
  for (Eigen::Index k = 0; k + 1 < n; ++k) {
    if (abs1(W[k + 1 + k * n]) > abs1(W[k + k * n])) {
      for (Eigen::Index j = k; j < cols; ++j) std::swap(W[k + j * n], W[k + 1 + j * n]);
    }
    if (!(abs1(W[k + k * n]) > tiny)) return Outcome::pole;
    inv[k] = recip(W[k + k * n]);
    const cd l = mul(W[k + 1 + k * n], inv[k]);
    for (Eigen::Index j = k + 1; j < cols; ++j) W[k + 1 + j * n] -= mul(l, W[k + j * n]);
  }
  if (!(abs1(W[n - 1 + (n - 1) * n]) > tiny)) return Outcome::pole;
  inv[n - 1] = recip(W[n - 1 + (n - 1) * n]);
  for (Eigen::Index q = 0; q < m; ++q) {
    cd* x = W + (n + q) * n;
    for (Eigen::Index i = n - 1; i >= 0; --i) {
      cd acc = x[i];
      for (Eigen::Index j = i + 1; j < n; ++j) acc -= mul(W[i + j * n], x[j]);
      x[i] = mul(acc, inv[i]);
    }
    for (Eigen::Index j = 0; j < n; ++j) {
      for (Eigen::Index i = 0; i < p; ++i) o[i + q * p] += mul(c[i + j * p], x[j]);
    }
  }
  for (Eigen::Index i = 0; i < p * m; ++i) {
    if (!std::isfinite(o[i].real()) || !std::isfinite(o[i].imag())) return Outcome::overflow;
  }
  return Outcome::ok;
}

namespace {

/// solve_at for n = N and m = 1 on L points at once, lane by lane the same operations in
/// the same order (so the same numbers), written so that the compiler keeps the lanes side by
/// side in vector registers. W0 = [-H | b] (N x (N + 1), real), C (p x N, real), sr/si the points s_b. A lane
/// that meets a pole or a reciprocal outside the fast range, or whose G is not finite, is marked
/// in `redo` for the caller to solve alone.
template <int N, int L>
void solve_lanes(const double* W0, const double* C, Eigen::Index p, const double* sr, const double* si, double norm,
                 const cd* D, cd* out, bool* redo) {
  using V = Eigen::Array<double, L, 1>;  // one value per lane, in SIMD registers
  using Mask = Eigen::Array<bool, L, 1>;
  constexpr int cols = N + 1;
  V Wr[N * cols], Wi[N * cols], ir[N], ii[N];
  for (int e = 0; e < N * cols; ++e) Wr[e].setConstant(W0[e]), Wi[e].setZero();
  const V s_r = Eigen::Map<const V>(sr), s_i = Eigen::Map<const V>(si);
  const V tiny = 4.0 * kEps * (norm + (s_r.abs() + s_i.abs()));
  for (int j = 0; j < N; ++j) Wr[j + j * N] += s_r, Wi[j + j * N] += s_i;
  Mask bad = Mask::Constant(false);
  const auto pivot = [&](int k) {
    const V& pr = Wr[k + k * N];
    const V& pi = Wi[k + k * N];
    const V n2 = pr * pr + pi * pi;
    bad = bad || !(pr.abs() + pi.abs() > tiny) || !(n2 >= 0x1p-1000 && n2 <= 0x1p+1000);
    const V inv = 1.0 / n2;
    ir[k] = pr * inv, ii[k] = -pi * inv;
  };
  for (int k = 0; k + 1 < N; ++k) {
    const int a = k + k * N;
    const Mask swap = Wr[a + 1].abs() + Wi[a + 1].abs() > Wr[a].abs() + Wi[a].abs();
    for (int j = k; j < cols; ++j) {
      const int u = k + j * N;
      const V ur = Wr[u], ui = Wi[u];
      Wr[u] = swap.select(Wr[u + 1], ur), Wi[u] = swap.select(Wi[u + 1], ui);
      Wr[u + 1] = swap.select(ur, Wr[u + 1]), Wi[u + 1] = swap.select(ui, Wi[u + 1]);
    }
    pivot(k);
    const V mr = Wr[a + 1] * ir[k] - Wi[a + 1] * ii[k], mi = Wr[a + 1] * ii[k] + Wi[a + 1] * ir[k];
    for (int j = k + 1; j < cols; ++j) {
      const int u = k + j * N;
      Wr[u + 1] -= mr * Wr[u] - mi * Wi[u];
      Wi[u + 1] -= mr * Wi[u] + mi * Wr[u];
    }
  }
  pivot(N - 1);
  V xr[N], xi[N];
  for (int i = N - 1; i >= 0; --i) {
    V ar = Wr[i + N * N], ai = Wi[i + N * N];
    for (int j = i + 1; j < N; ++j) {
      ar -= Wr[i + j * N] * xr[j] - Wi[i + j * N] * xi[j];
      ai -= Wr[i + j * N] * xi[j] + Wi[i + j * N] * xr[j];
    }
    xr[i] = ar * ir[i] - ai * ii[i];
    xi[i] = ar * ii[i] + ai * ir[i];
  }
  for (Eigen::Index i = 0; i < p; ++i) {
    V o_r = V::Constant(D[i].real()), o_i = V::Constant(D[i].imag());
    for (int j = 0; j < N; ++j) {
      // mul(c + 0j, x): the zero's products kept, as the scalar solve has them.
      const double c = C[i + j * p];
      o_r += c * xr[j] - 0.0 * xi[j];
      o_i += c * xi[j] + 0.0 * xr[j];
    }
    bad = bad || !o_r.isFinite() || !o_i.isFinite();
    for (int l = 0; l < L; ++l) out[i + l * p] = cd(o_r[l], o_i[l]);
  }
  for (int l = 0; l < L; ++l) redo[l] = bad[l];
}

/// solve_lanes over `count` points sb, L at a time (the last group padded with its last point),
/// for a model with one input and at most 8 outputs.
template <int N>
void evaluate_lanes(const Eigen::MatrixXcd& start, const Eigen::MatrixXcd& C, const Eigen::MatrixXcd& D, double norm,
                    const cd* sb, Eigen::Index count, cd* out, bool* redo) {
  constexpr int L = 4;
  const Eigen::Index p = D.rows();
  const Eigen::MatrixXd W0 = start.real();
  const Eigen::MatrixXd Cr = C.real();
  for (Eigen::Index k = 0; k < count; k += L) {
    double sr[L], si[L];
    bool r[L] = {false, false, false, false};
    for (int l = 0; l < L; ++l) {
      const cd s = sb[std::min<Eigen::Index>(k + l, count - 1)];
      sr[l] = s.real(), si[l] = s.imag();
    }
    cd o[8 * L];  // p <= 8
    solve_lanes<N, L>(W0.data(), Cr.data(), p, sr, si, norm, D.data(), o, r);
    for (int l = 0; l < L && k + l < count; ++l) {
      std::copy(o + l * p, o + (l + 1) * p, out + (k + l) * p);
      redo[k + l] = r[l];
    }
  }
}

}  // namespace

bool FrequencyEvaluator::try_evaluate_many(const std::vector<double>& w, Eigen::MatrixXcd& values) const {
  const Eigen::Index n = H_.rows(), m = D_.cols(), p = D_.rows(), count = static_cast<Eigen::Index>(w.size());
  values.resize(p * m, count);
  for (const double x : w) {
    if (!std::isfinite(x)) throw std::invalid_argument("frequency response: the frequency " + format_double(x) + " is not finite");
  }
  // A point the lanes leave (or a model they do not take) is solved alone.
  const std::unique_ptr<bool[]> redo(new bool[w.size()]);
  std::fill(redo.get(), redo.get() + w.size(), true);
  if (m == 1 && n >= 1 && n <= 8 && p <= 8) {
    std::vector<cd> sb(w.size());
    for (std::size_t k = 0; k < w.size(); ++k) sb[k] = point_of(sys_, w[k]) / frequency_scale_;
    cd* out = values.data();
    bool* r = redo.get();
    switch (n) {
      case 1: evaluate_lanes<1>(start_, C_, D_, norm_, sb.data(), count, out, r); break;
      case 2: evaluate_lanes<2>(start_, C_, D_, norm_, sb.data(), count, out, r); break;
      case 3: evaluate_lanes<3>(start_, C_, D_, norm_, sb.data(), count, out, r); break;
      case 4: evaluate_lanes<4>(start_, C_, D_, norm_, sb.data(), count, out, r); break;
      case 5: evaluate_lanes<5>(start_, C_, D_, norm_, sb.data(), count, out, r); break;
      case 6: evaluate_lanes<6>(start_, C_, D_, norm_, sb.data(), count, out, r); break;
      case 7: evaluate_lanes<7>(start_, C_, D_, norm_, sb.data(), count, out, r); break;
      default: evaluate_lanes<8>(start_, C_, D_, norm_, sb.data(), count, out, r); break;
    }
  }
  Eigen::MatrixXcd G, work;
  bool all = true;
  for (Eigen::Index k = 0; k < count; ++k) {
    if (!redo[static_cast<std::size_t>(k)]) continue;
    if (try_evaluate(w[static_cast<std::size_t>(k)], G, work)) {
      values.col(k) = G.reshaped();
    } else {
      values.col(k).setConstant(cd(std::numeric_limits<double>::quiet_NaN(), 0.0));
      all = false;
    }
  }
  return all;
}

void FrequencyEvaluator::evaluate_many(const std::vector<double>& w, Eigen::MatrixXcd& values) const {
  if (try_evaluate_many(w, values)) return;
  Eigen::MatrixXcd G, work;
  for (const double x : w) evaluate(x, G, work);  // throws at the first point that failed
}

void FrequencyEvaluator::evaluate_at(cd s, Eigen::MatrixXcd& out, Eigen::MatrixXcd& work) const {
  switch (solve_at(s, out, work)) {
    case Outcome::ok: return;
    case Outcome::pole: throw std::domain_error("frequency response: s = " + format_complex(s) + " is a pole of the model");
    case Outcome::overflow: throw std::domain_error("frequency response: G(" + format_complex(s) + ") overflows");
  }
}

bool FrequencyEvaluator::try_evaluate(double w, Eigen::MatrixXcd& out, Eigen::MatrixXcd& work) const {
  if (!std::isfinite(w)) throw std::invalid_argument("frequency response: the frequency " + format_double(w) + " is not finite");
  return solve_at(point_of(sys_, w), out, work) == Outcome::ok;
}

void FrequencyEvaluator::evaluate(double w, Eigen::MatrixXcd& out, Eigen::MatrixXcd& work) const {
  if (!std::isfinite(w)) throw std::invalid_argument("frequency response: the frequency " + format_double(w) + " is not finite");
  evaluate_at(point_of(sys_, w), out, work);
}

Eigen::MatrixXcd FrequencyEvaluator::operator()(double w) const {
  Eigen::MatrixXcd out, work;
  evaluate(w, out, work);
  return out;
}

Eigen::MatrixXcd FrequencyEvaluator::at(cd s) const {
  if (!std::isfinite(s.real()) || !std::isfinite(s.imag())) {
    throw std::invalid_argument("frequency response: the point " + format_complex(s) + " is not finite");
  }
  Eigen::MatrixXcd out, work;
  evaluate_at(s, out, work);
  return out;
}

// ---------------------------------------------------------------------------------------------
// FrequencyResponse

Eigen::Index FrequencyResponse::channel_row(Eigen::Index output, Eigen::Index input) const {
  if (output < 0 || output >= ny || input < 0 || input >= nu) {
    throw std::out_of_range("FrequencyResponse::channel: (" + std::to_string(output) + ", " + std::to_string(input) +
                            ") is outside " + std::to_string(ny) + " x " + std::to_string(nu));
  }
  return output + ny * input;
}

Eigen::VectorXcd FrequencyResponse::channel(Eigen::Index output, Eigen::Index input) const {
  return values.row(channel_row(output, input)).transpose();
}

Eigen::VectorXd FrequencyResponse::magnitude_db(Eigen::Index output, Eigen::Index input) const {
  const auto g = values.row(channel_row(output, input));
  Eigen::VectorXd db(g.size());
  // 10 log10 |G|^2 = (10 log10 2) log2 |G|^2 where |G|^2 is a normal double (no hypot, and
  // log2 is the cheaper function), else 20 log10 |G|.
  const double db_per_octave = 10.0 * std::log10(2.0);
  for (Eigen::Index k = 0; k < g.size(); ++k) {
    const double n2 = std::norm(g[k]);
    db[k] = n2 >= std::numeric_limits<double>::min() && n2 <= std::numeric_limits<double>::max()
                ? db_per_octave * std::log2(n2)
                : 20.0 * std::log10(std::max(std::abs(g[k]), std::numeric_limits<double>::min()));
  }
  return db;
}

Eigen::VectorXd FrequencyResponse::phase_deg(Eigen::Index output, Eigen::Index input) const {
  const auto g = values.row(channel_row(output, input));
  Eigen::VectorXd ph(g.size());
  double offset = 0.0, last = 0.0;
  for (Eigen::Index k = 0; k < g.size(); ++k) {
    const double a = std::arg(g[k]);
    if (k > 0) {
      const double d = a + offset - last;
      offset -= 2.0 * kPi * std::round(d / (2.0 * kPi));
    }
    last = a + offset;
    ph[k] = last * 180.0 / kPi;
  }
  return ph;
}

namespace {

/// The response of `sys` through `ev` at the frequencies w (checked).
FrequencyResponse response_on(const FrequencyEvaluator& ev, const StateSpace& sys, const std::vector<double>& w) {
  for (std::size_t k = 0; k < w.size(); ++k) {
    if (!std::isfinite(w[k]) || w[k] < 0.0 || (sys.is_discrete() && w[k] > nyquist(sys) * (1 + 4 * kEps))) {
      throw std::invalid_argument("frequency_response: frequency " + std::to_string(k) + " = " + format_double(w[k]) +
                                  " must be finite and in [0, " +
                                  (sys.is_discrete() ? format_double(nyquist(sys)) + "] (the Nyquist frequency)" : std::string("inf)")));
    }
  }
  FrequencyResponse r;
  r.frequencies = w;
  r.ny = sys.ny();
  r.nu = sys.nu();
  r.sample_time = sys.sample_time();
  ev.evaluate_many(w, r.values);
  return r;
}

}  // namespace

FrequencyResponse frequency_response(const StateSpace& sys, const std::vector<double>& w) {
  return response_on(FrequencyEvaluator(sys), sys, w);
}

std::vector<double> frequency_grid(const StateSpace& sys, int points) {
  if (points < 2) throw std::invalid_argument("frequency_grid: points = " + std::to_string(points) + " must be >= 2");
  return make_grid(sys, balance(sys), points, 0.0, 1.0);
}

// ---------------------------------------------------------------------------------------------
// Norms

namespace {

void check_rtol(double rtol, const char* who) {
  if (!(rtol >= 1e-14 && rtol <= 0.1)) {
    throw std::invalid_argument(std::string(who) + ": rtol = " + format_double(rtol) + " must be in [1e-14, 0.1]");
  }
}

/// The point of [a, b] where the golden-section search on f, maximised, ends: to `resolution`
/// of the interval (f is flat at a smooth peak, so at 1e-6 of an interval as wide as the peak f
/// there is within about 1e-12 of the peak, relative).
template <class F>
double golden_section(F&& f, double a, double b, double resolution = 1e-6) {
  const double g = 0.5 * (std::sqrt(5.0) - 1.0), width = b - a;
  double x1 = b - g * (b - a), x2 = a + g * (b - a), f1 = f(x1), f2 = f(x2);
  for (int k = 0; k < 80 && b - a > resolution * width; ++k) {
    if (f1 > f2) {
      b = x2, x2 = x1, f2 = f1, x1 = b - g * (b - a), f1 = f(x1);
    } else {
      a = x1, x1 = x2, f1 = f2, x2 = a + g * (b - a), f2 = f(x2);
    }
  }
  return f1 > f2 ? x1 : x2;
}

/// A bracket [a, b] (a >= 0) of a local maximum of f beside x (fx = f(x)): [x - h, x + h], or
/// where f rises on one side, the last three points of a walk uphill by doubling steps.
template <class F>
std::pair<double, double> bracket_peak(F&& f, double x, double fx, double h) {
  const double a = std::max(0.0, x - h), b = x + h, fa = f(a), fb = f(b);
  if (!(fa > fx) && !(fb > fx)) return {a, b};
  const double dir = fb >= fa ? 1.0 : -1.0;
  double before = x, at = dir > 0 ? b : a, f_at = std::max(fa, fb), step = h;
  for (int k = 0; k < 60 && at > 0.0; ++k) {
    step *= 2.0;
    const double next = std::max(0.0, at + dir * step), f_next = f(next);
    if (!(f_next > f_at)) return {std::min(before, next), std::max(before, next)};
    before = at, at = next, f_at = f_next;
  }
  return {std::min(before, at), std::max(before, at)};
}

/// The RefinedResponse of the image's G_b at w_b: for a continuous model the image itself (an
/// exact scaling of the model) at jw_b; for a discrete one the model balanced, at the point of
/// the unit circle that the Tustin map takes to jw_b (t = 2^e w_b Ts / 2), divided by the image's
/// gain.
struct RefinedImage {
  const ContinuousImage& im;
  std::optional<detail::RefinedResponse> r;
  double gain = 1.0;
  RefinedImage(const StateSpace& sys, const ContinuousImage& image) : im(image) {
    if (!sys.is_discrete()) {
      r.emplace(im.A, im.B, im.C, im.D);
      return;
    }
    r = detail::RefinedResponse::balanced(sys);
    gain = im.gain;
  }
  std::optional<double> sigma_max_at(double wb) const {
    const double t = 0.5 * im.scale * wb * im.Ts;
    const std::optional<Eigen::MatrixXcd> G = im.Ts == 0.0    ? r->at(cd(0.0, wb), 1.0)
                                              : std::isfinite(t) ? r->at(cd(1.0, t), cd(1.0, -t))
                                                                 : r->at(-1.0, 1.0);
    if (!G) return std::nullopt;
    const double g = sigma_max(*G) / gain;
    if (!std::isfinite(g)) return std::nullopt;
    return g;
  }
  /// The slope d sigma_max / dp at w_b (p = w_b, or for a discrete model t, which grows with w_b):
  /// Re(u' dG v) with u, v the singular vectors of sigma_max. Empty where the refinement does not
  /// contract or sigma_max is not well separated from the next singular value (then it is not
  /// smooth there).
  std::optional<double> slope_at(double wb) const {
    const double t = 0.5 * im.scale * wb * im.Ts;
    if (!std::isfinite(wb) || !std::isfinite(t)) return std::nullopt;
    const cd j(0.0, 1.0);
    const auto d = im.Ts == 0.0 ? r->derivative_at(cd(0.0, wb), 1.0, j, 0.0) : r->derivative_at(cd(1.0, t), cd(1.0, -t), j, -j);
    if (!d) return std::nullopt;
    double slope = 0.0;
    if (d->G.size() == 1) {
      const double g = std::abs(d->G(0, 0));
      if (!(g > 0.0)) return std::nullopt;
      slope = (std::conj(d->G(0, 0)) * d->dG(0, 0)).real() / g;
    } else {
      const Eigen::JacobiSVD<Eigen::MatrixXcd> svd(d->G, Eigen::ComputeThinU | Eigen::ComputeThinV);
      const Eigen::VectorXd& sv = svd.singularValues();
      if (!(sv(0) > 0.0) || (sv.size() > 1 && !(sv(0) - sv(1) > 1e-6 * sv(0)))) return std::nullopt;
      slope = (svd.matrixU().col(0).adjoint() * d->dG * svd.matrixV().col(0))(0, 0).real();
    }
    if (!std::isfinite(slope)) return std::nullopt;
    return slope;
  }
};

/// The frequency of a smooth peak of sigma_max beside w0 to the rounding of its slope, where the
/// slope changes sign: a golden-section search ends within about sqrt(eps) of the width of the
/// peak (sigma_max is flat there, to second order), the root of the slope within about eps
/// cond(jw I - A) of it. The bracket grows from 1e-9 w0 by factors of 8 (to 2e-3 w0) on the side
/// the slope rises to; inside it, bisect (the Illinois variant of regula falsi) to the resolution
/// of doubles. Empty where no sign change is found or a slope is not defined.
std::optional<double> peak_frequency(const RefinedImage& refined, double w0) {
  if (!(w0 > 0.0) || !std::isfinite(w0)) return std::nullopt;
  const std::optional<double> s0 = refined.slope_at(w0);
  if (!s0) return std::nullopt;
  if (*s0 == 0.0) return w0;
  const double dir = *s0 > 0.0 ? 1.0 : -1.0;
  bool undefined = false;  // a slope met on the way is not defined
  const auto slope = [&](double w) {
    const std::optional<double> s = refined.slope_at(w);
    undefined = undefined || !s;
    return s ? *s : std::numeric_limits<double>::quiet_NaN();
  };
  double a = w0, ga = *s0, h = 1e-9 * w0;
  for (int k = 0; k < 8; ++k, h *= 8.0) {
    const double b = w0 + dir * h;
    if (!(b > 0.0)) return std::nullopt;
    const double gb = slope(b);
    if (undefined) return std::nullopt;
    if (gb == 0.0) return b;
    if ((gb > 0.0) != (ga > 0.0)) {
      const double w = bisect(slope, a, b, ga, gb);
      if (undefined) return std::nullopt;
      return w;
    }
    a = b, ga = gb;
  }
  return std::nullopt;
}

// The peak of sigma_max(G) over frequency by the level-set iteration (hinf_norm's and
// linf_norm's); the caller has checked rtol and that no pole of A lies on the imaginary axis
// (unit circle).
PeakGain peak_gain(const StateSpace& sys, double rtol, const char* who) {
  PeakGain peak;
  peak.relative_accuracy = 2.0 * rtol;
  if (sys.nx() == 0) {
    peak.gain = sigma_max(sys.D().cast<cd>());
    peak.frequency = 0.0;
    return peak;
  }
  const ContinuousImage im(sys);
  const FrequencyEvaluator ev(im.system());
  Eigen::MatrixXcd G, work;
  const auto fast = [&](double wb) {
    ev.evaluate(wb, G, work);
    return sigma_max(G);
  };
  const double d_gain = sigma_max(im.D.cast<cd>());
  double best_wb = std::numeric_limits<double>::infinity();  // D's gain is reached at infinity
  // The interval between two crossings whose midpoint gave the best gain so far: sigma_max is
  // above the level there, and the peak is inside it.
  double lo = 0.0, hi = 0.0;
  const Eigen::VectorXcd poles = eigenvalues(im.A);
  double pole_scale = std::numeric_limits<double>::infinity();
  for (const cd& p : poles) {
    if (std::abs(p) > 0.0) pole_scale = std::min(pole_scale, std::abs(p));
  }
  if (!std::isfinite(pole_scale)) pole_scale = 1.0;
  // The level-set search with sigma_max evaluated by `sigma`; best_wb and peak.gain its result.
  const auto search = [&](const auto& sigma) {
    best_wb = std::numeric_limits<double>::infinity();
    peak.gain = d_gain;
    const auto consider = [&](double wb) {
      const double s = sigma(wb);
      if (s > peak.gain) peak.gain = s, best_wb = wb;
    };
    consider(0.0);
    for (const cd& p : poles) {
      consider(std::abs(p));
      if (p.imag() != 0.0) consider(std::abs(p.imag()));
    }
    if (peak.gain == 0.0) return;  // G is 0 at every point tried, and the Hamiltonian at level 0 is not defined
    lo = 0.0, hi = 0.0;
    for (int k = 1; k <= 50; ++k) {
      ++peak.iterations;
      // A candidate off the axis by more than kOnAxis is taken where sigma_max is within 1e-3 of
      // the level at it (a crossing missed would end the search early; a mode off the axis taken
      // would put midpoints off the centres of the intervals above the level, and slow the
      // iteration).
      const double level = (1.0 + 2.0 * rtol) * peak.gain;
      std::vector<double> w;
      for (const Crossing& c : level_set_crossings(im, level, d_gain)) {
        if (c.on_axis || std::abs(sigma(c.w) - level) <= 1e-3 * level) w.push_back(c.w);
      }
      if (w.empty()) break;
      if (w.size() == 1) consider(w[0]);
      for (std::size_t i = 0; i + 1 < w.size(); ++i) {
        const double was = peak.gain;
        consider(0.5 * (w[i] + w[i + 1]));
        if (peak.gain > was) lo = w[i], hi = w[i + 1];
      }
      // No midpoint reached the level: the candidates bound no interval above it, and the peak is
      // within 2 rtol (or they are rounding noise at the peak). A rise below the level is a
      // candidate's, not a crossing's, and is not worth another eigenvalue problem.
      if (!(peak.gain >= level)) break;
    }
    // The iteration ends where the Hamiltonian has no imaginary eigenvalue at the next level;
    // where it is badly conditioned, a crossing is lost before the peak is reached (the
    // sensitivity of a discrete loop with poles at 0.9995 +- 0.00087j, python-control's
    // margin_test: 2.4576146 at 2.5688 rad/s against the peak's 2.4579609 at 2.5599 rad/s). So the
    // peak is also sought in the last interval above a level by golden-section search on
    // sigma_max itself.
    if (hi > lo && std::isfinite(hi)) consider(golden_section(sigma, lo, hi));
  };
  search(fast);
  if (peak.gain == 0.0) {
    peak.frequency = 0.0;
    return peak;
  }
  // The gain at the peak found, by the refined evaluation. Where the Hessenberg solve was off by
  // more than rtol / 10 there (an ill-conditioned realisation or a lightly damped peak), its
  // values may have put the peak anywhere within that error, above the norm too: the search is
  // run again on refined values. A point within the rounding of a pole keeps the solve's value.
  const RefinedImage refined(sys, im);
  if (std::isfinite(best_wb)) {
    if (const std::optional<double> g = refined.sigma_max_at(best_wb)) {
      if (std::abs(*g - peak.gain) <= 0.1 * rtol * peak.gain) {
        peak.gain = *g;
        if (!(*g > d_gain)) peak.gain = d_gain, best_wb = std::numeric_limits<double>::infinity();
      } else {
        const auto exact = [&](double wb) {
          const std::optional<double> r = refined.sigma_max_at(wb);
          return r ? *r : fast(wb);
        };
        search(exact);
        // The crossings come from the Hamiltonian of the image, whose own rounding (of a discrete
        // model's Tustin map above all) may have moved a lightly damped peak by more than its
        // width: the peak of the refined values is sought beside the best point, from the last
        // interval's width (or 1e-3 of the frequency or of the smallest pole), by a bracket grown
        // uphill and a golden-section search inside it.
        if (std::isfinite(best_wb)) {
          const double h = 1e-3 * std::max(best_wb, pole_scale);
          const auto [a, b] = bracket_peak(exact, best_wb, peak.gain, hi > lo && std::isfinite(hi) ? hi - lo : h);
          const double w = golden_section(exact, a, b, 1e-9);  // the bracket may be far wider than the peak
          const double gw = exact(w);
          if (gw > peak.gain) peak.gain = gw, best_wb = w;
        }
      }
    }
  }
  // The frequency of the peak to the rounding of sigma_max's slope (where the peak is smooth), and
  // the gain there if it is higher.
  if (std::isfinite(best_wb) && best_wb > 0.0) {
    if (const std::optional<double> w = peak_frequency(refined, best_wb)) {
      if (const std::optional<double> g = refined.sigma_max_at(*w); g && *g >= peak.gain * (1.0 - 8.0 * kEps)) {
        best_wb = *w;
        peak.gain = std::max(peak.gain, *g);
      }
    }
  }
  if (std::isfinite(best_wb) || sys.is_discrete()) peak.frequency = im.frequency(best_wb);
  peak.gain *= im.gain;
  if (!std::isfinite(peak.gain)) throw std::overflow_error(std::string(who) + ": the norm is outside the range of doubles");
  return peak;
}

}  // namespace

PeakGain hinf_norm(const StateSpace& sys, double rtol) {
  check_rtol(rtol, "hinf_norm");
  require_stable(sys, "hinf_norm");
  return peak_gain(sys, rtol, "hinf_norm");
}

PeakGain linf_norm(const StateSpace& sys, double rtol) {
  check_rtol(rtol, "linf_norm");
  if (sys.nx() > 0) {
    // A pole on the axis (the circle) to within its uncertainty: G is unbounded there, or its
    // peak is decided by rounding. The Hamiltonian would have that imaginary eigenvalue at every
    // level, so the iteration cannot run either (even when the mode is cancelled in G).
    for (const EigenvalueCluster& c : spectrum(sys.A()).clusters) {
      const double distance = sys.is_discrete() ? std::abs(std::abs(c.value) - 1.0) : std::abs(c.value.real());
      if (distance <= c.uncertainty) {
        throw ControlError(ControlFailure::infinite_norm,
                           "linf_norm: the pole " + format_complex(c.value) +
                               (sys.is_discrete() ? " is on the unit circle" : " is on the imaginary axis") +
                               " (to within its rounding uncertainty " + format_double(c.uncertainty) +
                               "), so the peak gain is infinite; remove the mode first if it is cancelled "
                               "(minimal_realization)");
      }
    }
  }
  return peak_gain(sys, rtol, "linf_norm");
}

namespace {
double finite_norm(double v) {
  if (!std::isfinite(v)) throw std::overflow_error("h2_norm: the norm is outside the range of doubles");
  return v;
}
}  // namespace

double h2_norm(const StateSpace& sys) {
  require_stable(sys, "h2_norm");
  if (!sys.is_discrete() && sys.D().size() > 0 && sys.D().cwiseAbs().maxCoeff() > 0.0) {
    throw ControlError(ControlFailure::infinite_norm,
                       "h2_norm: D is not zero, so the H2 norm of the continuous model is infinite");
  }
  if (sys.nx() == 0) return sys.D().norm();
  // The balanced model, with its input and output units undone: G(2^e s_b) = C_b (s_b - A_b)^-1 B_b.
  const BalancedSystem b = balance(sys);
  const Eigen::MatrixXd Bb = b.system.B() * b.scaling.input.cwiseInverse().asDiagonal();
  const Eigen::MatrixXd Cb = b.scaling.output.asDiagonal() * b.system.C();
  const Eigen::MatrixXd Q = Bb * Bb.transpose();
  if (sys.is_discrete()) {
    const Eigen::MatrixXd P = dlyap(b.system.A(), Q).X;
    return finite_norm(std::sqrt(std::max(0.0, (Cb * P * Cb.transpose()).trace() + sys.D().squaredNorm())));
  }
  const Eigen::MatrixXd P = lyap(b.system.A(), Q).X;
  // ||G||^2 = (1/2pi) int |G(jw)|^2 dw = 2^e ||G_b||^2 (w = 2^e w_b).
  const double scale = detail::ldexp(1.0, b.scaling.frequency_exponent);
  return finite_norm(std::sqrt(std::max(0.0, scale * (Cb * P * Cb.transpose()).trace())));
}

// ---------------------------------------------------------------------------------------------
// Single loops

namespace {

/// The crossings of a single channel polished on its refined response (RefinedResponse of the
/// model balanced exactly, built on first use). A crossing is found as a root of |L| - level or
/// of Im L on the Hessenberg solve, whose relative error is cond(sI - A) eps: 9e-10 in the gain
/// crossover and 1.5e-8 in the phase margin of python-control's gh-523 loop (poles 5e-4 inside
/// the unit circle), 2e-7 in the crossings through a state basis of condition 2.5e7. From it,
/// Newton steps on the refined L and dL/dp (p = w, or t = tan(w Ts / 2) for a
/// discrete loop, with z = (1 + jt) / (1 - jt) on the unit circle exactly), until a step is below
/// 1e-10 p; L at the root is then L + dp dL, whose error (of order dp^2) is below a unit roundoff.
/// Usually one refined evaluation a crossover. Empty where the refinement does not contract, the
/// slope vanishes, or a step would leave 1e-4 of the start (then the crossover stands as found).
class RefinedLoop {
 public:
  enum class Root { gain, phase };
  struct Crossing {
    double w;
    cd l;
  };
  /// `balanced`, when given, is the balancing (balance()) of a model whose channel (output,
  /// input) is `loop`, which the caller has: the loop itself, or all the channels of a Bode
  /// diagram (it must outlive this).
  explicit RefinedLoop(const StateSpace& loop, const BalancedSystem* balanced = nullptr, Eigen::Index output = 0, Eigen::Index input = 0)
      : loop_(loop), balanced_(balanced), output_(output), input_(input) {}

  /// L at w (0 <= w <= the Nyquist frequency, where z = -1 exactly); empty as RefinedResponse::at.
  std::optional<cd> value(double w) {
    const double Ts = loop_.sample_time();
    const detail::RefinedResponse& r = response();
    std::optional<Eigen::MatrixXcd> l;
    if (Ts == 0.0) {
      l = r.at(cd(0.0, w * unit_), 1.0);
    } else if (w == nyquist(loop_)) {
      l = r.at(-1.0, 1.0);
    } else {
      const double t = std::tan(0.5 * w * Ts);
      l = r.at(cd(1.0, t), cd(1.0, -t));
    }
    if (!l) return std::nullopt;
    return (*l)(0, 0);
  }

  std::optional<Crossing> polish(double w0, Root root, double level = 1.0) {
    const double Ts = loop_.sample_time();
    if (!(w0 > 0.0) || !std::isfinite(w0) || (Ts > 0.0 && !(w0 < 0.999 * kPi / Ts))) return std::nullopt;
    const detail::RefinedResponse& r = response();
    const cd j(0.0, 1.0);
    const double p0 = Ts > 0.0 ? std::tan(0.5 * w0 * Ts) : w0;
    double p = p0;
    for (int k = 0; k < 4; ++k) {
      const auto d = Ts > 0.0 ? r.derivative_at(cd(1.0, p), cd(1.0, -p), j, -j) : r.derivative_at(cd(0.0, p * unit_), 1.0, j * unit_, 0.0);
      if (!d) return std::nullopt;
      const cd l = d->G(0, 0), dl = d->dG(0, 0);
      const double a = std::abs(l);
      const double f = root == Root::gain ? a - level : l.imag();
      const double df = root == Root::gain ? (std::conj(l) * dl).real() / a : dl.imag();
      const double dp = -f / df;
      if (!std::isfinite(dp) || std::abs(p + dp - p0) > 1e-4 * p0 || !(p + dp > 0.0)) return std::nullopt;
      if (std::abs(dp) <= 1e-10 * p) {
        const double w = Ts > 0.0 ? 2.0 / Ts * std::atan(p + dp) : p + dp;
        return Crossing{w, l + dp * dl};
      }
      p += dp;
    }
    return std::nullopt;
  }

 private:
  const detail::RefinedResponse& response() {
    if (!r_) {
      std::optional<BalancedSystem> own;
      if (!balanced_) own = balance(loop_), output_ = input_ = 0;
      const BalancedSystem& b = balanced_ ? *balanced_ : *own;
      // The channel of the balanced model, its input and output scales folded in (exact: powers
      // of 2), as RefinedResponse::balanced.
      r_.emplace(b.system.A(), b.system.B().col(input_) / b.scaling.input(input_),
                 b.scaling.output(output_) * b.system.C().row(output_), loop_.D());
      unit_ = detail::ldexp(1.0, -b.scaling.frequency_exponent);
    }
    return *r_;
  }

  const StateSpace& loop_;
  const BalancedSystem* balanced_;
  Eigen::Index output_, input_;
  std::optional<detail::RefinedResponse> r_;
  double unit_ = 1.0;  // 2^-e: a frequency of the loop in the balanced time unit
};

/// gain_crossings, with each crossing refined on `response` (the channel's response in the
/// original frequencies, from an evaluator the caller already has) or, when it is null, on an
/// evaluator of the balanced image; `image`, when given, is ContinuousImage(sys).
std::vector<double> level_crossings(const StateSpace& sys, double level, const LoopResponse* response,
                                    const ContinuousImage* image = nullptr) {
  require_siso(sys, "gain_crossings");
  if (!(level > 0.0) || !std::isfinite(level)) {
    throw std::invalid_argument("gain_crossings: the level " + format_double(level) + " must be finite and > 0");
  }
  if (sys.nx() == 0) return {};
  std::optional<ContinuousImage> own;
  if (!image) own.emplace(sys);
  const ContinuousImage& im = image ? *image : *own;
  const double lb = level / im.gain;  // the level in the image's units
  if (!(lb >= std::numeric_limits<double>::min()) || !std::isfinite(lb)) {
    throw std::domain_error("gain_crossings: the level " + format_double(level) +
                            " is outside the range of doubles beside the model's gains (scale " + format_double(im.gain) + ")");
  }
  std::optional<FrequencyEvaluator> ev;
  if (!response) ev.emplace(im.system());
  Eigen::MatrixXcd G, work;
  std::vector<double> out;
  const auto crossings_at = [&](double level_b) {
    bool on_pole = false;  // an evaluation met a pole (or overflowed)
    const auto value = [&](double wb) -> std::optional<cd> {
      if (response) {
        // G_b(j wb) = G(j w) / gain at the original frequency w (exact through Tustin too).
        if (const std::optional<cd> l = (*response)(im.frequency(wb))) return *l / im.gain;
      } else if (ev->try_evaluate(wb, G, work)) {
        return G(0, 0);
      }
      on_pole = true;
      return std::nullopt;
    };
    const auto g = [&](double wb) {
      const std::optional<cd> v = value(wb);
      return v ? std::abs(*v) - level_b : std::numeric_limits<double>::quiet_NaN();
    };
    for (const auto& [wb, spread, on_axis] : level_set_crossings(im, level_b, std::abs(im.D(0, 0)))) {
      double w = wb;
      on_pole = false;
      // Refine on G itself where |G| - level changes sign around the candidate, within what its
      // eigenvalue's real part says of its rounding.
      const double d = std::max({1e-6 * wb, 2.0 * spread, 1e-300});
      const double a = std::max(0.0, wb - d), b = wb + d;
      const double ga = g(a), gb = g(b);
      bool bracketed = !on_pole && (ga < 0.0) != (gb < 0.0);
      if (bracketed) {
        w = bisect(g, a, b, ga, gb);
      } else if (!on_pole) {
        // No sign change that near: where |G| is flat the eigenvalue can be further off than its
        // real part (a crossing at 0.99601 rad/s came out at 0.99333, with a real part of 1e-5),
        // so the bracket doubles, to 5 % of the candidate, until |G| - level changes sign on one
        // side of it. Only where |G| is at the level there (as below): elsewhere the candidate is a
        // mode off the axis.
        const double g0 = g(wb);
        for (double e = 2.0 * d; !on_pole && std::abs(g0) <= 1e-6 * level_b && e <= 0.05 * wb; e *= 2.0) {
          const double lo = std::max(0.0, wb - e), hi = wb + e, glo = g(lo), ghi = g(hi);
          if (on_pole) break;
          if ((glo < 0.0) != (g0 < 0.0)) {
            w = bisect(g, lo, wb, glo, g0), bracketed = true;
            break;
          }
          if ((ghi < 0.0) != (g0 < 0.0)) {
            w = bisect(g, wb, hi, g0, ghi), bracketed = true;
            break;
          }
        }
        // The eigenvalue can also be moved along the axis by far more than its real part says:
        // through an exact change of state basis of condition 2.5e7, the crossings' eigenvalues
        // were 5e-7 to 4.4e-5 (relative) from them with real parts of 1e-11, and three of five
        // crossings were lost. Where the secant of |G| - level through the two ends beside the
        // candidate meets the level within 1e-3 of it (kCandidate), a bracket around that point,
        // grown by doubling, is tried (a mode off the axis gives no sign change there, or a
        // crossing that another candidate finds too).
        if (!bracketed && !on_pole && std::abs(g0) > 1e-6 * level_b) {
          const double step = -g0 * (b - a) / (gb - ga);
          if (std::isfinite(step) && std::abs(step) > d && std::abs(step) <= kCandidate * wb) {
            const double wn = wb + step;
            for (double e = std::max(1e-6 * wn, 0.05 * std::abs(step)); !on_pole && e <= 4.0 * std::abs(step); e *= 2.0) {
              const double lo = std::max(0.0, wn - e), hi = wn + e, glo = g(lo), ghi = g(hi);
              if (on_pole) break;
              if ((glo < 0.0) != (ghi < 0.0)) {
                w = bisect(g, lo, hi, glo, ghi), bracketed = true;
                break;
              }
            }
          }
        }
      }
      const double gw = on_pole ? 0.0 : g(w);
      if (on_pole) continue;                         // on a pole
      // A candidate off the axis is a crossing only where |G| - level changes sign beside it: at a
      // level 1e-6 above a local maximum of |G| the maximum itself came within the test below.
      if (!on_axis && !bracketed) continue;
      if (std::abs(gw) > 1e-6 * level_b) continue;  // not a crossing of G: a hidden or cancelled mode
      // G within 1e-6 of its value at infinity (so the level within about 1e-6 of |D|): |G| - |D|
      // is then of order |G - D|^2, below rounding, and the crossing is the one at infinity moved
      // to a finite frequency by rounding (|G| of (s^2 + 0.5 s + 2) / (s^2 + 0.52 s + 2.1) "crossed"
      // 1 at 3e7 rad/s).
      if (const std::optional<cd> v = value(w); v && std::abs(*v - im.D(0, 0)) <= 1e-6 * std::abs(im.D(0, 0))) continue;
      out.push_back(im.frequency(w));
    }
  };
  // |D| = level: the Hamiltonian is not defined, but the pencil is (level_set_crossings takes it
  // there), with the crossing at infinity as an infinite eigenvalue.
  crossings_at(lb);
  std::sort(out.begin(), out.end());
  std::vector<double> unique;
  for (const double w : out) {
    if (unique.empty() || w - unique.back() > 1e-9 * w) unique.push_back(w);
  }
  return unique;
}

}  // namespace

std::vector<double> gain_crossings(const StateSpace& sys, double level) {
  std::vector<double> out;
  RefinedLoop refined(sys);
  for (double w : level_crossings(sys, level, nullptr)) {
    if (const std::optional<RefinedLoop::Crossing> c = refined.polish(w, RefinedLoop::Root::gain, level)) w = c->w;
    if (out.empty() || w - out.back() > 1e-9 * w) out.push_back(w);
  }
  return out;
}

namespace {

/// Where Im L(jw) may vanish, w > 0, in the loop's frequencies [rad/s]: with
/// (jw - A)^-1 = -(jw + A)(w^2 + A^2)^-1, Im L(jw) = w F(-w^2) for F(l) = C (l - A^2)^-1 B, so
/// the phase crossings are at the real negative zeros l = -w^2 of the model (A^2, B, C, 0), on
/// the balanced continuous image (the Tustin image of a discrete loop, whose frequency map is
/// exact). Zeros within 1e-3 of the negative real axis are kept: the caller decides on L itself.
/// Empty when F = 0 (L real at every frequency: the grid's runs on the axis find those).
std::vector<double> phase_crossing_candidates(const ContinuousImage& im) {
  std::vector<double> out;
  if (im.A.rows() == 0) return out;
  const Eigen::MatrixXd A2 = im.A * im.A;
  const Eigen::MatrixXd D = Eigen::MatrixXd::Zero(1, 1);
  const detail::Reduced r = detail::reduce(A2, im.B, im.C, D, Tolerances{}, detail::rounding_floor(A2, im.B, im.C, D));
  if (r.C.rows() == 0 || r.A.rows() == 0 || r.D.size() != 1 || r.D(0, 0) == 0.0) return out;
  // The zeros: the eigenvalues of A - B D^-1 C, without uncertainty (each is refined on L).
  const Eigen::MatrixXd Z = r.A - r.B * (r.C / r.D(0, 0));
  for_each_eigenvalue(Z, [&](cd l) {
    if (!(l.real() < 0.0) || !(std::abs(l.imag()) <= 1e-3 * std::abs(l))) return;
    const double w = im.frequency(std::sqrt(-l.real()));
    if (w > 0.0 && std::isfinite(w)) out.push_back(w);
  });
  return out;
}

}  // namespace

namespace {

/// The closed loop u = -y around L = (A, B, C, D), 1 + D != 0.
StateSpace closed_loop_sensitivity(const StateSpace& L) {
  const double d = 1.0 + L.D()(0, 0);
  if (!(std::abs(d) > 4 * kEps * (1.0 + std::abs(L.D()(0, 0))))) {
    throw std::domain_error("margins: 1 + D = 0, the feedback loop is not well posed");
  }
  // S = 1 / (1 + L): x' = (A - B C / d) x + B / d r, e = -C / d x + r / d.
  return StateSpace(L.A() - L.B() * L.C() / d, L.B() / d, -L.C() / d, Eigen::MatrixXd::Constant(1, 1, 1.0 / d),
                    L.sample_time());
}

}  // namespace

namespace {

/// Whether every eigenvalue of the closed loop S is in the stability region. Eigen's eigenvalues
/// (no uncertainty) decide when each is inside by more than 1e-6 |A| (1e-6 of the unit circle),
/// or one outside by as much: far beyond their rounding errors. Otherwise the careful spectrum.
bool closed_loop_stable(const StateSpace& S) {
  if (S.nx() == 0) return true;
  const Eigen::MatrixXd& A = S.A();
  if (!A.allFinite()) return is_stable(S, eigenvalues(A));  // refused there, naming the entry
  const double tol = S.is_discrete() ? 1e-6 : 1e-6 * A.cwiseAbs().rowwise().sum().maxCoeff();
  bool inside = true, outside = false;
  if (for_each_eigenvalue(A, [&](cd p) {
        const double d = S.is_discrete() ? std::abs(p) - 1.0 : p.real();
        inside = inside && d < -tol;
        outside = outside || d > tol;
      })) {
    if (inside) return true;
    if (outside) return false;
  }
  return is_stable(S, eigenvalues(A));
}

/// The margins of a single loop from its response L and L on an ascending grid (grid_l[k] NaN
/// where grid_w[k] is a pole): gain crossovers from the Hamiltonian; phase crossovers from the
/// grid, refined wherever the phase turns by more than 20 degrees between neighbours (so that no
/// pair of crossings hides between two points), each then refined on L itself and polished on
/// the refined response (RefinedLoop; `balanced`, when given, is the balancing of a model whose
/// channel (output, input) is the loop).
LoopMargins margins_from(const StateSpace& loop, bool stable, const LoopResponse& L, const std::vector<double>& grid_w,
                         const std::vector<cd>& grid_l, const BalancedSystem* balanced = nullptr, Eigen::Index output = 0,
                         Eigen::Index input = 0) {
  LoopMargins r;
  r.closed_loop_stable = stable;
  const ContinuousImage image(loop);
  RefinedLoop refined(loop, balanced, output, input);
  for (double w : level_crossings(loop, 1.0, &L, &image)) {
    if (!(w > 0.0)) continue;  // |L(0)| = 1: no phase to speak of at a single point
    std::optional<cd> l;
    if (const std::optional<RefinedLoop::Crossing> c = refined.polish(w, RefinedLoop::Root::gain)) {
      w = c->w, l = c->l;
    } else {
      l = L(w);
    }
    if (!l) continue;
    if (!r.gain_crossovers.empty() && w - r.gain_crossovers.back().frequency <= 1e-9 * w) continue;
    const double arg = std::arg(*l) * 180.0 / kPi;
    double pm = 180.0 + arg;  // in (0, 360]
    if (pm > 180.0) pm -= 360.0;
    const double delay = (pm >= 0.0 ? pm : pm + 360.0) * kPi / 180.0 / w;
    r.gain_crossovers.push_back({w, pm, std::isfinite(delay) ? std::optional<double>(delay) : std::nullopt});
  }

  const auto phase_at = [](double w, cd l) -> std::optional<PhaseCrossover> {
    const double gm = 1.0 / std::abs(l);
    // |L| = 0 or beyond the doubles (hypot overflows): no margin to report.
    if (!std::isfinite(gm) || !(gm > 0.0) || !std::isfinite(std::log10(gm))) return std::nullopt;
    return PhaseCrossover{w, gm, 20.0 * std::log10(gm)};
  };
  const auto add_phase = [&](double w, cd l) {
    if (!r.phase_crossovers.empty() && w - r.phase_crossovers.back().frequency <= 1e-9 * w) return;
    if (const std::optional<PhaseCrossover> p = phase_at(w, l)) r.phase_crossovers.push_back(*p);
  };
  // A sign change of Im L, found on L: polished on the refined response.
  const auto add_polished_phase = [&](double w, cd l) {
    if (const std::optional<RefinedLoop::Crossing> c = refined.polish(w, RefinedLoop::Root::phase)) {
      add_phase(c->w, c->l);
    } else {
      add_phase(w, l);
    }
  };
  std::vector<double> wk;
  std::vector<cd> lk;
  wk.reserve(grid_w.size() + 16);
  lk.reserve(grid_w.size() + 16);
  if (const std::optional<cd> l0 = L(0.0); l0 && l0->real() < 0.0) add_phase(0.0, refined.value(0.0).value_or(*l0));  // empty: a pole at s = 0 (z = 1)
  // Whether the phase turns by more than 20 degrees from a to b: cos(angle) < cos(20 deg), on
  // b conj(a) scaled by the sum of its parts' moduli (no overflow, no atan2).
  const double cos_max_turn = std::cos(20.0 * kPi / 180.0);
  const auto turns = [&](cd a, cd b) {
    cd x = mul(b, std::conj(a));
    const double s1 = abs1(x);
    if (!(s1 > 0.0) || !std::isfinite(s1)) return std::abs(std::arg(b * std::conj(a))) > 20.0 * kPi / 180.0;
    x /= s1;
    return x.real() < 0.0 || x.real() * x.real() < cos_max_turn * cos_max_turn * std::norm(x);
  };
  const auto fill = [&](const auto& self, double wa, cd la, double wb, cd lb, int depth) -> void {
    if (depth < 12 && turns(la, lb) && wb > wa * (1 + 1e-9)) {
      const double wm = std::sqrt(wa) * std::sqrt(wb);
      if (const std::optional<cd> lm = L(wm)) {
        self(self, wa, la, wm, *lm, depth + 1);
        wk.push_back(wm);
        lk.push_back(*lm);
        self(self, wm, *lm, wb, lb, depth + 1);
      }
    }
  };
  for (std::size_t k = 0; k < grid_w.size(); ++k) {
    const cd l = grid_l[k];
    if (std::isnan(l.real())) continue;
    if (!wk.empty()) fill(fill, wk.back(), lk.back(), grid_w[k], l, 0);
    lk.push_back(l);
    wk.push_back(grid_w[k]);
  }
  const auto im_of = [&](double w) {
    const std::optional<cd> l = L(w);
    return l ? l->imag() : std::numeric_limits<double>::quiet_NaN();
  };
  // A point is on the real axis when Im L is rounding noise beside |L|. Between two points off
  // the axis, a sign change of Im L is a crossing, refined by bisection on L itself. A run of
  // points on the negative real axis (a loop whose phase stays at -180 over a band) is one
  // crossover: at a gain crossover inside the band if there is one, else where |L| is nearest 1.
  const auto on_axis = [](cd l) {
    // |Im L| <= 1e-9 |L|, without the hypot: |L| is in [max, sqrt 2 max] of the parts' moduli.
    const double re = std::abs(l.real()), im = std::abs(l.imag());
    return im <= 1e-9 * re || (im <= 1e-9 * std::abs(l));
  };
  for (std::size_t k = 0; k < wk.size();) {
    if (on_axis(lk[k])) {
      std::size_t e = k;
      while (e + 1 < wk.size() && on_axis(lk[e + 1]) && (lk[e + 1].real() < 0.0) == (lk[k].real() < 0.0)) ++e;
      if (lk[k].real() < 0.0) {
        std::size_t best = k;
        // |log |L|| is smallest where max(|L|, 1/|L|) is.
        const auto off_one = [](cd l) {
          const double a = std::abs(l);
          return std::max(a, 1.0 / a);
        };
        for (std::size_t i = k; i <= e; ++i) {
          if (off_one(lk[i]) < off_one(lk[best])) best = i;
        }
        double w = wk[best];
        cd l = lk[best];
        for (const GainCrossover& g : r.gain_crossovers) {
          if (g.frequency >= wk[k] && g.frequency <= wk[e]) w = g.frequency;
        }
        // A point alone on the axis is within 1e-9 of a crossing (a loop in a time unit of 1e150
        // put a grid point 4.6e-14 from w_180 and its gain margin 2e-13 off): polished as one,
        // where the root stays between its neighbours.
        const std::optional<RefinedLoop::Crossing> c =
            k == e && w == wk[k] ? refined.polish(w, RefinedLoop::Root::phase) : std::nullopt;
        if (c && (k == 0 || c->w > wk[k - 1]) && (k + 1 == wk.size() || c->w < wk[k + 1])) {
          w = c->w, l = c->l;
        } else if (const std::optional<cd> lw = refined.value(w)) {
          l = *lw;
        } else if (w != wk[best]) {
          if (const std::optional<cd> lf = L(w)) l = *lf;
        }
        add_phase(w, l);
      }
      k = e + 1;
      continue;
    }
    if (k + 1 < wk.size() && !on_axis(lk[k + 1]) && (lk[k].imag() < 0.0) != (lk[k + 1].imag() < 0.0)) {
      const double w = bisect(im_of, wk[k], wk[k + 1], lk[k].imag(), lk[k + 1].imag());
      const std::optional<cd> l = L(w);
      if (l && l->real() < 0.0 && std::abs(l->imag()) <= 1e-6 * std::abs(*l)) add_polished_phase(w, *l);
    }
    ++k;
  }
  if (loop.is_discrete() && !wk.empty() && wk.back() == nyquist(loop) && lk.back().real() < 0.0) {
    add_phase(wk.back(), refined.value(wk.back()).value_or(lk.back()));
  }
  // The crossings the grid cannot see: Im L turning twice between two of its points (a lightly
  // damped pair of poles beside a pair of zeros). Each zero of F (phase_crossing_candidates) that
  // no crossover found so far is at is refined on L where Im L changes sign around it.
  const std::vector<PhaseCrossover> on_grid = r.phase_crossovers;
  std::vector<PhaseCrossover> found;
  for (const double c : phase_crossing_candidates(image)) {
    const bool known = std::any_of(on_grid.begin(), on_grid.end(),
                                   [&](const PhaseCrossover& p) { return std::abs(p.frequency - c) <= 1e-6 * c; });
    if (known) continue;
    // A crossing of the positive real axis (Im L = 0 there too) is not a phase crossover.
    if (const std::optional<cd> lc = L(c); !lc || lc->real() > 1e-3 * std::abs(*lc)) continue;
    for (const double d : {1e-10, 1e-8, 1e-6, 1e-4}) {
      const double a = c * (1 - d), b = c * (1 + d);
      const std::optional<cd> la = L(a), lb = L(b);
      if (!la || !lb) break;  // at a pole
      // Both ends clearly off the axis (not rounding noise, as inside a band where L stays real).
      if (on_axis(*la) || on_axis(*lb) || (la->imag() < 0.0) == (lb->imag() < 0.0)) continue;
      const double w = bisect(im_of, a, b, la->imag(), lb->imag());
      const std::optional<cd> l = L(w);
      if (l && l->real() < 0.0 && std::abs(l->imag()) <= 1e-6 * std::abs(*l)) {
        const std::optional<RefinedLoop::Crossing> x = refined.polish(w, RefinedLoop::Root::phase);
        if (const std::optional<PhaseCrossover> p = x ? phase_at(x->w, x->l) : phase_at(w, *l)) found.push_back(*p);
      }
      break;
    }
  }
  if (!found.empty()) {
    found.insert(found.end(), on_grid.begin(), on_grid.end());
    std::sort(found.begin(), found.end(), [](const PhaseCrossover& x, const PhaseCrossover& y) { return x.frequency < y.frequency; });
    r.phase_crossovers.clear();
    for (const PhaseCrossover& p : found) {
      if (r.phase_crossovers.empty() || p.frequency - r.phase_crossovers.back().frequency > 1e-9 * p.frequency) {
        r.phase_crossovers.push_back(p);
      }
    }
  }

  // Each phase crossover is checked on a second evaluation of L, through the dual realisation
  // (A', C', B', D: the same transfer function, rounded differently). Where L is evaluated only to
  // rounding noise (|L| of 1e-23 at high frequency from a cascade realisation, where C (sI - A)^-1 B
  // cancels), the noise's sign changes of Im L were taken for crossings: Scilab's bug_9285 loop,
  // (s - 859.64) / (s^2 (s + 1.36) (s + 4)^2 ((s + 7.07)^2 + 7.07^2)) in a cascade realisation,
  // listed 26 crossovers where the one at 3.474 rad/s is the only one (the phase at 8620 rad/s is
  // -174 degrees).
  if (!r.phase_crossovers.empty() && loop.nx() > 0) {
    const FrequencyEvaluator dual(StateSpace(loop.A().transpose(), loop.C().transpose(), loop.B().transpose(), loop.D(), loop.sample_time()));
    Eigen::MatrixXcd G, work;
    std::vector<PhaseCrossover> kept;
    for (const PhaseCrossover& p : r.phase_crossovers) {
      const std::optional<cd> l = L(p.frequency);
      if (!l || !dual.try_evaluate(p.frequency, G, work)) {
        kept.push_back(p);  // at a pole of either: left as found
        continue;
      }
      const cd ld = G(0, 0);
      if (std::abs(ld - *l) <= 1e-6 * std::abs(*l) && ld.real() < 0.0) kept.push_back(p);
    }
    r.phase_crossovers = std::move(kept);
  }
  for (const PhaseCrossover& p : r.phase_crossovers) {
    if (!r.gain_margin || std::abs(p.gain_margin_db) < std::abs(r.gain_margin->gain_margin_db)) r.gain_margin = p;
  }
  for (const GainCrossover& g : r.gain_crossovers) {
    if (!r.phase_margin || std::abs(g.phase_margin_deg) < std::abs(r.phase_margin->phase_margin_deg)) r.phase_margin = g;
    if (g.delay_margin && (!r.delay_margin || *g.delay_margin < *r.delay_margin->delay_margin)) r.delay_margin = g;
  }
  return r;
}

}  // namespace

LoopMargins margins(const StateSpace& loop) {
  require_siso(loop, "margins");
  const StateSpace S = closed_loop_sensitivity(loop);
  const BalancedSystem balanced = balance(loop);
  const FrequencyEvaluator ev(loop, balanced);
  Eigen::MatrixXcd G, work;
  const LoopResponse L = [&](double w) -> std::optional<cd> {
    if (ev.try_evaluate(w, G, work)) return G(0, 0);
    return std::nullopt;
  };
  // 10 points a decade over two decades beyond the poles and zeros, and the resonances.
  const std::vector<double> grid = make_grid(loop, balanced, 2, 10.0, 2.0);
  Eigen::MatrixXcd on_grid;  // NaN at a pole
  ev.try_evaluate_many(grid, on_grid);
  const std::vector<cd> values(on_grid.data(), on_grid.data() + on_grid.size());
  return margins_from(loop, closed_loop_stable(S), L, grid, values, &balanced);
}

BodeDiagram bode(const StateSpace& sys, int points) {
  BodeDiagram d;
  if (points < 2) throw std::invalid_argument("bode: points = " + std::to_string(points) + " must be >= 2");
  const BalancedSystem balanced = balance(sys);
  const std::vector<double> w = make_grid(sys, balanced, points, 0.0, 1.0);
  const FrequencyEvaluator ev(sys, balanced);
  d.response = response_on(ev, sys, w);
  // margins' grid: the Bode grid (at least as dense, over the same poles and zeros) and one more
  // decade on each side at 10 points a decade, so that it covers margins()'s two decades.
  std::vector<double> grid;
  const double a = std::log10(w.front()), b = std::log10(w.back());
  for (int k = 10; k >= 1; --k) grid.push_back(std::pow(10.0, a - 0.1 * k));
  const std::size_t first = grid.size();
  grid.insert(grid.end(), w.begin(), w.end());
  const bool to_nyquist = sys.is_discrete() && w.back() >= nyquist(sys);
  if (!to_nyquist) {
    for (int k = 1; k <= 10; ++k) grid.push_back(std::pow(10.0, b + 0.1 * k));
  }
  std::vector<double> extension;  // the grid's points outside the Bode grid, in order
  for (std::size_t k = 0; k < grid.size(); ++k) {
    if (k < first || k >= first + w.size()) extension.push_back(grid[k]);
  }
  Eigen::MatrixXcd outside;  // G there, NaN at a pole
  ev.try_evaluate_many(extension, outside);
  Eigen::MatrixXcd G, work;
  // Channels output-major, as transfer_functions.
  for (Eigen::Index i = 0; i < sys.ny(); ++i) {
    for (Eigen::Index j = 0; j < sys.nu(); ++j) {
      const StateSpace loop = sys.channel(i, j);
      std::optional<StateSpace> S;
      try {
        S.emplace(closed_loop_sensitivity(loop));
      } catch (const std::domain_error&) {
        d.margins.emplace_back();  // 1 + D = 0: not a well-posed loop
        continue;
      }
      const LoopResponse L = [&](double x) -> std::optional<cd> {
        if (ev.try_evaluate(x, G, work)) return G(i, j);
        return std::nullopt;
      };
      std::vector<cd> values;
      values.reserve(grid.size());
      const Eigen::Index row = i + sys.ny() * j;
      Eigen::Index o = 0;
      for (std::size_t k = 0; k < grid.size(); ++k) {
        const bool inside = k >= first && k < first + w.size();
        values.push_back(inside ? d.response.values(row, static_cast<Eigen::Index>(k - first)) : outside(row, o++));
      }
      d.margins.emplace_back(margins_from(loop, closed_loop_stable(*S), L, grid, values, &balanced, i, j));
    }
  }
  return d;
}

std::optional<double> bandwidth(const StateSpace& sys, double dbdrop) {
  require_siso(sys, "bandwidth");
  if (!(dbdrop < 0.0) || !std::isfinite(dbdrop)) {
    throw std::invalid_argument("bandwidth: dbdrop = " + format_double(dbdrop) + " dB must be finite and < 0");
  }
  const FrequencyEvaluator ev(sys);
  double g0 = 0.0;
  try {
    g0 = std::abs(ev(0.0)(0, 0));
  } catch (const std::domain_error&) {
    throw std::domain_error("bandwidth: the model has a pole at " + std::string(sys.is_discrete() ? "z = 1" : "s = 0") +
                            ", its DC gain is infinite");
  }
  if (!(g0 > 0.0)) throw std::domain_error("bandwidth: the DC gain is 0");
  const double level = g0 * std::pow(10.0, dbdrop / 20.0);
  if (!(level > 0.0)) {
    throw std::domain_error("bandwidth: " + format_double(dbdrop) + " dB below the DC gain " + format_double(g0) + " is below the range of doubles");
  }
  const std::vector<double> w = gain_crossings(sys, level);
  for (const double x : w) {
    if (x > 0.0) return x;
  }
  return std::nullopt;
}

PeakGain sensitivity_peak(const StateSpace& loop, double rtol) {
  require_siso(loop, "sensitivity_peak");
  const StateSpace S = closed_loop_sensitivity(loop);
  if (!closed_loop_stable(S)) {
    throw ControlError(ControlFailure::not_stable, "sensitivity_peak: the closed loop is not stable, Ms is infinite");
  }
  return hinf_norm(S, rtol);
}

}  // namespace plantkit
