#include "plantkit/transfer_function.hpp"

#include <cmath>
#include <limits>
#include <optional>
#include <stdexcept>

#include "numeric.hpp"
#include "refined_response.hpp"
#include "plantkit/balance.hpp"
#include "plantkit/eigenvalues.hpp"
#include "plantkit/polynomial.hpp"
#include "analysis_parts.hpp"
#include "staircase.hpp"
#include "zeros.hpp"

namespace plantkit {

using Eigen::Index;
using Eigen::MatrixXd;
using cd = std::complex<double>;

namespace {

Eigen::VectorXcd concat(const Eigen::VectorXcd& a, const Eigen::VectorXcd& b) {
  Eigen::VectorXcd v(a.size() + b.size());
  v << a, b;
  sort_roots(v);
  return v;
}

// G(at) = gain * prod(at - z) / prod(at - p) with at = 0 (continuous) or 1 (discrete), the
// factors interleaved so that no partial product overflows early. A pole at s = 0 is exactly 0
// (the balanced eigenvalue problem keeps structural zeros); one at z = 1 is within rounding of it.
std::optional<double> dc_gain(double gain, const Eigen::VectorXcd& z, const Eigen::VectorXcd& p, bool discrete) {
  const cd at = discrete ? 1.0 : 0.0;
  for (const auto& pole : p)
    if (discrete ? std::abs(pole - at) <= 64.0 * std::numeric_limits<double>::epsilon() : pole == at) return std::nullopt;
  cd v = gain;
  for (Index k = 0; k < std::max(z.size(), p.size()); ++k) {
    if (k < z.size()) v *= at - z(k);
    if (k < p.size()) v /= at - p(k);
  }
  if (!std::isfinite(v.real())) throw std::overflow_error("transfer_function: the DC gain is outside the double range");
  return v.real();
}

}  // namespace

// The eigenvalues of the model's own A (spectrum(A).values, in its units), computed on first use
// and then kept: the poles of every channel that keeps all the states.
const Eigen::VectorXcd& detail::ModelPoles::get() {
  if (known) return *known;
  if (!computed) computed = eigenvalues(A);
  return *computed;
}

namespace {

// The channel (output, input) of the balanced model `b`, in the original units; `reach` is the
// controllable part of (A, b_input) and `model_poles` the eigenvalues of the unbalanced model's A.
// A channel that keeps every state has A's eigenvalues as its poles: those of the model's own A,
// so that each channel and the stability verdict report the same values.
TransferFunction channel_tf(const BalancedSystem& b, Index output, Index input, const detail::ControllablePart& reach,
                            detail::ModelPoles& model_poles, const Tolerances& tol) {
  const StateSpace& sys = b.system;
  const int e = b.scaling.frequency_exponent;
  // The channel's B, C and D; A is the model's own (no StateSpace of the channel: its copy of A
  // and its checks of entries that the balanced model has already passed).
  const detail::Minimal m =
      detail::minimal(reach, sys.A(), sys.B().col(input), sys.C().row(output), sys.D().block(output, input, 1, 1), tol);
  TransferFunction tf;
  tf.output = output;
  tf.input = input;
  tf.sample_time = sys.sample_time();
  tf.cancelled = detail::unscaled(concat(m.uncontrollable, m.unobservable), e, "transfer_function: a pole or zero");
  const detail::Reduced r = detail::reduce(m.A, m.B, m.C, m.D, tol, detail::rounding_floor(m.A, m.B, m.C, m.D));
  if (r.C.rows() == 0) {  // no transfer at all: every mode is cancelled
    tf.num = Eigen::VectorXd::Zero(1);
    tf.den = Eigen::VectorXd::Ones(1);
    tf.dc_gain = 0.0;
    if (m.A.rows() > 0) tf.cancelled = concat(tf.cancelled, detail::unscaled(eigenvalues(m.A), e, "transfer_function: a pole or zero"));
    return tf;
  }
  const Index n = m.A.rows(), nz = r.A.rows();
  tf.relative_degree = static_cast<int>(n - nz);
  if (n == sys.nx()) {
    tf.poles = model_poles.get();
  } else {
    // The poles of a smaller channel are eigenvalues of the model's A too, and each is reported
    // as the one it matches to the staircases' rounding floor: their rotations do not keep an
    // exact eigenvalue (an integrator behind removed modes came out at -5e-29, with a DC gain of
    // 1e27), and the stability verdict reads the model's own values.
    tf.poles = detail::unscaled(eigenvalues(m.A), e, "transfer_function: a pole or zero");
    const Eigen::VectorXcd& own = model_poles.get();
    const double floor = detail::ldexp(m.noise, e);
    for (cd& p : tf.poles)
      if (const cd* q = detail::nearest(own, p); q && std::abs(*q - p) <= floor) p = *q;
  }
  tf.zeros = detail::unscaled(detail::reduced_zeros(r), e, "transfer_function: a pole or zero");
  // The balanced channel's gain k_b: G(s) = (ty / tu) G_b(s / 2^e), so k = k_b (ty / tu) 2^(e r).
  int ey = 0, eu = 0;
  std::frexp(b.scaling.output(output), &ey);
  std::frexp(b.scaling.input(input), &eu);
  // k_b is the channel's first Markov parameter that is not zero, c A^(r-1) b (r >= 1): in twice
  // the working precision from the balanced model's own entries it is exact where they are small
  // integers (the reduction's rotations left 3 as 2.9999999999999982), and it is kept where it
  // agrees with the reduction's to 1e-8 (a cancellation beyond 2^50 would not).
  double kb = r.gain * r.D(0, 0);
  if (tf.relative_degree > 0) {
    const double markov = detail::markov_parameter(sys.A(), sys.B().col(input), sys.C().row(output), tf.relative_degree);
    if (std::abs(markov - kb) <= 1e-8 * std::abs(kb)) kb = markov;
  }
  tf.gain = detail::ldexp(kb, e * tf.relative_degree + ey - eu);
  if (!std::isfinite(tf.gain)) throw std::overflow_error("transfer_function: the gain is outside the double range");
  tf.num = poly_from_roots(tf.zeros, tf.gain);
  tf.den = poly_from_roots(tf.poles);
  tf.dc_gain = dc_gain(tf.gain, tf.zeros, tf.poles, sys.is_discrete());
  tf.pole_info.reserve(static_cast<std::size_t>(tf.poles.size()));
  for (const auto& p : tf.poles) {
    if (sys.is_discrete() && p == cd(0.0, 0.0)) {
      tf.pole_info.push_back({p, std::nullopt, 1.0});
      continue;
    }
    const cd s = sys.is_discrete() ? std::log(p) / sys.sample_time() : p;
    const double wn = std::abs(s);
    tf.pole_info.push_back({p, wn, wn > 0 ? std::optional<double>(-s.real() / wn) : std::nullopt});
  }
  return tf;
}

}  // namespace

std::complex<double> TransferFunction::operator()(std::complex<double> s) const {
  return poly_eval(num, s) / poly_eval(den, s);
}

TransferFunction transfer_function(const StateSpace& sys, Index output, Index input, const Tolerances& tol) {
  validate(tol);
  (void)sys.channel(output, input);  // the range check, before any work
  const BalancedSystem b = balance(sys);
  const MatrixXd bj = b.system.B().col(input);
  detail::ModelPoles poles{sys.A(), nullptr, {}};
  return channel_tf(b, output, input, detail::controllable_part(b.system.A(), bj, tol), poles, tol);
}

std::vector<TransferFunction> detail::transfer_functions(const BalancedSystem& b, ModelPoles& model_poles,
                                                         const Tolerances& tol, const ControllablePart* controllable) {
  const Index ny = b.system.ny(), nu = b.system.nu();
  std::vector<TransferFunction> out(static_cast<std::size_t>(ny * nu));
  if (ny == 0) return out;
  for (Index j = 0; j < nu; ++j) {
    std::optional<ControllablePart> own;
    if (!controllable || nu != 1) {
      const MatrixXd bj = b.system.B().col(j);
      own = controllable_part(b.system.A(), bj, tol);
    }
    const ControllablePart& reach = own ? *own : *controllable;
    for (Index i = 0; i < ny; ++i) out[static_cast<std::size_t>(i * nu + j)] = channel_tf(b, i, j, reach, model_poles, tol);
  }
  return out;
}

std::vector<TransferFunction> transfer_functions(const StateSpace& sys, const Tolerances& tol) {
  validate(tol);
  detail::ModelPoles poles{sys.A(), nullptr, {}};
  return detail::transfer_functions(balance(sys), poles, tol);
}

}  // namespace plantkit
