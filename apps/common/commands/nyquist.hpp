#pragma once
// `plantkit-<plant> nyquist`: the Nyquist diagram of every channel of the linearisation (or its zoh model).

#include "common/frequency_report.hpp"
#include "common/model_setup.hpp"

namespace plantkit::apps {

template <ParametrizedPlant P>
class NyquistCommand final : public ModelCommand<P> {
 public:
  NyquistCommand(CLI::App& app, const PlantAppSpec& spec)
      : ModelCommand<P>(app, spec, "nyquist", "Nyquist data (Re, Im) of every channel of the linearisation", {{"text", "json", "csv"}, true, true}) {
    add_frequency_grid_options(*this->cmd_, grid_);
  }

 protected:
  void check() override {
    ts_ = this->sample_time();
    check_frequency_grid(grid_);
  }
  std::string report(const ModelSetup<P>& ms) override {
    const StateSpace sys = this->analysed(ms, ts_);
    return nyquist_report(sys, channel_names<P>(), frequency_grid(sys, grid_), this->format_, this->head(ms),
                       this->title(ms, "Nyquist data", ts_), this->plot_);
  }

 private:
  FrequencyGridArgs grid_;
  double ts_ = 0.0;
};

}  // namespace plantkit::apps
