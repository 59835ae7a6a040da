#include <iostream>
#include <string>
#include <nlohmann/json.hpp>
#include "plantkit/plantkit.hpp"
using json = nlohmann::json;
using Eigen::MatrixXd;
MatrixXd mat(const json& j) {
  if (j.is_null() || j.empty()) return MatrixXd(0, 0);
  MatrixXd M(j.size(), j[0].size());
  for (size_t i = 0; i < j.size(); ++i) for (size_t k = 0; k < j[i].size(); ++k) M(i, k) = j[i][k].get<double>();
  return M;
}
json out(const MatrixXd& M) {
  json j = json::array();
  for (int i = 0; i < M.rows(); ++i) { json r = json::array(); for (int k = 0; k < M.cols(); ++k) r.push_back(M(i, k)); j.push_back(r); }
  return j;
}
json cvec(const Eigen::VectorXcd& v) { json j = json::array(); for (auto z : v) j.push_back({z.real(), z.imag()}); return j; }
int main() {
  std::string line;
  std::cout.precision(17);
  while (std::getline(std::cin, line)) {
    json in = json::parse(line), r;
    const std::string op = in["op"];
    try {
      if (op == "lyap") { auto s = plantkit::lyap(mat(in["A"]), mat(in["Q"])); r = {{"ok", true}, {"X", out(s.X)}, {"res", s.residual}}; }
      else if (op == "dlyap") { auto s = plantkit::dlyap(mat(in["A"]), mat(in["Q"])); r = {{"ok", true}, {"X", out(s.X)}, {"res", s.residual}}; }
      else if (op == "sylvester") { auto s = plantkit::sylvester(mat(in["A"]), mat(in["B"]), mat(in["C"])); r = {{"ok", true}, {"X", out(s.X)}, {"res", s.residual}}; }
      else if (op == "lyapchol") { auto s = plantkit::lyap_cholesky(mat(in["A"]), mat(in["B"])); r = {{"ok", true}, {"X", out(s.L)}, {"res", s.residual}}; }
      else if (op == "place") {
        MatrixXd A = mat(in["A"]), B = mat(in["B"]);
        plantkit::StateSpace sys(A, B, MatrixXd::Identity(A.rows(), A.rows()), MatrixXd::Zero(A.rows(), B.cols()));
        std::vector<std::complex<double>> p;
        for (auto& z : in["poles"]) p.push_back({z[0].get<double>(), z[1].get<double>()});
        auto s = plantkit::place(sys, p);
        r = {{"ok", true}, {"X", out(s.K)}};
      }
      else if (op == "c2d" || op == "d2c") {
        MatrixXd A = mat(in["A"]), B = mat(in["B"]), C = mat(in["C"]), D = mat(in["D"]);
        auto m = plantkit::discretization_from_string(in["method"].get<std::string>());
        plantkit::StateSpace sys(A, B, C, D, op == "d2c" ? in["Ts"].get<double>() : 0.0);
        plantkit::StateSpace d = op == "c2d" ? plantkit::c2d(sys, in["Ts"].get<double>(), m) : plantkit::d2c(sys, m);
        r = {{"ok", true}, {"A", out(d.A())}, {"B", out(d.B())}, {"C", out(d.C())}, {"D", out(d.D())}};
      }
      else if (op == "h2") {
        MatrixXd A = mat(in["A"]), B = mat(in["B"]), C = mat(in["C"]);
        plantkit::StateSpace sys(A, B, C, MatrixXd::Zero(C.rows(), B.cols()), in.value("Ts", 0.0));
        r = {{"ok", true}, {"X", plantkit::h2_norm(sys)}};
      }
      else if (op == "lqe" || op == "dlqe") {
        MatrixXd A = mat(in["A"]), C = mat(in["C"]), G = mat(in["G"]), Qn = mat(in["Qn"]), Rn = mat(in["Rn"]), Nn = mat(in["Nn"]);
        plantkit::StateSpace sys(A, MatrixXd::Zero(A.rows(), 1), C, MatrixXd::Zero(C.rows(), 1), op == "dlqe" ? 1.0 : 0.0);
        auto s = op == "lqe" ? plantkit::lqe(sys, G, Qn, Rn, Nn) : plantkit::dlqe(sys, G, Qn, Rn, Nn);
        r = {{"ok", true}, {"X", out(s.L)}, {"P", out(s.P)}, {"res", s.residual}};
      }
      else if (op == "hinf" || op == "step") {
        plantkit::StateSpace sys(mat(in["A"]), mat(in["B"]), mat(in["C"]), mat(in["D"]), in.value("Ts", 0.0));
        if (op == "hinf") {
          auto g = plantkit::hinf_norm(sys);
          r = {{"ok", true}, {"X", g.gain}, {"w", g.frequency ? *g.frequency : -1.0}};
        } else {
          auto s = plantkit::step_response(sys, in["t"].get<std::vector<double>>());
          json ys = json::array();
          for (const auto& y : s.y) ys.push_back(out(y));
          r = {{"ok", true}, {"X", ys}};
        }
      }
      else if (op == "margins") {
        plantkit::StateSpace sys(mat(in["A"]), mat(in["B"]), mat(in["C"]), mat(in["D"]), in.value("Ts", 0.0));
        const auto m = plantkit::margins(sys);
        json g = json::array(), p = json::array();
        for (const auto& c : m.gain_crossovers) g.push_back({c.frequency, c.phase_margin_deg});
        for (const auto& c : m.phase_crossovers) p.push_back({c.frequency, c.gain_margin});
        r = {{"ok", true}, {"gain", g}, {"phase", p}, {"stable", m.closed_loop_stable}};
      }
      else if (op == "crossings") {
        plantkit::StateSpace sys(mat(in["A"]), mat(in["B"]), mat(in["C"]), mat(in["D"]), in.value("Ts", 0.0));
        r = {{"ok", true}, {"X", plantkit::gain_crossings(sys, in.value("level", 1.0))}};
      }
      else if (op == "stepinfo") {
        plantkit::StateSpace sys(mat(in["A"]), mat(in["B"]), mat(in["C"]), mat(in["D"]), in.value("Ts", 0.0));
        const auto i = plantkit::step_info(sys);
        r = {{"ok", true}, {"overshoot", i.overshoot_percent}, {"undershoot", i.undershoot_percent}, {"peak", i.peak},
             {"peak_time", i.peak_time}, {"settling", i.settling_time ? json(*i.settling_time) : json(nullptr)}};
      }
      else if (op == "zeros") {
        plantkit::StateSpace sys(mat(in["A"]), mat(in["B"]), mat(in["C"]), mat(in["D"]), in.value("Ts", 0.0));
        const auto z = plantkit::zeros(sys);
        r = {{"ok", true}, {"X", cvec(z.invariant)}, {"rank", z.normal_rank}};
      }
      else if (op == "tf") {
        plantkit::StateSpace sys(mat(in["A"]), mat(in["B"]), mat(in["C"]), mat(in["D"]), in.value("Ts", 0.0));
        const auto t = plantkit::transfer_function(sys, 0, 0);
        r = {{"ok", true}, {"zeros", cvec(t.zeros)}, {"poles", cvec(t.poles)}, {"gain", t.gain}};
      }
      else if (op == "care") { auto s = plantkit::care(mat(in["A"]), mat(in["B"]), mat(in["Q"]), mat(in["R"])); r = {{"ok", true}, {"X", out(s.X)}, {"res", s.residual}}; }
      else if (op == "dare") { auto s = plantkit::dare(mat(in["A"]), mat(in["B"]), mat(in["Q"]), mat(in["R"])); r = {{"ok", true}, {"X", out(s.X)}, {"res", s.residual}}; }
    } catch (const std::exception& e) { r = {{"ok", false}, {"error", e.what()}}; }
    std::cout << r.dump() << "\n";
  }
}
