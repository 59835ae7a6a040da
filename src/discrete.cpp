#include "plantkit/discrete.hpp"

#include <cmath>
#include <complex>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>

#include <Eigen/LU>

#include "numeric.hpp"
#include "matrix_exponential.hpp"
#include "plantkit/balance.hpp"
#include "plantkit/eigenvalues.hpp"
#include "plantkit/format.hpp"
#include "plantkit/polynomial.hpp"
#include "plantkit/transfer_function.hpp"

namespace plantkit {

using Eigen::Index;
using Eigen::MatrixXd;
using cd = std::complex<double>;

namespace {

struct Matrices {
  MatrixXd A, B, C, D;
};

MatrixXd I(Index n) { return MatrixXd::Identity(n, n); }

// The LU of a matrix that must be invertible to working precision, or a domain_error saying why.
Eigen::PartialPivLU<MatrixXd> invertible(const MatrixXd& M, const std::string& what) {
  Eigen::PartialPivLU<MatrixXd> lu(M);
  if (M.rows() > 0 && !(lu.rcond() > 64.0 * static_cast<double>(M.rows()) * detail::eps)) throw std::domain_error(what);
  return lu;
}

// exp(M) (matrix_exponential.hpp): refused when the sample time is so long against the model's
// time scales that the exponential is not representable.
MatrixXd expm(const MatrixXd& M) {
  return detail::expm(M, [] { return std::string("c2d: the sample time is far beyond the model's time scales"); });
}

// The bilinear step h: Ts, or 2 tan(w Ts / 2) / w pre-warped at w.
double bilinear_step(const char* fn, double Ts, double prewarp) {
  if (prewarp == 0.0) return Ts;
  if (!(prewarp > 0.0) || !std::isfinite(prewarp) || !(prewarp * Ts < std::numbers::pi)) {
    throw std::invalid_argument(std::string(fn) + ": the pre-warp frequency " + format_short(prewarp) +
                                " rad/s must be > 0 and below the Nyquist frequency pi / Ts = " +
                                format_short(std::numbers::pi / Ts) + " rad/s");
  }
  return 2.0 * std::tan(0.5 * prewarp * Ts) / prewarp;
}

// c2d of the balanced model (A, B, C, D) at its sample time h.
Matrices c2d_balanced(const Matrices& s, double h, Discretization method, double prewarp) {
  const Index n = s.A.rows(), m = s.B.cols();
  switch (method) {
    case Discretization::zoh: {
      MatrixXd M = MatrixXd::Zero(n + m, n + m);
      M.topLeftCorner(n, n) = s.A * h;
      M.topRightCorner(n, m) = s.B * h;
      const MatrixXd E = expm(M);
      return {E.topLeftCorner(n, n), E.topRightCorner(n, m), s.C, s.D};
    }
    case Discretization::foh: {
      MatrixXd M = MatrixXd::Zero(n + 2 * m, n + 2 * m);
      M.topLeftCorner(n, n) = s.A * h;
      M.block(0, n, n, m) = s.B * h;
      M.block(n, n + m, m, m) = I(m);
      const MatrixXd E = expm(M);
      const MatrixXd Phi = E.topLeftCorner(n, n), G1 = E.block(0, n, n, m), G2 = E.block(0, n + m, n, m);
      return {Phi, G1 - G2 + Phi * G2, s.C, s.D + s.C * G2};
    }
    case Discretization::tustin: {
      const double k = bilinear_step("c2d", h, prewarp);
      const auto lu = invertible(I(n) - 0.5 * k * s.A,
                                 "c2d: tustin needs I - A h/2 invertible, and A has an eigenvalue at 2/h = " +
                                     format_short(2.0 / k) + " (in balanced time units)");
      const MatrixXd Ad = lu.solve(I(n) + 0.5 * k * s.A);
      const MatrixXd Bd = lu.solve(s.B * k);
      const MatrixXd Cd = s.C * lu.inverse();
      return {Ad, Bd, Cd, s.D + 0.5 * s.C * Bd};
    }
    case Discretization::impulse: {
      const MatrixXd Ad = expm(s.A * h);
      return {Ad, Ad * s.B * h, s.C, s.C * s.B * h};
    }
    case Discretization::matched: break;  // on the transfer function, not here
  }
  throw std::logic_error("c2d: unreachable");
}

// The controllable canonical realisation of num(z) / den(z) (den monic, deg num <= deg den).
Matrices canonical(const Eigen::VectorXd& num, const Eigen::VectorXd& den) {
  const Index n = den.size() - 1;
  Eigen::VectorXd b = Eigen::VectorXd::Zero(n + 1);
  b.tail(num.size()) = num;
  Matrices r{MatrixXd::Zero(n, n), MatrixXd::Zero(n, 1), MatrixXd::Zero(1, n), MatrixXd::Constant(1, 1, b(0))};
  for (Index j = 0; j < n; ++j) {
    r.A(0, j) = -den(j + 1);
    r.C(0, j) = b(j + 1) - b(0) * den(j + 1);
  }
  for (Index i = 1; i < n; ++i) r.A(i, i - 1) = 1.0;
  if (n > 0) r.B(0, 0) = 1.0;
  return r;
}

StateSpace matched(const StateSpace& sys, double Ts) {
  if (sys.nu() != 1 || sys.ny() != 1) {
    throw std::invalid_argument("c2d: the matched method takes a single channel, and the model has " +
                                std::to_string(sys.ny()) + " outputs and " + std::to_string(sys.nu()) +
                                " inputs (take one with StateSpace::channel)");
  }
  // The balanced model's transfer function (G(s) = (Ty / Tu) G_b(s / 2^e)): in the model's own
  // time unit the coefficients can leave the doubles (a third-order lag in a time unit of 1e-200
  // has a gain of 1e-600, which underflowed to 0, and the matched model came out 0).
  const BalancedSystem bs = balance(sys);
  const TransferFunction g = transfer_function(bs.system, 0, 0);
  const double hb = Ts * detail::ldexp(1.0, bs.scaling.frequency_exponent);  // Ts in the balanced time unit
  if (g.is_zero()) return StateSpace(MatrixXd::Zero(0, 0), MatrixXd::Zero(0, 1), MatrixXd::Zero(1, 0), MatrixXd::Zero(1, 1), Ts);
  // z = exp(s Ts) for the poles and finite zeros; the zeros at infinity but one at z = -1 (one
  // sample of delay is kept, so that a strictly proper model stays strictly proper).
  const Index np = g.poles.size(), nzf = g.zeros.size();
  const Index extra = np > nzf ? np - nzf - 1 : 0;
  Eigen::VectorXcd zp(np), zz(nzf + extra);
  for (Index i = 0; i < np; ++i) zp(i) = std::exp(g.poles(i) * hb);
  for (Index i = 0; i < nzf; ++i) zz(i) = std::exp(g.zeros(i) * hb);
  for (Index i = 0; i < extra; ++i) zz(nzf + i) = -1.0;
  // The low-frequency gain: near s = 0, G(s) ~ k0 s^q with the factors at s = 0 taken out; the
  // discrete model near z = 1 behaves as k0 ((z - 1) / Ts)^q. Both products exclude the factors
  // at the origin (s = 0, z = 1 exactly, as exp maps them).
  cd k0 = g.gain, kd_factor = 1.0;
  int q = 0;
  for (Index i = 0; i < std::max(np, nzf); ++i) {
    if (i < nzf) {
      if (g.zeros(i) == cd(0.0, 0.0)) ++q;
      else k0 *= -g.zeros(i);
    }
    if (i < np) {
      if (g.poles(i) == cd(0.0, 0.0)) --q;
      else k0 /= -g.poles(i);
    }
  }
  for (Index i = 0; i < std::max(zz.size(), np); ++i) {
    if (i < zz.size() && !(i < nzf && g.zeros(i) == cd(0.0, 0.0))) kd_factor *= 1.0 - zz(i);
    if (i < np && g.poles(i) != cd(0.0, 0.0)) kd_factor /= 1.0 - zp(i);
  }
  const double gain = bs.scaling.output(0) / bs.scaling.input(0) * (k0 / (kd_factor * std::pow(hb, q))).real();
  if (!std::isfinite(gain) || gain == 0.0) {
    throw std::domain_error("c2d: the matched gain is not representable (a pole or zero maps onto z = 1)");
  }
  const Matrices r = canonical(poly_from_roots(zz, gain), poly_from_roots(zp));
  if (!r.A.allFinite() || !r.C.allFinite() || !r.D.allFinite()) throw std::domain_error("c2d: the matched model overflows");
  return StateSpace(r.A, r.B, r.C, r.D, Ts);
}

void require_sample_time(const char* fn, double Ts) {
  if (!(Ts > 0.0) || !std::isfinite(Ts)) {
    throw std::invalid_argument(std::string(fn) + ": the sample time " + format_short(Ts) + " is not a finite number > 0");
  }
}

// The model back in the original units from the balanced one (x = Tx x_b, u = Tu u_b, y = Ty y_b).
StateSpace unbalanced(const Matrices& r, const SystemScaling& sc, double Ts, const char* fn) {
  const Eigen::VectorXd &tx = sc.state, &tu = sc.input, &ty = sc.output;
  MatrixXd A = tx.asDiagonal() * r.A * tx.cwiseInverse().asDiagonal();
  MatrixXd B = tx.asDiagonal() * r.B * tu.cwiseInverse().asDiagonal();
  MatrixXd C = ty.asDiagonal() * r.C * tx.cwiseInverse().asDiagonal();
  MatrixXd D = ty.asDiagonal() * r.D * tu.cwiseInverse().asDiagonal();
  if (!A.allFinite() || !B.allFinite() || !C.allFinite() || !D.allFinite()) {
    throw std::domain_error(std::string(fn) + ": the result overflows the double range");
  }
  return StateSpace(std::move(A), std::move(B), std::move(C), std::move(D), Ts);
}

}  // namespace

std::string_view to_string(Discretization m) {
  switch (m) {
    case Discretization::zoh: return "zoh";
    case Discretization::foh: return "foh";
    case Discretization::tustin: return "tustin";
    case Discretization::matched: return "matched";
    case Discretization::impulse: return "impulse";
  }
  return "unknown";
}

Discretization discretization_from_string(std::string_view name) {
  for (Discretization m : {Discretization::zoh, Discretization::foh, Discretization::tustin, Discretization::matched,
                           Discretization::impulse}) {
    if (name == to_string(m)) return m;
  }
  throw std::invalid_argument("unknown discretisation method '" + std::string(name) +
                              "' (choose zoh, foh, tustin, matched or impulse)");
}

StateSpace c2d(const StateSpace& sys, double Ts, Discretization method, double prewarp) {
  require_sample_time("c2d", Ts);
  if (sys.is_discrete()) {
    throw std::invalid_argument("c2d: the model is already discrete (sample time " + format_short(sys.sample_time()) + " s)");
  }
  if (prewarp != 0.0 && method != Discretization::tustin) {
    throw std::invalid_argument("c2d: a pre-warp frequency is for the tustin method only, not " + std::string(to_string(method)));
  }
  if (method == Discretization::tustin) (void)bilinear_step("c2d", Ts, prewarp);  // checked in the given units
  if (method == Discretization::impulse && !sys.D().isZero(0.0)) {
    throw std::invalid_argument("c2d: the impulse method takes a strictly proper model (D = 0); this one has D != 0");
  }
  if (method == Discretization::matched) return matched(sys, Ts);
  // Balanced units and time unit (s = 2^e s_b): the sample time in the balanced time unit is
  // 2^e Ts and the pre-warp frequency 2^-e w; the discrete map does not depend on the unit.
  const BalancedSystem b = balance(sys);
  const int e = b.scaling.frequency_exponent;
  const double h = detail::ldexp(Ts, e);
  if (!std::isfinite(h) || h == 0.0) throw std::domain_error("c2d: the sample time is outside the model's time scale");
  const Matrices r = c2d_balanced({b.system.A(), b.system.B(), b.system.C(), b.system.D()}, h, method, detail::ldexp(prewarp, -e));
  return unbalanced(r, b.scaling, Ts, "c2d");
}

StateSpace d2c(const StateSpace& sys, Discretization method, double prewarp) {
  if (!sys.is_discrete()) throw std::invalid_argument("d2c: the model is continuous-time (it has no sample time)");
  if (method != Discretization::zoh && method != Discretization::foh && method != Discretization::tustin) {
    throw std::invalid_argument("d2c: the method " + std::string(to_string(method)) + " has no inverse here (use zoh, foh or tustin)");
  }
  if (prewarp != 0.0 && method != Discretization::tustin) {
    throw std::invalid_argument("d2c: a pre-warp frequency is for the tustin method only");
  }
  const double Ts = sys.sample_time();
  const BalancedSystem b = balance(sys);  // units only: a discrete model has no time unit to change
  const MatrixXd& Ad = b.system.A();
  const MatrixXd& Bd = b.system.B();
  const Index n = Ad.rows(), m = Bd.cols();
  Matrices r;
  if (method == Discretization::zoh || method == Discretization::foh) {
    if (n > 0) {
      const Spectrum sp = spectrum(Ad);
      for (Index i = 0; i < sp.values.size(); ++i) {
        const cd z = sp.values(i);
        const double u = sp.uncertainty(i);
        if (std::abs(z) <= u) {
          throw std::domain_error("d2c: A has the eigenvalue " + format_short(z) +
                                  " at 0: no continuous model samples to it (no matrix logarithm)");
        }
        if (z.real() < 0.0 && std::abs(z.imag()) <= u) {
          throw std::domain_error("d2c: A has the eigenvalue " + format_short(z) +
                                  " on the negative real axis: no real continuous model samples to it (no real matrix logarithm)");
        }
      }
      // A mode whose sample is 1e30 times smaller than the largest eigenvalue of A or the 1 of a held
      // input (the eigenvalues of [A B; 0 I]) has decayed by e^-69 in one step: the continuous model is then
      // determined by A's rounding more than by A (the logarithm's derivative at z is 1/z), and
      // an answer would be numbers without digits. Refused, as beyond the range it is checked in.
      const double big = std::max(sp.values.cwiseAbs().maxCoeff(), 1.0), small = sp.values.cwiseAbs().minCoeff();
      if (!(small * 1e30 >= big) || !(big <= 1e30)) {
        throw std::domain_error("d2c: A's eigenvalues go down to " + format_short(small) + " in magnitude, against " +
                                format_short(big) + " (the largest, or the 1 of a held input): too far apart for an accurate matrix logarithm");
      }
    }
    // zoh: the logarithm of [Ad Bd; 0 I]; foh: that of Ad alone, and B from Bd below.
    const Index k = method == Discretization::zoh ? m : 0;
    MatrixXd M = MatrixXd::Identity(n + k, n + k);
    M.topLeftCorner(n, n) = Ad;
    M.topRightCorner(n, k) = Bd.leftCols(k);
    // The logarithm takes square roots until M is near I: entries far outside the double range's
    // middle would overflow on the way (and the iteration would not end on what overflowed).
    const double norm = M.cwiseAbs().colwise().sum().maxCoeff();
    if (!(norm <= 1e100)) {
      throw std::domain_error("d2c: the model's entries (1-norm " + format_short(norm) +
                              " after balancing) are too large for the matrix logarithm");
    }
    const MatrixXd L = detail::logm(M, [] { return std::string("d2c: the matrix logarithm"); });
    if (method == Discretization::zoh) {
      r = {L.topLeftCorner(n, n) / Ts, L.topRightCorner(n, m) / Ts, b.system.C(), b.system.D()};
    } else {
      // c2d's foh: with [Phi G1 G2] the first block row of exp([A Ts, B Ts, 0; 0 0 I; 0 0 0]),
      // G1 = P1 B and G2 = P2 B are linear in B (P1, P2: the same exponential with B = I), so
      // Bd = (P1 - P2 + Ad P2) B and Dd = D + C P2 B. The matrix P1 - P2 + Ad P2 is
      // ((Ad - I) (A Ts)^-1)^2 Ts as a function of A Ts, invertible where the logarithm is principal
      // (|Im| < pi): its eigenvalues are ((e^x - 1) / x)^2 Ts.
      MatrixXd E = MatrixXd::Zero(3 * n, 3 * n);
      E.topLeftCorner(n, n) = L;
      E.block(0, n, n, n) = Ts * I(n);
      E.block(n, 2 * n, n, n) = I(n);
      const MatrixXd X = detail::expm(E, [] { return std::string("d2c: the foh hold map (an exponential of log(A)) is not representable"); });
      const MatrixXd P1 = X.block(0, n, n, n), P2 = X.block(0, 2 * n, n, n);
      const auto lu = invertible(P1 - P2 + Ad * P2, "d2c: foh needs the input's hold map invertible, and it is singular");
      const MatrixXd B = lu.solve(Bd);
      r = {L / Ts, B, b.system.C(), b.system.D() - b.system.C() * (P2 * B)};
    }
  } else {
    const double h = bilinear_step("d2c", Ts, prewarp);
    const auto lu = invertible(I(n) + Ad, "d2c: tustin needs I + A invertible, and A has an eigenvalue at z = -1");
    const MatrixXd Winv = lu.inverse();
    const MatrixXd C = 2.0 * b.system.C() * Winv;
    r = {(2.0 / h) * (I(n) - 2.0 * Winv), 2.0 * Winv * Bd / h, C, b.system.D() - 0.5 * C * Bd};
  }
  return unbalanced(r, b.scaling, 0.0, "d2c");
}

}  // namespace plantkit
