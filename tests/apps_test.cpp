// The programs, run as a user runs them: JSON checked against closed forms derived independently
// of the library, and every kind of bad input exits 2 with one line on stderr and nothing on stdout.

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "plantkit/plantkit.hpp"
#include "app_runner.hpp"

using nlohmann::json;
using namespace apps_test;

namespace {

Eigen::MatrixXd matrix(const json& j) {
  const auto rows = static_cast<Eigen::Index>(j.size());
  const auto cols = rows ? static_cast<Eigen::Index>(j[0].size()) : 0;
  Eigen::MatrixXd M(rows, cols);
  for (Eigen::Index r = 0; r < rows; ++r)
    for (Eigen::Index c = 0; c < cols; ++c) M(r, c) = j[static_cast<std::size_t>(r)][static_cast<std::size_t>(c)].get<double>();
  return M;
}

void check_close(const Eigen::MatrixXd& actual, const Eigen::MatrixXd& expected, double tol) {
  INFO("actual:\n" << actual << "\nexpected:\n" << expected);
  REQUIRE(actual.rows() == expected.rows());
  REQUIRE(actual.cols() == expected.cols());
  for (Eigen::Index r = 0; r < actual.rows(); ++r)
    for (Eigen::Index c = 0; c < actual.cols(); ++c)
      CHECK(std::abs(actual(r, c) - expected(r, c)) <= tol * std::max(1.0, std::abs(expected(r, c))));
}

std::vector<double> real_parts(const json& eigs) {
  std::vector<double> re;
  for (const auto& e : eigs) re.push_back(e["re"].get<double>());
  return re;
}

}  // namespace

TEST_CASE("apps: plantkit-cart-pendulum linearize --format json is the closed-form upright model", "[apps][cart_pendulum]") {
  const double M = 2.0, m = 0.5, l = 0.8, g = 9.81;
  const json j = run_json("plantkit-cart-pendulum", {"linearize", "--param", "M=2", "--param", "m=0.5",
                                                     "--param", "l=0.8", "--format", "json"});
  CHECK(j["plant"] == "cart_pendulum");
  CHECK(j["parameters"] == json({{"M", 2.0}, {"m", 0.5}, {"l", 0.8}, {"g", 9.81}}));
  CHECK(j["states"] == json({"theta", "theta_dot", "x", "x_dot"}));
  CHECK(j["inputs"] == json({"u"}));
  CHECK(j["outputs"] == json({"theta", "x"}));
  CHECK(j["equilibrium"] == true);
  CHECK(j["residual"] == json({0.0, 0.0, 0.0, 0.0}));
  Eigen::Matrix4d A;
  A << 0, 1, 0, 0, (M + m) * g / (M * l), 0, 0, 0, 0, 0, 0, 1, -m * g / M, 0, 0, 0;
  check_close(matrix(j["A"]), A, 1e-14);
  check_close(matrix(j["B"]), Eigen::Vector4d(0, -1 / (M * l), 0, 1 / M), 1e-14);
  Eigen::Matrix<double, 2, 4> C;
  C << 1, 0, 0, 0, 0, 0, 1, 0;
  check_close(matrix(j["C"]), C, 0.0);
  check_close(matrix(j["D"]), Eigen::Vector2d::Zero(), 0.0);
  const auto re = real_parts(j["eigenvalues"]);
  REQUIRE(re.size() == 4);
  CHECK(re[0] == Approx(std::sqrt((M + m) * g / (M * l))).epsilon(1e-12));
  CHECK(j["stability"] == "unstable");
}

TEST_CASE("apps: the JSON numbers read back to the library's doubles, bit for bit", "[apps]") {
  const json j = run_json("plantkit-cart-pendulum", {"linearize", "--x0", "0.3,-1.25,2,0.5", "--u0", "1.5",
                                                     "--format", "json"});
  const plantkit::CartPendulum<> plant;
  const auto m = plantkit::linearize(plant, plantkit::CartPendulum<>::State(0.3, -1.25, 2, 0.5),
                                     plantkit::CartPendulum<>::Input(1.5));
  const Eigen::MatrixXd A = matrix(j["A"]);
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) CHECK(A(r, c) == m.A(r, c) + 0.0);
  for (int i = 0; i < 4; ++i) CHECK(j["residual"][static_cast<std::size_t>(i)].get<double>() == m.residual(i));
  CHECK(j["equilibrium"] == false);
}

TEST_CASE("apps: off an equilibrium the program warns on stderr and still answers", "[apps]") {
  const Run r = run("plantkit-manipulator", {"linearize", "--x0", "0.5,0"});
  CHECK(r.rc == 0);
  CHECK_THAT(r.err, Catch::Contains("warning: the operating point is not an equilibrium"));
  CHECK_THAT(r.out, Catch::Contains("NOT an equilibrium"));
}

TEST_CASE("apps: plantkit-manipulator linearize trims u0 at theta_bar and matches the closed forms", "[apps][manipulator]") {
  // Default: theta_bar = pi/4; the notes' variant M = 3.5, m = 0.6 reproduces their numbers.
  for (const auto& [M, m] : {std::pair{3.52, 0.66}, std::pair{3.5, 0.6}}) {
    const double l = 1.4, lc = 0.5, B = 0.01, g = 9.81, th = std::numbers::pi / 4;
    const double I = M * lc * lc + m * l * l, W = (M * lc + m * l) * g;
    const json j = run_json("plantkit-manipulator", {"linearize", "--param", "M=" + std::to_string(M), "--param",
                                                     "m=" + std::to_string(m), "--format", "json"});
    CHECK(j["x0"][0].get<double>() == Approx(th).epsilon(1e-15));
    CHECK(j["u0"][0].get<double>() == Approx(W * std::cos(th)).epsilon(1e-13));
    Eigen::Matrix2d A;
    A << 0, 1, W * std::sin(th) / I, -B / I;
    check_close(matrix(j["A"]), A, 1e-13);
    check_close(matrix(j["B"]), Eigen::Vector2d(0, 1 / I), 1e-14);  // u0 never enters B
    CHECK(j["equilibrium"] == true);
    CHECK(j["stability"] == "unstable");
  }
  const json notes = run_json("plantkit-manipulator", {"linearize", "--param", "M=3.5", "--param", "m=0.6", "--format", "json"});
  CHECK(notes["u0"][0].get<double>() == Approx(17.9661).margin(5e-5));
  CHECK(notes["A"][1][0].get<double>() == Approx(8.7597).margin(5e-5));
  CHECK(notes["B"][1][0].get<double>() == Approx(0.4876).margin(5e-5));
  // --theta-bar: at rest straight up no torque is needed.
  const json up = run_json("plantkit-manipulator", {"linearize", "--theta-bar", "1.5707963267948966", "--format", "json"});
  CHECK(std::abs(up["u0"][0].get<double>()) <= 1e-12);
}

TEST_CASE("apps: plantkit-dc-motor linearize is the textbook model and marginally stable", "[apps][dc_motor]") {
  const double J = 0.02, b = 0.05, K = 0.02, R = 1.0, L = 0.03;
  const json j = run_json("plantkit-dc-motor", {"linearize", "--format", "json"});
  Eigen::Matrix3d A;
  A << 0, 1, 0, 0, -b / J, K / J, 0, -K / L, -R / L;
  check_close(matrix(j["A"]), A, 1e-15);
  check_close(matrix(j["B"]), Eigen::Vector3d(0, 0, 1 / L), 1e-15);
  CHECK(j["stability"] == "marginally_stable");
  // The roots of J L s^2 + (J R + b L) s + (b R + K^2), and 0.
  const double a2 = J * L, a1 = J * R + b * L, a0 = b * R + K * K;
  const double disc = std::sqrt(a1 * a1 - 4 * a2 * a0);
  const auto re = real_parts(j["eigenvalues"]);
  REQUIRE(re.size() == 3);
  CHECK(std::abs(re[0]) <= 1e-12);
  CHECK(re[1] == Approx((-a1 + disc) / (2 * a2)).epsilon(1e-12));
  CHECK(re[2] == Approx((-a1 - disc) / (2 * a2)).epsilon(1e-12));
}

TEST_CASE("apps: plantkit-exercises answers 1.1 to 1.5 in order", "[apps][exercises]") {
  const json j = run_json("plantkit-exercises", {"--format", "json"});
  const auto& ex = j["exercises"];
  REQUIRE(ex.size() == 5);
  const std::vector<std::string> ids{"1.1", "1.2", "1.3", "1.4", "1.5"};
  for (std::size_t i = 0; i < ids.size(); ++i) CHECK(ex[i]["id"] == ids[i]);
  CHECK(ex[0]["linearization"]["stability"] == "marginally_stable");
  CHECK(ex[3]["linearization"]["stability"] == "unstable");
  CHECK(ex[4]["linearization"]["stability"] == "unstable");
  CHECK(ex[3]["linearization"]["A"][1][0].get<double>() == Approx(1.3 * 9.81 / 0.3).epsilon(1e-14));
  CHECK(ex[4]["linearization"]["u0"][0].get<double>() ==
        Approx((3.52 * 0.5 + 0.66 * 1.4) * 9.81 * std::cos(std::numbers::pi / 4)).epsilon(1e-13));
  // 1.2 and 1.3 list the equilibria that trim finds.
  REQUIRE(ex[1]["equilibria"].size() == 2);
  CHECK(std::abs(ex[1]["equilibria"][0]["x"][0].get<double>()) <= 1e-12);
  CHECK(ex[1]["equilibria"][1]["x"][0].get<double>() == Approx(std::numbers::pi).epsilon(1e-12));
  REQUIRE(ex[2]["equilibria"].size() == 2);
  CHECK(ex[2]["equilibria"][1]["stability"] == "asymptotically_stable");  // hanging down, with friction
  const Run text = run("plantkit-exercises", {});
  CHECK(text.rc == 0);
  CHECK(text.out.find("Exercise 1.1") < text.out.find("Exercise 1.5"));
}

