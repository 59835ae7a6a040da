// Frequency response, norms and margins (include/plantkit/frequency.hpp): against closed forms,
// against direct complex solves on badly scaled systems, invariance under changes of state basis
// and of units, and the loop properties an LQR design guarantees.
#include "plantkit/frequency.hpp"

#include <array>
#include <cmath>
#include <complex>
#include <limits>
#include <numbers>
#include <random>
#include <stdexcept>
#include <vector>

#include <Eigen/LU>
#include <catch2/catch.hpp>

#include "plantkit/control_design.hpp"
#include "plantkit/discrete.hpp"
#include "linear_models.hpp"
#include "plantkit/linearize.hpp"
#include "plantkit/matrix_equations.hpp"
#include "plantkit/plants/cart_pendulum.hpp"
#include "plantkit/plants/dc_motor.hpp"
#include "plantkit/structure.hpp"

using namespace plantkit;
using plantkit::test::M;
using plantkit::test::second_order;
using cd = std::complex<double>;
using Catch::Matchers::Contains;

namespace {

constexpr double kPi = std::numbers::pi;

/// A stable random model (eigenvalues of A shifted left of -0.1).
StateSpace random_stable(std::mt19937& rng, int n, int m, int p) {
  std::normal_distribution<double> N(0.0, 1.0);
  Eigen::MatrixXd A = Eigen::MatrixXd::NullaryExpr(n, n, [&] { return N(rng); });
  const double shift = A.eigenvalues().real().maxCoeff() + 0.1 + std::abs(N(rng));
  A -= shift * Eigen::MatrixXd::Identity(n, n);
  return StateSpace(A, Eigen::MatrixXd::NullaryExpr(n, m, [&] { return N(rng); }),
                    Eigen::MatrixXd::NullaryExpr(p, n, [&] { return N(rng); }), Eigen::MatrixXd::Zero(p, m));
}

/// The model in another state basis and other units: x = T x', u = Su u', y = Sy y'.
StateSpace transform(const StateSpace& s, const Eigen::MatrixXd& T, const Eigen::VectorXd& su, const Eigen::VectorXd& sy) {
  const Eigen::MatrixXd Ti = T.inverse();
  return StateSpace(Ti * s.A() * T, Ti * s.B() * su.asDiagonal(), sy.cwiseInverse().asDiagonal() * s.C() * T,
                    sy.cwiseInverse().asDiagonal() * s.D() * su.asDiagonal(), s.sample_time());
}

double dense_peak(const StateSpace& s, double lo, double hi, int n) {
  const FrequencyEvaluator ev(s);
  double best = 0.0;
  for (int k = 0; k < n; ++k) {
    const double w = std::pow(10.0, std::log10(lo) + (std::log10(hi) - std::log10(lo)) * k / (n - 1));
    best = std::max(best, ev(w).jacobiSvd().singularValues()(0));
  }
  return best;
}

}  // namespace

TEST_CASE("frequency response: closed forms, direct solves and badly scaled systems", "[frequency]") {
  SECTION("second order against its closed form") {
    const double wn = 3.0, z = 0.2;
    const StateSpace s = second_order(wn, z);
    std::vector<double> w{0.0, 0.1, 1.0, 2.9, 3.0, 10.0, 1e4};
    const FrequencyResponse r = frequency_response(s, w);
    for (std::size_t k = 0; k < w.size(); ++k) {
      const cd jw(0.0, w[k]);
      const cd exact = wn * wn / (jw * jw + 2 * z * wn * jw + wn * wn);
      CHECK(std::abs(r.channel(0, 0)[static_cast<Eigen::Index>(k)] - exact) <= 1e-13 * std::abs(exact));
    }
    const Eigen::VectorXd ph = r.phase_deg(0, 0);
    CHECK(ph[0] == Approx(0.0).margin(1e-12));
    CHECK(ph[4] == Approx(-90.0).epsilon(1e-12));
    CHECK(ph[6] == Approx(-180.0).margin(0.05));
    CHECK(r.magnitude_db(0, 0)[0] == Approx(0.0).margin(1e-12));
  }

  SECTION("random MIMO models, in other bases and units spanning 1e-8 to 1e8, agree with a direct solve") {
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> e(-8.0, 8.0);
    for (int trial = 0; trial < 20; ++trial) {
      const StateSpace s = random_stable(rng, 5, 2, 3);
      Eigen::VectorXd tx(5), su(2), sy(3);
      for (auto* v : {&tx, &su, &sy}) {
        for (Eigen::Index i = 0; i < v->size(); ++i) (*v)[i] = std::pow(10.0, e(rng));
      }
      const StateSpace t = transform(s, tx.asDiagonal(), su, sy);
      const FrequencyEvaluator ev(s), et(t);
      for (const double w : {0.0, 0.01, 0.7, 3.0, 100.0}) {
        const Eigen::MatrixXcd G = ev(w);
        CHECK((G - s.frequency_response(cd(0, w))).norm() <= 1e-12 * G.norm());
        // G_t = Sy^-1 G Su
        const Eigen::MatrixXcd Gt = sy.cwiseInverse().cast<cd>().asDiagonal() * G * su.cast<cd>().asDiagonal();
        const Eigen::MatrixXcd Et = et(w);
        for (Eigen::Index i = 0; i < 3; ++i) {
          for (Eigen::Index j = 0; j < 2; ++j) CHECK(std::abs(Et(i, j) - Gt(i, j)) <= 1e-10 * std::abs(Gt(i, j)) + 1e-300);
        }
      }
    }
  }

  SECTION("a time unit of 1e6: poles at 1e6 rad/s") {
    const StateSpace s = second_order(1e6, 0.05);
    const FrequencyEvaluator ev(s);
    const cd jw(0.0, 1e6);
    CHECK(std::abs(ev(1e6)(0, 0) - 1e12 / (jw * jw + 1e5 * jw + 1e12)) <= 1e-12 * 10.0);
  }

  SECTION("discrete models: G(exp(jw Ts))") {
    const double Ts = 0.1;
    const StateSpace d = c2d(second_order(2.0, 0.3), Ts);
    const FrequencyEvaluator ev(d);
    for (const double w : {0.0, 1.0, 5.0, kPi / Ts}) {
      const cd z = std::polar(1.0, w * Ts);
      CHECK((ev(w) - d.frequency_response(z)).norm() <= 1e-12 * d.frequency_response(z).norm());
    }
    CHECK_THROWS_WITH(frequency_response(d, {kPi / Ts * 1.01}), Contains("Nyquist"));
  }

  SECTION("refusals") {
    const StateSpace integrator(M({{0}}), M({{1}}), M({{1}}), M({{0}}));
    CHECK_THROWS_AS(FrequencyEvaluator(integrator)(0.0), std::domain_error);
    CHECK_THROWS_WITH(frequency_response(integrator, {1.0, -1.0}), Contains("frequency 1 = -1"));
    CHECK_THROWS_AS(frequency_response(integrator, {std::nan("")}), std::invalid_argument);
    CHECK_THROWS_AS(frequency_grid(integrator, 1), std::invalid_argument);
    CHECK_THROWS_AS(FrequencyResponse(frequency_response(integrator, {1.0})).channel(1, 0), std::out_of_range);
  }
}

TEST_CASE("frequency response: a point within rounding of a multiple pole is refused, never a value without digits", "[frequency]") {
  // 1/(s (s^2 + 16)^2) in companion form (integer entries) at s = 3.99999999 i, 1e-8 from the
  // double pole: G = -3.906250067e13 i (50 digits, the same matrices). A running-error test of
  // the small pivots, tried on 2026-12-25 to evaluate such points where A is exact, returned
  // -8.8e12 i here (78 % off), and 1.4e37 against 2e21 elsewhere; refused instead.
  const StateSpace resonant(M({{0, -32, 0, -256, 0}, {1, 0, 0, 0, 0}, {0, 1, 0, 0, 0}, {0, 0, 1, 0, 0}, {0, 0, 0, 1, 0}}),
                            M({{1}, {0}, {0}, {0}, {0}}), M({{0, 0, 0, 0, 1}}), M({{0}}));
  const cd ref(0.0, -39062500670114.93);
  try {
    const cd g = FrequencyEvaluator(resonant).at(cd(0.0, 3.9999999900000001))(0, 0);
    CHECK(std::abs(g - ref) <= 1e-8 * std::abs(ref));
  } catch (const std::domain_error& e) {
    CHECK_THAT(std::string(e.what()), Contains("is a pole of the model"));
  }
  // 1/s^2: at 1e-8 rad/s the pivot s^2 is below 4 eps |A|, and a perturbation of A of that size
  // moves G there by a factor of 3 (in a rotated basis the double pole splits by sqrt(eps)).
  const StateSpace double_integrator(M({{0, 0}, {1, 0}}), M({{1}, {0}}), M({{0, 1}}), M({{0}}));
  CHECK(FrequencyEvaluator(double_integrator)(1e-6)(0, 0).real() == Approx(-1e12).epsilon(1e-14));
  CHECK_THROWS_WITH(FrequencyEvaluator(double_integrator)(1e-8), Contains("is a pole of the model"));
  // A computed realisation's integrator (python-control's of (s + 0.1) / (s (s + 1)): the
  // eigenvalue 2.8e-17) is a pole at s = 0, and its loop has no phase crossover there from the
  // residue's sign.
  const StateSpace computed(M({{-1.0, 0.0}, {-1.0000000000000007, 2.7755575615628914e-17}}), M({{1}, {0}}),
                            M({{1.0000000000000002, -0.09999999999999994}}), M({{0}}));
  CHECK_THROWS_WITH(FrequencyEvaluator(computed)(0.0), Contains("is a pole of the model"));
  CHECK(margins(computed).phase_crossovers.empty());
}

