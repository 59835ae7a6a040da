#pragma once
// `plantkit-<plant> pzmap`: the poles and zeros of every channel of the linearisation (or its zoh model).

#include "common/model_setup.hpp"
#include "common/pzmap_report.hpp"

namespace plantkit::apps {

template <ParametrizedPlant P>
class PzmapCommand final : public ModelCommand<P> {
 public:
  PzmapCommand(CLI::App& app, const PlantAppSpec& spec)
      : ModelCommand<P>(app, spec, "pzmap", "poles, zeros and cancelled modes of every channel of the linearisation",
                        {{"text", "json", "csv"}, true, true}) {}

 protected:
  void check() override { ts_ = this->sample_time(); }
  std::string report(const ModelSetup<P>& ms) override {
    return pzmap_report(this->analysed(ms, ts_), channel_names<P>(), this->format_, this->head(ms),
                        this->title(ms, "pole-zero map", ts_), this->plot_);
  }

 private:
  double ts_ = 0.0;
};

}  // namespace plantkit::apps
