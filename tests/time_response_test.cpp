// Exact linear time responses (include/plantkit/time_response.hpp): closed forms, CVODE on the
// (linear) DC motor, the zoh identity between a continuous and a discrete step, and the step
// characteristics of first- and second-order systems.
#include "plantkit/time_response.hpp"

#include <array>
#include <cmath>
#include <numbers>
#include <random>
#include <stdexcept>
#include <vector>

#include <catch2/catch.hpp>
#include <unsupported/Eigen/MatrixFunctions>

#include "plantkit/discrete.hpp"
#include "linear_models.hpp"
#include "plantkit/linearize.hpp"
#include "plantkit/matrix_equations.hpp"
#include "plantkit/plants/dc_motor.hpp"
#include "plantkit/simulate.hpp"

using namespace plantkit;
using plantkit::test::M;
using plantkit::test::second_order;
using Catch::Matchers::Contains;

namespace {


std::vector<double> linspace(double a, double b, int n) {
  std::vector<double> t;
  for (int k = 0; k < n; ++k) t.push_back(a + (b - a) * k / (n - 1));
  return t;
}

}  // namespace

TEST_CASE("step, impulse and initial responses: closed forms", "[time_response]") {
  const double a = 3.0;
  const StateSpace lag(M({{-a}}), M({{a}}), M({{1}}), M({{0}}));
  const std::vector<double> t = linspace(0.0, 2.0, 41);
  const TimeResponse s = step_response(lag, t), i = impulse_response(lag, t);
  for (std::size_t k = 0; k < t.size(); ++k) {
    const auto c = static_cast<Eigen::Index>(k);
    CHECK(s.y[0](0, c) == Approx(1 - std::exp(-a * t[k])).margin(1e-14));
    CHECK(i.y[0](0, c) == Approx(a * std::exp(-a * t[k])).epsilon(1e-13));
  }
  const double wn = 4.0, z = 0.3, wd = wn * std::sqrt(1 - z * z);
  const TimeResponse s2 = step_response(second_order(wn, z), t);
  for (std::size_t k = 0; k < t.size(); ++k) {
    const double e = 1 - std::exp(-z * wn * t[k]) * (std::cos(wd * t[k]) + z / std::sqrt(1 - z * z) * std::sin(wd * t[k]));
    CHECK(s2.y[0](0, static_cast<Eigen::Index>(k)) == Approx(e).margin(1e-13));
  }
  // Initial response: e^{A t} x0, at unequal steps.
  const StateSpace so = second_order(wn, z);
  const Eigen::Vector2d x0(1.0, -2.0);
  const std::vector<double> tu{0.0, 0.01, 0.5, 0.51, 3.0};
  const TimeResponse r = initial_response(so, x0, tu);
  for (std::size_t k = 0; k < tu.size(); ++k) {
    const Eigen::MatrixXd At = so.A() * tu[k];
    const Eigen::Vector2d x = At.exp() * x0;
    CHECK((r.x[0].col(static_cast<Eigen::Index>(k)) - x).norm() <= 1e-13 * x.norm() + 1e-15);
  }
}

TEST_CASE("the exact step of the DC motor equals CVODE on the (linear) plant", "[time_response]") {
  using Motor = DcMotor<>;
  const StateSpace sys = linearize(Motor{}, Motor::State::Zero(), Motor::Input::Zero());
  const std::vector<double> t = linspace(0.0, 3.0, 61);
  const TimeResponse s = step_response(sys, t);
  SimulationOptions o;
  o.rtol = 1e-11;
  o.atol = 1e-13;
  const Trajectory tr = simulate(Motor{}, Motor::State::Zero(), [](double, const Motor::State&) { return Motor::Input(1.0); }, t, o);
  CHECK((s.x[0] - tr.x).norm() <= 1e-8 * tr.x.norm());
}

