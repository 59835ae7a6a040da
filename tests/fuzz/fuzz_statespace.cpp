// The analysis of arbitrary state-space systems: any shape up to 8 states, 3 inputs and 3
// outputs, any entries (zeros, extreme magnitudes, Inf, NaN). Oracle: finite results,
// documented exceptions only.

#include <cstddef>
#include <cstdint>

#include "fuzz_common.hpp"
#include "plantkit/zeros.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  fuzz::Reader in(data, size);
  const int n = in.integer(1, 8), m = in.integer(1, 3), p = in.integer(1, 3);
  const int density = in.integer(1, 4);  // about density / 4 of the entries are non-zero
  const auto fill = [&](Eigen::MatrixXd& M) {
    for (Eigen::Index j = 0; j < M.cols(); ++j)
      for (Eigen::Index i = 0; i < M.rows(); ++i) M(i, j) = in.integer(1, 4) <= density ? in.number() : 0.0;
  };
  Eigen::MatrixXd A(n, n), B(n, m), C(p, n), D(p, m);
  fill(A);
  fill(B);
  fill(C);
  if (in.byte() % 2) fill(D); else D.setZero();
  fuzz::documented_errors_only([&] {
    const plantkit::StateSpace sys(A, B, C, D);
    fuzz::check(plantkit::analyze(sys));
    const auto z = plantkit::zeros(sys);
    fuzz::require_finite(z.invariant, "invariant zeros");
    fuzz::require_finite(z.transmission, "transmission zeros");
  });
  return 0;
}