TEST_CASE("evaluate_many: the numbers of evaluate, bit for bit, several frequencies at a time", "[frequency]") {
  // Every path: 1 to 10 states (the four-wide solve takes up to 8 with one input and at most 8
  // outputs; the rest are solved one at a time), 1 to 9 outputs, two inputs, feedthrough,
  // discrete models, poles on the grid (a column of NaN, and evaluate_many refuses as evaluate),
  // badly scaled A, and counts that are not a multiple of 4.
  std::mt19937 rng(20261215);
  std::normal_distribution<double> N(0.0, 1.0);
  for (int t = 0; t < 400; ++t) {
    const int n = 1 + t % 10, m = t % 13 == 0 ? 2 : 1, p = 1 + (t / 10) % 9;
    Eigen::MatrixXd A = Eigen::MatrixXd::NullaryExpr(n, n, [&] { return N(rng) * std::pow(10.0, 3.0 * N(rng)); });
    if (t % 7 == 0) A.setZero();  // a pole of order n at the origin: w = 0 is on it
    Eigen::MatrixXd D = Eigen::MatrixXd::Zero(p, m);
    if (t % 3 == 0) D = Eigen::MatrixXd::NullaryExpr(p, m, [&] { return N(rng); });
    const double Ts = t % 4 == 0 ? 0.1 : 0.0;
    const StateSpace s(A, Eigen::MatrixXd::NullaryExpr(n, m, [&] { return N(rng); }),
                       Eigen::MatrixXd::NullaryExpr(p, n, [&] { return N(rng); }), D, Ts);
    std::vector<double> w;
    const int count = 1 + t % 23;
    for (int k = 0; k < count; ++k) w.push_back(Ts > 0 ? k * (kPi / Ts) / std::max(1, count - 1) : (k == 0 ? 0.0 : std::pow(10.0, -3 + 6.0 * k / count)));
    const FrequencyEvaluator ev(s);
    Eigen::MatrixXcd many, G, work;
    const bool all = ev.try_evaluate_many(w, many);
    REQUIRE(many.rows() == p * m);
    REQUIRE(many.cols() == count);
    bool each = true;
    for (int k = 0; k < count; ++k) {
      if (ev.try_evaluate(w[static_cast<std::size_t>(k)], G, work)) {
        const Eigen::VectorXcd g = G.reshaped();
        for (Eigen::Index i = 0; i < g.size(); ++i) {
          CHECK(many(i, k).real() == g[i].real());
          CHECK(many(i, k).imag() == g[i].imag());
        }
      } else {
        each = false;
        CHECK(std::isnan(many(0, k).real()));
      }
    }
    CHECK(all == each);
    if (!each) CHECK_THROWS_AS(ev.evaluate_many(w, many), std::domain_error);
  }
  const StateSpace integrator(M({{0}}), M({{1}}), M({{1}}), M({{0}}));
  Eigen::MatrixXcd v;
  CHECK_THROWS_AS(FrequencyEvaluator(integrator).evaluate_many({1.0, std::nan("")}, v), std::invalid_argument);
  CHECK_THROWS_WITH(FrequencyEvaluator(integrator).evaluate_many({1.0, 2.0, 0.0}, v), Contains("pole"));
}

TEST_CASE("frequency grid: the decades around every pole and zero, and every resonance", "[frequency]") {
  const StateSpace s = second_order(50.0, 0.001);
  const std::vector<double> w = frequency_grid(s, 100);
  CHECK(std::is_sorted(w.begin(), w.end()));
  CHECK(w.front() == Approx(5.0));
  CHECK(w.back() == Approx(500.0));
  // The resonance peak, 1 / (2 zeta) = 500, is within 1 % on the grid.
  const FrequencyResponse r = frequency_response(s, w);
  CHECK(r.channel(0, 0).cwiseAbs().maxCoeff() >= 0.99 * 500.0);
  // A discrete model's grid ends at the Nyquist frequency.
  const std::vector<double> wd = frequency_grid(c2d(second_order(1.0, 0.5), 0.5), 50);
  CHECK(wd.back() == kPi / 0.5);
}

TEST_CASE("frequency grid: a channel of relative degree 3 or more has its zeros, not the rounding of its zero dynamics at the origin", "[frequency]") {
  // The chain 1 / ((s + 1) (s + 2) ... (s + n)), states in series: its zero dynamics have n
  // eigenvalues at the origin, which rounding spread by eps^(1/n) (6e-6 for n = 3), and the grid
  // of 1 / (s + 1)^3 began at 8.4e-7 rad/s instead of a decade below the poles; n = 5 also got
  // eight points around "resonances" of those eigenvalues.
  const auto chain = [](const std::vector<double>& poles, const Eigen::MatrixXd& C) {
    const auto n = static_cast<Eigen::Index>(poles.size());
    Eigen::MatrixXd A = Eigen::MatrixXd::Zero(n, n), B = Eigen::MatrixXd::Zero(n, 1);
    for (Eigen::Index i = 0; i < n; ++i) {
      A(i, i) = -poles[static_cast<std::size_t>(i)];
      if (i + 1 < n) A(i, i + 1) = 1.0;
    }
    B(n - 1, 0) = 1.0;
    return StateSpace(A, B, C, Eigen::MatrixXd::Zero(1, 1));
  };
  struct Case {
    StateSpace sys;
    double first, last;
  };
  const std::vector<Case> cases{
      {chain({1, 1, 1}, M({{1, 0, 0}})), 0.1, 10.0},
      {chain({1, 2, 3, 4, 5}, M({{1, 0, 0, 0, 0}})), 0.1, 50.0},
      {chain({1, 1, 1, 1}, M({{-0.99, 1, 0, 0}})), 1e-3, 10.0},  // (s + 0.01) / (s + 1)^4: a zero, relative degree 3
      {chain({1, 1, 1, 1}, M({{-1, 1, 0, 0}})), 0.1, 10.0},     // s / (s + 1)^4: the zero at the origin is no feature
  };
  for (const Case& c : cases) {
    const std::vector<double> w = frequency_grid(c.sys, 200);
    CHECK(w.size() == 200);
    CHECK(w.front() == Approx(c.first).epsilon(1e-12));
    CHECK(w.back() == Approx(c.last).epsilon(1e-12));
  }
}

TEST_CASE("frequency grid: an undamped zero's notch is a point of the grid, an undamped pole's frequency is not (harold's all_integrators)", "[frequency]") {
  // harold's test_frequency_response_all_integrators: 0.2 (s^2 + 1) / s^2, and 0.2 (z^2 + 1) /
  // (z - 1)^2 at Ts = 1 ms, whose zeros are at 1 rad/s and pi / (2 Ts): min |G| on the grid in a
  // band around them must be below 1e-6. The points 5e-5 to either side gave 2e-5.
  const Eigen::MatrixXd zero = Eigen::MatrixXd::Zero(1, 1);
  const StateSpace c(M({{0, 0}, {1, 0}}), M({{1}, {0}}), M({{0, 0.2}}), M({{0.2}}));  // 0.2 + 0.2 / s^2
  const StateSpace d(M({{2, -1}, {1, 0}}), M({{1}, {0}}), M({{0.4, 0}}), M({{0.2}}), 1e-3);  // 0.2 + (0.4 z) / (z - 1)^2
  for (const auto& [sys, notch] : {std::pair{c, 1.0}, std::pair{d, kPi / 2e-3}}) {
    const std::vector<double> w = frequency_grid(sys, 200);
    const FrequencyResponse r = frequency_response(sys, w);
    double least = std::numeric_limits<double>::infinity(), at = 0.0;
    for (std::size_t k = 0; k < w.size(); ++k)
      if (std::abs(r.channel(0, 0)(static_cast<Eigen::Index>(k))) < least) least = std::abs(r.channel(0, 0)(static_cast<Eigen::Index>(k))), at = w[k];
    CHECK(least < 1e-12);
    CHECK(at == Approx(notch).epsilon(1e-12));
  }
  // A zero that shares its frequency with an undamped pole (s^2 + 1) / (s^2 + 1), not minimal:
  // that frequency is a pole of the model, and stays out of the grid.
  const StateSpace pair(M({{0, 1}, {-1, 0}}), M({{0}, {1}}), M({{1, 0}}), M({{1}}));  // 1 + 1 / (s^2 + 1) has zeros at +-j sqrt(2)
  const StateSpace cancelled(M({{0, 1, 0}, {-1, 0, 0}, {0, 0, -1}}), M({{0}, {0}, {1}}), M({{1, 0, 1}}), zero);  // 1 / (s + 1), a mode at +-j unreached
  for (const StateSpace& sys : {pair, cancelled}) {
    const std::vector<double> w = frequency_grid(sys, 200);
    CHECK(std::none_of(w.begin(), w.end(), [](double x) { return x == 1.0; }));
    CHECK(frequency_response(sys, w).values.allFinite());
  }
}

TEST_CASE("frequency grid: a discrete model's reaches Nyquist's frequency without a gap, and a pair that cancels at z = 1 is no feature", "[frequency][discrete]") {
  // The widest step between neighbours: the even logarithmic spacing of the grid's ends (points
  // added at resonances only make it denser).
  const auto widest_step = [](const std::vector<double>& w) {
    double r = 1.0;
    for (std::size_t k = 0; k + 1 < w.size(); ++k) r = std::max(r, w[k + 1] / w[k]);
    return r;
  };
  const auto even_step = [](const std::vector<double>& w) { return std::pow(w.back() / w.front(), 1.0 / (static_cast<double>(w.size()) - 1.0)); };
  const Eigen::MatrixXd one = Eigen::MatrixXd::Ones(1, 1), zero = Eigen::MatrixXd::Zero(1, 1);
  struct Case {
    const char* name;
    StateSpace sys;
  };
  const std::vector<Case> cases{
      // harold's test_frequency_response: scipy's tf2ss of (z - 1) / (z - 1)^2, which is 1 / (z - 1).
      // The zero comes out at 1 - 2.2e-16, and the grid was 199 points between 1.1e-16 and
      // 2.2e-14 rad/s and then Nyquist's, the first a pole of the model.
      {"(z - 1) / (z - 1)^2, Ts = 0.1", StateSpace(M({{2, -1}, {1, 0}}), M({{1}, {0}}), M({{1, -1}}), zero, 0.1)},
      {"1 / (z - 1), Ts = 0.1", StateSpace(one, one, one, zero, 0.1)},
      // These ended a decade above their features and jumped to Nyquist's point.
      {"1 / (z - 1), Ts = 1e-3", StateSpace(one, one, one, zero, 1e-3)},
      {"1 / (z - 1 + 1e-9), Ts = 1", StateSpace(Eigen::MatrixXd::Constant(1, 1, 1.0 - 1e-9), one, one, zero, 1.0)},
  };
  for (const Case& c : cases) {
    INFO(c.name);
    const std::vector<double> w = frequency_grid(c.sys, 200);
    REQUIRE(w.size() >= 200);
    CHECK(w.back() == kPi / c.sys.sample_time());
    CHECK(widest_step(w) <= even_step(w) * (1.0 + 1e-9));
    CHECK(w.front() * c.sys.sample_time() >= 1e-12);
    // Every point is a frequency the response is defined at (z = 1, the pole, is not on the grid).
    const FrequencyResponse r = frequency_response(c.sys, w);
    CHECK(r.channel(0, 0).allFinite());
  }
  // The cancelled pair leaves the grid of 1 / (z - 1).
  CHECK(frequency_grid(cases[0].sys, 200) == frequency_grid(cases[1].sys, 200));
}