TEST_CASE("zoh is exact for a step: the discrete step equals the continuous one at the samples", "[time_response]") {
  const StateSpace c = second_order(2.0, 0.2);
  const double Ts = 0.05;
  const StateSpace d = c2d(c, Ts);
  std::vector<double> t;
  for (int k = 0; k <= 100; ++k) t.push_back(k * Ts);
  const TimeResponse sc = step_response(c, t), sd = step_response(d, t);
  CHECK((sc.y[0] - sd.y[0]).norm() <= 1e-12 * sc.y[0].norm());
  // The discrete impulse: y[0] = D, y[k] = C A^(k-1) B.
  const TimeResponse id = impulse_response(d, {0.0, Ts, 2 * Ts, 5 * Ts});
  CHECK(id.y[0](0, 0) == d.D()(0, 0));
  CHECK(id.y[0](0, 1) == Approx((d.C() * d.B())(0, 0)));
  CHECK(id.y[0](0, 3) == Approx((d.C() * Eigen::MatrixXd(d.A()).pow(4) * d.B())(0, 0)));
  CHECK_THROWS_WITH(step_response(d, {0.0, 0.07}), Contains("not a whole number of samples"));
}

TEST_CASE("step_info: closed forms of first and second order, invariant under a change of basis", "[time_response]") {
  const double a = 2.0;
  const StepInfo f = step_info(StateSpace(M({{-a}}), M({{3 * a}}), M({{1}}), M({{0}})));
  CHECK(f.steady_state == Approx(3.0));
  CHECK(*f.rise_time == Approx(std::log(9.0) / a).epsilon(1e-9));
  CHECK(*f.settling_time == Approx(std::log(50.0) / a).epsilon(1e-9));
  CHECK(f.overshoot_percent == 0.0);
  for (const double z : {0.1, 0.4, 0.7}) {
    const double wn = 5.0, wd = wn * std::sqrt(1 - z * z);
    const StepInfo s = step_info(second_order(wn, z));
    CHECK(s.overshoot_percent == Approx(100 * std::exp(-std::numbers::pi * z / std::sqrt(1 - z * z))).epsilon(1e-8));
    CHECK(s.peak_time == Approx(std::numbers::pi / wd).epsilon(1e-6));
    // The settling time: the last time the envelope-bounded response leaves the 2 % band.
    const StateSpace so = second_order(wn, z);
    const TimeResponse after = step_response(so, linspace(*s.settling_time, *s.settling_time + 20.0, 4001));
    CHECK((after.y[0].array() - 1.0).abs().maxCoeff() <= 0.02 + 1e-9);
    const TimeResponse just_before = step_response(so, linspace(0.0, *s.settling_time - 1e-6, 20001));
    CHECK((just_before.y[0].array() - 1.0).abs().maxCoeff() > 0.02);
    // Another state basis: the same numbers.
    const Eigen::Matrix2d T = (Eigen::Matrix2d() << 2.0, 1.0, -0.5, 3.0).finished();
    const StateSpace t(T.inverse() * so.A() * T, T.inverse() * so.B(), so.C() * T, so.D());
    const StepInfo st = step_info(t);
    CHECK(st.overshoot_percent == Approx(s.overshoot_percent).epsilon(1e-8));
    CHECK(*st.settling_time == Approx(*s.settling_time).epsilon(1e-8));
    CHECK(*st.rise_time == Approx(*s.rise_time).epsilon(1e-8));
  }
  // A non-minimum-phase system undershoots: (1 - s) / (s + 1)^2.
  const StateSpace nmp(M({{0, 1}, {-1, -2}}), M({{0}, {1}}), M({{1, -1}}), M({{0}}));
  CHECK(step_info(nmp).undershoot_percent > 10.0);
}

