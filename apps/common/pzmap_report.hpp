#pragma once
// The `pzmap` subcommand's report (text, JSON, CSV) and its figure, for any linear model.

#include <string>
#include <vector>

#include "common/plot.hpp"
#include "common/report.hpp"
#include "plantkit/linear_model.hpp"

namespace plantkit::apps {

/// The eigenvalues of A and, per channel, the poles and zeros of its minimal transfer function
/// and the modes it cancels: CSV (one row per point: channel,kind,re,im with kind eigenvalue,
/// pole, zero or cancelled), JSON (added to `head`) or text. With a `plot` file name, also the
/// pole-zero map, one plane per channel.
std::string pzmap_report(const StateSpace& sys, const std::vector<ChannelNames>& channels, const std::string& format, Json head,
                         const std::string& title, const PlotTarget& plot = {});

}  // namespace plantkit::apps