TEST_CASE("apps: --help and --version exit 0", "[apps]") {
  for (const std::string prog : {"plantkit-dc-motor", "plantkit-cart-pendulum", "plantkit-manipulator", "plantkit-exercises"}) {
    const Run v = run(prog, {"--version"});
    CHECK(v.rc == 0);
    CHECK_THAT(v.out, Catch::Contains("plantkit " + plantkit::version()));
    const Run h = run(prog, {"--help"});
    CHECK(h.rc == 0);
    CHECK_THAT(h.out, Catch::Contains("--version"));
  }
}

TEST_CASE("apps: every kind of bad input exits 2 with one line on stderr and nothing on stdout", "[apps][errors]") {
  struct Case {
    std::string program;
    std::vector<std::string> args;
    std::string message;  // part of the one line
  };
  const std::vector<Case> cases{
      {"plantkit-cart-pendulum", {"linearize", "--bogus"}, "--bogus"},
      {"plantkit-cart-pendulum", {}, "subcommand"},
      {"plantkit-cart-pendulum", {"linearize", "--param", "q=1"}, "unknown parameter 'q'"},
      {"plantkit-cart-pendulum", {"linearize", "--param", "M"}, "expected NAME=VALUE"},
      {"plantkit-cart-pendulum", {"linearize", "--param", "M=abc"}, "'abc' is not a number"},
      {"plantkit-cart-pendulum", {"linearize", "--param", "M=1kg"}, "'1kg' is not a number"},
      {"plantkit-cart-pendulum", {"linearize", "--param", "M=nan"}, "not a finite number"},
      {"plantkit-cart-pendulum", {"linearize", "--param", "m=inf"}, "not a finite number"},
      {"plantkit-cart-pendulum", {"linearize", "--param", "M=-1"}, "parameter M (cart mass) = -1"},
      {"plantkit-cart-pendulum", {"linearize", "--param", "l=0"}, "must be finite and > 0"},
      {"plantkit-dc-motor", {"linearize", "--param", "L=0"}, "parameter L"},
      {"plantkit-dc-motor", {"linearize", "--param", "b=-0.1"}, ">= 0"},
      {"plantkit-manipulator", {"linearize", "--param", "lc=3"}, "lc <= l"},
      {"plantkit-cart-pendulum", {"linearize", "--x0", "0,0,0"}, "expected 4 comma-separated values"},
      {"plantkit-cart-pendulum", {"linearize", "--x0", "0,0,0,0,0"}, "got 5"},
      {"plantkit-cart-pendulum", {"linearize", "--x0", "0,,0,0"}, "--x0 entry 2: empty value"},
      {"plantkit-cart-pendulum", {"linearize", "--x0", "0,nan,0,0"}, "not a finite number"},
      {"plantkit-cart-pendulum", {"linearize", "--u0", "1,2"}, "expected 1 value"},
      {"plantkit-dc-motor", {"linearize", "--u0", "inf"}, "not a finite number"},
      {"plantkit-manipulator", {"linearize", "--theta-bar", "pi"}, "--theta-bar"},
      {"plantkit-manipulator", {"linearize", "--theta-bar", "1", "--x0", "1,0"}, "excludes"},
      {"plantkit-cart-pendulum", {"linearize", "--format", "xml"}, "xml"},
      {"plantkit-exercises", {"--format", "yaml"}, "yaml"},
      {"plantkit-exercises", {"extra"}, "extra"},
      // Models that double precision cannot hold name the parameter or the operating point.
      {"plantkit-dc-motor", {"linearize", "--param", "J=1e-310"}, "--param J: '1e-310' underflows"},
      // The number parser (issue 9): exactly the decimal forms, underflow called underflow.
      {"plantkit-dc-motor", {"linearize", "--u0", "+-1"}, "--u0 entry 1: '+-1' is not a number"},
      {"plantkit-dc-motor", {"linearize", "--u0", "0x10"}, "'0x10' is not a number"},
      {"plantkit-dc-motor", {"linearize", "--u0", "1e"}, "'1e' is not a number"},
      {"plantkit-dc-motor", {"linearize", "--u0", "."}, "'.' is not a number"},
      {"plantkit-dc-motor", {"linearize", "--u0", ""}, "--u0 entry 1: empty value"},
      {"plantkit-dc-motor", {"linearize", "--x0", ""}, "--x0 entry 1: empty value"},
      {"plantkit-dc-motor", {"linearize", "--u0", "1e-400"}, "'1e-400' underflows"},
      {"plantkit-dc-motor", {"linearize", "--u0", "-4.9e-324"}, "underflows"},
      {"plantkit-dc-motor", {"linearize", "--u0", "1e400"}, "'1e400' overflows"},
      {"plantkit-dc-motor", {"linearize", "--u0", "-Infinity"}, "not a finite number"},
      {"plantkit-manipulator", {"linearize", "--theta-bar", ""}, "--theta-bar: empty value"},
      // Parameters checked with what the plant derives from them.
      {"plantkit-dc-motor", {"linearize", "--param", "J=1e-300", "--param", "b=1e10"}, "-b / J = -inf overflows"},
      {"plantkit-dc-motor", {"simulate", "--x0", "0,0,0", "--t-end", "1", "--param", "L=1e-309"}, "'1e-309' underflows"},
      {"plantkit-manipulator", {"linearize", "--param", "l=1e300", "--x0", "0,0"}, "l = 1e+300"},
      {"plantkit-manipulator", {"linearize", "--param", "l=1e300", "--theta-bar", "0.5"}, "l = 1e+300"},
      {"plantkit-dc-motor", {"linearize", "--param", "J=1e10", "--param", "b=1e-300"}, "is subnormal"},
      {"plantkit-dc-motor", {"linearize", "--u0", "1e308"}, "caused by the operating point"},
      {"plantkit-dc-motor", {"linearize", "--u0", "1e308", "--format", "json"}, "overflows"},
      {"plantkit-cart-pendulum", {"linearize", "--param", "M=1e-200"}, "caused by parameter M = 1e-200"},
      {"plantkit-dc-motor", {"bode", "--points", "1"}, "--points must be a whole number"},
      {"plantkit-dc-motor", {"bode", "--points", "2.5"}, "--points must be a whole number"},
      {"plantkit-dc-motor", {"margin", "--sample-time", "0"}, "--sample-time must be > 0"},
      {"plantkit-dc-motor", {"bode", "--sample-time", "nan"}, "not a finite number"},
      {"plantkit-dc-motor", {"step", "--t-end", "-1"}, "--t-end must be > 0"},
      {"plantkit-dc-motor", {"impulse", "--points", "0"}, "--points must be a whole number"},
      {"plantkit-cart-pendulum", {"compare", "--dx0", "0.1,0"}, "--dx0: expected 4"},
      {"plantkit-cart-pendulum", {"compare", "--amplitudes", "1,x"}, "--amplitudes entry 2"},
  };
  for (const auto& c : cases) {
    std::string argv;
    for (const auto& a : c.args) argv += " " + a;
    INFO(c.program << argv);
    const Run r = run(c.program, c.args);
    INFO("stderr: " << r.err);
    CHECK(r.rc == 2);
    CHECK(r.out.empty());
    CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1);
    CHECK_THAT(r.err, Catch::Contains(c.message));
    CHECK_THAT(r.err, Catch::StartsWith(c.program + ": error: "));
  }
}

TEST_CASE("apps: the JSON carries controllability, observability and the minimal transfer functions", "[apps][transfer_function]") {
  const double M = 2.0, m = 0.5, l = 0.8, g = 9.81, a = (M + m) * g / (M * l);
  const json j = run_json("plantkit-cart-pendulum", {"linearize", "--param", "M=2", "--param", "m=0.5",
                                                     "--param", "l=0.8", "--format", "json"});
  CHECK(j["controllable"] == true);
  CHECK(j["observable"] == true);
  const auto& tfs = j["transfer_functions"];
  REQUIRE(tfs.size() == 2);
  const auto& f1 = tfs[0];
  CHECK(f1["output"] == "theta");
  CHECK(f1["input"] == "u");
  REQUIRE(f1["num"].size() == 1);
  CHECK(f1["num"][0].get<double>() == Approx(-1 / (M * l)).epsilon(1e-13));
  REQUIRE(f1["den"].size() == 3);
  CHECK(f1["den"][0].get<double>() == 1.0);
  CHECK(std::abs(f1["den"][1].get<double>()) <= 1e-12);
  CHECK(f1["den"][2].get<double>() == Approx(-a).epsilon(1e-13));
  CHECK(f1["zeros"].empty());
  CHECK(f1["cancelled"].size() == 2);  // the cart's double pole at 0
  const auto& f2 = tfs[1];
  CHECK(f2["output"] == "x");
  REQUIRE(f2["zeros"].size() == 2);
  CHECK(std::abs(f2["zeros"][0]["re"].get<double>()) == Approx(std::sqrt(g / l)).epsilon(1e-12));
  CHECK(f2["den"].size() == 5);
  CHECK(f2["cancelled"].empty());
  CHECK(f2["gain"].get<double>() == Approx(1 / M).epsilon(1e-13));
}