namespace {

/// python-control's gh-523 loop, L = 5e4 / (s^4 + 101 s^3 + 10101 s^2 + 10100 s + 10000) sampled
/// (zoh) at Ts = 1e-3, in python-control's realisation: poles 5e-4 inside the unit circle.
StateSpace gh523_loop() {
  const Eigen::MatrixXd A = M({{3.894328586424322, -0.5692599813932453, -0.37022042508904296, 0.9039330328858655},
                               {10.000000000000004, 2.1299615942274592e-16, -2.6493715765003385e-15, 1.0972079670447865e-15},
                               {0.0, -1.0000000000000004, 1.283584334815892e-15, 2.8651692399395803e-16},
                               {0.0, 0.0, 0.10000000000000128, 3.7816971776294395e-16}});
  const Eigen::MatrixXd B = M({{0.10000000000000003}, {0.0}, {0.0}, {0.0}});
  const Eigen::MatrixXd C = M({{2.0412649348600098e-08, 2.199772364264163e-08, -2.1557671647798352e-08, -1.921232950508055e-08}});
  return StateSpace(A, B, C, M({{0.0}}), 1e-3);
}

}  // namespace

TEST_CASE("H-infinity norm: closed forms, bases, units and a dense grid", "[frequency]") {
  SECTION("second order: 1 / (2 zeta sqrt(1 - zeta^2)) at wn sqrt(1 - 2 zeta^2)") {
    // The frequency to the rounding of the slope of |G| (a search on |G| alone, flat at its peak,
    // ended 1.8e-11 away, and 1.3e-10 for the Tustin image below).
    for (const double z : {1e-4, 0.005, 0.05, 0.3, 0.6}) {
      const PeakGain p = hinf_norm(second_order(7.0, z), 1e-12);
      CHECK(p.gain == Approx(1.0 / (2 * z * std::sqrt(1 - z * z))).epsilon(1e-10));
      REQUIRE(p.frequency);
      const double w = 7.0 * std::sqrt(1 - 2 * z * z);
      CHECK(*p.frequency == Approx(w).epsilon(1e-14));
      // Tustin's map keeps the peak's height and moves it to (2 / Ts) atan(w Ts / 2).
      const PeakGain d = hinf_norm(c2d(second_order(7.0, z), 0.05, Discretization::tustin), 1e-12);
      REQUIRE(d.frequency);
      CHECK(*d.frequency == Approx(2.0 / 0.05 * std::atan(w * 0.05 / 2.0)).epsilon(1e-14));
    }
    const PeakGain p = hinf_norm(second_order(7.0, 0.9));  // no resonance: the peak is the DC gain
    CHECK(p.gain == Approx(1.0).epsilon(1e-8));
    CHECK(*p.frequency == Approx(0.0).margin(1e-6));
  }
  SECTION("a peak at infinite frequency (D dominates) and a static gain") {
    const StateSpace lead(M({{-2}}), M({{1}}), M({{-1}}), M({{1}}));  // (s + 1) / (s + 2)
    const PeakGain p = hinf_norm(lead);
    CHECK(p.gain == Approx(1.0).epsilon(1e-8));
    CHECK_FALSE(p.frequency);
    CHECK(hinf_norm(StateSpace(Eigen::MatrixXd(0, 0), Eigen::MatrixXd(0, 2), Eigen::MatrixXd(1, 0), M({{3, 4}}))).gain == Approx(5.0));
  }
  SECTION("discrete first order b / (z - a): |b| / (1 - |a|)") {
    const PeakGain p = hinf_norm(StateSpace(M({{-0.8}}), M({{1}}), M({{0.5}}), M({{0}}), 0.01));
    CHECK(p.gain == Approx(0.5 / 0.2).epsilon(1e-8));
    CHECK(*p.frequency == Approx(kPi / 0.01));
  }
  SECTION("random MIMO models: at least the grid's peak, invariant under bases and units") {
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> e(-6.0, 6.0);
    for (int trial = 0; trial < 15; ++trial) {
      const StateSpace s = random_stable(rng, 4, 2, 2);
      const PeakGain p = hinf_norm(s);
      const double grid = dense_peak(s, 1e-3, 1e3, 2000);
      CHECK(p.gain >= grid * (1 - 1e-9));
      CHECK(p.gain <= grid * 1.01);
      if (p.frequency) CHECK(FrequencyEvaluator(s)(*p.frequency).jacobiSvd().singularValues()(0) == Approx(p.gain).epsilon(1e-8));
      // A well-conditioned change of basis, then state units spanning 1e-6 to 1e6.
      const Eigen::MatrixXd R = Eigen::MatrixXd::Identity(4, 4) + 0.3 * Eigen::MatrixXd::Random(4, 4);
      Eigen::VectorXd tx(4);
      for (Eigen::Index i = 0; i < 4; ++i) tx[i] = std::pow(10.0, e(rng));
      const double a = std::pow(10.0, e(rng));
      // The same units on both inputs and both outputs keep singular values (up to a / b).
      const double b = std::pow(10.0, e(rng));
      const StateSpace t = transform(transform(s, R, Eigen::VectorXd::Ones(2), Eigen::VectorXd::Ones(2)), tx.asDiagonal(),
                                     Eigen::VectorXd::Constant(2, a), Eigen::VectorXd::Constant(2, b));
      const PeakGain q = hinf_norm(t);
      CHECK(q.gain == Approx(p.gain * a / b).epsilon(1e-7));
      CHECK(q.frequency.has_value() == p.frequency.has_value());
      if (p.frequency && q.frequency) CHECK(*q.frequency == Approx(*p.frequency).epsilon(1e-10));
      // Time in units 2^10 and 1000 times longer: A and B times c, the peak at c times the
      // frequency (exactly, for a power of 2: the balancing takes the same model).
      for (const double c : {1024.0, 1000.0}) {
        const PeakGain r = hinf_norm(StateSpace(c * s.A(), c * s.B(), s.C(), s.D()));
        CHECK(r.gain == Approx(p.gain).epsilon(c == 1024.0 ? 0.0 : 1e-12));
        REQUIRE(r.frequency.has_value() == p.frequency.has_value());
        if (p.frequency) CHECK(*r.frequency == Approx(c * *p.frequency).epsilon(c == 1024.0 ? 0.0 : 1e-12));
      }
    }
  }
  SECTION("two channels mixed by rotations: the stronger resonance's peak and frequency") {
    // G = U diag(g1, g2) V' with g1 = 9 / (s^2 + 0.3 s + 9) (zeta 0.05), g2 half a second order
    // of 10 rad/s: sigma_max = |g1| about g1's peak, at 3 sqrt(1 - 2 zeta^2).
    const Eigen::MatrixXd A = M({{0, 1, 0, 0}, {-9, -0.3, 0, 0}, {0, 0, 0, 1}, {0, 0, -100, -6}});
    const Eigen::MatrixXd B0 = M({{0, 0}, {9, 0}, {0, 0}, {0, 50}}), C0 = M({{1, 0, 0, 0}, {0, 0, 1, 0}});
    const Eigen::MatrixXd U = M({{0.6, -0.8}, {0.8, 0.6}}), V = M({{0.28, 0.96}, {-0.96, 0.28}});
    const PeakGain p = hinf_norm(StateSpace(A, B0 * V.transpose(), U * C0, Eigen::MatrixXd::Zero(2, 2)), 1e-12);
    const double z = 0.05;
    CHECK(p.gain == Approx(1.0 / (2 * z * std::sqrt(1 - z * z))).epsilon(1e-13));
    REQUIRE(p.frequency);
    CHECK(*p.frequency == Approx(3.0 * std::sqrt(1 - 2 * z * z)).epsilon(1e-14));
  }
  SECTION("a peak just above the gain at infinity, in any basis (python-control's and SLICOT's value)") {
    // G = 1 + ((a1 - b1) s + a0 - b0) / (s^2 + b1 s + b0): |G(jw)|^2 = f(x), x = w^2, with
    // f = (x^2 + N1 x + N2) / (x^2 + D1 x + D2), N1 = a1^2 - 2 a0, N2 = a0^2 (D1, D2 from b), and
    // its peak at the positive roots of (D1 - N1) x^2 + 2 (D2 - N2) x + N1 D2 - N2 D1 (long
    // double: D1 - N1 is small). Where D1 - N1 is a hair above 0 the peak is just above |D| = 1, at
    // a frequency far above the poles': the Hamiltonian at a level near |D| has entries of order
    // 1 / (g^2 - |D|^2), which buried its imaginary eigenvalues (the norm came out as |D| = 1).
    const auto exact = [](double a1, double a0, double b1, double b0) {
      using L = long double;
      const L N1 = L(a1) * a1 - 2 * L(a0), N2 = L(a0) * a0, D1 = L(b1) * b1 - 2 * L(b0), D2 = L(b0) * b0;
      const auto f = [&](L x) { return (x * x + N1 * x + N2) / (x * x + D1 * x + D2); };
      const L c2 = D1 - N1, c1 = 2 * (D2 - N2), c0 = N1 * D2 - N2 * D1;
      L best = std::max(L(1), f(0));
      const L disc = c1 * c1 - 4 * c2 * c0;
      if (c2 != 0 && disc >= 0)
        for (const int sign : {1, -1})
          if (const L x = (-c1 + sign * std::sqrt(disc)) / (2 * c2); x > 0) best = std::max(best, f(x));
      return static_cast<double>(std::sqrt(best));
    };
    // The case python-control's suite check found: 1.0000187836391972 at 23.845 rad/s.
    const StateSpace g(M({{4.048536, 2.621456}, {-12.253, -5.91}}), M({{0.464}, {0}}), M({{-1.001, -0.346}}), M({{1}}));
    CHECK(hinf_norm(g).gain == Approx(1.0000187836391972).epsilon(2e-9));
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    std::normal_distribution<double> normal;
    for (int trial = 0; trial < 300; ++trial) {
      const double b0 = std::pow(10.0, 2 * u(rng) - 1), b1 = std::pow(10.0, 2 * u(rng) - 1.5) * std::sqrt(b0);
      const double a0 = b0 * std::pow(10.0, -2 * u(rng));
      const double a1 = std::sqrt(std::max(b1 * b1 - 2 * b0 + 2 * a0 + std::pow(10.0, -8 * u(rng)) * b0, 1e-12));
      const double peak = exact(a1, a0, b1, b0);
      Eigen::Matrix2d T;
      T << normal(rng), normal(rng), normal(rng), normal(rng);
      const Eigen::Matrix2d Ti = T.inverse();
      const Eigen::Matrix2d A = (Eigen::Matrix2d() << 0, 1, -b0, -b1).finished();
      const StateSpace s(Ti * A * T, Ti * Eigen::Vector2d(0, 1), Eigen::RowVector2d(a0 - b0, a1 - b1) * T, M({{1}}));
      INFO("trial " << trial << ": peak - 1 = " << peak - 1 << ", cond T = " << T.jacobiSvd().singularValues()(0) / T.jacobiSvd().singularValues()(1));
      // The basis rounds the model by about eps cond(T)^2 (relative): within that, the norm to its rtol.
      CHECK(std::abs(hinf_norm(s).gain - peak) <= 2e-9 * peak + 8e-16 * std::pow((T.norm() * Ti.norm()), 2) * peak);
    }
  }
  SECTION("the sensitivity of L = (s + 1) / s^2 in python-control's realisation: 2 / sqrt(3) at sqrt(2)") {
    // A carries rounding noise of 1e-17 to 1e-32 beside its ones.
    const StateSpace L(M({{-7.850462293418875e-17, -1.232595164407831e-32}, {-0.9999999999999996, -1.1102230246251565e-16}}),
                       M({{1.0}, {0.0}}), M({{0.9999999999999998, -1.0}}), M({{0.0}}));
    const PeakGain ms = sensitivity_peak(L);
    CHECK(ms.gain == Approx(2.0 / std::sqrt(3.0)).epsilon(1e-9));
    REQUIRE(ms.frequency);
    CHECK(*ms.frequency == Approx(std::sqrt(2.0)).epsilon(1e-14));
    const StateSpace Lc(M({{0, 1}, {0, 0}}), M({{0}, {1}}), M({{1, 1}}), M({{0}}));
    CHECK(sensitivity_peak(Lc).gain == Approx(2.0 / std::sqrt(3.0)).epsilon(1e-9));
  }
  SECTION("python-control gh-523: a discrete sensitivity with poles at 0.9995 +- 0.00087j") {
    // S = 1 / (1 + L) of gh523_loop(). Its Hamiltonian (of the Tustin image) lost
    // the crossings before the peak: 2.4576146 at 2.5688 rad/s was returned. The peak is
    // 2.45796093661014 at 2.559856982214974 rad/s (mpmath, 60 digits, on these matrices: the root
    // of the slope of |S|^2; a search on |S| itself ended at 2.5598569889950005).
    const StateSpace L = gh523_loop();
    const Eigen::MatrixXd &A = L.A(), &B = L.B(), &C = L.C();
    const StateSpace S(A - B * C, B, -C, M({{1.0}}), 1e-3);
    const PeakGain p = hinf_norm(S);
    CHECK(p.gain == Approx(2.45796093661014).epsilon(2e-9));
    REQUIRE(p.frequency);
    CHECK(*p.frequency == Approx(2.559856982214974).epsilon(1e-14));
    const PeakGain ms = sensitivity_peak(L);
    CHECK(ms.gain == Approx(2.45796093661014).epsilon(2e-9));
    REQUIRE(ms.frequency);
    CHECK(*ms.frequency == Approx(2.559856982214974).epsilon(1e-14));
  }
  SECTION("refusals") {
    CHECK_THROWS_MATCHES(hinf_norm(second_order(1.0, -0.1)), ControlError,
                         Catch::Predicate<ControlError>([](const ControlError& e) { return e.reason() == ControlFailure::not_stable; }));
    CHECK_THROWS_AS(hinf_norm(second_order(1.0, 0.0)), ControlError);  // poles on the axis
    CHECK_THROWS_AS(hinf_norm(second_order(1.0, 0.5), 0.0), std::invalid_argument);
  }
}

