#pragma once
// The `step`, `impulse` and `compare` subcommands' reports (text, JSON, CSV).

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "common/plot.hpp"
#include "common/report.hpp"
#include "plantkit/compare.hpp"
#include "plantkit/time_response.hpp"

namespace plantkit::apps {

/// The step characteristics of one channel, or empty where it has none (not stable, a zero at DC).
std::optional<StepInfo> step_info_if_any(const StateSpace& channel);

/// The step (impulse = false) or impulse response of every channel at the times t: CSV (t, then
/// one column <out>/<in> per channel), JSON (added to `head`: "t" and one object per channel, a
/// step's with its "info" when the channel is stable and has a non-zero steady state) or text
/// (each channel's step characteristics, then at most 20 rows).
/// With a `plot` file name, also draws the responses there.
std::string time_response_report(const StateSpace& sys, const std::vector<ChannelNames>& channels, const std::vector<double>& t,
                                 bool impulse, const std::string& format, Json head, const std::string& title,
                                 const PlotTarget& plot = {});

/// The nonlinear and linear responses side by side: CSV (t, then <name>_nonlinear and
/// <name>_linear for each state, then each output), JSON (added to `head`) or text (the largest
/// deviations, the sweep, then at most 20 rows of the outputs).
/// With a `plot` file name, also draws the outputs, nonlinear beside linear.
std::string compare_report(const LinearComparison& c, const std::vector<std::string_view>& states,
                           const std::vector<SignalInfo>& outputs, const std::vector<double>& amplitudes,
                           const std::vector<double>& sweep, const std::string& format, Json head, const std::string& title,
                           const PlotTarget& plot = {});

}  // namespace plantkit::apps
