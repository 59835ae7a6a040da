#pragma once
// Grouping numerically equal eigenvalues. Internal to src/.

#include <algorithm>
#include <complex>
#include <vector>

#include <Eigen/Core>

namespace plantkit::detail {

struct EigenCluster {
  std::complex<double> mean;  // the eigenvalue, as the mean of its computed copies
  int count;                  // algebraic multiplicity
};

// Eigenvalues within `tol` (absolute) of a cluster's first member join it. Rounding splits an
// eigenvalue of a k x k Jordan block into k copies about eps^(1/k) |A| apart whose mean is
// accurate to eps |A|: the mean is what the rank tests use.
inline std::vector<EigenCluster> cluster_eigenvalues(const std::vector<std::complex<double>>& ev, double tol) {
  std::vector<EigenCluster> out;
  std::vector<bool> used(ev.size(), false);
  for (std::size_t i = 0; i < ev.size(); ++i) {
    if (used[i]) continue;
    std::complex<double> sum = 0.0;
    int count = 0;
    for (std::size_t j = i; j < ev.size(); ++j) {
      if (!used[j] && std::abs(ev[j] - ev[i]) <= tol) {
        used[j] = true;
        sum += ev[j];
        ++count;
      }
    }
    out.push_back({sum / static_cast<double>(count), count});
  }
  return out;
}

inline std::vector<std::complex<double>> to_vector(const Eigen::VectorXcd& v) {
  return {v.data(), v.data() + v.size()};
}

}  // namespace plantkit::detail

namespace plantkit::detail {

// The order plantkit lists roots in: decreasing real part, then increasing imaginary part.
inline void sort_roots(Eigen::VectorXcd& v) {
  std::sort(v.data(), v.data() + v.size(), [](std::complex<double> a, std::complex<double> b) {
    return a.real() != b.real() ? a.real() > b.real() : a.imag() < b.imag();
  });
}

// Parts below tol (absolute) are rounding residue of an exact 0: set them to 0.
inline void snap_small(Eigen::VectorXcd& v, double tol) {
  for (auto& z : v) {
    z = {std::abs(z.real()) <= tol ? 0.0 : z.real(), std::abs(z.imag()) <= tol ? 0.0 : z.imag()};
  }
}

}  // namespace plantkit::detail