TEST_CASE("H-infinity norm and gain crossings where sigma_max is flat (RobustAndOptimalControl.jl's test_manual_hinf)", "[frequency]") {
  // The closed loop lft(Gsyn, Km) of test_manual_hinf.jl, its outputs e and u: the gain moves by
  // 7e-6 (relative) between 0 and 5.4 rad/s, and the Hamiltonian's eigenvalues at the crossings
  // of a level near the peak come out 1e-5 off the axis. They were taken for no crossings:
  // hinf_norm at rtol 1e-11 to 1e-13 returned 0.3148344853, 6.8e-6 below the peak, claiming 2e-12,
  // and gain_crossings of the channel found none at a level it exceeds over 0.02 rad/s.
  // References: a 50-digit golden-section search on sigma_max and root finding on |G| - level.
  const Eigen::MatrixXd A = M({{-0.1, -1.0, 0.0, 0.0, -226.5648, -32.4972, -703.6977, -117.9357},
                               {1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0},
                               {0.0, 1.0, -0.1, 0.0, 0.0, 0.0, 0.0, 0.0},
                               {0.0, 0.0, 0.0, -99.49879346007116, -226.5648, -32.4972, -703.6977, -117.9357},
                               {0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0},
                               {0.0, 0.0, 0.0, 0.0, -227.5648, -32.5972, -703.6977, -117.9357},
                               {0.0, 1.0, 0.0, 0.0, 0.0, 0.0, -0.1, 0.0},
                               {0.0, 0.0, 0.0, 0.0, -226.5648, -32.4972, -703.6977, -217.4345}});
  const Eigen::MatrixXd B = M({{0}, {0}, {1}, {0}, {0}, {0}, {1}, {0}});
  const Eigen::MatrixXd C = M({{0.0, 0.1, 0.99, 0.0, 0.0, 0.0, 0.0, 0.0},
                               {0.0, 0.0, 0.0, -9.948884358072515, -22.656480000000002, -3.24972, -70.36977, -11.79357}});
  const StateSpace loop(A, B, C, M({{0.1}, {0.0}}));
  const double peak = 0.31483661513034467;
  for (const double rtol : {1e-6, 1e-9, 1e-11, 1e-12, 1e-13}) {
    const PeakGain p = hinf_norm(loop, rtol);
    CHECK(std::abs(p.gain - peak) <= p.relative_accuracy * peak);
    REQUIRE(p.frequency);
    // The gain is the (refined) value at the frequency returned; the Hessenberg solve agrees to its
    // rounding.
    CHECK(FrequencyEvaluator(loop)(*p.frequency).jacobiSvd().singularValues()(0) == Approx(p.gain).epsilon(1e-13));
  }
  // The channel do -> e alone: its peak 0.31483447062667393 at 1.00614 rad/s, and at the level
  // 0.31483447 the crossings 0.996007911 and 1.015975402 rad/s (ill-conditioned: |G| - level is
  // 1e-10 between them).
  const StateSpace e = loop.channel(0, 0);
  const PeakGain pe = hinf_norm(e, 1e-12);
  CHECK(std::abs(pe.gain - 0.31483447062667393) <= pe.relative_accuracy * 0.31483447062667393);
  const std::vector<double> w = gain_crossings(e, 0.31483447);
  REQUIRE(w.size() == 2);
  CHECK(w[0] == Approx(0.996007911).epsilon(1e-6));
  CHECK(w[1] == Approx(1.015975402).epsilon(1e-6));
}

namespace {

/// Changes of state basis exact in doubles: integer matrices T of determinant 1, whose inverses
/// are integer matrices too, of condition 6e4 (T1) and 2.5e7 (T2).
struct ExactBasis {
  Eigen::MatrixXd T, Ti;
};
ExactBasis exact_basis(int k) {
  if (k == 1) {
    return {M({{9, 10, 81, -85, -2, 9}, {-29, -34, -9, 141, 7, -1}, {0, 0, 1, 9, 0, 0},
               {0, 0, 0, 1, 0, 0}, {54, 63, 9, -248, -13, 1}, {0, 0, 9, -5, 0, 1}}),
            M({{1, 4, 0, -18, 2, -7}, {1, -9, 0, 49, -5, -13}, {0, 0, 1, -9, 0, 0},
               {0, 0, 0, 1, 0, 0}, {9, -27, 0, 144, -16, -92}, {0, 0, -9, 86, 0, 1}})};
  }
  return {M({{1, 210, 0, -157, 38, 1687}, {0, 1, 0, 0, 0, 8}, {0, 233, 1, -132, 32, 1864},
             {0, -56, 0, 33, -8, -448}, {0, -329, 0, 194, -47, -2632}, {9, 1927, -9, -1485, 360, 15480}}),
          M({{64, 0, -63, -1015, 128, -7}, {72, -63, -72, -1152, 144, -8}, {0, -9, 1, 4, 0, 0},
             {0, 0, 0, -47, 8, 0}, {0, -7, 0, -194, 33, 0}, {-9, 8, 9, 144, -18, 1}})};
}

/// (T L T^-1, T eb, ec' T^-1, 0) with eb = (1, 0, 1, 0, 1, 1), ec = (1, 0, 1, 1, 1, 0): every entry
/// exact, so that G = ec' (sI - L)^-1 eb exactly; basis 0 is L itself.
StateSpace in_exact_basis(const Eigen::MatrixXd& L, int basis, double Ts) {
  const Eigen::VectorXd eb = (Eigen::VectorXd(6) << 1, 0, 1, 0, 1, 1).finished();
  const Eigen::RowVectorXd ec = (Eigen::RowVectorXd(6) << 1, 0, 1, 1, 1, 0).finished();
  if (basis == 0) return StateSpace(L, eb, ec, Eigen::MatrixXd::Zero(1, 1), Ts);
  const ExactBasis t = exact_basis(basis);
  REQUIRE(t.T * t.Ti == Eigen::MatrixXd::Identity(6, 6));
  const Eigen::MatrixXd A = t.T * L * t.Ti;
  REQUIRE(A * t.T == t.T * L);  // no rounding
  return StateSpace(A, t.T * eb, ec * t.Ti, Eigen::MatrixXd::Zero(1, 1), Ts);
}

}  // namespace

