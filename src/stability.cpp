#include "plantkit/stability.hpp"

#include <cmath>
#include <algorithm>
#include <limits>
#include <initializer_list>
#include <optional>
#include <string>
#include <string_view>

#include "analysis_parts.hpp"
#include "bidiagonal_svd.hpp"
#include "numeric.hpp"
#include "plantkit/format.hpp"

namespace plantkit {
namespace {

using cd = std::complex<double>;

// Geometric multiplicity of the axis eigenvalue `c` (mean on the axis) of A.
int geometric_multiplicity(const BalancedMatrix& bal, const EigenvalueCluster& c, cd on_axis, const Tolerances& tol) {
  const Eigen::Index n = bal.matrix.rows();
  const cd lambda(detail::ldexp(on_axis.real(), -bal.exponent), detail::ldexp(on_axis.imag(), -bal.exponent));
  const double threshold = detail::ldexp(c.radius, -bal.exponent) +
                           tol.eigenvalue_margin * static_cast<double>(n) *
                               std::numeric_limits<double>::epsilon() * bal.matrix.norm();
  const auto zero = [&](const auto& sv) { return static_cast<int>((sv.array() <= threshold).count()); };
  // The singular values to absolute accuracy (bidiagonal_svd.hpp), all that a threshold of order
  // eps |A| asks. At a real eigenvalue (s = 0, z = 1) the shifted matrix is real, and the real SVD
  // gives the complex one's values (every imaginary part it would carry is zero) for less work.
  if (lambda.imag() == 0.0) {
    Eigen::MatrixXd shifted = bal.matrix;
    shifted.diagonal().array() -= lambda.real();
    return std::clamp(detail::with_singular_values_absolute(shifted, zero), 1, c.multiplicity);
  }
  const Eigen::MatrixXcd shifted = bal.matrix.cast<cd>() - lambda * Eigen::MatrixXcd::Identity(n, n);
  return std::clamp(detail::with_singular_values_absolute(shifted, zero), 1, c.multiplicity);
}

}  // namespace

std::string_view to_string(Stability s) {
  switch (s) {
    case Stability::asymptotically_stable: return "asymptotically_stable";
    case Stability::marginally_stable: return "marginally_stable";
    case Stability::unstable: return "unstable";
  }
  return "unknown";
}

namespace {

StabilityReport judge(const Eigen::Ref<const Eigen::MatrixXd>& A, const Tolerances& tol, bool discrete) {
  return detail::stability_of(A, spectrum(A, tol), tol, discrete);
}

}  // namespace

// The verdict about the imaginary axis (continuous time) or the unit circle (discrete time).
StabilityReport detail::stability_of(const Eigen::Ref<const Eigen::MatrixXd>& A, const Spectrum& sp, const Tolerances& tol,
                                     bool discrete) {
  StabilityReport rep;
  rep.discrete = discrete;
  rep.eigenvalues = sp.values;
  rep.uncertainty = sp.uncertainty;
  std::optional<BalancedMatrix> bal;
  for (const EigenvalueCluster& c : sp.clusters) {
    // The signed distance from the boundary, positive on the unstable side.
    const double out = discrete ? std::abs(c.value) - 1.0 : c.value.real();
    if (out > c.uncertainty) {
      rep.right_half_plane.push_back(c.value);
    } else if (out >= -c.uncertainty) {
      if (!bal) {
        // dgebal alone can leave a coupling as small as the units made it, when the row and column
        // it is in have no other entries to balance it against (a Jordan block at 0 whose states
        // are scaled by 2^30 reads as semisimple): it starts from Curtis and Reid's scaling,
        // which does not depend on the units.
        Eigen::MatrixXd start = A;
        detail::curtis_reid(start);
        bal = plantkit::balance_matrix(start);
      }
      const cd on_boundary = discrete ? (c.value == cd(0.0, 0.0) ? cd(1.0, 0.0) : c.value / std::abs(c.value))
                                      : cd(0.0, c.value.imag());
      rep.imaginary_axis.push_back({on_boundary, c.multiplicity, geometric_multiplicity(*bal, c, on_boundary, tol), c.uncertainty});
    }
  }

  // The reason, written into one buffer: the clauses of an unstable verdict, or the list of the
  // semisimple eigenvalues on the boundary.
  const std::string_view boundary = discrete ? "on the unit circle" : "on the imaginary axis";
  std::string& why = rep.reason;
  why.reserve(160);
  const auto clause = [&why](std::initializer_list<std::string_view> parts) {
    if (!why.empty()) why += "; ";
    for (std::string_view p : parts) why += p;
  };
  if (!rep.right_half_plane.empty()) {
    clause({"eigenvalue ", format_short(rep.right_half_plane.front()),
            discrete ? " lies outside the unit circle" : " has positive real part"});
  }
  for (const auto& c : rep.imaginary_axis) {
    if (!c.semisimple()) {
      clause({"eigenvalue ", format_short(c.value), " ", boundary, " has algebraic multiplicity ", std::to_string(c.algebraic),
              " but geometric multiplicity ", std::to_string(c.geometric),
              discrete ? " (a Jordan block: solutions grow polynomially in k)"
                       : " (a Jordan block: solutions grow polynomially in t)"});
    }
  }
  if (!why.empty()) {
    rep.verdict = Stability::unstable;
    return rep;
  }
  if (!rep.imaginary_axis.empty()) {
    why = discrete ? "no eigenvalue outside the unit circle" : "no eigenvalue in the right half-plane";
    why += "; those ";
    why += boundary;
    why += " (";
    for (std::size_t k = 0; k < rep.imaginary_axis.size(); ++k) {
      const AxisEigenvalue& c = rep.imaginary_axis[k];
      if (k > 0) why += ", ";
      why += format_short(c.value);
      if (c.algebraic > 1) {
        why += " (x";
        why += std::to_string(c.algebraic);
        why += ")";
      }
    }
    why += ", to within their uncertainty) are semisimple";
    rep.verdict = Stability::marginally_stable;
    return rep;
  }
  rep.verdict = Stability::asymptotically_stable;
  if (rep.eigenvalues.size() == 0) {
    rep.reason = "no states: nothing can grow";
    return rep;
  }
  rep.reason = discrete ? "every eigenvalue lies inside the unit circle, beyond its uncertainty"
                        : "every eigenvalue has negative real part, beyond its uncertainty";
  return rep;
}

Spectrum detail::scaled_spectrum(Spectrum sp, int e) {
  const auto scale = [e](cd z) { return cd(detail::ldexp(z.real(), e), detail::ldexp(z.imag(), e)); };
  for (auto& v : sp.values) v = scale(v);
  for (auto& u : sp.uncertainty) u = detail::ldexp(u, e);
  for (auto& c : sp.clusters) {
    c.value = scale(c.value);
    c.uncertainty = detail::ldexp(c.uncertainty, e);
    c.radius = detail::ldexp(c.radius, e);
  }
  return sp;
}

StabilityReport stability(const Eigen::Ref<const Eigen::MatrixXd>& A, const Tolerances& tol) { return judge(A, tol, false); }

StabilityReport discrete_stability(const Eigen::Ref<const Eigen::MatrixXd>& A, const Tolerances& tol) {
  return judge(A, tol, true);
}

StabilityReport stability(const StateSpace& sys, const Tolerances& tol) { return judge(sys.A(), tol, sys.is_discrete()); }

}  // namespace plantkit
