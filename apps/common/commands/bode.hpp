#pragma once
// `plantkit-<plant> bode`: the Bode diagram of every channel of the linearisation (or its zoh model).

#include "common/frequency_report.hpp"
#include "common/model_setup.hpp"

namespace plantkit::apps {

template <ParametrizedPlant P>
class BodeCommand final : public ModelCommand<P> {
 public:
  BodeCommand(CLI::App& app, const PlantAppSpec& spec)
      : ModelCommand<P>(app, spec, "bode", "frequency response of every channel of the linearisation: magnitude [dB], phase [deg]", {{"text", "json", "csv"}, true, true}) {
    add_frequency_grid_options(*this->cmd_, grid_);
  }

 protected:
  void check() override {
    ts_ = this->sample_time();
    check_frequency_grid(grid_);
  }
  std::string report(const ModelSetup<P>& ms) override {
    const StateSpace sys = this->analysed(ms, ts_);
    return bode_report(sys, channel_names<P>(), frequency_grid(sys, grid_), this->format_, this->head(ms),
                       this->title(ms, "frequency response", ts_), this->plot_);
  }

 private:
  FrequencyGridArgs grid_;
  double ts_ = 0.0;
};

}  // namespace plantkit::apps