TEST_CASE("step_info: the same characteristics in a time unit from 1e-300 to 1e300", "[time_response][units]") {
  // Time in units of 1/k s: A and B k times as large, every time 1/k as long. In a time unit of
  // 1e200 the transfer function of a third-order lag has a gain of 1e600, and step_info refused
  // the model ("the gain is outside the double range"); in one of 1e-200 its DC gain underflowed
  // to 0, and step_info reported a zero at DC. The poles, zeros and DC gain now come from the
  // balanced model's transfer function.
  const std::vector<StateSpace> models{
      StateSpace(M({{-1, 1, 0}, {0, -2, 1}, {0, 0, -3}}), M({{0}, {0}, {4}}), M({{1, 0.5, 0}}), M({{0}})),  // 2 (s + 3) / ((s + 1) (s + 2) (s + 3))
      StateSpace(M({{0, 1, 0}, {-1, -0.02, 1}, {0, 0, -1}}), M({{0}, {0}, {0.5}}), M({{1, 0, 0}}), M({{0}})),  // lightly damped
      StateSpace(M({{0, 1}, {-2, -3}}), M({{0}, {1}}), M({{2, -1}}), M({{0}})),  // (2 - s) / ((s + 1) (s + 2)): an undershoot
  };
  for (const StateSpace& s : models) {
    const StepInfo ref = step_info(s);
    for (const double k : {1e-300, 1e-200, 1e-100, 1e100, 1e200, 1e300}) {
      CAPTURE(s.nx(), k);
      const StepInfo info = step_info(StateSpace(k * s.A(), k * s.B(), s.C(), s.D()));
      CHECK(info.steady_state == Approx(ref.steady_state).epsilon(1e-14));
      REQUIRE(info.rise_time);
      REQUIRE(info.settling_time);
      CHECK(*info.rise_time * k == Approx(*ref.rise_time).epsilon(1e-12));
      CHECK(*info.settling_time * k == Approx(*ref.settling_time).epsilon(1e-12));
      CHECK(info.overshoot_percent == Approx(ref.overshoot_percent).epsilon(1e-12).margin(1e-12));
      CHECK(info.undershoot_percent == Approx(ref.undershoot_percent).epsilon(1e-12).margin(1e-12));
      CHECK(info.peak == Approx(ref.peak).epsilon(1e-14));
      CHECK(info.peak_time * k == Approx(ref.peak_time).epsilon(1e-7));  // a flat peak: its time to sqrt(eps)
    }
  }
}

TEST_CASE("step_info: the undershoot and the peak are refined on the exact response (python-control's and MATLAB's cases)", "[time_response]") {
  // (1 - s) / (s^2 + s + 1) (python-control's timeresp_test, from MATLAB): y = 1 - e^(-t/2) (cos wt +
  // sqrt 3 sin wt), w = sqrt 3 / 2. y' = 0 at w t = pi/6 (the undershoot, 1 - sqrt 3 e^(-pi/(6 sqrt 3)))
  // and at w t = 7 pi / 6 (the peak 1 + sqrt 3 e^(-7 pi/(6 sqrt 3))). MATLAB's grid gives 28.0 % and
  // 1.208 at 4.282; the undershoot was read off plantkit's grid too (28.0166 %).
  const double r3 = std::sqrt(3.0), pi = std::numbers::pi;
  const StateSpace kpos(M({{0, 1}, {-1, -1}}), M({{0}, {1}}), M({{1, -1}}), M({{0}}));
  const StepInfo i = step_info(kpos);
  CHECK(i.undershoot_percent == Approx(100.0 * (r3 * std::exp(-pi / (6 * r3)) - 1.0)).epsilon(1e-9));
  CHECK(i.peak == Approx(1.0 + r3 * std::exp(-7 * pi / (6 * r3))).epsilon(1e-12));
  CHECK(i.peak_time == Approx(7 * pi / (3 * r3)).epsilon(1e-7));
  CHECK(i.overshoot_percent == Approx(100.0 * r3 * std::exp(-7 * pi / (6 * r3))).epsilon(1e-10));
  // The same with the sign of the gain turned: the peak is signed as y.
  const StepInfo n = step_info(StateSpace(kpos.A(), kpos.B(), -kpos.C(), kpos.D()));
  CHECK(n.peak == Approx(-i.peak).epsilon(1e-12));
  CHECK(n.undershoot_percent == Approx(i.undershoot_percent).epsilon(1e-12));
  // (1 - s) / (1 + s): y = 1 - 2 e^-t starts at -1, and |y| < 1 after. The peak (max |y|) is y(0)
  // = -1 at t = 0, as MATLAB's stepinfo has it (not the end of the time grid, where y < 1).
  const StepInfo a = step_info(StateSpace(M({{-1}}), M({{1}}), M({{2}}), M({{-1}})));
  CHECK(a.peak == Approx(-1.0).epsilon(1e-14));
  CHECK(a.peak_time == 0.0);
  CHECK(a.undershoot_percent == Approx(100.0).epsilon(1e-12));
  CHECK(a.overshoot_percent == 0.0);
  CHECK(*a.rise_time == Approx(std::log(9.0)).epsilon(1e-9));
  CHECK(*a.settling_time == Approx(std::log(100.0)).epsilon(1e-9));
  // A constant response (python-control's test_step_info_nonstep, from MATLAB): a static gain of
  // +-1, and a state that nothing reads beside D = 2. Its peak is at t = 0, the first time it is
  // reached (it was some grid time: 6.65 s, 4.65 s).
  for (const StateSpace& c : {StateSpace(Eigen::MatrixXd(0, 0), Eigen::MatrixXd(0, 1), Eigen::MatrixXd(1, 0), M({{1}})),
                              StateSpace(Eigen::MatrixXd(0, 0), Eigen::MatrixXd(0, 1), Eigen::MatrixXd(1, 0), M({{-1}})),
                              StateSpace(M({{-1}}), M({{1}}), M({{0}}), M({{2}}))}) {
    const StepInfo k = step_info(c);
    CHECK(k.peak == c.D()(0, 0));
    CHECK(k.peak_time == 0.0);
    CHECK(k.overshoot_percent == 0.0);
    CHECK(k.undershoot_percent == 0.0);
  }
}

