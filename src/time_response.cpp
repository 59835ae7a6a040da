#include "plantkit/time_response.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>

#include "matrix_exponential.hpp"
#include "numeric.hpp"
#include "plantkit/balance.hpp"
#include "plantkit/eigenvalues.hpp"
#include "plantkit/format.hpp"
#include "plantkit/matrix_equations.hpp"
#include "plantkit/transfer_function.hpp"
#include "refined_response.hpp"

namespace plantkit {
namespace {

/// The sample index of each time of a discrete model (whole multiples of Ts, to 1e-9).
std::vector<long> sample_indices(const StateSpace& sys, const std::vector<double>& t, const char* who) {
  std::vector<long> k(t.size());
  for (std::size_t i = 0; i < t.size(); ++i) {
    const double q = t[i] / sys.sample_time();
    const double r = std::round(q);
    if (!(std::abs(q - r) <= 1e-9 * std::max(1.0, r)) || r > 1e9) {
      throw std::invalid_argument(std::string(who) + ": time " + std::to_string(i) + " = " + format_double(t[i]) +
                                  " is not a whole number of samples of Ts = " + format_double(sys.sample_time()) +
                                  " (at most 1e9)");
    }
    k[i] = static_cast<long>(r);
  }
  return k;
}

void check_times(const std::vector<double>& t, const char* who) {
  for (std::size_t i = 0; i < t.size(); ++i) {
    if (!std::isfinite(t[i]) || t[i] < 0.0 || (i > 0 && t[i] < t[i - 1])) {
      throw std::invalid_argument(std::string(who) + ": time " + std::to_string(i) + " = " + format_double(t[i]) +
                                  " must be finite, >= 0 and not before the one before it");
    }
  }
}

/// x(t_i) for x' = A x + B u with u constant per column (columns of X0 and U side by side), by
/// exp([A B; 0 0] h) over each interval (cached while h repeats, to the rounding of the times);
/// x(0) = X0. The exponential is taken in the balanced state units, x = Tx x_b (balance(): powers
/// of 2, exact), as c2d takes it: the scaling and squaring of a matrix whose entries are 10^10
/// apart (states in units 10^-5 .. 10^5) squares as often as its largest entry asks, and lost up
/// to 7 digits of the response.
/// `units`: balance(sys).scaling.state when the caller has it (step_info evaluates one time at a
/// time), else computed here.
std::vector<Eigen::MatrixXd> propagate(const StateSpace& sys, const std::vector<double>& t, const Eigen::MatrixXd& X0,
                                       const Eigen::MatrixXd& U, const Eigen::VectorXd* units = nullptr) {
  const Eigen::Index n = sys.nx(), m = sys.nu();
  std::vector<Eigen::MatrixXd> out;
  out.reserve(t.size());
  Eigen::MatrixXd X = X0;
  double now = 0.0, h_cached = -1.0;
  Eigen::MatrixXd Phi, Gamma, M;
  Eigen::VectorXd tx;
  for (const double ti : t) {
    const double h = ti - now;
    if (h > 0.0 && n > 0) {
      // Steps equal to the rounding of the times themselves (a grid t_k = k T / N) are the same
      // step: one exponential for the whole grid.
      if (!(std::abs(h - h_cached) <= 4.0 * std::numeric_limits<double>::epsilon() * ti)) {
        if (tx.size() == 0) {
          tx = units ? *units : balance(sys).scaling.state;
          M = Eigen::MatrixXd::Zero(n + m, n + m);
        }
        M.topLeftCorner(n, n) = tx.cwiseInverse().asDiagonal() * sys.A() * tx.asDiagonal() * h;
        M.topRightCorner(n, m) = tx.cwiseInverse().asDiagonal() * sys.B() * h;
        const Eigen::MatrixXd E = detail::expm(M, [&] {
          return "time response: the step from t = " + format_double(now) + " to " + format_double(ti) +
                 " is far beyond the model's time scales";
        });
        Phi = tx.asDiagonal() * E.topLeftCorner(n, n) * tx.cwiseInverse().asDiagonal();
        Gamma = tx.asDiagonal() * E.topRightCorner(n, m);
        h_cached = h;
      }
      X = Phi * X + Gamma * U;
    }
    now = ti;
    if (!X.allFinite()) {
      throw std::domain_error("time response: the state overflows by t = " + format_double(ti));
    }
    out.push_back(X);
  }
  return out;
}

/// x[k_i] of x[k+1] = A x[k] + B u[k] from x[0] = X0, with u[k] = U for every k or, with
/// `pulse`, at k = 0 only.
std::vector<Eigen::MatrixXd> recurse(const StateSpace& sys, const std::vector<long>& k, const Eigen::MatrixXd& X0,
                                     const Eigen::MatrixXd& U, bool pulse) {
  std::vector<Eigen::MatrixXd> out;
  out.reserve(k.size());
  Eigen::MatrixXd X = X0;
  long now = 0;
  for (const long ki : k) {
    for (; now < ki; ++now) {
      const bool input_on = !pulse || now == 0;
      X = sys.A() * X;
      if (input_on) X += sys.B() * U;
      if (!X.allFinite()) throw std::domain_error("time response: the state overflows by sample " + std::to_string(now + 1));
    }
    out.push_back(X);
  }
  return out;
}

TimeResponse assemble(const StateSpace& sys, const std::vector<double>& t, const std::vector<Eigen::MatrixXd>& X,
                      const Eigen::MatrixXd& Dterm, const std::vector<bool>& with_d) {
  // X[i] is nx x c: column j is input j's state at t[i].
  const Eigen::Index c = X.empty() ? Dterm.cols() : X.front().cols();
  TimeResponse r;
  r.t = t;
  for (Eigen::Index j = 0; j < c; ++j) {
    Eigen::MatrixXd x(sys.nx(), static_cast<Eigen::Index>(t.size())), y(sys.ny(), static_cast<Eigen::Index>(t.size()));
    for (std::size_t i = 0; i < t.size(); ++i) {
      x.col(static_cast<Eigen::Index>(i)) = X[i].col(j);
      y.col(static_cast<Eigen::Index>(i)) = sys.C() * X[i].col(j);
      if (with_d[i]) y.col(static_cast<Eigen::Index>(i)) += Dterm.col(j);
      if (!y.col(static_cast<Eigen::Index>(i)).allFinite()) {
        throw std::domain_error("time response: the output overflows at t = " + format_double(t[i]));
      }
    }
    r.x.push_back(std::move(x));
    r.y.push_back(std::move(y));
  }
  return r;
}

/// The steady state of the step, G(0) (G(1) in z), from the model itself by iterative refinement
/// on its exactly balanced matrices (detail::RefinedResponse): the transfer function's gain times
/// its zeros over its poles loses digits where poles cluster near DC (three poles within 3e-3 of
/// z = 1 came out 9.7e-7 off, and every time read against it). The transfer function's value is
/// kept where the refinement does not contract (a mode at DC that the channel cannot see) or
/// disagrees with it by more than 1e-3 (not a rounding difference).
/// `b` is balance(sys).
double steady_state(const StateSpace& sys, const BalancedSystem& b, std::optional<double> dc_gain) {
  const double from_tf = dc_gain.value_or(0.0);
  if (sys.nx() == 0) return from_tf;
  const std::optional<Eigen::MatrixXcd> G = detail::RefinedResponse::balanced(sys, b).at(sys.is_discrete() ? 1.0 : 0.0, 1.0);
  if (!G || !(std::abs((*G)(0, 0).real() - from_tf) <= 1e-3 * std::abs(from_tf))) return from_tf;
  return (*G)(0, 0).real();
}

}  // namespace

TimeResponse step_response(const StateSpace& sys, const std::vector<double>& t) {
  check_times(t, "step_response");
  const Eigen::Index n = sys.nx(), m = sys.nu();
  const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(m, m);
  const std::vector<Eigen::MatrixXd> X =
      sys.is_discrete() ? recurse(sys, sample_indices(sys, t, "step_response"), Eigen::MatrixXd::Zero(n, m), I, false)
                        : propagate(sys, t, Eigen::MatrixXd::Zero(n, m), I);
  return assemble(sys, t, X, sys.D(), std::vector<bool>(t.size(), true));
}

TimeResponse impulse_response(const StateSpace& sys, const std::vector<double>& t) {
  check_times(t, "impulse_response");
  const Eigen::Index n = sys.nx(), m = sys.nu();
  if (sys.is_discrete()) {
    const std::vector<long> k = sample_indices(sys, t, "impulse_response");
    const std::vector<Eigen::MatrixXd> X = recurse(sys, k, Eigen::MatrixXd::Zero(n, m), Eigen::MatrixXd::Identity(m, m), true);
    std::vector<bool> with_d(t.size());
    for (std::size_t i = 0; i < t.size(); ++i) with_d[i] = k[i] == 0;
    return assemble(sys, t, X, sys.D(), with_d);
  }
  const std::vector<Eigen::MatrixXd> X = propagate(sys, t, sys.B(), Eigen::MatrixXd::Zero(m, m));
  return assemble(sys, t, X, sys.D(), std::vector<bool>(t.size(), false));
}

TimeResponse initial_response(const StateSpace& sys, const Eigen::VectorXd& x0, const std::vector<double>& t) {
  check_times(t, "initial_response");
  if (x0.size() != sys.nx()) {
    throw std::invalid_argument("initial_response: x0 has " + std::to_string(x0.size()) + " entries, the model " +
                                std::to_string(sys.nx()) + " states");
  }
  if (!x0.allFinite()) throw std::invalid_argument("initial_response: x0 is not finite");
  const Eigen::MatrixXd U = Eigen::MatrixXd::Zero(sys.nu(), 1);
  const std::vector<Eigen::MatrixXd> X = sys.is_discrete() ? recurse(sys, sample_indices(sys, t, "initial_response"), x0, U, false)
                                                           : propagate(sys, t, x0, U);
  return assemble(sys, t, X, Eigen::MatrixXd::Zero(sys.ny(), 1), std::vector<bool>(t.size(), false));
}

std::vector<double> response_times(const StateSpace& sys, int points) {
  if (points < 2) throw std::invalid_argument("response_times: points = " + std::to_string(points) + " must be >= 2");
  double T = 0.0;
  if (sys.nx() > 0) {
    for (std::complex<double> p : eigenvalues(sys.A())) {
      if (sys.is_discrete()) {
        if (std::abs(p) == 0.0) continue;
        p = std::log(p) / sys.sample_time();
      }
      const double rate = std::abs(p.real()), freq = std::abs(p.imag());
      if (rate > 0.0) T = std::max(T, 7.0 / rate);
      if (freq > 0.0) T = std::max(T, 5.0 * 2.0 * std::numbers::pi / freq);
    }
  }
  if (!(T > 0.0) || !std::isfinite(T)) T = 10.0;
  std::vector<double> t;
  if (sys.is_discrete()) {
    const double Ts = sys.sample_time();
    const long N = std::max(1L, static_cast<long>(std::min(std::ceil(T / Ts), 1e9)));
    const long step = std::max(1L, (N + points - 2) / (points - 1));
    for (long k = 0; k <= N; k += step) t.push_back(static_cast<double>(k) * Ts);
    return t;
  }
  for (int k = 0; k < points; ++k) t.push_back(T * k / (points - 1));
  return t;
}

StepInfo step_info(const StateSpace& sys, double settling, double rise_low, double rise_high) {
  if (sys.nu() != 1 || sys.ny() != 1) {
    throw std::invalid_argument("step_info: the model must have one input and one output");
  }
  if (!(settling > 0.0 && settling < 1.0) || !(rise_low >= 0.0 && rise_low < rise_high && rise_high <= 1.0)) {
    throw std::invalid_argument("step_info: need 0 < settling < 1 and 0 <= rise_low < rise_high <= 1");
  }
  // The channel's own poles and DC gain: those of its minimal realisation, so that a mode the
  // output cannot see or the input cannot move (the DC motor's angle, for its speed) is no bar.
  // They come from the balanced model's transfer function, scaled back exactly (G(s) =
  // Ty G_b(s / 2^e) / Tu): in the model's own time unit its coefficients can leave the doubles
  // (in a time unit of 1e200 the gain of a third-order lag overflowed, and step_info refused it;
  // in one of 1e-200 its DC gain underflowed to 0, and step_info reported a zero at DC).
  const BalancedSystem balanced = balance(sys);
  const TransferFunction tf = transfer_function(balanced.system, 0, 0);
  const double to_model = sys.is_discrete() ? 1.0 : detail::ldexp(1.0, balanced.scaling.frequency_exponent);
  const Eigen::VectorXcd poles = tf.poles * to_model, zeros = tf.zeros * to_model;
  std::optional<double> dc_gain;
  if (tf.dc_gain) dc_gain = *tf.dc_gain * balanced.scaling.output(0) / balanced.scaling.input(0);
  if (dc_gain && !std::isfinite(*dc_gain)) {
    throw std::domain_error("step_info: the steady state (the DC gain) is outside the range of doubles");
  }
  for (const std::complex<double>& p : poles) {
    if (sys.is_discrete() ? !(std::abs(p) < 1.0) : !(p.real() < 0.0)) {
      throw ControlError(ControlFailure::not_stable, "step_info: the channel is not stable (a pole at " +
                                                         format_double(p.real()) + (p.imag() < 0 ? " - " : " + ") +
                                                         format_double(std::abs(p.imag())) + "j): no steady state");
    }
  }
  // A zero at DC to rounding (within 1000 eps of the largest pole or zero) makes the steady state 0.
  double scale = 0.0;
  for (const auto& p : poles) scale = std::max(scale, std::abs(p));
  for (const auto& z : zeros) scale = std::max(scale, std::abs(z));
  bool dc_zero = false;
  for (const auto& z : zeros) dc_zero = dc_zero || std::abs(sys.is_discrete() ? z - 1.0 : z) <= 1e3 * std::numeric_limits<double>::epsilon() * scale;
  StepInfo info;
  info.steady_state = dc_zero ? 0.0 : steady_state(sys, balanced, dc_gain);
  const double yss = info.steady_state;
  if (!(yss != 0.0)) throw std::domain_error("step_info: the steady state is 0 (a zero at DC): no rise or settling to measure");
  const double sgn = yss > 0.0 ? 1.0 : -1.0, band = settling * std::abs(yss);

  // The response on a grid long enough to have settled well inside the band: response_times'
  // 2000 points, and where an oscillating pole of the channel would be sampled fewer than 16 times
  // a period while it lasts (30 time constants), that many (below), so that every extreme and
  // every excursion out of the band is on the grid before it is refined:
  // with zeta = 0.001 the grid's 3 points a period took the peak of the fifth swing for the first,
  // and G = 1/(100 s + 1) - 50 s/(s^2 + s + 100) lost its peak at 0.15 s. A discrete model's grid
  // is every sample (at most 10^6 of them): between samples there is nothing to refine.
  std::vector<double> t = response_times(sys, 2000);
  if (sys.is_discrete()) {
    const double Ts = sys.sample_time();
    const long N = std::lround(t.back() / Ts);
    if (N > static_cast<long>(t.size()) - 1 && N <= 1000000) {
      t.resize(static_cast<std::size_t>(N) + 1);
      for (long k = 0; k <= N; ++k) t[static_cast<std::size_t>(k)] = static_cast<double>(k) * Ts;
    }
  } else if (t.size() > 1) {
    const double T = t.back(), base = T / static_cast<double>(t.size() - 1);
    struct Need {
      double until, step;
    };
    std::vector<Need> needs;
    for (const std::complex<double>& p : poles) {
      const double step = 2.0 * std::numbers::pi / std::abs(p.imag()) / 16.0;
      if (p.imag() > 0.0 && step < base) needs.push_back({std::min(T, 30.0 / std::abs(p.real())), step});
    }
    if (!needs.empty()) {
      std::vector<double> ends{T};
      for (const Need& q : needs) ends.push_back(q.until);
      std::sort(ends.begin(), ends.end());
      ends.erase(std::unique(ends.begin(), ends.end()), ends.end());
      // Per piece [start, end]: the finest step of the poles still ringing at its end.
      std::vector<double> steps;
      double start = 0.0, total = 0.0;
      for (const double end : ends) {
        double h = base;
        for (const Need& q : needs)
          if (q.until >= end) h = std::min(h, q.step);
        steps.push_back(h);
        total += (end - start) / h;
        start = end;
      }
      // Beyond 200,000 points (a pair with zeta below about 1e-4), the first 50,000 keep the full
      // resolution (the largest swings come first) and the rest is coarsened to fit.
      const double full = total > 2e5 ? 5e4 : total, coarsen = total > 2e5 ? (total - full) / 1.5e5 : 1.0;
      std::vector<double> fine{0.0};
      // (from, to] in equal steps of at most `step`; returns their number.
      const auto fill = [&fine](double from, double to, double step) {
        const auto pieces = std::max(1L, static_cast<long>(std::ceil((to - from) / step)));
        const double h = (to - from) / static_cast<double>(pieces);
        for (long k = 1; k <= pieces; ++k) fine.push_back(k == pieces ? to : from + h * static_cast<double>(k));
        return static_cast<double>(pieces);
      };
      double budget = full;  // points left at full resolution
      start = 0.0;
      for (std::size_t i = 0; i < ends.size(); ++i) {
        double from = start;
        if (budget > 0.0 && ends[i] > from) {  // at full resolution as far as the budget goes
          const double upto = std::min(ends[i], from + budget * steps[i]);
          budget -= fill(from, upto, steps[i]);
          from = upto;
        }
        if (ends[i] > from) fill(from, ends[i], steps[i] * coarsen);
        start = ends[i];
      }
      t = std::move(fine);
    }
  }
  Eigen::RowVectorXd y;
  for (int tries = 0;; ++tries) {
    y = step_response(sys, t).y[0].row(0);
    // Settled where the whole last 1/16 of the grid (several periods of any oscillation on it) is
    // inside a quarter of the band, not only its last point: an oscillating discrete response had
    // its last sample near yss by chance, and its settling time came out at 5312 samples against
    // 6226. (1/16: a lag is at 6.6 time constants there, inside the quarter band, and keeps its grid.)
    const Eigen::Index tail = std::max<Eigen::Index>(1, y.size() / 16);
    if ((y.tail(tail).array() - yss).abs().maxCoeff() <= 0.25 * band || tries == 6) break;
    if (sys.is_discrete()) {
      // Every sample to twice the end (at most 10^6 of them): doubling the times would keep every
      // other sample only, and nothing between them is looked at, so the swings on odd samples
      // were lost ((z - 1.5) / ((z - 0.2) (z - 0.3)), Ts = 1: its first sample, y[1] = 1, the peak
      // and an undershoot of 112 %, came out as no undershoot and the peak at t = 12).
      const double Ts = sys.sample_time();
      const long n = 2 * std::lround(t.back() / Ts);
      if (n <= 1000000) {
        t.resize(static_cast<std::size_t>(n) + 1);
        for (long k = 0; k <= n; ++k) t[static_cast<std::size_t>(k)] = static_cast<double>(k) * Ts;
        continue;
      }
    }
    for (double& ti : t) ti *= 2.0;  // whole samples stay whole samples
  }
  const Eigen::Index N = y.size();
  // The exact response at any time (continuous): one exponential per evaluation, in the state
  // units of one balancing.
  const Eigen::VectorXd& units = balanced.scaling.state;
  const auto exact = [&](double ti) {
    if (sys.is_discrete()) return std::numeric_limits<double>::quiet_NaN();
    const Eigen::MatrixXd x = propagate(sys, {ti}, Eigen::MatrixXd::Zero(sys.nx(), 1), Eigen::MatrixXd::Ones(1, 1), &units).back();
    return (sys.C() * x)(0, 0) + sys.D()(0, 0);
  };
  const auto refine = [&](Eigen::Index k, auto&& f) {  // a root of f in [t[k-1], t[k]], f(t[k-1]) < 0 <= f(t[k])
    if (sys.is_discrete() || k == 0) return t[static_cast<std::size_t>(k)];
    double a = t[static_cast<std::size_t>(k - 1)], b = t[static_cast<std::size_t>(k)];
    for (int i = 0; i < 60; ++i) {
      const double c = 0.5 * (a + b);
      (f(exact(c)) < 0.0 ? a : b) = c;
    }
    return 0.5 * (a + b);
  };
  const auto first_reaching = [&](double level) -> std::optional<double> {
    for (Eigen::Index k = 0; k < N; ++k) {
      if (sgn * y[k] >= level * std::abs(yss)) return refine(k, [&](double v) { return sgn * v - level * std::abs(yss); });
    }
    return std::nullopt;
  };
  const std::optional<double> t_low = first_reaching(rise_low), t_high = first_reaching(rise_high);
  if (t_low && t_high) info.rise_time = *t_high - *t_low;

  // The extreme of s * y near grid point k: golden-section search on the exact response over
  // [t[k-1], t[k+1]] (continuous; the grid value if that is not smaller), as (time, y).
  // (`iterations` 80: to the resolution of the times; 30, a screening of a candidate to 1e-6 of
  // the grid's step, its value to 1e-12 of the swing.)
  const auto extreme = [&](Eigen::Index k, double s, int iterations = 80) -> std::pair<double, double> {
    const std::size_t i = static_cast<std::size_t>(k);
    if (sys.is_discrete()) return {t[i], y[k]};
    double a = t[k > 0 ? i - 1 : i], b = t[k + 1 < N ? i + 1 : i];
    if (!(b > a)) return {t[i], y[k]};
    const double g = (std::sqrt(5.0) - 1.0) / 2.0;
    double c = b - g * (b - a), d = a + g * (b - a), fc = s * exact(c), fd = s * exact(d);
    for (int it = 0; it < iterations; ++it) {
      if (fc > fd) b = d, d = c, fd = fc, c = b - g * (b - a), fc = s * exact(c);
      else a = c, c = d, fc = fd, d = a + g * (b - a), fd = s * exact(d);
    }
    const double tp = 0.5 * (a + b), yp = exact(tp);
    return s * yp > s * y[k] ? std::pair(tp, yp) : std::pair(t[i], y[k]);
  };
  // The grid's local maxima of s * y (the ends included) within 4 % of the response's range of the
  // largest: the grid sees each swing to within 2 % of its amplitude, so the largest is among
  // them. The 8 highest are screened, and the best of them refined.
  const double range = y.maxCoeff() - y.minCoeff();
  const auto largest = [&](double s) -> std::pair<double, double> {
    std::vector<std::pair<double, Eigen::Index>> peaks;
    for (Eigen::Index k = 0; k < N; ++k) {
      if ((k == 0 || s * y[k] >= s * y[k - 1]) && (k + 1 == N || s * y[k] >= s * y[k + 1])) peaks.push_back({s * y[k], k});
    }
    // (Of equal values the earliest: a constant response peaks at t = 0, as in MATLAB's stepinfo.)
    std::sort(peaks.begin(), peaks.end(), [](const auto& a, const auto& b) { return a.first > b.first || (a.first == b.first && a.second < b.second); });
    Eigen::Index best_k = peaks.front().second;
    double best = -std::numeric_limits<double>::infinity();
    for (std::size_t i = 1; i < std::min<std::size_t>(peaks.size(), 8); ++i) {
      if (peaks[i].first < peaks.front().first - 0.04 * range) break;
      if (i == 1) best = s * extreme(best_k, s, 30).second;
      const double e = s * extreme(peaks[i].second, s, 30).second;
      if (e > best) best = e, best_k = peaks[i].second;
    }
    return extreme(best_k, s);
  };

  Eigen::Index last_out = -1;
  for (Eigen::Index k = 0; k < N; ++k) {
    if (std::abs(y[k] - yss) > band) last_out = k;
  }
  if (last_out < 0) {
    info.settling_time = 0.0;
  } else if (last_out + 1 < N) {
    info.settling_time = refine(last_out + 1, [&](double v) { return band - std::abs(v - yss); });
  }
  // A swing after that whose grid points stay within the band but whose crest leaves it (the grid
  // sees the crest to within 2 % of its amplitude): the settling time is then after the crest.
  // From the last crest back: the first found out of the band decides.
  if (info.settling_time && !sys.is_discrete()) {
    for (Eigen::Index k = N - 2; k > last_out && k >= 1; --k) {
      const double e = std::abs(y[k] - yss);
      if (e < 0.97 * band || e < std::abs(y[k - 1] - yss) || e < std::abs(y[k + 1] - yss)) continue;
      const double s = y[k] >= yss ? 1.0 : -1.0;
      const auto [tc, yc] = extreme(k, s, 30);
      if (!(std::abs(yc - yss) > band)) continue;
      double a = tc, b = t[static_cast<std::size_t>(k + 1)];  // out at a, in at b
      for (int i = 0; i < 60; ++i) {
        const double c = 0.5 * (a + b);
        (std::abs(exact(c) - yss) > band ? a : b) = c;
      }
      info.settling_time = 0.5 * (a + b);
      break;
    }
  }

  const auto [tp_high, y_high] = largest(sgn);  // the furthest toward (and beyond) y_ss
  const auto [tp_low, y_low] = largest(-sgn);   // the furthest the other way
  // The peak is max |y| (as MATLAB's stepinfo): the undershoot's extreme when it is the larger,
  // as for (1 - s) / (1 + s), whose y(0) = -1 is beyond every later value.
  const bool high = std::abs(y_high) >= std::abs(y_low);
  info.peak = high ? y_high : y_low;
  info.peak_time = high ? tp_high : tp_low;
  info.overshoot_percent = std::max(0.0, (sgn * y_high - std::abs(yss)) / std::abs(yss) * 100.0);
  info.undershoot_percent = std::max(0.0, -sgn * y_low / std::abs(yss) * 100.0);
  for (const double v : {info.peak, info.peak_time, info.overshoot_percent, info.undershoot_percent,
                         info.rise_time.value_or(0.0), info.settling_time.value_or(0.0)}) {
    if (!std::isfinite(v)) {
      throw std::domain_error("step_info: the characteristics overflow (steady state " + format_double(yss) + ", peak " +
                              format_double(info.peak) + ")");
    }
  }
  return info;
}

}  // namespace plantkit