TEST_CASE("apps: the exercises name their transfer functions as the notes do", "[apps][exercises][transfer_function]") {
  const json j = run_json("plantkit-exercises", {"--format", "json"});
  const auto& ex = j["exercises"];
  const auto tf = [&](std::size_t e, std::size_t k) -> const json& { return ex[e]["linearization"]["transfer_functions"][k]; };
  CHECK(tf(0, 0)["name"] == "G_theta");
  CHECK(tf(0, 0)["den"].size() == 4);  // third order
  CHECK(tf(0, 1)["name"] == "G_omega");
  CHECK(tf(0, 1)["den"].size() == 3);  // second order: the theta mode cancels
  CHECK(tf(3, 0)["name"] == "F1");
  CHECK(tf(3, 0)["den"].size() == 3);
  CHECK(tf(3, 1)["name"] == "F2");
  CHECK(tf(3, 1)["den"].size() == 5);
  CHECK(tf(4, 0)["name"] == "G_p");
  CHECK(tf(4, 0)["den"].size() == 3);
  const double I = 3.52 * 0.25 + 0.66 * 1.96;
  CHECK(tf(4, 0)["num"][0].get<double>() == Approx(1 / I).epsilon(1e-14));  // u0 never enters G_p
  const Run text = run("plantkit-exercises", {});
  CHECK_THAT(text.out, Catch::Contains("F1 = theta/u = -3.33333 / (s^2 - 42.51)"));
  CHECK_THAT(text.out, Catch::Contains("F2 = x/u = (s^2 - 32.7) / (s^2 (s^2 - 42.51))"));
  CHECK_THAT(text.out, Catch::Contains("G_omega = omega/V = 33.3333 / (s^2 + 35.8333 s + 84)"));
  CHECK_THAT(text.out, Catch::Contains("G_p = theta/u = 0.460066 / (s^2 + 0.00460066 s - 8.56558)"));
}

TEST_CASE("apps: simulate prints CSV with a header and one row per output time", "[apps][simulate]") {
  const Run r = run("plantkit-cart-pendulum", {"simulate", "--x0", "0.1,0,0,0", "--t-end", "1", "--dt", "0.25"});
  REQUIRE(r.rc == 0);
  CHECK(r.err.empty());
  std::istringstream in(r.out);
  std::string line;
  std::vector<std::string> lines;
  while (std::getline(in, line)) lines.push_back(line);
  REQUIRE(lines.size() == 6);
  CHECK(lines[0] == "t,theta,theta_dot,x,x_dot,u");
  CHECK(lines[1] == "0,0.1,0,0,0,0");
  CHECK(lines[5].rfind("1,", 0) == 0);
  // The values are the library's, to the last bit.
  const auto tr = plantkit::simulate(plantkit::CartPendulum<>{}, plantkit::CartPendulum<>::State(0.1, 0, 0, 0),
                                     plantkit::constant_input<plantkit::CartPendulum<>>(plantkit::CartPendulum<>::Input::Zero()),
                                     plantkit::output_times(0.0, 1.0, 0.25));
  std::istringstream row(lines[5]);
  std::string cell;
  std::getline(row, cell, ',');
  for (int i = 0; i < 4; ++i) {
    std::getline(row, cell, ',');
    CHECK(std::stod(cell) == tr.x(i, 4));
  }
}

TEST_CASE("apps: simulate --format json carries t, x, u and the statistics", "[apps][simulate]") {
  const json j = run_json("plantkit-dc-motor", {"simulate", "--x0", "0,0,0", "--u", "1", "--t-end", "2", "--dt", "0.5",
                                                "--rtol", "1e-10", "--atol", "1e-12", "--method", "adams", "--format", "json"});
  CHECK(j["t"] == json({0.0, 0.5, 1.0, 1.5, 2.0}));
  REQUIRE(j["x"].size() == 5);
  CHECK(j["x"][0] == json({0.0, 0.0, 0.0}));
  CHECK(j["u"][4] == json({1.0}));
  CHECK(j["stats"]["steps"].get<long>() > 0);
  CHECK(j["stats"]["rhs_evals"].get<long>() > 0);
  CHECK(j["stats"]["jac_evals"].get<long>() == 0);  // Adams: fixed-point iteration
  // Steady speed under 1 V: K / (b R + K^2).
  const json slow = run_json("plantkit-dc-motor", {"simulate", "--x0", "0,0,0", "--u", "1", "--t-end", "10", "--format", "json"});
  CHECK(slow["x"].back()[1].get<double>() == Approx(0.02 / (0.05 + 0.0004)).epsilon(1e-6));
}

TEST_CASE("apps: simulate refuses bad arguments with exit 2, and a CVODE failure exits 1", "[apps][simulate][errors]") {
  const std::vector<std::pair<std::vector<std::string>, std::string>> cases{
      {{"simulate", "--t-end", "1"}, "--x0"},
      {{"simulate", "--x0", "0,0,0,0"}, "--t-end"},
      {{"simulate", "--x0", "0,0,0", "--t-end", "1"}, "expected 4"},
      {{"simulate", "--x0", "0,0,0,0", "--t-end", "0"}, "--t-end: 0 must be > 0"},
      {{"simulate", "--x0", "0,0,0,0", "--t-end", "1", "--dt", "-1"}, "--dt"},
      {{"simulate", "--x0", "0,0,0,0", "--t-end", "1", "--dt", "1e-9"}, "10^6"},
      {{"simulate", "--x0", "0,0,0,0", "--t-end", "1", "--rtol", "0"}, "--rtol"},
      {{"simulate", "--x0", "0,0,0,0", "--t-end", "1", "--atol", "nan"}, "not a finite number"},
      {{"simulate", "--x0", "0,0,0,0", "--t-end", "1", "--method", "rk4"}, "rk4"},
      {{"simulate", "--x0", "0,0,0,0", "--t-end", "1", "--format", "text"}, "text"},
      {{"simulate", "--x0", "0,0,0,0", "--t-end", "1", "--u", "1,2"}, "--u"},
      {{"simulate", "--x0", "0,0,0,0", "--t-end", "1", "--param", "M=0"}, "parameter M"},
      {{"simulate", "--x0", "0,0,0,0", "--t-end", "1", "--dt", ""}, "--dt: empty value"},
      {{"simulate", "--x0", "0,0,0,0", "--t-end", "1", "--u", ""}, "--u entry 1: empty value"},
      {{"simulate", "--x0", "0,0,0,0", "--t-end", "1", "--rtol", "4.9e-324"}, "--rtol: '4.9e-324' underflows"},
      {{"simulate", "--x0", "0,0,0,0", "--t-end", "1", "--max-steps", "0"}, "--max-steps"},
      {{"simulate", "--x0", "0,0,0,0", "--t-end", "1", "--max-steps", "1.5"}, "whole number"},
      {{"simulate", "--x0", "0,0,0,0", "--t-end", "1", "--time-limit", "-1"}, "--time-limit"},
  };
  for (const auto& [args, message] : cases) {
    std::string command_line;  // (a lambda cannot capture a structured binding before Clang 16)
    for (const auto& a : args) command_line += a + " ";
    INFO(command_line);
    const Run r = run("plantkit-cart-pendulum", args);
    INFO("stderr: " << r.err);
    CHECK(r.rc == 2);
    CHECK(r.out.empty());
    CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1);
    CHECK_THAT(r.err, Catch::Contains(message));
  }
  const Run fail = run("plantkit-cart-pendulum", {"simulate", "--x0", "0.1,0,0,0", "--t-end", "1", "--rtol", "1e-30", "--atol", "1e-300"});
  INFO("stderr: " << fail.err);
  CHECK(fail.rc == 1);
  CHECK(fail.out.empty());
  CHECK(std::count(fail.err.begin(), fail.err.end(), '\n') == 1);
  CHECK_THAT(fail.err, Catch::Contains("CV_TOO_MUCH_ACC"));
}