TEST_CASE("H-infinity norm: a change of state basis exact in doubles leaves the norm, whatever its conditioning", "[frequency]") {
  // A = T L T^-1, B = T eb, C = ec' T^-1 with T an integer matrix of determinant 1 (its inverse is
  // an integer matrix too), so that every entry is exact in doubles and G = ec' (sI - L)^-1 eb
  // exactly. L has a mode damped by 2^-12 at 1 rad/s. The Hessenberg solve is backward stable,
  // and its error at the peak grows with cond(T): the gain came out 2.8e-8 high for T1
  // (cond 6e4) and 6.4e-5 low for T2 (cond 2.5e7), at every rtol, claiming 2e-12; the discrete
  // model through T2 was 1.2 % low. References: 50-digit golden-section searches on L's form.
  SECTION("continuous") {
    const double z1 = 0x1p-12, z2 = 0x1p-10;
    const Eigen::MatrixXd L = M({{-z1, 1, 0, 0, 0, 0}, {-1, -z1, 0, 0, 0, 0}, {0, 0, -z2, 3, 0, 0},
                                 {0, 0, -3, -z2, 0, 0}, {0, 0, 0, 0, -0.5, 0}, {0, 0, 0, 0, 0, -2}});
    const double peak = 2048.025600784166975;  // at 1.0000001102335682 rad/s
    for (const StateSpace& sys : {in_exact_basis(L, 0, 0.0), in_exact_basis(L, 1, 0.0), in_exact_basis(L, 2, 0.0)}) {
      for (const double rtol : {1e-6, 1e-9, 1e-12}) {
        const PeakGain p = hinf_norm(sys, rtol);
        CHECK(std::abs(p.gain - peak) <= p.relative_accuracy * peak);
        REQUIRE(p.frequency);
        CHECK(*p.frequency == Approx(1.0000001102335682).epsilon(1e-14));
      }
    }
  }
  SECTION("discrete, Ts = 1/4") {
    const double b = 14188.0 / 16384.0;  // sqrt(3)/2 to 14 bits: |z| = 1 - 5.1e-5
    const Eigen::MatrixXd L = M({{0.5, b, 0, 0, 0, 0}, {-b, 0.5, 0, 0, 0, 0}, {0, 0, -0.5, 0.75, 0, 0},
                                 {0, 0, -0.75, -0.5, 0, 0}, {0, 0, 0, 0, 0.5, 0}, {0, 0, 0, 0, 0, -0.25}});
    const double peak = 9852.7341300728541491;  // at 4.1886729908225507 rad/s
    // A rounded exp(j w Ts) would move G by about eps / 5e-5 = 4e-12 (relative) so close to the
    // pole: the refined value is taken at (1 + jt) / (1 - jt), on the unit circle exactly.
    for (const StateSpace& sys : {in_exact_basis(L, 0, 0.25), in_exact_basis(L, 1, 0.25), in_exact_basis(L, 2, 0.25)}) {
      for (const double rtol : {1e-6, 1e-9, 1e-12}) {
        const PeakGain p = hinf_norm(sys, rtol);
        CHECK(std::abs(p.gain - peak) <= p.relative_accuracy * peak);
        REQUIRE(p.frequency);
        CHECK(*p.frequency == Approx(4.1886729908225507).epsilon(1e-14));
      }
    }
  }
}

TEST_CASE("L-infinity norm: the peak gain of unstable models, python-control's and MATLAB's values", "[frequency]") {
  const auto reason_is = [](ControlFailure f) {
    return Catch::Predicate<ControlError>([f](const ControlError& e) { return e.reason() == f; });
  };
  SECTION("python-control's sysnorm cases (their values from MATLAB)") {
    // 1 / (1 - s): unstable, the peak 1 at w = 0; its zoh sample at 0.1 s keeps the DC gain.
    const StateSpace g2(M({{1}}), M({{1}}), M({{-1}}), M({{0}}));
    const PeakGain p2 = linf_norm(g2);
    CHECK(p2.gain == Approx(1.0).epsilon(1e-9));
    REQUIRE(p2.frequency);
    CHECK(*p2.frequency == Approx(0.0).margin(1e-6));
    CHECK(linf_norm(c2d(g2, 0.1)).gain == Approx(1.0).epsilon(1e-9));
    CHECK_THROWS_MATCHES(hinf_norm(g2), ControlError, reason_is(ControlFailure::not_stable));
    // The stable third-order MIMO model: the same number from both norms, continuous and sampled.
    const StateSpace g4(M({{-1.017041847539126, -0.224182952826418, 0.042538079149249},
                           {-0.310374015319095, -0.516461581407780, -0.119195790221750},
                           {-1.452723568727942, 1.7995860837102088, -1.491935830615152}}),
                        M({{0.312858596637428, -0.164879019209038},
                           {-0.864879917324456, 0.627707287528727},
                           {-0.030051296196269, 1.093265669039484}}),
                        M({{1.109273297614398, 0.077359091130425, -1.113500741486764},
                           {-0.863652821988714, -1.214117043615409, -0.006849328103348}}),
                        Eigen::MatrixXd::Zero(2, 2));
    CHECK(linf_norm(g4).gain == Approx(4.276759162964244).epsilon(1e-9));
    CHECK(linf_norm(g4).gain == hinf_norm(g4).gain);
    CHECK(linf_norm(c2d(g4, 0.1)).gain == Approx(4.276759162964228).epsilon(1e-9));
    // 1 / (s^2 + 1) and its sample: poles on the axis and the circle, an infinite peak.
    CHECK_THROWS_MATCHES(linf_norm(second_order(1.0, 0.0)), ControlError, reason_is(ControlFailure::infinite_norm));
    CHECK_THROWS_MATCHES(linf_norm(c2d(second_order(1.0, 0.0), 0.1)), ControlError, reason_is(ControlFailure::infinite_norm));
  }
  SECTION("the mirror image G(-s) of a stable model has the same peak; bases, units and a dense grid") {
    // (-A, B, -C, D) realises G(-s), whose gain at jw is |G(-jw)| = |G(jw)|.
    std::mt19937 rng(23);
    std::uniform_real_distribution<double> e(-6.0, 6.0);
    for (int trial = 0; trial < 10; ++trial) {
      const StateSpace s = random_stable(rng, 4, 2, 2);
      const PeakGain h = hinf_norm(s);
      CHECK(linf_norm(s).gain == h.gain);
      const StateSpace mirror(-s.A(), s.B(), -s.C(), s.D());
      const PeakGain l = linf_norm(mirror);
      CHECK(l.gain == Approx(h.gain).epsilon(1e-8));
      // Poles on both sides: [A1 N; 0 -A2] with A1, A2 stable, against the grid's peak.
      Eigen::MatrixXd A(4, 4);
      A << random_stable(rng, 2, 1, 1).A(), Eigen::MatrixXd::Random(2, 2), Eigen::MatrixXd::Zero(2, 2),
          -random_stable(rng, 2, 1, 1).A();
      const StateSpace mixed(A, s.B(), s.C(), s.D());
      const PeakGain p = linf_norm(mixed);
      const double grid = dense_peak(mixed, 1e-3, 1e3, 2000);
      CHECK(p.gain >= grid * (1 - 1e-9));
      CHECK(p.gain <= grid * 1.01);
      if (p.frequency) CHECK(FrequencyEvaluator(mixed)(*p.frequency).jacobiSvd().singularValues()(0) == Approx(p.gain).epsilon(1e-8));
      const Eigen::MatrixXd R = Eigen::MatrixXd::Identity(4, 4) + 0.3 * Eigen::MatrixXd::Random(4, 4);
      Eigen::VectorXd tx(4);
      for (Eigen::Index i = 0; i < 4; ++i) tx[i] = std::pow(10.0, e(rng));
      const double a = std::pow(10.0, e(rng)), b = std::pow(10.0, e(rng));
      const StateSpace t = transform(transform(mixed, R, Eigen::VectorXd::Ones(2), Eigen::VectorXd::Ones(2)), tx.asDiagonal(),
                                     Eigen::VectorXd::Constant(2, a), Eigen::VectorXd::Constant(2, b));
      CHECK(linf_norm(t).gain == Approx(p.gain * a / b).epsilon(1e-7));
    }
  }
  SECTION("an unstable resonance: 1 / (s^2 - 2 zeta wn s + wn^2) peaks as its stable mirror") {
    for (const double z : {0.01, 0.2}) {
      const StateSpace s(M({{0, 1}, {-49.0, 2 * z * 7.0}}), M({{0}, {49.0}}), M({{1, 0}}), M({{0}}));
      const PeakGain p = linf_norm(s, 1e-12);
      CHECK(p.gain == Approx(1.0 / (2 * z * std::sqrt(1 - z * z))).epsilon(1e-10));
      REQUIRE(p.frequency);
      CHECK(*p.frequency == Approx(7.0 * std::sqrt(1 - 2 * z * z)).epsilon(1e-5));
    }
  }
  SECTION("refusals: a pole on the axis, cancelled or not, and a bad rtol") {
    CHECK_THROWS_MATCHES(linf_norm(StateSpace(M({{0}}), M({{1}}), M({{1}}), M({{0}}))), ControlError,
                         reason_is(ControlFailure::infinite_norm));  // 1 / s
    // An uncontrollable integrator beside 1 / (s + 1): G is bounded, but the iteration cannot run.
    const StateSpace hidden(M({{0, 0}, {0, -1}}), M({{0}, {1}}), M({{1, 1}}), M({{0}}));
    CHECK_THROWS_WITH(linf_norm(hidden), Contains("imaginary axis") && Contains("minimal_realization"));
    CHECK(linf_norm(minimal_realization(hidden).system).gain == Approx(1.0).epsilon(1e-9));
    CHECK_THROWS_MATCHES(linf_norm(StateSpace(M({{1}}), M({{1}}), M({{1}}), M({{0}}), 0.1)), ControlError,
                         reason_is(ControlFailure::infinite_norm));  // 1 / (z - 1)
    CHECK_THROWS_AS(linf_norm(second_order(1.0, -0.5), 0.5), std::invalid_argument);
  }
}

