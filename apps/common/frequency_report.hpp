#pragma once
// The `bode` and `margin` subcommands' reports (text, JSON, CSV), for any linear model.

#include <string>
#include <vector>

#include "common/plot.hpp"
#include "common/report.hpp"
#include "plantkit/frequency.hpp"
#include "plantkit/linear_model.hpp"

namespace plantkit::apps {

/// The Bode data of every channel on `w`: CSV (w, then <out>/<in>_db and <out>/<in>_deg per
/// channel), JSON ("frequencies" and one object per channel, added to `head`) or text (a table
/// of at most `rows` of the frequencies, then each channel's DC and peak gain).
/// With a `plot` file name, also draws the Bode diagram there, each channel's margins marked.
std::string bode_report(const StateSpace& sys, const std::vector<ChannelNames>& channels, const std::vector<double>& w,
                        const std::string& format, Json head, const std::string& title, const PlotTarget& plot = {});

/// The Nyquist data of every channel on `w`: CSV (w, then <out>/<in>_re and <out>/<in>_im per
/// channel), JSON ("frequencies" and per channel "re", "im") or text (at most 20 rows); with a
/// `plot` file name, also the Nyquist diagram.
std::string nyquist_report(const StateSpace& sys, const std::vector<ChannelNames>& channels, const std::vector<double>& w,
                           const std::string& format, Json head, const std::string& title, const PlotTarget& plot = {});

/// The margins of each channel taken as a loop (u = -y): every crossover, the smallest margins,
/// closed-loop stability and, if stable, Ms. JSON (added to `head`) or text.
/// With a `plot` file name, also the loops' Bode diagram with their margins marked.
std::string margin_report(const StateSpace& sys, const std::vector<ChannelNames>& channels, const std::string& format,
                          Json head, const std::string& title, const PlotTarget& plot = {});

}  // namespace plantkit::apps
