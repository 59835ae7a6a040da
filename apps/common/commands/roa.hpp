#pragma once
// `plantkit-<plant> roa`: the region of attraction of the nonlinear closed loop over a grid.

#include "common/figures.hpp"
#include "common/model_setup.hpp"
#include "plantkit/controllers.hpp"
#include "plantkit/region_of_attraction.hpp"

namespace plantkit::apps {

/// `roa`: one CSV row (or JSON object) per initial state, and the counts.
template <ParametrizedPlant P>
std::string roa_report(const ModelSetup<P>& s, const RegionOfAttraction<P::nx>& r, const RoaOptions& o, bool json) {
  const auto summary = [&] {
    Json j;
    j["points"] = r.points.size();
    j["converged"] = r.converged;
    j["escaped"] = r.escaped;
    j["undecided"] = r.undecided;
    j["fraction_converged"] = r.fraction();
    j["stopped_by_time_limit"] = r.cancelled;
    return j;
  };
  if (json) {
    Json j = design_json_head(s);
    j["t_end"] = o.t_end;
    j["tolerance"] = o.tolerance;
    Json bounds = Json::array();
    for (double b : o.bounds) bounds.push_back(std::isfinite(b) ? Json(b) : Json(nullptr));
    j["bounds"] = bounds;
    Json pts = Json::array();
    for (const auto& p : r.points) {
      pts.push_back(Json{{"x0", json_vector(p.x0)}, {"outcome", std::string(to_string(p.outcome))}, {"time", p.time}});
    }
    j["runs"] = pts;
    j["summary"] = summary();
    require_finite(j);
    return j.dump(2) + "\n";
  }
  std::string out = join(names(P::states)) + ",outcome,time\n";
  for (const auto& p : r.points) {
    for (int i = 0; i < P::nx; ++i) out += format_double(p.x0(i) + 0.0) + ",";
    out += std::string(to_string(p.outcome)) + "," + format_double(p.time) + "\n";
  }
  out += "# " + std::to_string(r.converged) + " of " + std::to_string(r.points.size()) + " converged (" +
         format_short(100.0 * r.fraction(), 4) + " %), " + std::to_string(r.escaped) + " escaped, " +
         std::to_string(r.undecided) + " undecided" + (r.cancelled ? " (the sweep stopped at --time-limit)" : "") + "\n";
  return out;
}

template <ParametrizedPlant P>
class RoaCommand final : public ModelCommand<P> {
 public:
  RoaCommand(CLI::App& app, const PlantAppSpec& spec)
      : ModelCommand<P>(app, spec, "roa", "region of attraction of the nonlinear closed loop over a grid of initial states",
                        {{"csv", "json"}, false, true}) {
    add_controller_options(*this->cmd_, design_, join(names(P::states)), join(names(P::inputs)));
    add_roa_options(*this->cmd_, args_, join(names(P::states)));
  }

 protected:
  std::string report(const ModelSetup<P>& ms) override {
    args_.format = this->format_;
    RoaOptions o = parse_roa(args_, names(P::states), ms.model.x0);
    const StateFeedback<P> feedback(controller_gain<P>(design_, ms.model), ms.model);
    o.progress = terminal_count_progress(this->spec_.program + " roa");
    RegionOfAttraction<P::nx> r = [&] {
      try {
        return region_of_attraction(ms.plant, ms.model.x0, feedback, o);
      } catch (const std::invalid_argument& e) {
        throw UsageError(e.what());
      }
    }();
    if (this->plot_) {
      std::vector<Eigen::VectorXd> x0;
      std::vector<std::string> outcome;
      std::vector<double> time;
      for (const auto& p : r.points) {
        x0.emplace_back(p.x0);
        outcome.emplace_back(to_string(p.outcome));
        time.push_back(p.time);
      }
      write_plot(roa_figure(std::string(P::name) + ": region of attraction of the closed loop, " + format_short(100.0 * r.fraction(), 4) +
                                " % of " + std::to_string(r.points.size()) + " initial states converge",
                            x0, outcome, time, infos(P::states)),
                 this->plot_);
    }
    return roa_report(ms, r, o, this->format_ == "json");
  }

 private:
  DesignArgs design_;
  RoaArgs args_;
};

}  // namespace plantkit::apps