TEST_CASE("step_info: light damping and mixed time scales (the grid resolves every swing)", "[time_response]") {
  const double pi = std::numbers::pi;
  // zeta = 0.001: 637 periods before settling, which the 2000-point grid sampled 3 times a period;
  // it took the fifth swing's crest (97.21 %) for the first (99.69 %), and a crest between its
  // points for inside the band (settling 3880.12 s). The settling time: mpmath's root of
  // |y - 1| = 0.02 at the last crest that leaves the band.
  for (const double z : {0.001, 0.003, 0.006}) {
    const StateSpace s = second_order(1.0, z);
    const StepInfo i = step_info(s);
    const double wd = std::sqrt(1 - z * z);
    CHECK(i.overshoot_percent == Approx(100 * std::exp(-pi * z / wd)).epsilon(1e-10));
    CHECK(i.peak_time == Approx(pi / wd).epsilon(1e-6));
    if (z == 0.001) CHECK(*i.settling_time == Approx(3911.3232289755148668).epsilon(1e-12));
    // Out of the band just before the settling time, within it after (on the last crests).
    const TimeResponse before = step_response(s, linspace(*i.settling_time - 8.0, *i.settling_time - 1e-7, 8001));
    CHECK((before.y[0].array() - 1.0).abs().maxCoeff() > 0.02);
    const TimeResponse after = step_response(s, linspace(*i.settling_time, *i.settling_time + 40.0, 40001));
    CHECK((after.y[0].array() - 1.0).abs().maxCoeff() <= 0.02 + 1e-12);
  }
  // G = 1/(100 s + 1) - 50 s/(s^2 + s + 100) (found by checking plantkit against python-control's
  // cases): the fast pair swings to -4.63 at 0.15 s and +3.96 at 0.47 s, long before the slow lag
  // settles; its period, 0.63 s, was 3 grid points, and the peak came out as +2.90 at 1.10 s.
  // mpmath's extremes of the exact response.
  const StateSpace mixed(M({{-0.01, 0, 0}, {0, 0, 1}, {0, -100, -1}}), M({{0.01}, {0}, {1}}), M({{1, 0, -50}}), M({{0}}));
  const StepInfo m = step_info(mixed);
  CHECK(m.peak == Approx(-4.6319386912328797).epsilon(1e-12));
  CHECK(m.peak_time == Approx(0.15224645203036152).epsilon(1e-7));
  CHECK(m.undershoot_percent == Approx(463.19386912328797).epsilon(1e-12));
  CHECK(m.overshoot_percent == Approx(296.38003462353954).epsilon(1e-12));
  CHECK(*m.rise_time == Approx(0.0191054).epsilon(1e-5));  // the exact response's root, to 6 digits
}

