#pragma once
// `plantkit-<plant> place`: pole placement about an operating point.

#include "common/model_setup.hpp"
#include "plantkit/analysis.hpp"

namespace plantkit::apps {

/// `place`: K, the poles achieved and their conditioning.
template <ParametrizedPlant P>
std::string place_report(const ModelSetup<P>& s, const std::vector<std::complex<double>>& poles, bool json) {
  const PlacementResult r = design([&] { return place(s.model, poles); });
  const StabilityReport cl = stability(Eigen::MatrixXd(s.model.A - s.model.B * r.K));
  if (json) {
    Json j = design_json_head(s);
    j["requested_poles"] = json_complex(r.requested);
    j["K"] = json_matrix(r.K);
    j["achieved_poles"] = json_complex(r.achieved);
    j["max_pole_error"] = r.max_error;
    j["eigenvector_condition"] = r.eigenvector_condition;
    j["closed_loop_stability"] = std::string(to_string(cl.verdict));
    require_finite(j);
    return j.dump(2) + "\n";
  }
  std::string out = design_text_head(s, "pole placement");
  out += gain_text<P>(r.K);
  out += "poles requested: ";
  for (Eigen::Index i = 0; i < r.requested.size(); ++i) out += (i ? ", " : "") + format_short(r.requested(i));
  out += "\npoles achieved:  ";
  for (Eigen::Index i = 0; i < r.achieved.size(); ++i) out += (i ? ", " : "") + format_short(r.achieved(i), 10);
  out += "\nmax |achieved - requested| = " + format_short(r.max_error, 3) + ", eigenvector condition number " +
         format_short(r.eigenvector_condition, 4) + "\n";
  out += "closed-loop stability: " + std::string(to_string(cl.verdict)) + "\n";
  return out;
}

template <ParametrizedPlant P>
class PlaceCommand final : public ModelCommand<P> {
 public:
  PlaceCommand(CLI::App& app, const PlantAppSpec& spec)
      : ModelCommand<P>(app, spec, "place", "pole placement about an operating point: K and the poles achieved", {{"text", "json"}}) {
    add_place_options(*this->cmd_, design_);
    design_.poles_opt->required();
  }

 protected:
  void check() override { poles_ = parse_poles(design_.poles, "--poles"); }
  std::string report(const ModelSetup<P>& ms) override { return place_report(ms, poles_, this->format_ == "json"); }

 private:
  DesignArgs design_;
  std::vector<std::complex<double>> poles_;
};

}  // namespace plantkit::apps
