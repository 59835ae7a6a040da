#include "lapack.hpp"

#include <complex>
#include <stdexcept>
#include <string>

#define lapack_complex_float std::complex<float>
#define lapack_complex_double std::complex<double>
#include <lapacke.h>

namespace plantkit::detail {
namespace {

lapack_int to_int(Eigen::Index n) { return static_cast<lapack_int>(n); }

void check(lapack_int info, const char* routine) {
  if (info < 0) throw std::logic_error(std::string(routine) + ": argument " + std::to_string(-info) + " is invalid");
  if (info > 0) throw std::runtime_error(std::string(routine) + ": the QR iteration did not converge");
}

}  // namespace

Eigen::VectorXd lapack_balance(Eigen::MatrixXd& A) {
  const lapack_int n = to_int(A.rows());
  Eigen::VectorXd scale = Eigen::VectorXd::Ones(n);
  if (n == 0) return scale;
  lapack_int ilo = 0, ihi = 0;
  check(LAPACKE_dgebal(LAPACK_COL_MAJOR, 'S', n, A.data(), n, &ilo, &ihi, scale.data()), "dgebal");
  return scale;
}

LapackEigen lapack_eigen(Eigen::MatrixXd A) {
  const lapack_int n = to_int(A.rows());
  LapackEigen r;
  r.wr.resize(n);
  r.wi.resize(n);
  r.rconde.resize(n);
  if (n == 0) return r;
  Eigen::MatrixXd vl(n, n), vr(n, n);
  Eigen::VectorXd scale(n), rcondv(n);
  lapack_int ilo = 0, ihi = 0;
  check(LAPACKE_dgeevx(LAPACK_COL_MAJOR, 'N', 'V', 'V', 'E', n, A.data(), n, r.wr.data(), r.wi.data(), vl.data(), n,
                       vr.data(), n, &ilo, &ihi, scale.data(), &r.norm1, r.rconde.data(), rcondv.data()),
        "dgeevx");
  return r;
}

LapackSchur lapack_schur(Eigen::MatrixXd A) {
  const lapack_int n = to_int(A.rows());
  LapackSchur s;
  s.wr.resize(n);
  s.wi.resize(n);
  if (n > 0) {
    lapack_int sdim = 0;
    double vs = 0.0;
    check(LAPACKE_dgees(LAPACK_COL_MAJOR, 'N', 'N', nullptr, n, A.data(), n, &sdim, s.wr.data(), s.wi.data(), &vs, 1),
          "dgees");
  }
  s.T = std::move(A);
  return s;
}

double lapack_mean_rcond(LapackSchur schur, const std::vector<int>& select) {
  const lapack_int n = to_int(schur.T.rows());
  if (n == 0) return 1.0;
  std::vector<lapack_logical> sel(select.begin(), select.end());
  lapack_int m = 0;
  double s = 1.0, sep = 0.0, q = 0.0;
  // LAPACKE_dtrsen passes no IWORK for JOB = 'E', into which dtrsen writes: call the _work form.
  std::vector<double> work(static_cast<std::size_t>(n) * static_cast<std::size_t>(n) + 1);
  std::vector<lapack_int> iwork(static_cast<std::size_t>(n) * static_cast<std::size_t>(n) + 1);
  check(LAPACKE_dtrsen_work(LAPACK_COL_MAJOR, 'E', 'N', sel.data(), n, schur.T.data(), n, &q, 1, schur.wr.data(),
                            schur.wi.data(), &m, &s, &sep, work.data(), static_cast<lapack_int>(work.size()),
                            iwork.data(), static_cast<lapack_int>(iwork.size())),
        "dtrsen");
  return s;
}

}  // namespace plantkit::detail