TEST_CASE("H2 norm: closed forms, the impulse response's energy and refusals", "[frequency]") {
  // 1 / (s + a): 1 / (2a); the second order: wn / (4 zeta).
  CHECK(h2_norm(StateSpace(M({{-3}}), M({{1}}), M({{1}}), M({{0}}))) == Approx(std::sqrt(1.0 / 6.0)).epsilon(1e-12));
  CHECK(h2_norm(second_order(5.0, 0.1)) == Approx(std::sqrt(5.0 / 0.4)).epsilon(1e-11));
  CHECK(h2_norm(second_order(5e6, 0.1)) == Approx(std::sqrt(5e6 / 0.4)).epsilon(1e-11));
  // b / (z - a) + d: b^2 / (1 - a^2) + d^2.
  CHECK(h2_norm(StateSpace(M({{0.6}}), M({{2}}), M({{1}}), M({{0.5}}), 1.0)) ==
        Approx(std::sqrt(4.0 / 0.64 + 0.25)).epsilon(1e-12));
  // c2d(zoh) of a continuous model, sampled finely: ||G_d||^2 / Ts -> ||G||^2.
  const StateSpace c = second_order(2.0, 0.4);
  CHECK(h2_norm(c2d(c, 1e-4)) / std::sqrt(1e-4) == Approx(h2_norm(c)).epsilon(1e-3));
  CHECK_THROWS_MATCHES(h2_norm(StateSpace(M({{-1}}), M({{1}}), M({{1}}), M({{1}}))), ControlError,
                       Catch::Predicate<ControlError>([](const ControlError& e) { return e.reason() == ControlFailure::infinite_norm; }));
  CHECK_THROWS_AS(h2_norm(second_order(1.0, -0.2)), ControlError);
}

TEST_CASE("margins: no phase crossover where L is evaluated only to rounding noise (Scilab's bug_9285, a cascade realisation)", "[frequency]") {
  // L = (s - 859.64) / (s^2 (s + 1.36) (s + 4)^2 ((s + 7.07)^2 + 7.07^2)), realised as a cascade:
  // at high frequency C (sI - A)^-1 B cancels to |L| = 1e-23, and the noise's sign changes of
  // Im L were listed as 25 more crossovers (at 8620 rad/s the phase is -174 degrees). The one
  // crossover, from a 60-digit evaluation: 3.47403554198 rad/s, gain margin 148.040830091.
  const Eigen::MatrixXd A = M({{0, 1, 0, 0, 0, 0, 0},
                               {-99.9698, -14.14, 0, 0, 0, 0, 0},
                               {-859.64, 1, 0, 0, 0, 0, 0},
                               {0, 0, 1, 0, 0, 0, 0},
                               {0, 0, 0, 1, -1.36, 0, 0},
                               {0, 0, 0, 0, 1, -4, 0},
                               {0, 0, 0, 0, 0, 1, -4}});
  Eigen::MatrixXd B = Eigen::MatrixXd::Zero(7, 1), C = Eigen::MatrixXd::Zero(1, 7);
  B(1, 0) = 1.0;
  C(0, 6) = 1.0;
  const LoopMargins m = margins(StateSpace(A, B, C, Eigen::MatrixXd::Zero(1, 1)));
  REQUIRE(m.phase_crossovers.size() == 1);
  CHECK(m.phase_crossovers[0].frequency == Approx(3.47403554198).epsilon(1e-10));
  CHECK(m.phase_crossovers[0].gain_margin == Approx(148.040830091).epsilon(1e-10));
  REQUIRE(m.gain_margin);
  CHECK(m.gain_margin->frequency == m.phase_crossovers[0].frequency);
}

TEST_CASE("margins: closed forms, every crossing, and the LQR loop's guarantees", "[frequency]") {
  SECTION("k / (s (s + 1) (s + 2)): the phase crossover at sqrt 2, GM = 6 / k") {
    // (s^3 + 3 s^2 + 2 s) in companion form, numerator k = 2.
    const StateSpace L(M({{0, 1, 0}, {0, 0, 1}, {0, -2, -3}}), M({{0}, {0}, {2}}), M({{1, 0, 0}}), M({{0}}));
    const LoopMargins m = margins(L);
    REQUIRE(m.gain_margin);
    CHECK(m.gain_margin->frequency == Approx(std::sqrt(2.0)).epsilon(1e-10));
    CHECK(m.gain_margin->gain_margin == Approx(3.0).epsilon(1e-10));
    REQUIRE(m.gain_crossovers.size() == 1);
    const double wc = m.gain_crossovers[0].frequency;
    CHECK(2.0 / (wc * std::sqrt((wc * wc + 1) * (wc * wc + 4))) == Approx(1.0).epsilon(1e-12));
    const double pm = 180.0 - 90.0 - std::atan(wc) * 180 / kPi - std::atan(wc / 2) * 180 / kPi;
    CHECK(m.phase_margin->phase_margin_deg == Approx(pm).epsilon(1e-10));
    CHECK(*m.delay_margin->delay_margin == Approx(pm * kPi / 180 / wc).epsilon(1e-10));
    CHECK(m.closed_loop_stable);
  }
  SECTION("an integrator K / s: PM 90 at w = K, delay margin pi / (2K), no phase crossover") {
    const LoopMargins m = margins(StateSpace(M({{0}}), M({{1}}), M({{4}}), M({{0}})));
    REQUIRE(m.gain_crossovers.size() == 1);
    CHECK(m.gain_crossovers[0].frequency == Approx(4.0).epsilon(1e-12));
    CHECK(m.phase_margin->phase_margin_deg == Approx(90.0).epsilon(1e-12));
    CHECK(*m.delay_margin->delay_margin == Approx(kPi / 8.0).epsilon(1e-12));
    CHECK_FALSE(m.gain_margin);
  }
  SECTION("a resonant loop with three gain crossovers, each found") {
    // 2 * 100 / ((s + 1)(s^2 + 0.4 s + 100)).
    // x1 = u / (s + 1), then y'' + 0.4 y' + 100 y = 200 x1.
    const StateSpace L(M({{-1, 0, 0}, {0, 0, 1}, {2 * 100, -100, -0.4}}), M({{1}, {0}, {0}}), M({{0, 1, 0}}), M({{0}}));
    const LoopMargins m = margins(L);
    REQUIRE(m.gain_crossovers.size() == 3);
    const FrequencyEvaluator ev(L);
    for (const GainCrossover& g : m.gain_crossovers) CHECK(std::abs(ev(g.frequency)(0, 0)) == Approx(1.0).epsilon(1e-12));
    // Count the crossings on a fine grid: the same three.
    int count = 0;
    double last = std::abs(ev(1e-3)(0, 0)) - 1;
    for (int k = 1; k <= 200000; ++k) {
      const double v = std::abs(ev(1e-3 * std::pow(1e6, k / 200000.0))(0, 0)) - 1;
      count += (v < 0) != (last < 0);
      last = v;
    }
    CHECK(count == 3);
    for (const PhaseCrossover& p : m.phase_crossovers) {
      const cd l = ev(p.frequency)(0, 0);
      CHECK(std::abs(l.imag()) <= 1e-9 * std::abs(l));
      CHECK(l.real() < 0);
    }
  }
  SECTION("a lightly damped pair of poles beside a pair of zeros: two crossings between grid points") {
    // L = (0.1653 s^2 + 0.0357 s + 31.78) / (s^4 + 2.239 s^3 + 206.4 s^2 + 461.2 s): zeros at
    // 13.87 rad/s and poles at 14.37 (damping ~1e-3) behind k / (s (s + 2.23)), found by
    // bench/peers/differential/margins.py. Im L changes sign at 14.42 and 14.52 rad/s, both between
    // two points of the grid (10 points a decade, and the resonances), and the phase turns by less
    // than 20 degrees from one of those points to the next: the grid alone missed both.
    const double a3 = 2.239046522133027, a2 = 206.42038043717665, a1 = 461.18138235331054;
    const Eigen::MatrixXd A = M({{0, 1, 0, 0}, {0, 0, 1, 0}, {0, 0, 0, 1}, {0, -a1, -a2, -a3}});
    const Eigen::MatrixXd C = M({{31.78465835719031, 0.03573708109446142, 0.16528656189431046, 0}});
    for (const double Ts : {0.0, 0.002}) {
      INFO("Ts = " << Ts);
      const StateSpace Lc(A, M({{0}, {0}, {0}, {1}}), C, M({{0}}));
      const StateSpace L = Ts > 0 ? c2d(Lc, Ts) : Lc;
      const LoopMargins m = margins(L);
      const FrequencyEvaluator ev(L);
      // Every sign change of Im L where Re L < 0, on 400000 points over 1 .. 100 rad/s.
      std::vector<double> brute;
      double wl = 1.0;
      cd ll = ev(wl)(0, 0);
      for (int i = 1; i <= 400000; ++i) {
        const double w = std::pow(100.0, i / 400000.0);
        const cd l = ev(w)(0, 0);
        if ((l.imag() < 0) != (ll.imag() < 0) && l.real() < 0) brute.push_back(0.5 * (w + wl));
        wl = w, ll = l;
      }
      REQUIRE(brute.size() >= 2);
      std::vector<double> found;
      for (const PhaseCrossover& p : m.phase_crossovers) {
        const cd l = ev(p.frequency)(0, 0);
        CHECK(std::abs(l.imag()) <= 1e-9 * std::abs(l));
        CHECK(l.real() < 0);
        // The margin is L's refined value; the Hessenberg solve here is 2e-11 off it at 14.40 rad/s
        // (Ts = 0.002; the refined one agrees with 50 digits to 7e-17).
        CHECK(p.gain_margin == Approx(1.0 / std::abs(l)).epsilon(1e-10));
        if (p.frequency >= 1.0 && p.frequency <= 100.0) found.push_back(p.frequency);
      }
      REQUIRE(found.size() == brute.size());
      for (std::size_t i = 0; i < found.size(); ++i) CHECK(found[i] == Approx(brute[i]).epsilon(2e-5));
    }
  }
  SECTION("the LQR loop of the cart: phase margin >= 60, Ms <= 1 (Kalman's return difference)") {
    using Cart = CartPendulum<>;
    const StateSpace sys = linearize(Cart{}, Cart::State::Zero(), Cart::Input::Zero());
    const LqrResult k = lqr(sys, Eigen::MatrixXd(Eigen::Vector4d(10, 1, 1, 1).asDiagonal()), M({{0.1}}));
    const StateSpace L(sys.A(), sys.B(), k.K, M({{0}}));  // broken at the plant input
    const LoopMargins m = margins(L);
    CHECK(m.closed_loop_stable);
    REQUIRE(m.phase_margin);
    CHECK(m.phase_margin->phase_margin_deg >= 60.0 - 1e-9);
    for (const PhaseCrossover& p : m.phase_crossovers) CHECK(p.gain_margin <= 0.5 + 1e-9);  // gain reduction margin
    const PeakGain ms = sensitivity_peak(L);
    CHECK(ms.gain <= 1.0 + 1e-8);
    // The same loop in other units (state in mrad / mm, input in kN): the same margins.
    const Eigen::Vector4d tx(1e-3, 1e-3, 1e-3, 1e-3);
    const StateSpace Lt = transform(L, Eigen::MatrixXd(tx.asDiagonal()), Eigen::VectorXd::Constant(1, 1e3), Eigen::VectorXd::Constant(1, 1e3));
    const LoopMargins mt = margins(Lt);
    CHECK(mt.phase_margin->phase_margin_deg == Approx(m.phase_margin->phase_margin_deg).epsilon(1e-9));
    CHECK(mt.phase_margin->frequency == Approx(m.phase_margin->frequency).epsilon(1e-9));
    CHECK(mt.phase_crossovers.size() == m.phase_crossovers.size());
  }
  SECTION("a discrete loop: the margins of K / (z - 1) at Ts") {
    const double Ts = 0.1, K = 0.5;
    const LoopMargins m = margins(StateSpace(M({{1}}), M({{1}}), M({{K}}), M({{0}}), Ts));
    // |K / (e^{jwTs} - 1)| = 1 at 2 sin(w Ts / 2) = K; the phase crossover at Nyquist, |L| = K / 2.
    REQUIRE(m.gain_crossovers.size() == 1);
    CHECK(m.gain_crossovers[0].frequency == Approx(2.0 / Ts * std::asin(K / 2)).epsilon(1e-10));
    REQUIRE(m.gain_margin);
    CHECK(m.gain_margin->frequency == Approx(kPi / Ts));
    CHECK(m.gain_margin->gain_margin == Approx(2.0 / K).epsilon(1e-10));
  }
  SECTION("refusals") {
    CHECK_THROWS_WITH(margins(StateSpace(M({{-1}}), M({{1, 1}}), M({{1}}), M({{0, 0}}))), Contains("one input and one output"));
    CHECK_THROWS_WITH(margins(StateSpace(M({{-1}}), M({{1}}), M({{1}}), M({{-1}}))), Contains("not well posed"));
    CHECK_THROWS_AS(sensitivity_peak(StateSpace(M({{1}}), M({{1}}), M({{0.5}}), M({{0}}))), ControlError);
  }
}

