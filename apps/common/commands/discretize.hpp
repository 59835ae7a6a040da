#pragma once
// `plantkit-<plant> discretize`: the discrete-time model of the linearisation, analysed.

#include "common/model_setup.hpp"
#include "plantkit/analysis.hpp"
#include "plantkit/discrete.hpp"

namespace plantkit::apps {

template <ParametrizedPlant P>
class DiscretizeCommand final : public ModelCommand<P> {
 public:
  DiscretizeCommand(CLI::App& app, const PlantAppSpec& spec)
      : ModelCommand<P>(app, spec, "discretize", "the discrete-time model of the linearisation at a sample time, analysed", {{"text", "json"}}) {
    this->cmd_->add_option("--sample-time", ts_, "sample time Ts [s], > 0")->required();
    this->cmd_->add_option("--method", method_, "zoh (default), foh, tustin, matched (one output and one input) or impulse")
        ->check(CLI::IsMember({"zoh", "foh", "tustin", "matched", "impulse"}));
    prewarp_opt_ = this->cmd_->add_option("--prewarp", prewarp_text_, "tustin only: the frequency [rad/s] matched exactly, below pi / Ts");
  }

 protected:
  void check() override {
    sample_time_ = positive_value(ts_, "--sample-time");
    kind_ = discretization_from_string(method_);
    prewarp_ = 0.0;
    if (prewarp_opt_->count() > 0) {
      if (kind_ != Discretization::tustin) throw UsageError("--prewarp is for --method tustin only");
      prewarp_ = parse_number(prewarp_text_, "--prewarp");
    }
  }
  std::string report(const ModelSetup<P>& ms) override {
    const StateSpace d = c2d(ms.model, sample_time_, kind_, prewarp_);
    const Analysis analysis = analyze(d);
    const bool plant_states = kind_ != Discretization::matched;
    return this->format_ == "json"
               ? discretization_json(ms.plant, ms.model, d, method_, plant_states, analysis).dump(2) + "\n"
               : std::string(P::name) + ": discretisation of the linearisation " + ms.op.how + "\n" +
                     discretization_text(ms.plant, ms.model, d, method_, plant_states, analysis);
  }

 private:
  std::string ts_, method_ = "zoh", prewarp_text_;
  CLI::Option* prewarp_opt_ = nullptr;
  double sample_time_ = 0.0, prewarp_ = 0.0;
  Discretization kind_ = Discretization::zoh;
};

}  // namespace plantkit::apps