TEST_CASE("step_info: a discrete model keeps every sample when its horizon grows (python-control's kind of case)", "[time_response][discrete]") {
  // (z - c) / (z^2 + a1 z + a0), Ts = 1: too slow to settle within response_times' first horizon,
  // whose times were doubled, keeping every other sample; the first, y[1] = 1, is the peak of each.
  // The reference applies step_info's definitions to the recursion run in long double.
  for (const auto& [a1, a0, c] : {std::array{-0.5, 0.06, 1.5}, std::array{-0.7, 0.12, 2.0}, std::array{-0.5, 0.06, 0.9},
                                  std::array{-0.7, 0.12, 0.9}, std::array{-0.4, 0.03, 0.9}}) {
    const StateSpace sys(M({{-a1, -a0}, {1, 0}}), M({{1}, {0}}), M({{1, -c}}), M({{0}}), 1.0);
    using L = long double;
    std::vector<L> y;
    L x1 = 0, x2 = 0;
    for (int k = 0; k < 400; ++k) {
      y.push_back(x1 - L(c) * x2);
      const L n1 = -L(a1) * x1 - L(a0) * x2 + 1;
      x2 = x1, x1 = n1;
    }
    const L yss = (1 - L(c)) / (1 + L(a1) + L(a0)), s = yss > 0 ? 1 : -1;
    const auto first = [&](L level) {
      for (std::size_t k = 0; k < y.size(); ++k)
        if (s * y[k] >= level * s * yss) return static_cast<double>(k);
      return -1.0;
    };
    std::size_t last_out = 0;
    L high = s * y[0], low = -s * y[0], peak = 0;
    double peak_time = 0;
    for (std::size_t k = 0; k < y.size(); ++k) {
      if (std::abs(y[k] - yss) > 0.02L * s * yss) last_out = k;
      high = std::max(high, s * y[k]), low = std::max(low, -s * y[k]);
      if (std::abs(y[k]) > std::abs(peak)) peak = y[k], peak_time = static_cast<double>(k);
    }
    const StepInfo info = step_info(sys);
    INFO("c = " << c << ", a1 = " << a1 << ", a0 = " << a0);
    CHECK(info.steady_state == Approx(static_cast<double>(yss)).epsilon(1e-14));
    REQUIRE(info.rise_time);
    CHECK(*info.rise_time == first(0.9L) - first(0.1L));
    REQUIRE(info.settling_time);
    CHECK(*info.settling_time == static_cast<double>(last_out + 1));
    CHECK(info.overshoot_percent == Approx(static_cast<double>(std::max(L(0), (high - s * yss) / (s * yss) * 100))).margin(1e-10));
    CHECK(info.undershoot_percent == Approx(static_cast<double>(std::max(L(0), low / (s * yss) * 100))).margin(1e-10));
    if (std::abs(peak) > std::abs(yss) * (1 + 1e-9L)) {  // an extreme (where |y| only approaches |y_ss|, the peak is the horizon's end)
      CHECK(info.peak == Approx(static_cast<double>(peak)).epsilon(1e-14));
      CHECK(info.peak_time == peak_time);
    }
  }
}

TEST_CASE("step_info: a discrete response settles only where the whole end of its grid is in the band", "[time_response][discrete]") {
  // Poles -0.986417 +- 0.156044j (|z| = 0.99869) and -0.933357, a zero at -0.340607, Ts = 1: the
  // horizon stopped growing where its last sample happened to lie within a quarter of the band,
  // and the settling time came out at 5312 samples; the response leaves the 2 % band until 6225
  // (a helper's differential test). Reference: step_info's definitions on the recursion run in
  // long double for 20000 samples (|z|^20000 = 4e-12, and the first swing is 93 times y_ss).
  const StateSpace sys(M({{-2.9061910824924269, -2.8387268788831919, -0.93090075474102318}, {1, 0, 0}, {0, 1, 0}}), M({{1}, {0}, {0}}),
                       M({{0, 0.035380398095981841, 0.01205082798363746}}), M({{0}}), 1.0);
  using L = long double;
  L x[3] = {0, 0, 0};
  std::vector<L> y;
  for (int k = 0; k < 20000; ++k) {
    y.push_back(L(sys.C()(0, 1)) * x[1] + L(sys.C()(0, 2)) * x[2]);
    const L n0 = L(sys.A()(0, 0)) * x[0] + L(sys.A()(0, 1)) * x[1] + L(sys.A()(0, 2)) * x[2] + 1;
    x[2] = x[1], x[1] = x[0], x[0] = n0;
  }
  const L yss = 0.0061793051443528304L;  // C (I - A)^-1 B in 40-digit mpmath
  std::size_t last_out = 0;
  L high = y[0];
  for (std::size_t k = 0; k < y.size(); ++k) {
    if (std::abs(y[k] - yss) > 0.02L * std::abs(yss)) last_out = k;
    high = std::max(high, y[k]);
  }
  const StepInfo info = step_info(sys);
  CHECK(info.steady_state == Approx(static_cast<double>(yss)).epsilon(1e-14));
  REQUIRE(info.settling_time);
  CHECK(*info.settling_time == static_cast<double>(last_out + 1));
  CHECK(last_out + 1 == 6226);
  CHECK(info.overshoot_percent == Approx(static_cast<double>((high - yss) / yss * 100)).epsilon(1e-9));
}

