#pragma once
// `plantkit-<plant> compare`: the nonlinear plant (CVODE) beside its linear model, from a
// perturbation of the operating point, and optionally a sweep of the perturbation's size.

#include "common/model_setup.hpp"
#include "common/time_report.hpp"
#include "plantkit/compare.hpp"

namespace plantkit::apps {

template <ParametrizedPlant P>
class CompareCommand final : public ModelCommand<P> {
 public:
  CompareCommand(CLI::App& app, const PlantAppSpec& spec)
      : ModelCommand<P>(app, spec, "compare", "the nonlinear plant beside its linear model, from a perturbation of the operating point",
                        {{"text", "json", "csv"}, false, true}) {
    CLI::App& c = *this->cmd_;
    t_end_opt_ = c.add_option("--t-end", t_end_text_, "final time [s] (default 2)");
    c.add_option("--points", points_text_, "output times from 0 to --t-end, >= 2 (default 101)");
    CLI::Option* dx0 = c.add_option("--dx0", dx0_text_, "state perturbation at t = 0, comma-separated: " + join(names(P::states)) + " (default 0)");
    CLI::Option* du = c.add_option("--du", du_text_, "input perturbation held from t = 0, comma-separated: " + join(names(P::inputs)) + " (default 0)");
    c.add_option("--perturb", perturb_text_,
                 "the perturbation by name instead, NAME=DELTA[,NAME=DELTA...], NAME a state (at t = 0) or an input (held)")
        ->excludes(dx0)
        ->excludes(du);
    c.add_option("--amplitudes", amplitudes_text_,
                 "also sweep the perturbation times each of these factors, comma-separated (the largest deviation of each)");
  }

 protected:
  void check() override {
    t_end_ = t_end_opt_->count() > 0 ? positive_value(t_end_text_, "--t-end") : 2.0;
    points_ = point_count(points_text_, "--points");
    dx0_ = P::State::Zero();
    du_ = P::Input::Zero();
    if (!dx0_text_.empty()) dx0_ = parse_vector(dx0_text_, "--dx0", P::nx, names(P::states));
    if (!du_text_.empty()) du_ = parse_vector(du_text_, "--du", P::nu, names(P::inputs));
    if (!perturb_text_.empty()) parse_perturbation();
    amplitudes_.clear();
    if (!amplitudes_text_.empty()) {
      const Eigen::VectorXd a = parse_vector(amplitudes_text_, "--amplitudes", -1, {});
      amplitudes_.assign(a.data(), a.data() + a.size());
    }
  }
  std::string report(const ModelSetup<P>& ms) override {
    std::vector<double> t;
    for (int k = 0; k < points_; ++k) t.push_back(t_end_ * k / (points_ - 1));
    SimulationOptions o;
    o.rtol = 1e-10;
    o.atol = 1e-12;
    const LinearComparison c = compare_linear(ms.plant, ms.model, dx0_, du_, t, o);
    const std::vector<double> sweep = amplitudes_.empty() ? std::vector<double>{} : compare_sweep(ms.plant, ms.model, dx0_, du_, amplitudes_, t, o);
    Json head = this->head(ms);
    head["dx0"] = json_vector(dx0_);
    head["du"] = json_vector(du_);
    return compare_report(c, names(P::states), infos(P::outputs), amplitudes_, sweep, this->format_, head,
                          std::string(P::name) + ": the nonlinear plant beside its linearisation " + ms.op.how, this->plot_);
  }

 private:
  /// NAME=DELTA[,NAME=DELTA...] into dx0_ and du_.
  void parse_perturbation() {
    std::size_t start = 0;
    while (start <= perturb_text_.size()) {
      const std::size_t end = std::min(perturb_text_.find(',', start), perturb_text_.size());
      const std::string item = perturb_text_.substr(start, end - start);
      const std::size_t eq = item.find('=');
      const std::string name = eq == std::string::npos ? item : item.substr(0, eq);
      if (eq == std::string::npos || name.empty()) throw UsageError("--perturb " + quote_text(item) + ": expected NAME=DELTA");
      const double v = parse_number(std::string_view(item).substr(eq + 1), "--perturb " + name);
      bool known = false;
      for (int i = 0; i < P::nx; ++i)
        if (P::states[static_cast<std::size_t>(i)].name == name) dx0_(i) = v, known = true;
      for (int j = 0; j < P::nu; ++j)
        if (P::inputs[static_cast<std::size_t>(j)].name == name) du_(j) = v, known = true;
      if (!known) {
        throw UsageError("--perturb: unknown name " + quote_text(name) + "; states: " + join(names(P::states)) + "; inputs: " + join(names(P::inputs)));
      }
      start = end + 1;
    }
  }

  std::string t_end_text_, points_text_ = "101", dx0_text_, du_text_, perturb_text_, amplitudes_text_;
  CLI::Option* t_end_opt_ = nullptr;
  double t_end_ = 2.0;
  int points_ = 101;
  typename P::State dx0_;
  typename P::Input du_;
  std::vector<double> amplitudes_;
};

}  // namespace plantkit::apps
