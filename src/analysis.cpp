#include "plantkit/analysis.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>

#include "eigen_clusters.hpp"
#include "plantkit/format.hpp"
#include "plantkit/transfer_function.hpp"

namespace plantkit {
namespace {

void require_square_finite(const Eigen::Ref<const Eigen::MatrixXd>& A, const char* who) {
  if (A.rows() != A.cols()) {
    throw std::invalid_argument(std::string(who) + ": A must be square, got " +
                                std::to_string(A.rows()) + "x" + std::to_string(A.cols()));
  }
  if (!A.allFinite()) throw std::invalid_argument(std::string(who) + ": A has a non-finite entry");
}

// Six significant digits: these numbers go into sentences, not into results.
std::string short_number(double v) {
  std::ostringstream os;
  os.precision(6);
  os << (v == 0.0 ? 0.0 : v);
  return os.str();
}

std::string format_complex(std::complex<double> z) {
  if (z.imag() == 0.0) return short_number(z.real());
  return short_number(z.real()) + (z.imag() < 0 ? " - " : " + ") + short_number(std::abs(z.imag())) + "i";
}

}  // namespace

Eigen::VectorXcd eigenvalues(const Eigen::Ref<const Eigen::MatrixXd>& A) {
  require_square_finite(A, "eigenvalues");
  if (A.rows() == 0) return {};
  Eigen::EigenSolver<Eigen::MatrixXd> es(A, /*computeEigenvectors=*/false);
  if (es.info() != Eigen::Success) {
    throw std::runtime_error("eigenvalues: the QR iteration did not converge");
  }
  Eigen::VectorXcd ev = es.eigenvalues();
  detail::sort_roots(ev);
  return ev;
}

Eigen::VectorXd characteristic_polynomial(const Eigen::Ref<const Eigen::MatrixXd>& A) {
  return poly_from_roots(eigenvalues(A));
}

std::string_view to_string(Stability s) {
  switch (s) {
    case Stability::asymptotically_stable: return "asymptotically_stable";
    case Stability::marginally_stable: return "marginally_stable";
    case Stability::unstable: return "unstable";
  }
  return "unknown";
}

StabilityReport stability(const Eigen::Ref<const Eigen::MatrixXd>& A, const StabilityOptions& opt) {
  if (!(opt.tolerance > 0.0) || !std::isfinite(opt.tolerance)) {
    throw std::invalid_argument("stability: tolerance must be finite and > 0, got " +
                                format_double(opt.tolerance));
  }
  StabilityReport rep;
  rep.eigenvalues = eigenvalues(A);
  const Eigen::Index n = A.rows();
  rep.tolerance = opt.tolerance * std::max(1.0, A.norm());
  const double tol = rep.tolerance;

  std::vector<std::complex<double>> axis;
  for (const auto& ev : rep.eigenvalues) {
    if (ev.real() > tol) rep.right_half_plane.push_back(ev);
    else if (ev.real() >= -tol) axis.push_back(ev);
  }
  for (const auto& c : detail::cluster_eigenvalues(axis, tol)) {
    const std::complex<double> lambda(0.0, c.mean.imag());  // on the axis, to the tolerance
    const Eigen::MatrixXcd shifted =
        A.cast<std::complex<double>>() - lambda * Eigen::MatrixXcd::Identity(n, n);
    Eigen::JacobiSVD<Eigen::MatrixXcd> svd(shifted);
    const auto rank = (svd.singularValues().array() > tol).count();
    rep.imaginary_axis.push_back({lambda, c.count, static_cast<int>(n - rank)});
  }

  const std::string bound = short_number(tol);
  std::vector<std::string> why;
  if (!rep.right_half_plane.empty()) {
    why.push_back("eigenvalue " + format_complex(rep.right_half_plane.front()) +
                  " has positive real part (> " + bound + ")");
  }
  for (const auto& c : rep.imaginary_axis) {
    if (!c.semisimple()) {
      why.push_back("eigenvalue " + format_complex(c.value) +
                    " on the imaginary axis has algebraic multiplicity " +
                    std::to_string(c.algebraic) + " but geometric multiplicity " +
                    std::to_string(c.geometric) + " (a Jordan block: solutions grow polynomially in t)");
    }
  }
  if (!why.empty()) {
    rep.verdict = Stability::unstable;
    for (const auto& w : why) {
      if (!rep.reason.empty()) rep.reason += "; ";
      rep.reason += w;
    }
    return rep;
  }
  if (!rep.imaginary_axis.empty()) {
    std::string values;
    for (const auto& c : rep.imaginary_axis) {
      if (!values.empty()) values += ", ";
      values += format_complex(c.value);
    }
    rep.verdict = Stability::marginally_stable;
    rep.reason = "no eigenvalue in the right half-plane; those on the imaginary axis (" + values +
                 ", |Re| <= " + bound + ") are semisimple";
    return rep;
  }
  rep.verdict = Stability::asymptotically_stable;
  rep.reason = "every eigenvalue has real part < -" + bound;
  return rep;
}

Analysis analyze(const StateSpace& sys, const AnalysisOptions& opt) {
  return {stability(sys.A(), opt.stability),
          controllability(sys, opt.structure),
          observability(sys, opt.structure),
          stabilizability(sys, opt.structure),
          detectability(sys, opt.structure),
          transfer_functions(sys, opt.structure)};
}

}  // namespace plantkit