TEST_CASE("step_info: the steady state where poles cluster near z = 1 is the model's DC gain to rounding", "[time_response][discrete]") {
  // Poles 0.999425, 0.999664, 0.997863 and -0.605379, zeros 0.743946 and 0.861062, Ts = 0.1: the
  // transfer function's gain times (1 - z_i) / (1 - p_i) came out 9.7e-7 off C (I - A)^-1 B, and
  // the rise and settling levels with it (a helper's differential test: 12 of 600 random discrete
  // models with poles near 1). Reference: C (I - A)^-1 B in 40-digit mpmath.
  const StateSpace sys(M({{2.3915735856005758, -1.1796153605649626, -0.81549346901932029, 0.60353524332197794},
                          {1, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, 0}}),
                       M({{1}, {0}, {0}, {0}}), M({{0, 0.12023979607708386, -0.192985851385089, 0.077023664592104357}}), M({{0}}), 0.1);
  CHECK(step_info(sys).steady_state == Approx(6464289.4854278341).epsilon(1e-14));
  // The same model in other units of its states (powers of 2 from 2^-20 to 2^30, exact): the
  // same value.
  const Eigen::Vector4d d(0x1p-20, 1.0, 0x1p+30, 0x1p-7);
  const StateSpace scaled(d.asDiagonal().inverse() * sys.A() * d.asDiagonal(), d.asDiagonal().inverse() * sys.B(),
                          sys.C() * d.asDiagonal(), sys.D(), 0.1);
  CHECK(step_info(scaled).steady_state == Approx(6464289.4854278341).epsilon(1e-14));
}

TEST_CASE("time responses: refusals", "[time_response]") {
  const StateSpace lag(M({{-1}}), M({{1}}), M({{1}}), M({{0}}));
  CHECK_THROWS_WITH(step_response(lag, {0.0, 1.0, 0.5}), Contains("time 2 = 0.5"));
  CHECK_THROWS_AS(step_response(lag, {-1.0}), std::invalid_argument);
  CHECK_THROWS_AS(impulse_response(lag, {std::nan("")}), std::invalid_argument);
  CHECK_THROWS_AS(initial_response(lag, Eigen::VectorXd::Zero(2), {0.0}), std::invalid_argument);
  CHECK_THROWS_AS(step_info(StateSpace(M({{1}}), M({{1}}), M({{1}}), M({{0}}))), ControlError);
  CHECK_THROWS_AS(step_info(StateSpace(M({{-1}}), M({{1, 1}}), M({{1}}), M({{0, 0}}))), std::invalid_argument);
  CHECK_THROWS_AS(step_info(StateSpace(M({{-1, 0}, {0, -2}}), M({{1}, {1}}), M({{1, -2}}), M({{0}}))), std::domain_error);
  CHECK_THROWS_AS(response_times(lag, 1), std::invalid_argument);
  CHECK_THROWS_WITH(step_response(StateSpace(M({{800}}), M({{1}}), M({{1}}), M({{0}})), {0.0, 10.0}), Contains("overflows"));
  // A stiff lag is still exact: the step of x' = -a x + u is (1 - e^{-a t}) / a (Eigen's
  // exponential gave 0 for a = 1e20, and 0.78e-16 for a = 1e16).
  for (const double a : {1e16, 1e20, 1e200}) {
    const TimeResponse r = step_response(StateSpace(M({{-a}}), M({{1}}), M({{1}}), M({{0}})), {0.0, 1.0});
    CHECK(r.y[0](0, 1) == Approx(1.0 / a).epsilon(1e-14));
  }
  // |A h| beyond the double range: said, not "the state overflows" (the step response of a = -1e300
  // is 1e-300, but its exponential over h = 1e10 cannot be formed).
  CHECK_THROWS_WITH(step_response(StateSpace(M({{-1e300}}), M({{1}}), M({{1}}), M({{0}})), {0.0, 1e10}),
                    Contains("far beyond the model's time scales"));
}

