#pragma once
// `plantkit-<plant> linearize`: the linearisation at an operating point and its analysis.

#include "common/model_setup.hpp"
#include "plantkit/analysis.hpp"

namespace plantkit::apps {

template <ParametrizedPlant P>
class LinearizeCommand final : public ModelCommand<P> {
 public:
  LinearizeCommand(CLI::App& app, const PlantAppSpec& spec)
      : ModelCommand<P>(app, spec, "linearize", "linearise at an operating point and analyse A", {{"text", "json"}}) {}

 protected:
  std::string report(const ModelSetup<P>& ms) override {
    const Analysis analysis = analyze(ms.model);
    return this->format_ == "json" ? linearization_json(ms.plant, ms.model, analysis).dump(2) + "\n"
                                   : std::string(P::name) + ": linearisation " + ms.op.how + "\n" +
                                         linearization_text(ms.plant, ms.model, analysis);
  }
};

}  // namespace plantkit::apps