TEST_CASE("apps: the simulations of issue 9 end with one line and exit 1, quickly", "[apps][simulate][errors]") {
  struct Case {
    std::string program;
    std::vector<std::string> args;
    std::string message;
  };
  std::vector<Case> cases{
      {"plantkit-dc-motor", {"simulate", "--x0", "0.83,250.4,-0.84", "--t-end", "1e308", "--dt", "1e308", "--atol", "1e-12"},
       "TIME_NOT_FINITE"},
      {"plantkit-cart-pendulum", {"simulate", "--x0", "0.1,0,0,0", "--t-end", "1e6", "--dt", "1", "--max-steps", "20000"},
       "MAX_TOTAL_STEPS"},
      {"plantkit-cart-pendulum", {"simulate", "--x0", "0.1,0,0,0", "--t-end", "1e6", "--dt", "1", "--time-limit", "0.05"},
       "TIME_LIMIT"},
      {"plantkit-dc-motor", {"simulate", "--x0", "1.7e308,1.7e308,0", "--t-end", "1", "--u", "1e308"}, "simulate:"},
  };
  if (PLANTKIT_HAS_ODEINT) {
    cases.push_back({"plantkit-manipulator",
                     {"simulate", "--x0", "1.586649487474956,-1e308", "--u", "212.7564026264265", "--t-end", "0.002719",
                      "--dt", "0.0013595", "--rtol", "1e-300", "--atol", "1e-12", "--method", "dopri5"},
                     "Dormand-Prince"});
  }
  for (const auto& c : cases) {
    INFO(c.program << [&] { std::string s; for (const auto& a : c.args) s += " " + a; return s; }());
    const Run r = run(c.program, c.args);
    INFO("stderr: " << r.err);
    CHECK(r.rc == 1);
    CHECK(r.out.empty());
    CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1);
    CHECK_THAT(r.err, Catch::StartsWith(c.program + ": numerical failure: ") && Catch::Contains(c.message));
  }
}

TEST_CASE("apps: a failed write to stdout is one line on stderr and exit 1 (issue 9: > /dev/full)", "[apps][errors]") {
  if (!std::filesystem::exists("/dev/full")) return;
  for (const std::string prog : {"plantkit-cart-pendulum", "plantkit-exercises"}) {
    INFO(prog);
    const std::string err = (std::filesystem::temp_directory_path() / "plantkit_full_err").string();
    const std::string cmd = quote(std::string(PLANTKIT_BIN_DIR) + "/" + prog) +
                            (prog == "plantkit-exercises" ? "" : " linearize") + " >/dev/full 2>" + quote(err);
    const int status = std::system(cmd.c_str());
    REQUIRE(WIFEXITED(status));
    CHECK(WEXITSTATUS(status) == 1);
    const std::string text = slurp(err);
    INFO("stderr: " << text);
    CHECK(std::count(text.begin(), text.end(), '\n') == 1);
    CHECK_THAT(text, Catch::Contains("cannot write to stdout: No space left on device"));
  }
}

#if PLANTKIT_HAS_ODEINT
TEST_CASE("apps: simulate --method dopri5 agrees with CVODE", "[apps][simulate][dopri5]") {
  const std::vector<std::string> common{"simulate", "--x0", "2.6,0,0,0", "--t-end", "2", "--dt", "1",
                                        "--rtol", "1e-10", "--atol", "1e-12", "--format", "json"};
  auto with = [&](const std::string& method) {
    auto args = common;
    args.insert(args.end(), {"--method", method});
    return run_json("plantkit-cart-pendulum", args);
  };
  const json dp = with("dopri5"), bdf = with("bdf");
  CHECK(dp["stats"]["jac_evals"].get<long>() == 0);
  for (std::size_t i = 0; i < 4; ++i) {
    CHECK(dp["x"][2][i].get<double>() == Approx(bdf["x"][2][i].get<double>()).margin(1e-6));
  }
}
#endif

TEST_CASE("apps: a small DC motor with time scales from 1e-7 s to 1e-2 s gets its closed-form transfer functions", "[apps][dc_motor][units]") {
  // The case the |A|-relative tolerances got wrong: theta/V reported as 0, all modes cancelled.
  const double J = 1e-6, b = 1e-6, K = 0.01, R = 1.0, L = 1e-7;
  const json j = run_json("plantkit-dc-motor", {"linearize", "--param", "J=1e-6", "--param", "b=1e-6", "--param", "K=0.01",
                                                "--param", "L=1e-7", "--format", "json"});
  CHECK(j["controllable"] == true);
  CHECK(j["observable"] == true);
  const double q1 = R / L + b / J, q2 = (R * b + K * K) / (J * L), k = K / (J * L);
  const auto& tfs = j["transfer_functions"];
  REQUIRE(tfs.size() == 2);
  const std::vector<double> num0 = tfs[0]["num"], den0 = tfs[0]["den"], num1 = tfs[1]["num"], den1 = tfs[1]["den"];
  REQUIRE(num0.size() == 1);
  CHECK(num0[0] == Approx(k).epsilon(1e-12));
  REQUIRE(den0.size() == 4);
  CHECK(den0[1] == Approx(q1).epsilon(1e-12));
  CHECK(den0[2] == Approx(q2).epsilon(1e-8));  // the slow pole to eps |fast| / |slow|
  CHECK(den0[3] == 0.0);
  CHECK(tfs[0]["cancelled"].empty());
  REQUIRE(den1.size() == 3);
  CHECK(num1[0] == Approx(k).epsilon(1e-12));
  CHECK(den1[2] == Approx(q2).epsilon(1e-8));
  REQUIRE(tfs[1]["cancelled"].size() == 1);  // theta's integrator, unobservable from omega
  CHECK(j["stability"] == "marginally_stable");
}

TEST_CASE("apps: an explicit operating point of the manipulator does not run the exercise's trim", "[apps][manipulator]") {
  // l = 1e300 makes the holding torque at pi/4 overflow; at (0, 0) with u0 = 0 the model is fine.
  const Run r = run("plantkit-manipulator", {"linearize", "--param", "l=1e300", "--param", "m=1e-300", "--x0", "0,0", "--format", "json"});
  INFO("stderr: " << r.err);
  CHECK(r.rc == 0);
}

// ---- control design (issue 10) ----------------------------------------------------------------

TEST_CASE("apps: lqr --format json is the library's LQR of the linearisation", "[apps][control]") {
  const json j = run_json("plantkit-cart-pendulum", {"lqr", "--q", "10,1,10,1", "--r", "0.1", "--format", "json"});
  for (const char* key : {"plant", "parameters", "states", "inputs", "x0", "u0", "equilibrium", "Q", "R", "N", "K", "S",
                          "closed_loop_eigenvalues", "closed_loop_stability", "residual"}) {
    CHECK(j.contains(key));
  }
  const plantkit::CartPendulum<> cart;
  const auto model = plantkit::linearize(cart, plantkit::CartPendulum<>::State::Zero(), plantkit::CartPendulum<>::Input::Zero());
  const plantkit::LqrResult r = plantkit::lqr(model, Eigen::Vector4d(10, 1, 10, 1).asDiagonal().toDenseMatrix(),
                                              Eigen::MatrixXd::Constant(1, 1, 0.1));
  for (int i = 0; i < 4; ++i) CHECK(j["K"][0][i].get<double>() == r.K(0, i));  // shortest round trip: bit for bit
  CHECK(j["S"][2][2].get<double>() == r.S(2, 2));
  CHECK(j["closed_loop_stability"] == "asymptotically_stable");
  CHECK(j["closed_loop_eigenvalues"].size() == 4);
  for (const auto& z : j["closed_loop_eigenvalues"]) CHECK(z["re"].get<double>() < 0);
  CHECK(j["residual"].get<double>() <= 1e-14);
  // A full matrix gives the same as its diagonal.
  const json f = run_json("plantkit-cart-pendulum",
                          {"lqr", "--q-matrix", "10,0,0,0;0,1,0,0;0,0,10,0;0,0,0,1", "--r-matrix", "0.1", "--format", "json"});
  CHECK(f["K"] == j["K"]);
}

TEST_CASE("apps: place --format json places the poles", "[apps][control]") {
  const json j = run_json("plantkit-manipulator", {"place", "--poles", "-4+3j,-4-3j", "--format", "json"});
  CHECK(j["x0"][0].get<double>() == Approx(std::numbers::pi / 4));
  REQUIRE(j["achieved_poles"].size() == 2);
  CHECK(j["achieved_poles"][0]["re"].get<double>() == Approx(-4.0).epsilon(1e-12));
  CHECK(std::abs(j["achieved_poles"][0]["im"].get<double>()) == Approx(3.0).epsilon(1e-12));
  CHECK(j["max_pole_error"].get<double>() <= 1e-12);
  CHECK(j["eigenvector_condition"].get<double>() >= 1.0);
  CHECK(j["closed_loop_stability"] == "asymptotically_stable");
}