TEST_CASE("margins: every crossover to rounding, whatever the conditioning of the realisation", "[frequency]") {
  // A crossover is found on the Hessenberg solve (relative error cond(sI - A) eps) and polished by
  // Newton steps on the refined response. References: 50- and 60-digit roots of |L| - 1 and Im L
  // on the same matrices (mpmath).
  SECTION("python-control gh-523: a discrete loop with poles 5e-4 inside the unit circle") {
    // The gain crossover was 9.3e-10 off and the phase margin 1.5e-8.
    const LoopMargins m = margins(gh523_loop());
    REQUIRE(m.gain_crossovers.size() == 1);
    REQUIRE(m.phase_crossovers.size() == 1);
    CHECK(m.gain_crossovers[0].frequency == Approx(2.3293358052096052717).epsilon(1e-15));
    CHECK(m.gain_crossovers[0].phase_margin_deg == Approx(26.356359564840422132).epsilon(1e-14));
    CHECK(m.phase_crossovers[0].frequency == Approx(9.7635855311966347877).epsilon(1e-15));
    CHECK(m.phase_crossovers[0].gain_margin == Approx(18.876634894313134111).epsilon(1e-15));
  }
  SECTION("an exact change of state basis (integer T, det T = 1) of condition 6e4 and 2.5e7") {
    // The model of the H-infinity test of exact bases, as a loop: five gain crossovers, two
    // on each side of the resonance at 1 rad/s (damping 2^-12) and one at 4.28, and a phase
    // crossover at 2.48. Through T2 the Hamiltonian's eigenvalues came out 5e-7 to 4.4e-5 from
    // the crossings with real parts of 1e-11, and three of the five were lost.
    const double z1 = 0x1p-12, z2 = 0x1p-10;
    const Eigen::MatrixXd L = M({{-z1, 1, 0, 0, 0, 0}, {-1, -z1, 0, 0, 0, 0}, {0, 0, -z2, 3, 0, 0},
                                 {0, 0, -3, -z2, 0, 0}, {0, 0, 0, 0, -0.5, 0}, {0, 0, 0, 0, 0, -2}});
    const std::array<double, 5> wc = {0.39661487855093059144, 0.75966750328454577311, 1.8667225162039771593,
                                      2.4937490721146763988, 4.2792712590851045011};
    const std::array<double, 5> pm = {152.72727772468147116, -104.51531400584499285, 65.82801349628895814,
                                      -2.0160409473749845516, 110.45177812975475994};
    for (int basis = 0; basis < 3; ++basis) {
      INFO("basis " << basis);
      const StateSpace loop = in_exact_basis(L, basis, 0.0);
      const LoopMargins m = margins(loop);
      REQUIRE(m.gain_crossovers.size() == 5);
      const std::vector<double> w = gain_crossings(loop, 1.0);
      REQUIRE(w.size() == 5);
      for (std::size_t k = 0; k < 5; ++k) {
        CHECK(m.gain_crossovers[k].frequency == Approx(wc[k]).epsilon(1e-14));
        CHECK(m.gain_crossovers[k].phase_margin_deg == Approx(pm[k]).epsilon(1e-13));
        CHECK(w[k] == Approx(wc[k]).epsilon(1e-14));
      }
      REQUIRE(m.phase_crossovers.size() == 1);
      CHECK(m.phase_crossovers[0].frequency == Approx(2.4786449287215465874).epsilon(1e-14));
      CHECK(m.phase_crossovers[0].gain_margin == Approx(1.0306955842276903814).epsilon(1e-14));
    }
    // The discrete twin of the H-infinity test (|z| = 1 - 5.1e-5): its only phase crossover is at
    // the Nyquist frequency, L(-1) = -2.705145123485656, which the Hessenberg solve through T2
    // had 1.1e-9 off.
    const double b = 14188.0 / 16384.0;
    const Eigen::MatrixXd Ld = M({{0.5, b, 0, 0, 0, 0}, {-b, 0.5, 0, 0, 0, 0}, {0, 0, -0.5, 0.75, 0, 0},
                                  {0, 0, -0.75, -0.5, 0, 0}, {0, 0, 0, 0, 0.5, 0}, {0, 0, 0, 0, 0, -0.25}});
    for (const StateSpace& loop : {in_exact_basis(Ld, 0, 0.25), in_exact_basis(Ld, 2, 0.25)}) {
      const LoopMargins m = margins(loop);
      CHECK(m.gain_crossovers.empty());
      REQUIRE(m.phase_crossovers.size() == 1);
      CHECK(m.phase_crossovers[0].frequency == Approx(4.0 * std::numbers::pi).epsilon(1e-15));
      CHECK(m.phase_crossovers[0].gain_margin == Approx(0.369665934488376602866733).epsilon(1e-15));
    }
  }
}

TEST_CASE("bandwidth and gain crossings at a level", "[frequency]") {
  // -3 dB as MATLAB, Octave and python-control define it: |G| = 10^(-3/20) |G(0)|. For a/(s + a) at
  // w = a sqrt(10^(-d/10) - 1): 0.99763 a; the half-power point (d = 10 log10 2) is a.
  const StateSpace lag(M({{-3}}), M({{3}}), M({{1}}), M({{0}}));
  CHECK(*bandwidth(lag) == Approx(3.0 * std::sqrt(std::pow(10.0, 0.3) - 1.0)).epsilon(1e-12));
  CHECK(*bandwidth(lag) == Approx(2.9929).epsilon(1e-4));
  CHECK(*bandwidth(lag, -10.0 * std::log10(2.0)) == Approx(3.0).epsilon(1e-12));
  CHECK(*bandwidth(lag, -20.0) == Approx(3.0 * std::sqrt(99.0)).epsilon(1e-12));
  // wn^2 / (s^2 + 2 z wn s + wn^2): |G|^2 = k^2 at (w/wn)^2 = 1 - 2z^2 + sqrt((1 - 2z^2)^2 - 1 + 1/k^2).
  const double z = 0.3, wn = 2.0;
  for (const double d : {-3.0, -10.0 * std::log10(2.0), -6.0, -40.0}) {
    const double k2 = std::pow(10.0, d / 10.0), a = 1 - 2 * z * z;
    CHECK(*bandwidth(second_order(wn, z), d) == Approx(wn * std::sqrt(a + std::sqrt(a * a - 1 + 1 / k2))).epsilon(1e-12));
  }
  CHECK_FALSE(bandwidth(StateSpace(M({{-1}}), M({{1}}), M({{0.2}}), M({{1}}))));  // 1 + 0.2/(s+1): never -3 dB
  CHECK_THROWS_AS(bandwidth(StateSpace(M({{0}}), M({{1}}), M({{1}}), M({{0}}))), std::domain_error);
  for (const double bad : {0.0, 3.0, std::nan(""), -std::numeric_limits<double>::infinity()}) {
    CHECK_THROWS_WITH(bandwidth(lag, bad), Contains("dbdrop"));
  }
  SECTION("at the gain at infinity: |G| = |D| = 1 crossed once where |G| stays within 1e-5 of 1") {
    // G = (s^2 + a1 s + a0) / (s^2 + b1 s + b0): |G(jw)|^2 = 1 at w^2 = (b0^2 - a0^2) / (a1^2 - 2 a0 - b1^2 + 2 b0),
    // in any basis. The Hamiltonian is not defined at |D| (it was taken a hair above and below: two
    // crossings 2e-7 apart, and one at 1.5e5 rad/s where |G| - 1 is 1e-12), nor accurate beside it
    // (the crossing at 16.96 rad/s of python-control's case was missed): the pencil gives it.
    std::mt19937 rng(5);
    std::normal_distribution<double> normal;
    for (const auto& [a1, a0, b1, b0] : {std::array{1.397, 7.416, 1.861, 8.194}, std::array{0.5, 2.0, 0.52, 2.1}}) {
      using L = long double;
      const double crossing = static_cast<double>(
          std::sqrt((L(b0) * b0 - L(a0) * a0) / (L(a1) * a1 - 2 * L(a0) - L(b1) * b1 + 2 * L(b0))));
      for (int basis = 0; basis < 4; ++basis) {
        Eigen::Matrix2d T = Eigen::Matrix2d::Identity();
        if (basis > 0) T << normal(rng), normal(rng), normal(rng), normal(rng);
        const Eigen::Matrix2d Ti = T.inverse(), A = (Eigen::Matrix2d() << 0, 1, -b0, -b1).finished();
        const StateSpace g(Ti * A * T, Ti * Eigen::Vector2d(0, 1), Eigen::RowVector2d(a0 - b0, a1 - b1) * T, M({{1}}));
        const std::vector<double> w = gain_crossings(g, 1.0);
        REQUIRE(w.size() == 1);
        CHECK(w[0] == Approx(crossing).epsilon(1e-9));
        const LoopMargins m = margins(g);
        REQUIRE(m.gain_crossovers.size() == 1);
        CHECK(m.gain_crossovers[0].frequency == Approx(crossing).epsilon(1e-9));
      }
    }
  }
  // DC motor speed channel: the level crossings are where |G| equals the level.
  using Motor = DcMotor<>;
  const StateSpace motor = StateSpace(linearize(Motor{}, Motor::State::Zero(), Motor::Input::Zero())).channel(1, 0);
  const FrequencyEvaluator ev(motor);
  for (const double level : {0.3, 0.1, 0.01}) {
    const std::vector<double> w = gain_crossings(motor, level);
    REQUIRE(w.size() == 1);
    CHECK(std::abs(ev(w[0])(0, 0)) == Approx(level).epsilon(1e-12));
  }
}

