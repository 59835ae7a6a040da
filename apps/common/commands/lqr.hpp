#pragma once
// `plantkit-<plant> lqr`: the linear-quadratic regulator about an operating point.

#include "common/model_setup.hpp"
#include "plantkit/analysis.hpp"

namespace plantkit::apps {

/// `lqr`: K, S, the closed loop and the Riccati residual.
template <ParametrizedPlant P>
std::string lqr_report(const ModelSetup<P>& s, const Weights& w, bool json) {
  const LqrResult r = design([&] { return lqr(s.model, w.Q, w.R, w.N); });
  const StabilityReport cl = stability(Eigen::MatrixXd(s.model.A - s.model.B * r.K));
  if (json) {
    Json j = design_json_head(s);
    j["Q"] = json_matrix(w.Q);
    j["R"] = json_matrix(w.R);
    j["N"] = json_matrix(w.N);
    j["K"] = json_matrix(r.K);
    j["S"] = json_matrix(r.S);
    j["closed_loop_eigenvalues"] = json_complex(cl.eigenvalues);
    j["closed_loop_stability"] = std::string(to_string(cl.verdict));
    j["residual"] = r.residual;
    require_finite(j);
    return j.dump(2) + "\n";
  }
  std::string out = design_text_head(s, "LQR");
  out += text_matrix("Q", w.Q, labels(P::states), labels(P::states));
  out += text_matrix("R", w.R, labels(P::inputs), labels(P::inputs));
  if (!w.N.isZero()) out += text_matrix("N", w.N, labels(P::states), labels(P::inputs));
  out += gain_text<P>(r.K);
  out += text_matrix("S (cost dx' S dx)", r.S, labels(P::states), labels(P::states));
  out += text_stability(cl, "A - B K");
  out += "Riccati residual (relative): " + format_short(r.residual, 3) + "\n";
  return out;
}

template <ParametrizedPlant P>
class LqrCommand final : public ModelCommand<P> {
 public:
  LqrCommand(CLI::App& app, const PlantAppSpec& spec)
      : ModelCommand<P>(app, spec, "lqr", "linear-quadratic regulator about an operating point: K, S, the closed loop", {{"text", "json"}}) {
    add_lqr_options(*this->cmd_, design_, join(names(P::states)), join(names(P::inputs)));
  }

 protected:
  void check() override { weights_ = parse_weights(design_, P::nx, P::nu); }
  std::string report(const ModelSetup<P>& ms) override { return lqr_report(ms, weights_, this->format_ == "json"); }

 private:
  DesignArgs design_;
  Weights weights_;
};

}  // namespace plantkit::apps