TEST_CASE("apps: simulate --controller catches the cart pendulum from 0.5 rad", "[apps][control][simulate]") {
  for (const std::vector<std::string>& ctrl : {std::vector<std::string>{"--controller", "lqr", "--q", "10,1,10,1", "--r", "0.1"},
                                               std::vector<std::string>{"--controller", "place", "--poles", "-2,-3,-1+2j,-1-2j"}}) {
    std::vector<std::string> args{"simulate", "--x0", "0.5,0,0,0", "--t-end", "15", "--dt", "0.5", "--format", "json"};
    args.insert(args.end(), ctrl.begin(), ctrl.end());
    const json j = run_json("plantkit-cart-pendulum", args);
    const auto& last = j["x"].back();
    for (int i = 0; i < 4; ++i) CHECK(std::abs(last[i].get<double>()) <= 1e-3);
  }
  // --k: the gain as typed; limits hold.
  const Run r = run("plantkit-cart-pendulum", {"simulate", "--x0", "0.1,0,0,0", "--t-end", "2", "--dt", "0.1", "--controller", "k",
                                               "--k", "-54.6,-9.4,-10,-9.8", "--u-min", "-3", "--u-max", "3"});
  REQUIRE(r.rc == 0);
  std::istringstream in(r.out);
  std::string line;
  std::getline(in, line);
  CHECK(line == "t,theta,theta_dot,x,x_dot,u");
  while (std::getline(in, line)) CHECK(std::abs(std::stod(line.substr(line.rfind(',') + 1))) <= 3.0);
}

TEST_CASE("apps: roa classifies a grid and sums it up", "[apps][control][roa]") {
  const Run r = run("plantkit-cart-pendulum", {"roa", "--controller", "lqr", "--q", "10,1,10,1", "--r", "0.1", "--grid",
                                               "theta=-1.2:1.2:5,theta_dot=-3:3:3", "--t-end", "8", "--threads", "2"});
  INFO(r.err);
  REQUIRE(r.rc == 0);
  std::istringstream in(r.out);
  std::string line;
  std::getline(in, line);
  CHECK(line == "theta,theta_dot,x,x_dot,outcome,time");
  int rows = 0;
  while (std::getline(in, line) && line[0] != '#') ++rows;
  CHECK(rows == 15);
  CHECK(line.rfind("# ", 0) == 0);
  CHECK(line.find("converged") != std::string::npos);
  const json j = run_json("plantkit-cart-pendulum", {"roa", "--controller", "lqr", "--q", "10,1,10,1", "--r", "0.1", "--grid",
                                                     "theta=-1.2:1.2:5,theta_dot=-3:3:3", "--t-end", "8", "--format", "json"});
  CHECK(j["runs"].size() == 15);
  CHECK(j["runs"][7]["outcome"] == "converged");  // the equilibrium itself
  const auto& s = j["summary"];
  CHECK(s["converged"].get<int>() + s["escaped"].get<int>() + s["undecided"].get<int>() == 15);
  CHECK(s["fraction_converged"].get<double>() == Approx(s["converged"].get<double>() / 15.0));
}

TEST_CASE("apps: bad control input exits 2, no stabilising solution exits 1, one line each", "[apps][control][errors]") {
  const std::vector<std::pair<std::vector<std::string>, std::string>> bad{
      {{"lqr", "--q", "1,1,1", "--r", "1"}, "--q: 3 values, expected 4"},
      {{"lqr", "--q-matrix", "1,2,0,0;3,4,0,0;0,0,1,0;0,0,0,1", "--r", "1"}, "Q is not symmetric"},
      {{"lqr", "--q", "1,1,1,1", "--r", "-1"}, "R is not symmetric positive definite"},
      {{"lqr", "--q", "-1,1,1,1", "--r", "1"}, "not positive semidefinite"},
      {{"lqr", "--q", "1,1,1,1"}, "--r"},
      {{"lqr", "--q", "1,1,1,1", "--r", "1", "--n", "1;1;1"}, "--n: 3 rows, expected 4"},
      {{"place", "--poles", "-1+2j,-1,-2,-3"}, "not closed under conjugation"},
      {{"place", "--poles", "-1,-2,-3"}, "3 poles for 4 states"},
      {{"place", "--poles", "-1,-2,-3,nan"}, "is not a finite number"},
      {{"simulate", "--x0", "0,0,0,0", "--t-end", "1", "--controller", "place"}, "needs --poles"},
      {{"simulate", "--x0", "0,0,0,0", "--t-end", "1", "--controller", "k", "--k", "1,2"}, "--k: row 0 has 2 entries"},
      {{"simulate", "--x0", "0,0,0,0", "--t-end", "1", "--controller", "k", "--k", "1,2,3,4", "--u-min", "1", "--u-max", "0"}, "--u-min"},
      {{"roa", "--controller", "lqr", "--q", "1,1,1,1", "--r", "1", "--grid", "phi=-1:1:3"}, "no state named 'phi'"},
      {{"roa", "--controller", "lqr", "--q", "1,1,1,1", "--r", "1", "--grid", "theta=-1:1"}, "is not NAME=LOWER:UPPER:POINTS"},
      {{"roa", "--controller", "lqr", "--q", "1,1,1,1", "--r", "1", "--grid", "theta=-1:1:3", "--bound", "theta=-1"}, "must be > 0"},
  };
  for (const auto& [args, message] : bad) {
    const Run r = run("plantkit-cart-pendulum", args);
    INFO(args[0] << " ... : " << r.err);
    CHECK(r.rc == 2);
    CHECK(r.out.empty());
    CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1);
    CHECK(r.err.find(message) != std::string::npos);
  }
  // Q = 0 leaves the cart's position mode (at 0) unweighted: no stabilising solution.
  const Run r = run("plantkit-cart-pendulum", {"lqr", "--q", "0,0,0,0", "--r", "1"});
  CHECK(r.rc == 1);
  CHECK(r.out.empty());
  CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1);
  CHECK(r.err.find("imaginary axis") != std::string::npos);
}

TEST_CASE("apps: discretize --format json is c2d of the linearisation, with its sample time and method", "[apps][discrete]") {
  const json j = run_json("plantkit-cart-pendulum", {"discretize", "--sample-time", "0.01", "--format", "json"});
  for (const char* key : {"plant", "parameters", "states", "inputs", "outputs", "x0", "u0", "y0", "residual", "equilibrium",
                          "sample_time", "method", "A", "B", "C", "D", "eigenvalues", "stability", "controllable",
                          "observable", "transfer_functions", "stabilizable", "detectable", "structure_tests"}) {
    CHECK(j.contains(key));
  }
  CHECK(j["sample_time"].get<double>() == 0.01);
  CHECK(j["method"] == "zoh");
  CHECK(j["stability"] == "unstable");
  const plantkit::CartPendulum<> cart;
  const auto model = plantkit::linearize(cart, plantkit::CartPendulum<>::State::Zero(), plantkit::CartPendulum<>::Input::Zero());
  const plantkit::StateSpace d = plantkit::c2d(model, 0.01);
  CHECK(matrix(j["A"]) == d.A());  // shortest round trip: bit for bit
  CHECK(matrix(j["B"]) == d.B());
  // theta/u: the poles are exp(+-sqrt(g (M + m) / (M l)) Ts).
  const double w = std::sqrt(9.81 * 1.3 / 0.3);
  const auto& poles = j["transfer_functions"][0]["poles"];
  REQUIRE(poles.size() == 2);
  for (const auto& p : poles) {
    const double re = p["re"].get<double>();
    CHECK(std::min(std::abs(re - std::exp(w * 0.01)), std::abs(re - std::exp(-w * 0.01))) <= 1e-12);
  }
  // Every method of the manipulator (one input, one output) gives a model; matched a realisation.
  // Each keeps the continuous verdict (the manipulator at pi/4 is unstable).
  const json lin = run_json("plantkit-manipulator", {"linearize", "--format", "json"});
  for (const char* method : {"zoh", "foh", "tustin", "matched", "impulse"}) {
    const json m = run_json("plantkit-manipulator", {"discretize", "--sample-time", "0.05", "--method", method, "--format", "json"});
    CHECK(m["method"] == method);
    CHECK(m["stability"] == lin["stability"]);
    CHECK(m.contains("realization_states") == (std::string(method) == "matched"));
  }
  const json pw = run_json("plantkit-dc-motor", {"discretize", "--sample-time", "0.1", "--method", "tustin", "--prewarp", "10", "--format", "json"});
  CHECK(pw["method"] == "tustin");
}

TEST_CASE("apps: discretize refuses bad input with exit 2 and one line", "[apps][discrete][errors]") {
  const std::vector<std::pair<std::vector<std::string>, std::string>> bad{
      {{"discretize", "--sample-time", "0"}, "--sample-time must be > 0"},
      {{"discretize", "--sample-time", "-0.1"}, "--sample-time must be > 0"},
      {{"discretize", "--sample-time", "nan"}, "--sample-time"},
      {{"discretize", "--sample-time", "inf"}, "--sample-time"},
      {{"discretize"}, "--sample-time is required"},
      {{"discretize", "--sample-time", "0.1", "--method", "bilinear"}, "--method"},
      {{"discretize", "--sample-time", "0.1", "--method", "matched"}, "single channel"},
      {{"discretize", "--sample-time", "0.1", "--prewarp", "1"}, "--prewarp is for --method tustin only"},
      {{"discretize", "--sample-time", "0.1", "--method", "tustin", "--prewarp", "40"}, "Nyquist"},
  };
  for (const auto& [args, message] : bad) {
    const Run r = run("plantkit-cart-pendulum", args);
    INFO(args.back() << " : " << r.err);
    CHECK(r.rc == 2);
    CHECK(r.out.empty());
    CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1);
    CHECK(r.err.find(message) != std::string::npos);
  }
}