namespace {

void check_same_margins(const LoopMargins& a, const LoopMargins& b) {
  CHECK(a.closed_loop_stable == b.closed_loop_stable);
  REQUIRE(a.gain_crossovers.size() == b.gain_crossovers.size());
  REQUIRE(a.phase_crossovers.size() == b.phase_crossovers.size());
  for (std::size_t k = 0; k < a.gain_crossovers.size(); ++k) {
    CHECK(a.gain_crossovers[k].frequency == Approx(b.gain_crossovers[k].frequency).epsilon(1e-12));
    CHECK(a.gain_crossovers[k].phase_margin_deg == Approx(b.gain_crossovers[k].phase_margin_deg).epsilon(1e-12).margin(1e-8));
  }
  for (std::size_t k = 0; k < a.phase_crossovers.size(); ++k) {
    CHECK(a.phase_crossovers[k].frequency == Approx(b.phase_crossovers[k].frequency).epsilon(1e-12).margin(1e-12));
    CHECK(a.phase_crossovers[k].gain_margin_db == Approx(b.phase_crossovers[k].gain_margin_db).epsilon(1e-12).margin(1e-8));
  }
}

}  // namespace

TEST_CASE("bode: the response of frequency_response on frequency_grid, and every channel's margins as margins()", "[frequency]") {
  std::mt19937 rng(2026);
  std::vector<StateSpace> models{
      StateSpace(linearize(CartPendulum<>{}, CartPendulum<>::State::Zero(), CartPendulum<>::Input::Zero())),
      StateSpace(linearize(DcMotor<>{}, DcMotor<>::State::Zero(), DcMotor<>::Input::Zero())),
      // k / (s (s + 1) (s + 2)) with k = 10: unstable in closed loop, one phase crossover.
      StateSpace(M({{0, 1, 0}, {0, 0, 1}, {0, -2, -3}}), M({{0}, {0}, {10}}), M({{1, 0, 0}}), M({{0}})),
      // A resonant loop with several crossings of both kinds, and its zoh model.
      StateSpace(M({{0, 1, 0, 0}, {-100, -0.2, 0, 0}, {0, 0, 0, 1}, {0, 0, -4, -0.4}}), M({{0}, {150}, {0}, {8}}),
                 M({{1, 0, -1, 0}}), M({{0.05}})),
      c2d(second_order(3.0, 0.05), 0.1)};
  for (int k = 0; k < 6; ++k) {
    StateSpace r = random_stable(rng, 5, 2, 2);
    // Some unstable, some with feedthrough: the loop's verdict and crossings differ.
    models.emplace_back(r.A() + (k % 2) * 0.5 * Eigen::MatrixXd::Identity(5, 5), 3.0 * r.B(), r.C(),
                        (k % 3) * 0.3 * Eigen::MatrixXd::Ones(2, 2));
  }
  for (const StateSpace& s : models) {
    const BodeDiagram d = bode(s, 200);
    const std::vector<double> w = frequency_grid(s, 200);
    const FrequencyResponse r = frequency_response(s, w);
    REQUIRE(d.response.frequencies == w);
    CHECK(d.response.values == r.values);
    REQUIRE(d.margins.size() == static_cast<std::size_t>(s.ny() * s.nu()));
    std::size_t c = 0;
    for (Eigen::Index i = 0; i < s.ny(); ++i) {
      for (Eigen::Index j = 0; j < s.nu(); ++j, ++c) {
        INFO("model with " << s.nx() << " states, channel " << i << "," << j);
        REQUIRE(d.margins[c]);
        check_same_margins(*d.margins[c], margins(s.channel(i, j)));
        // The verdict is the careful one: the eigenvalues of the closed loop with their uncertainty.
        const StateSpace L = s.channel(i, j);
        const double dd = 1.0 + L.D()(0, 0);
        const StateSpace S(L.A() - L.B() * L.C() / dd, L.B() / dd, -L.C() / dd, Eigen::MatrixXd::Constant(1, 1, 1.0 / dd), L.sample_time());
        CHECK(d.margins[c]->closed_loop_stable == (stability(S).verdict == Stability::asymptotically_stable));
      }
    }
  }
  // 1 + D = 0: that loop is not well posed; its margins are empty, the response is there.
  const StateSpace bad(M({{-1}}), M({{1}}), M({{1}}), M({{-1}}));
  const BodeDiagram d = bode(bad, 20);
  REQUIRE(d.margins.size() == 1);
  CHECK(!d.margins[0]);
  CHECK(d.response.values.cols() == static_cast<Eigen::Index>(d.response.frequencies.size()));
  CHECK_THROWS_AS(bode(bad, 1), std::invalid_argument);
}

TEST_CASE("bode: the margins do not change with the state basis, the units of u and y, or the time unit", "[frequency][units]") {
  // The resonant loop with several crossings, in another state basis and with u = 1e4 u',
  // y = 1e4 y' (the same loop G' = G), and then with time in milliseconds (A and B per ms are
  // 1e-3 times those per s, and every frequency is 1000 times smaller).
  const StateSpace s(M({{0, 1, 0, 0}, {-100, -0.2, 0, 0}, {0, 0, 0, 1}, {0, 0, -4, -0.4}}), M({{0}, {150}, {0}, {8}}),
                     M({{1, 0, -1, 0}}), M({{0.05}}));
  const Eigen::MatrixXd T = M({{1, 2, 0, 0}, {0, 1, 0, 3}, {1e-3, 0, 1, 0}, {0, 0, 0, 5}});
  const StateSpace t = transform(s, T, Eigen::VectorXd::Constant(1, 1e4), Eigen::VectorXd::Constant(1, 1e4));
  const double k = 1e-3;  // [s per ms]: A and B per ms are k times A and B per s
  const StateSpace ms(k * t.A(), k * t.B(), t.C(), t.D());
  const BodeDiagram a = bode(s, 200), b = bode(t, 200), c = bode(ms, 200);
  REQUIRE(a.margins[0]);
  REQUIRE(b.margins[0]);
  REQUIRE(c.margins[0]);
  check_same_margins(*a.margins[0], *b.margins[0]);
  LoopMargins scaled = *c.margins[0];
  for (auto& g : scaled.gain_crossovers) g.frequency /= k;
  for (auto& p : scaled.phase_crossovers) p.frequency /= k;
  check_same_margins(*a.margins[0], scaled);
  CHECK(a.margins[0]->gain_crossovers.size() >= 2);
  CHECK(a.margins[0]->phase_crossovers.size() >= 1);
}

TEST_CASE("margins, bode and the grid in a time unit from 1e-300 to 1e300: the same crossovers and points, to rounding", "[frequency][units]") {
  // Time in units of 1/k s: A and B k times as large, every frequency k times. A lightly damped
  // loop's margins and Bode diagram were refused from k = 1e200 ("the frequency inf is not
  // finite": the geometric mean of two grid points as sqrt(a b)), as was the discrete loop with
  // Ts = 1e-201; the integrator loop's gain margin 3 came out 2.9999999999998 from k = 1e150 (a
  // grid point 4.6e-14 from w_180 was taken as the crossover, unpolished).
  const StateSpace integrator(M({{0, 1, 0}, {0, -1, 1}, {0, 0, -2}}), M({{0}, {0}, {2}}), M({{1, 0, 0}}), M({{0}}));  // 2 / (s (s + 1) (s + 2))
  const StateSpace resonant(M({{0, 1, 0}, {-1, -0.02, 1}, {0, 0, -1}}), M({{0}, {0}, {0.5}}), M({{1, 0, 0}}), M({{0}}));
  const StateSpace discrete(M({{1.5, -0.7}, {1, 0}}), M({{1}, {0}}), M({{0.3, 0.2}}), M({{0}}), 0.1);
  const auto in_time_unit = [](const StateSpace& s, double k) {
    return s.is_discrete() ? StateSpace(s.A(), s.B(), s.C(), s.D(), s.sample_time() / k) : StateSpace(k * s.A(), k * s.B(), s.C(), s.D());
  };
  for (const StateSpace& s : {integrator, resonant, discrete}) {
    const LoopMargins reference = margins(s);
    const std::vector<double> grid = frequency_grid(s, 200);
    for (const double k : {1e-300, 1e-200, 1e-100, 1e100, 1e150, 1e200, 1e250, 1e300}) {
      CAPTURE(k, s.nx(), s.sample_time());
      const StateSpace t = in_time_unit(s, k);
      LoopMargins m = margins(t);
      for (auto& g : m.gain_crossovers) g.frequency /= k;
      for (auto& p : m.phase_crossovers) p.frequency /= k;
      check_same_margins(reference, m);
      const BodeDiagram b = bode(t, 200);
      REQUIRE(b.margins[0]);
      CHECK(b.margins[0]->phase_crossovers.size() == reference.phase_crossovers.size());
      const std::vector<double> w = frequency_grid(t, 200);
      REQUIRE(w.size() == grid.size());
      for (std::size_t i = 0; i < w.size(); ++i) CHECK(w[i] / k == Approx(grid[i]).epsilon(1e-12));
      if (&s == &integrator) {
        REQUIRE(m.gain_margin);
        CHECK(std::abs(m.gain_margin->gain_margin - 3.0) <= 4 * std::numeric_limits<double>::epsilon() * 3.0);
        CHECK(std::abs(m.gain_margin->frequency - std::sqrt(2.0)) <= 4 * std::numeric_limits<double>::epsilon() * std::sqrt(2.0));
      }
    }
  }
}
