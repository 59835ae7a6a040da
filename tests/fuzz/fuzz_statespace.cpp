// The analysis of arbitrary state-space systems: any shape up to 8 states, 3 inputs and 3
// outputs, any entries (zeros, extreme magnitudes, Inf, NaN), and the control design on them (lqr,
// dlqr, place, lyap, dlyap), its discretisation (c2d by every method, the analysis of the discrete
// model, d2c back), the frequency domain (response on the automatic grid, the H-infinity and H2
// norms, the margins of the first channel, bode with every channel's margins) and the exact step response with its characteristics.
// Oracle: finite results, documented exceptions only; analyze without evidence says the same as
// with it.

#include <cstddef>
#include <complex>
#include <cstdint>
#include <vector>

#include "fuzz_common.hpp"
#include "plantkit/control_design.hpp"
#include "plantkit/discrete.hpp"
#include "plantkit/frequency.hpp"
#include "plantkit/time_response.hpp"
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
    const plantkit::Analysis full = plantkit::analyze(sys);
    fuzz::check(full);
    fuzz::check_same_without_evidence(sys, full);
    const auto z = plantkit::zeros(sys);
    fuzz::require_finite(z.invariant, "invariant zeros");
    fuzz::require_finite(z.transmission, "transmission zeros");
  });
  // Control design on the same system: Q = C'C + I (positive definite), R = I, real poles.
  const Eigen::MatrixXd Q = C.transpose() * C + Eigen::MatrixXd::Identity(n, n), R = Eigen::MatrixXd::Identity(m, m);
  fuzz::documented_errors_only([&] {
    const plantkit::LqrResult r = plantkit::lqr(plantkit::StateSpace(A, B, C, D), Q, R);
    fuzz::require_finite(r.K, "lqr K");
    fuzz::require_finite(r.S, "lqr S");
    fuzz::require_finite(r.closed_loop_eigenvalues, "lqr closed-loop eigenvalues");
  });
  fuzz::documented_errors_only([&] {
    const plantkit::LqrResult r = plantkit::dlqr(A, B, Q, R);
    fuzz::require_finite(r.K, "dlqr K");
  });
  fuzz::documented_errors_only([&] {
    std::vector<std::complex<double>> poles;
    for (int i = 0; i < n; ++i) poles.emplace_back(-1.0 - i, 0.0);
    const plantkit::PlacementResult r = plantkit::place(plantkit::StateSpace(A, B, C, D), poles);
    fuzz::require_finite(r.K, "place K");
    fuzz::require_finite(r.achieved, "placed poles");
  });
  fuzz::documented_errors_only([&] {
    fuzz::require_finite(plantkit::lyap(A, Eigen::MatrixXd::Identity(n, n)).X, "lyap X");
    fuzz::require_finite(plantkit::dlyap(A, Eigen::MatrixXd::Identity(n, n)).X, "dlyap X");
  });
  fuzz::documented_errors_only([&] {
    const auto method = static_cast<plantkit::Discretization>(in.byte() % 5);
    const plantkit::StateSpace d = plantkit::c2d(plantkit::StateSpace(A, B, C, D), 0.1, method);
    fuzz::check(plantkit::analyze(d));
    if (method == plantkit::Discretization::zoh || method == plantkit::Discretization::tustin) {
      const plantkit::StateSpace c = plantkit::d2c(d, method);
      fuzz::require_finite(c.A(), "d2c A");
      fuzz::require_finite(c.B(), "d2c B");
    }
  });
  fuzz::documented_errors_only([&] {
    const plantkit::StateSpace sys(A, B, C, D);
    const plantkit::FrequencyResponse r = plantkit::frequency_response(sys, plantkit::frequency_grid(sys, 20));
    fuzz::require_finite(r.values, "frequency response");
    fuzz::require_finite(r.phase_deg(0, 0), "phase");
  });
  fuzz::documented_errors_only([&] { fuzz::require_finite(plantkit::hinf_norm(plantkit::StateSpace(A, B, C, D)).gain, "hinf"); });
  fuzz::documented_errors_only([&] { fuzz::require_finite(plantkit::h2_norm(plantkit::StateSpace(A, B, C, D)), "h2"); });
  const auto check_margins = [](const plantkit::LoopMargins& mg) {
    for (const auto& g : mg.gain_crossovers) {
      for (const double v : {g.delay_margin.value_or(0.0), g.phase_margin_deg, g.frequency}) fuzz::require_finite(v, "gain crossover");
    }
    for (const auto& q : mg.phase_crossovers) {
      for (const double v : {q.gain_margin, q.gain_margin_db, q.frequency}) fuzz::require_finite(v, "phase crossover");
    }
  };
  fuzz::documented_errors_only([&] { check_margins(plantkit::margins(plantkit::StateSpace(A, B, C, D).channel(0, 0))); });
  fuzz::documented_errors_only([&] {
    const plantkit::BodeDiagram d = plantkit::bode(plantkit::StateSpace(A, B, C, D), 20);
    fuzz::require_finite(d.response.values, "bode response");
    for (const auto& m : d.margins)
      if (m) check_margins(*m);
  });
  fuzz::documented_errors_only([&] {
    const plantkit::StateSpace sys(A, B, C, D);
    const plantkit::TimeResponse s = plantkit::step_response(sys, plantkit::response_times(sys, 20));
    fuzz::require_finite(s.y[0], "step response");
    const plantkit::StepInfo i = plantkit::step_info(sys.channel(0, 0));
    for (const double v : {i.peak, i.peak_time, i.overshoot_percent, i.undershoot_percent, i.steady_state}) fuzz::require_finite(v, "step info");
  });
  return 0;
}
