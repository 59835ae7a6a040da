#include "common/pzmap_report.hpp"

#include "common/figures.hpp"
#include "plantkit/eigenvalues.hpp"
#include "plantkit/transfer_function.hpp"

namespace plantkit::apps {
namespace {

std::string points_text(const Eigen::VectorXcd& z) {
  if (z.size() == 0) return "none";
  std::string out;
  for (Eigen::Index k = 0; k < z.size(); ++k) out += (k ? ", " : "") + format_short(z[k]);
  return out;
}

}  // namespace

std::string pzmap_report(const StateSpace& sys, const std::vector<ChannelNames>& channels, const std::string& format, Json head,
                         const std::string& title, const PlotTarget& plot) {
  const std::vector<TransferFunction> tfs = transfer_functions(sys);
  const Eigen::VectorXcd eig = eigenvalues(sys.A());
  if (plot) write_plot(pzmap_figure(title, channels, tfs, sys.sample_time()), plot);
  if (format == "csv") {
    std::string out = "channel,kind,re,im\n";
    const auto rows = [&out](const std::string& ch, const char* kind, const Eigen::VectorXcd& z) {
      for (Eigen::Index k = 0; k < z.size(); ++k) out += ch + "," + kind + "," + format_double(z[k].real()) + "," + format_double(z[k].imag()) + "\n";
    };
    rows("", "eigenvalue", eig);
    for (std::size_t c = 0; c < channels.size(); ++c) {
      const std::string ch = channels[c].output + "/" + channels[c].input;
      rows(ch, "pole", tfs[c].poles);
      rows(ch, "zero", tfs[c].zeros);
      rows(ch, "cancelled", tfs[c].cancelled);
    }
    return out;
  }
  if (format == "json") {
    head["sample_time"] = sys.sample_time();
    head["eigenvalues"] = json_complex(eig);
    Json chans = Json::array();
    for (std::size_t c = 0; c < channels.size(); ++c) {
      chans.push_back(Json{{"output", channels[c].output},
                           {"input", channels[c].input},
                           {"poles", json_complex(tfs[c].poles)},
                           {"zeros", json_complex(tfs[c].zeros)},
                           {"cancelled", json_complex(tfs[c].cancelled)},
                           {"gain", tfs[c].gain}});
    }
    head["channels"] = chans;
    require_finite(head);
    return head.dump(2) + "\n";
  }
  std::string out = title + "\n  eigenvalues of A: " + points_text(eig) + "\n";
  for (std::size_t c = 0; c < channels.size(); ++c) {
    out += "  " + channels[c].output + "/" + channels[c].input + ": poles " + points_text(tfs[c].poles) + "; zeros " +
           points_text(tfs[c].zeros) + "; cancelled " + points_text(tfs[c].cancelled) + "; gain " + format_short(tfs[c].gain) + "\n";
  }
  return out;
}

}  // namespace plantkit::apps
