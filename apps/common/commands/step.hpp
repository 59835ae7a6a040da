#pragma once
// `plantkit-<plant> step` and `impulse`: the exact unit-step or unit-impulse response of every
// channel of the linearisation (or its zoh model), from the matrix exponential.

#include "common/model_setup.hpp"
#include "common/time_report.hpp"
#include "plantkit/simulation.hpp"

namespace plantkit::apps {

template <ParametrizedPlant P>
class TimeResponseCommand final : public ModelCommand<P> {
 public:
  TimeResponseCommand(CLI::App& app, const PlantAppSpec& spec, bool impulse)
      : ModelCommand<P>(app, spec, impulse ? "impulse" : "step",
                        impulse ? "exact unit-impulse response of every channel of the linearisation"
                                : "exact unit-step response of every channel of the linearisation, and its characteristics",
                        {{"text", "json", "csv"}, true, true}),
        impulse_(impulse) {
    t_end_opt_ = this->cmd_->add_option("--t-end", t_end_text_, "final time [s] (default: long enough to settle)");
    points_opt_ = this->cmd_->add_option("--points", points_text_, "output times from 0 to --t-end, >= 2 (default 500)");
    dt_opt_ = this->cmd_->add_option("--dt", dt_text_, "output interval [s] instead of --points (whole samples for --sample-time)")
                  ->excludes(points_opt_);
  }

 protected:
  void check() override {
    ts_ = this->sample_time();
    points_ = point_count(points_text_, "--points");
    t_end_ = t_end_opt_->count() > 0 ? positive_value(t_end_text_, "--t-end") : 0.0;
    dt_ = dt_opt_->count() > 0 ? positive_value(dt_text_, "--dt") : 0.0;
    if (dt_ > 0.0 && t_end_ > 0.0 && t_end_ / dt_ > 1e6) throw UsageError("--dt: " + dt_text_ + " gives more than 10^6 output times up to --t-end");
  }
  std::string report(const ModelSetup<P>& ms) override {
    const StateSpace sys = this->analysed(ms, ts_);
    double t_end = t_end_;
    if (t_end == 0.0) {
      const std::vector<double> automatic = response_times(sys, points_);
      if (dt_ == 0.0) return render(ms, sys, automatic);
      t_end = automatic.back();
    }
    std::vector<double> t;
    if (ts_ > 0.0) {
      // Whole samples: every stride-th one up to t_end.
      const long n = static_cast<long>(std::floor(t_end / ts_ + 1e-9));
      const long stride = dt_ > 0.0 ? std::max(1L, std::lround(dt_ / ts_)) : std::max(1L, (n + points_ - 2) / (points_ - 1));
      if (n / stride > 1'000'000) throw UsageError("--t-end / --dt give more than 10^6 output times");
      for (long k = 0; k <= n; k += stride) t.push_back(static_cast<double>(k) * ts_);
    } else if (dt_ > 0.0) {
      if (t_end / dt_ > 1e6) throw UsageError("--dt: " + dt_text_ + " gives more than 10^6 output times up to " + format_short(t_end) + " s");
      t = output_times(0.0, t_end, dt_);
    } else {
      for (int k = 0; k < points_; ++k) t.push_back(t_end * k / (points_ - 1));
    }
    return render(ms, sys, t);
  }

 private:
  std::string render(const ModelSetup<P>& ms, const StateSpace& sys, const std::vector<double>& t) {
    return time_response_report(sys, channel_names<P>(), t, impulse_, this->format_, this->head(ms),
                                this->title(ms, impulse_ ? "impulse response" : "step response", ts_), this->plot_);
  }

  bool impulse_;
  std::string t_end_text_, points_text_ = "500", dt_text_;
  CLI::Option *t_end_opt_ = nullptr, *points_opt_ = nullptr, *dt_opt_ = nullptr;
  double ts_ = 0.0, t_end_ = 0.0, dt_ = 0.0;
  int points_ = 500;
};

}  // namespace plantkit::apps