TEST_CASE("apps: simulate --sample-time runs dlqr sampled on the nonlinear cart", "[apps][discrete][simulate]") {
  const std::vector<std::string> base{"simulate", "--x0", "0.3,0,0,0", "--t-end", "5", "--dt", "0.5", "--controller", "lqr",
                                      "--q", "10,1,10,1", "--r", "0.1", "--format", "json"};
  std::vector<std::string> args = base;
  args.insert(args.end(), {"--sample-time", "0.01"});
  const json j = run_json("plantkit-cart-pendulum", args);
  REQUIRE(j.contains("samples"));
  CHECK(j["samples"]["t"].size() == 500);
  CHECK(j["samples"]["u"].size() == 500);
  CHECK(std::abs(j["x"].back()[0].get<double>()) < 1e-2);  // caught
  // The held input between samples is the last sample's.
  CHECK(j["u"][1][0].get<double>() == j["samples"]["u"][50][0].get<double>());
  // With one sample of delay the first input is u0 (= 0).
  args.push_back("--delay");
  const json d = run_json("plantkit-cart-pendulum", args);
  CHECK(d["samples"]["u"][0][0].get<double>() == 0.0);
  for (const auto& [extra, message] : std::vector<std::pair<std::vector<std::string>, std::string>>{
           {{"--sample-time", "0"}, "--sample-time must be > 0"},
           {{"--sample-time", "x"}, "--sample-time"},
           {{"--delay"}, "--delay requires --sample-time"}}) {
    std::vector<std::string> a = base;
    a.insert(a.end(), extra.begin(), extra.end());
    const Run r = run("plantkit-cart-pendulum", a);
    INFO(r.err);
    CHECK(r.rc == 2);
    CHECK(r.out.empty());
    CHECK(r.err.find(message) != std::string::npos);
  }
}

TEST_CASE("apps: simulate --input FILE.csv replays a signal; a malformed file is refused naming its line", "[apps][simulate][input]") {
  const auto file = [](const std::string& name, const std::string& text) {
    const std::string path = (std::filesystem::temp_directory_path() / ("plantkit_input_" + name + ".csv")).string();
    std::ofstream(path) << text;
    return path;
  };
  const std::string good = file("good", "t,V\n0,1\n0.5,0\r\n\n1,2\n");
  const std::vector<std::string> base{"simulate", "--x0", "0,0,0", "--t-end", "1.5", "--dt", "0.25", "--format", "json"};
  std::vector<std::string> args = base;
  args.insert(args.end(), {"--input", good});
  const json j = run_json("plantkit-dc-motor", args);
  const std::vector<double> zoh{1, 1, 0, 0, 2, 2, 2};
  for (std::size_t k = 0; k < zoh.size(); ++k) CHECK(j["u"][k][0].get<double>() == zoh[k]);
  args.insert(args.end(), {"--hold", "linear"});
  const json l = run_json("plantkit-dc-motor", args);
  CHECK(l["u"][1][0].get<double>() == Approx(0.5));
  CHECK(l["u"][3][0].get<double>() == Approx(1.0));
  const std::vector<std::pair<std::string, std::string>> bad{
      {"t,u\n0,1\n", ":1: the header must be 't,V'"},
      {"t,V\n0,1\n0.5\n", ":3: 1 fields, expected 2"},
      {"t,V\n0,1\n0.5,abc\n", ":3: V: 'abc' is not a number"},
      {"t,V\n0,1\n0.5,inf\n", ":3: V: 'inf' is not a finite number"},
      {"t,V\n0,1\n0,2\n", ":3: t = 0 does not come after"},
      {"t,V\n0.5,1\n", "the first row is at t = 0.5, after the start time 0"},
      {"t,V\n", "no rows after the header"},
      {"", "empty"},
  };
  int n = 0;
  for (const auto& [text, message] : bad) {
    std::vector<std::string> a = base;
    a.insert(a.end(), {"--input", file("bad" + std::to_string(n++), text)});
    const Run r = run("plantkit-dc-motor", a);
    INFO(text << " -> " << r.err);
    CHECK(r.rc == 2);
    CHECK(r.out.empty());
    CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1);
    CHECK(r.err.find(message) != std::string::npos);
  }
  std::vector<std::string> missing = base;
  missing.insert(missing.end(), {"--input", "/nonexistent/plantkit.csv"});
  CHECK(run("plantkit-dc-motor", missing).rc == 2);
  std::vector<std::string> both = base;
  both.insert(both.end(), {"--input", good, "--u", "1"});
  CHECK(run("plantkit-dc-motor", both).rc == 2);
}

TEST_CASE("apps: bode and margin of the DC motor are the closed forms of its loop", "[apps][frequency]") {
  // theta/V = K / (s ((J s + b)(L s + R) + K^2)) with the default parameters.
  const double J = 0.02, b = 0.05, K = 0.02, R = 1.0, L = 0.03;
  const auto G = [&](double w) {
    const std::complex<double> s(0.0, w);
    return K / (s * ((J * s + b) * (L * s + R) + K * K));
  };
  const json bode = run_json("plantkit-dc-motor", {"bode", "--points", "50", "--format", "json"});
  const auto& w = bode["frequencies"];
  REQUIRE(w.size() >= 50);
  const auto& ch = bode["channels"][0];
  CHECK(ch["output"] == "theta");
  for (std::size_t k = 0; k < w.size(); ++k) {
    const double wk = w[k].get<double>();
    CHECK(ch["magnitude_db"][k].get<double>() == Approx(20 * std::log10(std::abs(G(wk)))).epsilon(1e-10));
    // An integrator and two lags: the phase falls from -90 to -270, unwrapped.
    CHECK(ch["phase_deg"][k].get<double>() == Approx(std::arg(G(wk)) * 180 / std::numbers::pi - (std::arg(G(wk)) > 0 ? 360 : 0)).epsilon(1e-10));
  }
  const json m = run_json("plantkit-dc-motor", {"margin", "--format", "json"});
  const auto& loop = m["loops"][0];
  CHECK(loop["closed_loop_stable"] == true);
  // Phase crossover where the imaginary part of the denominator vanishes: w^2 = (b R + K^2) / (J L).
  const double w180 = std::sqrt((b * R + K * K) / (J * L));
  CHECK(loop["gain_margin_frequency"].get<double>() == Approx(w180).epsilon(1e-9));
  CHECK(loop["gain_margin_db"].get<double>() == Approx(-20 * std::log10(std::abs(G(w180)))).epsilon(1e-9));
  const double wc = loop["phase_margin_frequency"].get<double>();
  CHECK(std::abs(G(wc)) == Approx(1.0).epsilon(1e-10));
  CHECK(loop["phase_margin_deg"].get<double>() == Approx(180 + std::arg(G(wc)) * 180 / std::numbers::pi).epsilon(1e-10));
  const Run csv = run("plantkit-dc-motor", {"bode", "--points", "50", "--format", "csv"});
  REQUIRE(csv.rc == 0);
  CHECK_THAT(csv.out, Catch::StartsWith("w,theta/V_db,theta/V_deg,omega/V_db,omega/V_deg\n"));
  CHECK(std::count(csv.out.begin(), csv.out.end(), '\n') == static_cast<long>(w.size()) + 1);
}

TEST_CASE("apps: step gives the DC motor's speed its first-order-like characteristics; compare is exact on it", "[apps][time_response]") {
  const json s = run_json("plantkit-dc-motor", {"step", "--format", "json", "--points", "200"});
  const auto& omega = s["channels"][1];
  CHECK(omega["output"] == "omega");
  // omega/V = K / ((J s + b)(L s + R) + K^2): DC gain K / (b R + K^2).
  CHECK(omega["info"]["steady_state"].get<double>() == Approx(0.02 / (0.05 + 0.0004)).epsilon(1e-10));
  CHECK(omega["info"]["overshoot_percent"].get<double>() == 0.0);
  CHECK(s["channels"][0]["info"].is_null());  // theta integrates: no steady state
  const json c = run_json("plantkit-dc-motor", {"compare", "--dx0", "0.1,1,0", "--du", "3", "--format", "json", "--amplitudes", "1,10"});
  for (const auto& d : c["max_output_deviation"]) CHECK(d.get<double>() <= 1e-6);
  REQUIRE(c["sweep"].size() == 2);
  const json cart = run_json("plantkit-cart-pendulum", {"compare", "--dx0", "0.01,0,0,0", "--t-end", "0.5", "--format", "json", "--amplitudes", "1,2"});
  const double e1 = cart["sweep"][0]["max_output_deviation"].get<double>(), e2 = cart["sweep"][1]["max_output_deviation"].get<double>();
  CHECK(e2 / e1 == Approx(8.0).epsilon(0.1));  // the upright cart's nonlinearity is odd: cubic growth
}

