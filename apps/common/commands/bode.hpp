#pragma once
// `plantkit-<plant> bode` and `nyquist`: the Bode or Nyquist data of every channel of the
// linearisation (or its zoh model), on the automatic grid or the frequencies given.

#include "common/frequency_report.hpp"
#include "common/model_setup.hpp"

namespace plantkit::apps {

template <ParametrizedPlant P>
class FrequencyCommand final : public ModelCommand<P> {
 public:
  FrequencyCommand(CLI::App& app, const PlantAppSpec& spec, bool nyquist)
      : ModelCommand<P>(app, spec, nyquist ? "nyquist" : "bode",
                        nyquist ? "Nyquist data (Re, Im) of every channel of the linearisation"
                                : "frequency response of every channel of the linearisation: magnitude [dB], phase [deg]",
                        {{"text", "json", "csv"}, true, true}),
        nyquist_(nyquist) {
    add_frequency_grid_options(*this->cmd_, grid_);
  }

 protected:
  void check() override {
    ts_ = this->sample_time();
    check_frequency_grid(grid_);
  }
  std::string report(const ModelSetup<P>& ms) override {
    const StateSpace sys = this->analysed(ms, ts_);
    const auto render = nyquist_ ? nyquist_report : bode_report;
    return render(sys, channel_names<P>(), frequency_grid(sys, grid_), this->format_, this->head(ms),
                  this->title(ms, nyquist_ ? "Nyquist data" : "frequency response", ts_), this->plot_);
  }

 private:
  bool nyquist_;
  FrequencyGridArgs grid_;
  double ts_ = 0.0;
};

}  // namespace plantkit::apps
