// Uses an installed plantkit as a user's project would: a plant of the user's own, run through
// the generic machinery, and one of plantkit's plants. Exits non-zero on any disagreement.
#include <cmath>
#include <cstdio>
#include <numbers>

#include <plantkit/plantkit.hpp>

namespace {

/// Parameters of the user's plant, outside the scalar template so that every MassSpringDamper<T>
/// takes the same struct.
struct MassSpringDamperParams {
  double m = 1.0, c = 0.5, k = 4.0;
};

/// m q'' + c q' + k q = u: a user's plant, rebindable so that the Jacobian check can use autodiff.
template <typename T = double>
class MassSpringDamper {
 public:
  using Params = MassSpringDamperParams;
  using Scalar = T;
  static constexpr int nx = 2, nu = 1, ny = 1;
  using State = Eigen::Matrix<T, nx, 1>;
  using Input = Eigen::Matrix<T, nu, 1>;
  using Output = Eigen::Matrix<T, ny, 1>;
  template <typename U>
  using rebind = MassSpringDamper<U>;
  static constexpr std::array<plantkit::SignalInfo, nx> states{{{"q", "m", "position"}, {"v", "m/s", "velocity"}}};
  static constexpr std::array<plantkit::SignalInfo, nu> inputs{{{"F", "N", "force"}}};
  static constexpr std::array<plantkit::SignalInfo, ny> outputs{{{"q", "m", "position"}}};

  explicit MassSpringDamper(const Params& p = {}) : p_(p) {}
  const Params& params() const { return p_; }
  State f(const State& x, const Input& u) const {
    State xd;
    xd << x(1), (u(0) - p_.c * x(1) - p_.k * x(0)) / p_.m;
    return xd;
  }
  Output h(const State& x, const Input&) const { return x.template head<1>(); }
  Eigen::Matrix<T, 2, 2> dfdx(const State&, const Input&) const {
    Eigen::Matrix<T, 2, 2> A;
    A << T(0), T(1), T(-p_.k / p_.m), T(-p_.c / p_.m);
    return A;
  }
  Eigen::Matrix<T, 2, 1> dfdu(const State&, const Input&) const { return {T(0), T(1 / p_.m)}; }
  Eigen::Matrix<T, 1, 2> dhdx(const State&, const Input&) const { return {T(1), T(0)}; }
  Eigen::Matrix<T, 1, 1> dhdu(const State&, const Input&) const { return Eigen::Matrix<T, 1, 1>::Zero(); }

 private:
  Params p_;
};

}  // namespace

int main() {
  int failures = 0;
  const auto expect = [&](bool ok, const char* what) {
    std::printf("%s: %s\n", ok ? "ok" : "FAILED", what);
    failures += ok ? 0 : 1;
  };

  const MassSpringDamper<> msd;
  const auto check = plantkit::check_jacobians(msd, {0.1, -0.2}, MassSpringDamper<>::Input(1.0));
  expect(check.autodiff_checked && check.passed(), "a user's plant passes check_jacobians");
  const auto m = plantkit::linearize(msd, MassSpringDamper<>::State::Zero(), MassSpringDamper<>::Input::Zero());
  expect(plantkit::stability(m).verdict == plantkit::Stability::asymptotically_stable, "damped oscillator is stable");

  const plantkit::Manipulator<> arm;
  const auto t = plantkit::trim(arm, plantkit::TrimSpec<plantkit::Manipulator<>>::hold_state({std::numbers::pi / 4, 0.0}));
  const auto& p = arm.params();
  expect(std::abs(t.u(0) - p.first_moment() * p.g * std::cos(std::numbers::pi / 4)) < 1e-9, "trim finds u0");
  // CVODE through the installed library: the DC motor settles at K / (b R + K^2) under 1 V.
  const plantkit::DcMotor<> motor;
  const auto tr = plantkit::simulate(motor, plantkit::DcMotor<>::State::Zero(),
                                     plantkit::constant_input<plantkit::DcMotor<>>(plantkit::DcMotor<>::Input(1.0)),
                                     plantkit::output_times(0.0, 10.0, 1.0));
  const auto& q = motor.params();
  expect(std::abs(tr.x(1, tr.x.cols() - 1) - q.K / (q.b * q.R + q.K * q.K)) < 1e-6, "simulate reaches the steady speed");
  const auto free_msd = plantkit::simulate(msd, {1.0, 0.0}, [](double, const MassSpringDamper<>::State&) { return 0.0; },
                                           plantkit::output_times(0.0, 30.0, 15.0));
  expect(free_msd.x.col(2).norm() < 0.01 && free_msd.stats.steps > 0, "a user's plant simulates and decays");
  std::printf("%s\n", plantkit::version_line().c_str());
  return failures == 0 ? 0 : 1;
}