TEST_CASE("apps: nyquist is bode's G in Cartesian form; bode --w and --w-min/--w-max set the frequencies", "[apps][frequency]") {
  const std::vector<std::string> w{"--w", "0.1,1,3.5,10,100"};
  std::vector<std::string> bode_args{"bode", "--format", "json"}, nyq_args{"nyquist", "--format", "json"};
  bode_args.insert(bode_args.end(), w.begin(), w.end());
  nyq_args.insert(nyq_args.end(), w.begin(), w.end());
  for (const char* plant : {"plantkit-dc-motor", "plantkit-cart-pendulum", "plantkit-manipulator"}) {
    const json b = run_json(plant, bode_args), n = run_json(plant, nyq_args);
    REQUIRE(b["frequencies"] == json::parse("[0.1, 1, 3.5, 10, 100]"));
    REQUIRE(n["frequencies"] == b["frequencies"]);
    for (std::size_t c = 0; c < b["channels"].size(); ++c) {
      for (std::size_t k = 0; k < 5; ++k) {
        const std::complex<double> g(n["channels"][c]["re"][k].get<double>(), n["channels"][c]["im"][k].get<double>());
        CHECK(std::abs(g) == Approx(b["channels"][c]["magnitude"][k].get<double>()).epsilon(1e-13));
        CHECK(20 * std::log10(std::abs(g)) == Approx(b["channels"][c]["magnitude_db"][k].get<double>()).epsilon(1e-12).margin(1e-12));
      }
    }
  }
  const json g = run_json("plantkit-cart-pendulum", {"bode", "--format", "json", "--w-min", "0.5", "--w-max", "50", "--points", "3"});
  CHECK(g["frequencies"][0].get<double>() == 0.5);
  CHECK(g["frequencies"][1].get<double>() == Approx(5.0).epsilon(1e-14));
  CHECK(g["frequencies"][2].get<double>() == 50.0);
  for (const auto& [args, message] : std::vector<std::pair<std::vector<std::string>, std::string>>{
           {{"bode", "--w", "1,0.5"}, "must be ascending"},
           {{"nyquist", "--w", "-1,2"}, "is negative"},
           {{"bode", "--w-min", "10", "--w-max", "1"}, "must exceed --w-min"},
           {{"bode", "--w-min", "1"}, "requires --w-max"}}) {
    const Run r = run("plantkit-cart-pendulum", args);
    INFO(r.err);
    CHECK(r.rc == 2);
    CHECK(r.err.find(message) != std::string::npos);
  }
}

TEST_CASE("apps: pzmap is the linearisation's transfer functions: poles, zeros, cancelled modes", "[apps][frequency]") {
  for (const char* plant : {"plantkit-dc-motor", "plantkit-cart-pendulum", "plantkit-manipulator"}) {
    const json p = run_json(plant, {"pzmap", "--format", "json"}), l = run_json(plant, {"linearize", "--format", "json"});
    CHECK(p["eigenvalues"] == l["eigenvalues"]);
    REQUIRE(p["channels"].size() == l["transfer_functions"].size());
    for (std::size_t c = 0; c < p["channels"].size(); ++c) {
      for (const char* key : {"poles", "zeros", "cancelled", "gain"}) CHECK(p["channels"][c][key] == l["transfer_functions"][c][key]);
    }
  }
}

TEST_CASE("apps: margin --gain K scales the gain margin by 1/K; --output keeps that output's loops", "[apps][frequency]") {
  const json one = run_json("plantkit-dc-motor", {"margin", "--format", "json"});
  const json two = run_json("plantkit-dc-motor", {"margin", "--format", "json", "--gain", "2", "--output", "theta"});
  REQUIRE(two["loops"].size() == 1);
  CHECK(two["loops"][0]["output"] == "theta");
  CHECK(two["gain"].get<double>() == 2.0);
  CHECK(two["loops"][0]["gain_margin"].get<double>() == Approx(one["loops"][0]["gain_margin"].get<double>() / 2).epsilon(1e-9));
  // The phase crossover does not move with K; every crossing is listed.
  CHECK(two["loops"][0]["gain_margin_frequency"].get<double>() == Approx(one["loops"][0]["gain_margin_frequency"].get<double>()).epsilon(1e-9));
  CHECK(one["loops"][0]["crossings"].size() == one["loops"][0]["gain_crossovers"].size() + one["loops"][0]["phase_crossovers"].size());
  const Run bad = run("plantkit-dc-motor", {"margin", "--output", "phi"});
  CHECK(bad.rc == 2);
  CHECK(bad.err.find("unknown output 'phi'") != std::string::npos);
}

TEST_CASE("apps: compare --perturb NAME=DELTA is --dx0 and --du by name", "[apps][time_response]") {
  const json named = run_json("plantkit-cart-pendulum", {"compare", "--perturb", "theta=0.02,u=0.1", "--t-end", "0.5", "--format", "json"});
  const json vectors = run_json("plantkit-cart-pendulum", {"compare", "--dx0", "0.02,0,0,0", "--du", "0.1", "--t-end", "0.5", "--format", "json"});
  CHECK(named == vectors);
  const Run bad = run("plantkit-cart-pendulum", {"compare", "--perturb", "phi=1"});
  CHECK(bad.rc == 2);
  CHECK(bad.err.find("unknown name 'phi'") != std::string::npos);
  const json dt = run_json("plantkit-dc-motor", {"step", "--t-end", "1", "--dt", "0.25", "--format", "json"});
  CHECK(dt["t"] == json::parse("[0, 0.25, 0.5, 0.75, 1]"));
}

TEST_CASE("apps: the exercises print each plant's equations of motion as its class states them", "[apps][exercises]") {
  const json j = run_json("plantkit-exercises", {"--format", "json"});
  const auto starts_with = [](const json& printed, const auto& stated) {
    REQUIRE(printed.size() >= stated.size());
    for (std::size_t k = 0; k < stated.size(); ++k) CHECK(printed[k].get<std::string>() == std::string(stated[k]));
  };
  starts_with(j["exercises"][0]["equations"], plantkit::DcMotor<>::equations);
  starts_with(j["exercises"][1]["equations"], plantkit::CartPendulum<>::equations);
  starts_with(j["exercises"][2]["equations"], plantkit::Manipulator<>::equations);
}

namespace {

std::string write_temp(const std::string& name, const std::string& text) {
  const std::filesystem::path p = std::filesystem::temp_directory_path() / ("plantkit_batch_" + std::to_string(::getpid()) + "_" + name);
  std::ofstream(p) << text;
  return p.string();
}

std::vector<json> json_lines(const std::string& text) {
  std::vector<json> out;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) out.push_back(json::parse(line));
  return out;
}

// Twelve cart cases: open loop, lqr, place and a given gain, other parameters, and three that
// fail in their slots (a weight that is not definite, an input that blows the state up, poles
// that cannot be placed).
const std::string batch_cases = R"({"x0": [0.1, 0, 0, 0], "t_end": 1}
{"x0": [0.5, 0, 0, 0], "t_end": 10, "dt": 0.5, "controller": {"type": "lqr", "q": [10, 1, 10, 1], "r": [0.1]}}
{"parameters": {"M": 2.5, "m": 0.3}, "x0": [0.3, 0, 0, 0], "t_end": 10, "controller": {"type": "place", "poles": [-2, -3, "-1+2j", {"re": -1, "im": -2}]}}
{"x0": [0.1, 0, 0, 0], "t_end": 2, "controller": {"type": "k", "k": [[-54.6, -9.4, -10, -9.8]], "u_min": [-3], "u_max": [3]}}

{"x0": [0, 0, 0, 0], "u": 0.5, "t_end": 2, "dt": 0.25}
{"x0": [0.2, 0, 0, 0], "t_end": 1, "controller": {"type": "lqr", "q": [-1, 1, 1, 1], "r": 1}}
{"x0": [0.1, 0, 0, 0], "u": [1e300], "t_end": 1}
{"parameters": {"l": 0.8}, "x0": [0.05, 0.1, 0, 0], "t_end": 3, "controller": {"type": "lqr", "q": [[10, 0, 0, 0], [0, 1, 0, 0], [0, 0, 10, 0], [0, 0, 0, 1]], "r": [[0.1]]}}
{"x0": [0.1, 0, 0, 0], "t_end": 1, "controller": {"type": "place", "poles": [-1, -1, -1, -1, -1]}}
{"x0": [3.0, 0, 0, 0], "t_end": 0.5}
{"x0": [0.1, 0, 0, 0], "t_end": 1, "controller": {"type": "lqr", "q": [1, 1, 1, 1], "r": [1], "x_op": [0, 0, 0.5, 0]}}
{"x0": [0.2, -0.1, 0.3, 0], "t_end": 4, "dt": 0.1, "controller": {"type": "lqr", "q": [10, 1, 10, 1], "r": [0.1], "u_min": [-1], "u_max": [1]}}
)";

}  // namespace