TEST_CASE("step, impulse and initial responses: the states' units change the states by those units, and the outputs not at all",
          "[time_response][units]") {
  // x = T xs with T = diag(10^-5 .. 10^5): As = T^-1 A T, Bs = T^-1 B, Cs = C T, xs0 = T^-1 x0. The
  // outputs are the same; the previous library took the exponential in the given units, where A's
  // entries are 10^10 apart, and lost up to 7 digits of y (7.5e-7 relative on random models).
  std::mt19937 gen(2312);
  std::normal_distribution<double> nd;
  std::uniform_real_distribution<double> expo(-5.0, 5.0);
  for (int trial = 0; trial < 30; ++trial) {
    const Eigen::Index n = 2 + trial % 5, m = 1 + trial % 2;
    Eigen::MatrixXd A(n, n), B(n, m), C(2, n), D = Eigen::MatrixXd::Zero(2, m);
    for (Eigen::Index i = 0; i < A.size(); ++i) A.data()[i] = nd(gen);
    for (Eigen::Index i = 0; i < B.size(); ++i) B.data()[i] = nd(gen);
    for (Eigen::Index i = 0; i < C.size(); ++i) C.data()[i] = nd(gen);
    A -= (A.eigenvalues().real().maxCoeff() + 0.5) * Eigen::MatrixXd::Identity(n, n);
    Eigen::VectorXd T(n), x0(n);
    for (Eigen::Index i = 0; i < n; ++i) T(i) = std::pow(10.0, std::round(expo(gen))), x0(i) = nd(gen);
    const StateSpace sys(A, B, C, D);
    const StateSpace scaled(T.cwiseInverse().asDiagonal() * A * T.asDiagonal(), T.cwiseInverse().asDiagonal() * B,
                            C * T.asDiagonal(), D);
    const std::vector<double> t = linspace(0.0, 8.0, 9);
    INFO("trial " << trial << " n = " << n << " units " << T.transpose());
    const auto same = [&](const TimeResponse& a, const TimeResponse& b) {
      for (std::size_t j = 0; j < a.y.size(); ++j) {
        const double top = a.y[j].cwiseAbs().maxCoeff();
        CHECK((a.y[j] - b.y[j]).cwiseAbs().maxCoeff() <= 1e-12 * top);
        CHECK((T.asDiagonal() * b.x[j] - a.x[j]).cwiseAbs().maxCoeff() <= 1e-12 * a.x[j].cwiseAbs().maxCoeff());
      }
    };
    same(step_response(sys, t), step_response(scaled, t));
    same(impulse_response(sys, t), impulse_response(scaled, t));
    same(initial_response(sys, x0, t), initial_response(scaled, T.cwiseInverse().asDiagonal() * x0, t));
  }
}

TEST_CASE("step_info: an integrator behind unobservable modes has no steady state", "[time_response][regression]") {
  // G = 0.063984 / s, realised with two unobservable states: its pole came out at -5e-29 and
  // step_info returned a steady state of 1.27e27 (found by a differential check).
  const StateSpace s(M({{0, 0, 0}, {1.693, 0, 0}, {0.962, 0, 0}}), M({{-0.516}, {0.698}, {-0.454}}), M({{-0.124, 0, 0}}), M({{0}}));
  CHECK_THROWS_MATCHES(step_info(s), ControlError,
                       Catch::Predicate<ControlError>([](const ControlError& e) { return e.reason() == ControlFailure::not_stable; }));
}
