#pragma once
// `plantkit-<plant> margin`: each channel of the linearisation as a loop u = -K y: its margins.

#include "common/frequency_report.hpp"
#include "common/model_setup.hpp"

namespace plantkit::apps {

template <ParametrizedPlant P>
class MarginCommand final : public ModelCommand<P> {
 public:
  MarginCommand(CLI::App& app, const PlantAppSpec& spec)
      : ModelCommand<P>(app, spec, "margin", "gain, phase and delay margins of each channel as a loop u = -K y, and Ms",
                        {{"text", "json"}, true, true}) {
    output_opt_ = this->cmd_->add_option("--output", output_, "only the loops from the output NAME: " + join(names(P::outputs)));
    this->cmd_->add_option("--gain", gain_text_, "the loop gain K: the loop is K G (default 1)");
  }

 protected:
  void check() override {
    ts_ = this->sample_time();
    gain_ = gain_text_.empty() ? 1.0 : parse_number(gain_text_, "--gain");
    if (gain_ == 0.0) throw UsageError("--gain must not be 0 (there is no loop)");
    output_index_ = -1;
    if (output_opt_->count() > 0) {
      for (std::size_t i = 0; i < P::outputs.size(); ++i)
        if (P::outputs[i].name == output_) output_index_ = static_cast<Eigen::Index>(i);
      if (output_index_ < 0) throw UsageError("--output: unknown output " + quote_text(output_) + "; outputs: " + join(names(P::outputs)));
    }
  }
  std::string report(const ModelSetup<P>& ms) override {
    const StateSpace g = this->analysed(ms, ts_);
    std::vector<ChannelNames> channels = channel_names<P>();
    Eigen::MatrixXd C = gain_ * g.C(), D = gain_ * g.D();
    if (output_index_ >= 0) {
      C = C.row(output_index_).eval();
      D = D.row(output_index_).eval();
      std::vector<ChannelNames> kept;
      for (const ChannelNames& c : channels)
        if (c.output == output_) kept.push_back(c);
      channels = kept;
    }
    const StateSpace loop(g.A(), g.B(), C, D, g.sample_time());
    Json head = this->head(ms);
    head["gain"] = gain_;
    const std::string what = gain_ == 1.0 ? "loop margins" : "loop margins with the gain K = " + format_short(gain_);
    return margin_report(loop, channels, this->format_, head, this->title(ms, what, ts_), this->plot_);
  }

 private:
  std::string output_, gain_text_;
  CLI::Option* output_opt_ = nullptr;
  Eigen::Index output_index_ = -1;
  double ts_ = 0.0, gain_ = 1.0;
};

}  // namespace plantkit::apps
