#include <iostream>
#include <string>
#include <cmath>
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
             {"peak_time", i.peak_time}, {"steady", i.steady_state}, {"rise", i.rise_time ? json(*i.rise_time) : json(nullptr)}, {"settling", i.settling_time ? json(*i.settling_time) : json(nullptr)}};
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

      else if (op == "freq" || op == "impulse" || op == "initial" || op == "tfall" || op == "struct" || op == "stab" || op == "minreal" || op == "bw" || op == "ms" || op == "lqr" || op == "dlqr" || op == "bode" || op == "grid" || op == "fat" || op == "sffr" || op == "dcgain") {
        plantkit::StateSpace sys(mat(in["A"]), mat(in["B"]), mat(in["C"]), mat(in["D"]), in.value("Ts", 0.0));
        if (op == "freq") {
          auto fr = plantkit::frequency_response(sys, in["w"].get<std::vector<double>>());
          json re = json::array(), im = json::array(), mag = json::array(), ph = json::array();
          for (int k = 0; k < fr.values.cols(); ++k) {
            json a = json::array(), b = json::array();
            for (int i = 0; i < fr.values.rows(); ++i) { a.push_back(fr.values(i, k).real()); b.push_back(fr.values(i, k).imag()); }
            re.push_back(a); im.push_back(b);
          }
          for (int o = 0; o < fr.ny; ++o) for (int i = 0; i < fr.nu; ++i) {
            auto m = fr.magnitude_db(o, i); auto p = fr.phase_deg(o, i);
            json a = json::array(), b = json::array();
            for (auto v : m) a.push_back(v); for (auto v : p) b.push_back(v);
            mag.push_back(a); ph.push_back(b);
          }
          r = {{"ok", true}, {"re", re}, {"im", im}, {"db", mag}, {"deg", ph}};
        } else if (op == "fat" || op == "sffr") {  // G(s) at complex points: FrequencyEvaluator::at, StateSpace::frequency_response
          const plantkit::FrequencyEvaluator ev(sys);
          json re = json::array(), im = json::array();
          for (auto& z : in["s"]) {
            const std::complex<double> s(z[0].get<double>(), z[1].get<double>());
            const Eigen::MatrixXcd G = op == "fat" ? ev.at(s) : sys.frequency_response(s);
            json a = json::array(), b = json::array();
            for (int i = 0; i < G.cols(); ++i) for (int o = 0; o < G.rows(); ++o) { a.push_back(G(o, i).real()); b.push_back(G(o, i).imag()); }
            re.push_back(a); im.push_back(b);
          }
          r = {{"ok", true}, {"re", re}, {"im", im}};
        } else if (op == "grid") {
          r = {{"ok", true}, {"X", plantkit::frequency_grid(sys, in.value("points", 200))}};
        } else if (op == "impulse" || op == "initial") {
          auto t = in["t"].get<std::vector<double>>();
          plantkit::TimeResponse s;
          if (op == "impulse") s = plantkit::impulse_response(sys, t);
          else { MatrixXd x0 = mat(in["x0"]); s = plantkit::initial_response(sys, Eigen::VectorXd(x0.col(0)), t); }
          json ys = json::array();
          for (const auto& y : s.y) ys.push_back(out(y));
          r = {{"ok", true}, {"X", ys}};
        } else if (op == "tfall") {
          auto tfs = plantkit::transfer_functions(sys);
          json arr = json::array();
          for (auto& t : tfs) {
            json num = json::array(), den = json::array();
            for (auto v : t.num) num.push_back(v); for (auto v : t.den) den.push_back(v);
            arr.push_back({{"o", t.output}, {"i", t.input}, {"zeros", cvec(t.zeros)}, {"poles", cvec(t.poles)}, {"gain", t.gain},
                           {"rd", t.relative_degree}, {"num", num}, {"den", den}, {"cancelled", cvec(t.cancelled)},
                           {"dc", t.dc_gain ? json(*t.dc_gain) : json(nullptr)}});
          }
          r = {{"ok", true}, {"X", arr}};
        } else if (op == "struct") {
          auto f = [](const plantkit::Structure& s) { return json{{"holds", s.holds}, {"order", s.order}, {"hidden", cvec(s.hidden_modes)}, {"agree", s.tests_agree()}}; };
          r = {{"ok", true}, {"ctrb", f(plantkit::controllability(sys))}, {"obsv", f(plantkit::observability(sys))},
               {"stabz", f(plantkit::stabilizability(sys))}, {"detect", f(plantkit::detectability(sys))}};
        } else if (op == "stab") {
          auto s = plantkit::stability(sys);
          json ax = json::array();
          for (auto& a : s.imaginary_axis) ax.push_back({a.value.real(), a.value.imag(), a.algebraic, a.geometric});
          r = {{"ok", true}, {"verdict", std::string(plantkit::to_string(s.verdict))}, {"axis", ax}, {"eig", cvec(s.eigenvalues)}, {"reason", s.reason}};
        } else if (op == "minreal") {
          auto m = plantkit::minimal_realization(sys);
          r = {{"ok", true}, {"n", m.system.nx()}, {"A", out(m.system.A())}, {"B", out(m.system.B())}, {"C", out(m.system.C())}, {"D", out(m.system.D())},
               {"unc", cvec(m.uncontrollable)}, {"uno", cvec(m.unobservable)}};
        } else if (op == "bw") {
          auto b = plantkit::bandwidth(sys);
          r = {{"ok", true}, {"X", b ? json(*b) : json(nullptr)}};
        } else if (op == "ms") {
          auto g = plantkit::sensitivity_peak(sys);
          r = {{"ok", true}, {"X", g.gain}, {"w", g.frequency ? *g.frequency : -1.0}};
        } else if (op == "lqr" || op == "dlqr") {
          MatrixXd N = in.contains("N") ? mat(in["N"]) : MatrixXd();
          auto s = op == "lqr" ? plantkit::lqr(sys, mat(in["Q"]), mat(in["R"]), N) : plantkit::dlqr(sys, mat(in["Q"]), mat(in["R"]), N);
          r = {{"ok", true}, {"K", out(s.K)}, {"S", out(s.S)}, {"cl", cvec(s.closed_loop_eigenvalues)}, {"res", s.residual}};
        } else if (op == "dcgain") {
          auto z = plantkit::transfer_function(sys, in.value("o", 0), in.value("i", 0));
          r = {{"ok", true}, {"X", z.dc_gain ? json(*z.dc_gain) : json(nullptr)}};
        }
      }
      else if (op == "care") { auto s = plantkit::care(mat(in["A"]), mat(in["B"]), mat(in["Q"]), mat(in["R"])); r = {{"ok", true}, {"X", out(s.X)}, {"res", s.residual}}; }
      else if (op == "dare") { auto s = plantkit::dare(mat(in["A"]), mat(in["B"]), mat(in["Q"]), mat(in["R"])); r = {{"ok", true}, {"X", out(s.X)}, {"res", s.residual}}; }
    } catch (const std::exception& e) { r = {{"ok", false}, {"error", e.what()}}; }
    std::cout << r.dump() << "\n";
  }
}