TEST_CASE("apps: batch runs one case per line, in order, failures in their slots", "[apps][batch]") {
  const std::string file = write_temp("cases.jsonl", batch_cases);
  const Run r = run("plantkit-cart-pendulum", {"batch", file});
  INFO(r.err);
  REQUIRE(r.rc == 0);
  CHECK(r.err.empty());
  const std::vector<json> out = json_lines(r.out);
  REQUIRE(out.size() == 12);
  for (std::size_t i = 0; i < out.size(); ++i) {
    INFO("case " << i << ": " << out[i].dump());
    CHECK(out[i]["index"] == i);
    const bool fails = i == 5 || i == 6 || i == 8;
    CHECK(out[i]["status"] == (fails ? "error" : "ok"));
    if (fails) {
      CHECK(!out[i]["error"].get<std::string>().empty());
    } else {
      CHECK(out[i]["x_final"].size() == 4);
      CHECK(out[i]["stats"]["steps"].get<long>() > 0);
      CHECK(!out[i].contains("t"));
    }
  }
  CHECK_THAT(out[5]["error"].get<std::string>(), Catch::Matchers::Contains("Q"));
  // The controllers catch the pendulum; the open loop from 3 rad swings on.
  for (std::size_t i : {1, 2, 7})
    for (int k = 0; k < 4; ++k) CHECK(std::abs(out[i]["x_final"][k].get<double>()) < 0.05);
  // A case is the same run as `simulate` with the same options, bit for bit.
  const json sim = run_json("plantkit-cart-pendulum", {"simulate", "--x0", "0.5,0,0,0", "--t-end", "10", "--dt", "0.5", "--controller",
                                                       "lqr", "--q", "10,1,10,1", "--r", "0.1", "--format", "json"});
  CHECK(out[1]["x_final"] == sim["x"].back());
  CHECK(out[1]["stats"] == sim["stats"]);
  const json open = run_json("plantkit-cart-pendulum", {"simulate", "--x0", "0,0,0,0", "--u", "0.5", "--t-end", "2", "--dt", "0.25",
                                                        "--format", "json"});
  CHECK(out[4]["x_final"] == open["x"].back());

  SECTION("any number of threads gives the same lines") {
    for (const char* threads : {"1", "3"}) CHECK(run("plantkit-cart-pendulum", {"batch", file, "--threads", threads}).out == r.out);
  }
  SECTION("the shards' outputs, concatenated and sorted by index, are the unsharded output") {
    std::vector<json> all;
    for (int s = 0; s < 5; ++s) {
      const Run part = run("plantkit-cart-pendulum", {"batch", file, "--shard", std::to_string(s) + "/5"});
      REQUIRE(part.rc == 0);
      for (const json& j : json_lines(part.out)) {
        CHECK(j["index"].get<int>() % 5 == s);
        all.push_back(j);
      }
    }
    std::sort(all.begin(), all.end(), [](const json& a, const json& b) { return a["index"] < b["index"]; });
    REQUIRE(all.size() == out.size());
    for (std::size_t i = 0; i < all.size(); ++i) CHECK(all[i].dump() == out[i].dump());
  }
  SECTION("--trajectories adds t, x and u") {
    const std::vector<json> tr = json_lines(run("plantkit-cart-pendulum", {"batch", file, "--trajectories", "--shard", "4/12"}).out);
    REQUIRE(tr.size() == 1);
    CHECK(tr[0]["t"] == open["t"]);
    CHECK(tr[0]["x"] == open["x"]);
    CHECK(tr[0]["u"] == open["u"]);
  }
}

TEST_CASE("apps: batch of the other plants, the manipulator's controller at theta_bar", "[apps][batch]") {
  const std::string motor = write_temp("motor.jsonl", R"({"parameters": {"R": 2}, "x0": [0, 0, 0], "u": 1, "t_end": 0.5}
{"x0": [0, 0, 0], "u": [2], "t_end": 0.5, "dt": 0.05}
)");
  const std::vector<json> m = json_lines(run("plantkit-dc-motor", {"batch", motor}).out);
  REQUIRE(m.size() == 2);
  const json sim = run_json("plantkit-dc-motor", {"simulate", "--param", "R=2", "--x0", "0,0,0", "--u", "1", "--t-end", "0.5", "--format", "json"});
  CHECK(m[0]["x_final"] == sim["x"].back());
  const std::string arm = write_temp("arm.jsonl", R"({"x0": [0.9, 0], "t_end": 5, "controller": {"type": "lqr", "q": [10, 1], "r": [1], "theta_bar": 1.0}}
)");
  const std::vector<json> a = json_lines(run("plantkit-manipulator", {"batch", arm}).out);
  REQUIRE(a.size() == 1);
  INFO(a[0].dump());
  REQUIRE(a[0]["status"] == "ok");
  CHECK(a[0]["x_final"][0].get<double>() == Approx(1.0).margin(1e-3));
}

TEST_CASE("apps: batch refuses a malformed line naming it, with exit 2 and nothing on stdout; no cases, no output", "[apps][batch][errors]") {
  const std::string good = R"({"x0": [0.1, 0, 0, 0], "t_end": 1})";
  const std::vector<std::pair<std::string, std::string>> bad{
      {"{\"x0\": [0.1, 0, 0, 0], \"t_end\": 1", "line 3: not JSON"},
      {"[1, 2]", "line 3: expected one JSON object"},
      {R"({"t_end": 1})", "line 3: x0 is missing"},
      {R"({"x0": [0.1, 0, 0], "t_end": 1})", "line 3: x0: 3 numbers, expected 4 (theta, theta_dot, x, x_dot)"},
      {R"({"x0": [0.1, 0, "a", 0], "t_end": 1})", "line 3: x0[2]: expected a number, not a string"},
      {R"({"x_0": [0.1, 0, 0, 0], "t_end": 1})", "line 3: unknown field 'x_0'"},
      {R"({"x0": [0.1, 0, 0, 0], "t_end": -1})", "line 3: t_end: -1 must be > 0"},
      {R"({"x0": [0.1, 0, 0, 0]})", "line 3: t_end is missing"},
      {R"({"x0": [0.1, 0, 0, 0], "t_end": 1, "dt": 1e-9})", "line 3: dt"},
      {R"({"parameters": {"mass": 1}, "x0": [0.1, 0, 0, 0], "t_end": 1})", "line 3: parameters: unknown parameter 'mass'"},
      {R"({"parameters": {"M": -1}, "x0": [0.1, 0, 0, 0], "t_end": 1})", "line 3: "},
      {R"({"x0": [0.1, 0, 0, 0], "t_end": 1, "u": 1, "controller": {"type": "k", "k": [[1, 2, 3, 4]]}})", "line 3: give u"},
      {R"({"x0": [0.1, 0, 0, 0], "t_end": 1, "controller": {"type": "pid"}})", "line 3: controller.type: 'pid' is not lqr, place or k"},
      {R"({"x0": [0.1, 0, 0, 0], "t_end": 1, "controller": {"type": "lqr", "q": [1, 1, 1, 1]}})", "line 3: controller: lqr needs q and r"},
      {R"({"x0": [0.1, 0, 0, 0], "t_end": 1, "controller": {"type": "k", "k": [[1, 2, 3]]}})", "line 3: controller.k[0]: expected a row of 4"},
      {R"({"x0": [0.1, 0, 0, 0], "t_end": 1, "controller": {"type": "place", "poles": ["-1+j", "x"]}})", "line 3: controller.poles[1]"},
      {R"({"x0": [0.1, 0, 0, 0], "t_end": 1, "controller": {"type": "lqr", "q": [1, 1, 1, 1], "r": [1], "theta_bar": 1}})",
       "line 3: controller.theta_bar: only the manipulator"},
      {R"({"x0": [1e999, 0, 0, 0], "t_end": 1})", "line 3: "},
  };
  for (const auto& [line, message] : bad) {
    // The malformed line comes after a good one and a blank one: nothing runs, nothing is printed.
    const std::string file = write_temp("bad.jsonl", good + "\n\n" + line + "\n" + good + "\n");
    for (const char* shard : {"0/1", "1/2"}) {
      const Run r = run("plantkit-cart-pendulum", {"batch", file, "--shard", shard});
      INFO(line << " (shard " << shard << "): " << r.err);
      CHECK(r.rc == 2);
      CHECK(r.out.empty());
      CHECK_THAT(r.err, Catch::Matchers::Contains(message));
      CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1);
    }
  }
  for (const std::vector<std::string>& args : {std::vector<std::string>{"batch", "--shard", "2/2"}, {"batch", "--shard", "1"},
                                               {"batch", "--shard", "0/0"}, {"batch", "--threads", "-1"},
                                               {"batch", "/nonexistent/cases.jsonl"}, {"batch", "/tmp"}, {"batch", "/dev/zero"}}) {
    const Run r = run("plantkit-cart-pendulum", args);
    INFO(args.back() << ": " << r.err);
    CHECK(r.rc == 2);
    CHECK(r.out.empty());
  }
  // An empty input (stdin here is /dev/null), or only blank lines: an empty output.
  for (const std::vector<std::string>& args : {std::vector<std::string>{"batch"}, {"batch", "-"}, {"batch", write_temp("blank.jsonl", "\n  \n")}}) {
    const Run r = run("plantkit-cart-pendulum", args);
    CHECK(r.rc == 0);
    CHECK(r.out.empty());
    CHECK(r.err.empty());
  }
}
