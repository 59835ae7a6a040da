#include "common/time_report.hpp"

#include "common/figures.hpp"

#include <algorithm>

#include "plantkit/matrix_equations.hpp"

namespace plantkit::apps {
namespace {

std::string label(const ChannelNames& c) { return c.output + "/" + c.input; }

std::string pad(const std::string& s, std::size_t width) {
  return s.size() >= width ? s : std::string(width - s.size(), ' ') + s;
}

Json optional_number(const std::optional<double>& v) { return v ? Json(*v) : Json(nullptr); }

std::string info_text(const std::optional<StepInfo>& i) {
  if (!i) return "no steady state (not stable, or a zero at DC)";
  const auto opt = [](const std::optional<double>& v) { return v ? format_short(*v) + " s" : std::string("none"); };
  return "steady state " + format_short(i->steady_state) + ", rise time " + opt(i->rise_time) + ", settling time (2 %) " +
         opt(i->settling_time) + ", overshoot " + format_short(i->overshoot_percent) + " %, undershoot " +
         format_short(i->undershoot_percent) + " %, peak " + format_short(i->peak) + " at " + format_short(i->peak_time) + " s";
}

}  // namespace

std::optional<StepInfo> step_info_if_any(const StateSpace& channel) {
  try {
    return step_info(channel);
  } catch (const ControlError&) {
    return std::nullopt;
  } catch (const std::domain_error&) {
    return std::nullopt;
  }
}

std::string time_response_report(const StateSpace& sys, const std::vector<ChannelNames>& channels, const std::vector<double>& t,
                                 bool impulse, const std::string& format, Json head, const std::string& title,
                                 const PlotTarget& plot) {
  const TimeResponse r = impulse ? impulse_response(sys, t) : step_response(sys, t);
  // rows[c]: channel c (output-major, as `channels`).
  std::vector<Eigen::RowVectorXd> rows;
  for (Eigen::Index i = 0; i < sys.ny(); ++i) {
    for (Eigen::Index j = 0; j < sys.nu(); ++j) rows.push_back(r.y[static_cast<std::size_t>(j)].row(i));
  }
  // The step characteristics, where they are shown (not in CSV).
  std::vector<std::optional<StepInfo>> infos;
  const bool with_info = !impulse && (format != "csv" || static_cast<bool>(plot));
  for (Eigen::Index i = 0; i < sys.ny(); ++i) {
    for (Eigen::Index j = 0; j < sys.nu(); ++j) infos.push_back(with_info ? step_info_if_any(sys.channel(i, j)) : std::nullopt);
  }
  if (plot) write_plot(time_figure(title, t, channels, rows, infos, impulse), plot);
  if (format == "csv") {
    std::string out = "t";
    for (const ChannelNames& c : channels) out += "," + label(c);
    out += "\n";
    for (std::size_t k = 0; k < t.size(); ++k) {
      out += format_double(t[k]);
      for (const auto& row : rows) out += "," + format_double(row[static_cast<Eigen::Index>(k)]);
      out += "\n";
    }
    return out;
  }
  if (format == "json") {
    head["sample_time"] = sys.sample_time();
    head["t"] = t;
    Json chans = Json::array();
    for (std::size_t k = 0; k < channels.size(); ++k) {
      Json ch{{"output", channels[k].output}, {"input", channels[k].input}, {"y", json_vector(rows[k].transpose())}};
      if (!impulse) {
        const auto& i = infos[k];
        // DESIGN.md's flat fields (null where undefined), then the whole of step_info.
        ch["steady_state"] = i ? Json(i->steady_state) : Json(nullptr);
        ch["rise_time"] = i ? optional_number(i->rise_time) : Json(nullptr);
        ch["settling_time"] = i ? optional_number(i->settling_time) : Json(nullptr);
        ch["overshoot"] = i ? Json(i->overshoot_percent) : Json(nullptr);
        ch["info"] = i ? Json{{"steady_state", i->steady_state},
                              {"rise_time", optional_number(i->rise_time)},
                              {"settling_time", optional_number(i->settling_time)},
                              {"overshoot_percent", i->overshoot_percent},
                              {"undershoot_percent", i->undershoot_percent},
                              {"peak", i->peak},
                              {"peak_time", i->peak_time}}
                       : Json(nullptr);
      }
      chans.push_back(ch);
    }
    head["channels"] = chans;
    require_finite(head);
    return head.dump(2) + "\n";
  }
  std::string out = title + "\n";
  if (!impulse) {
    for (std::size_t k = 0; k < channels.size(); ++k) out += "  " + label(channels[k]) + ": " + info_text(infos[k]) + "\n";
  }
  out += pad("t [s]", 11);
  for (const ChannelNames& ch : channels) out += pad(label(ch), 15);
  out += "\n";
  const std::size_t step = std::max<std::size_t>(1, (t.size() + 19) / 20);
  for (std::size_t k = 0; k < t.size(); k += step) {
    out += pad(format_short(t[k]), 11);
    for (const auto& row : rows) out += pad(format_short(row[static_cast<Eigen::Index>(k)]), 15);
    out += "\n";
  }
  out += "(" + std::to_string(t.size()) + " times; every one with --format csv or json)\n";
  return out;
}

std::string compare_report(const LinearComparison& c, const std::vector<std::string_view>& states,
                           const std::vector<SignalInfo>& outputs, const std::vector<double>& amplitudes,
                           const std::vector<double>& sweep, const std::string& format, Json head, const std::string& title,
                           const PlotTarget& plot) {
  if (plot) write_plot(compare_figure(title, c, outputs), plot);
  if (format == "csv") {
    std::string out = "t";
    for (const auto& n : states) out += "," + std::string(n) + "_nonlinear," + std::string(n) + "_linear";
    for (const auto& o : outputs) out += ",y_" + std::string(o.name) + "_nonlinear,y_" + std::string(o.name) + "_linear";
    out += "\n";
    for (std::size_t k = 0; k < c.t.size(); ++k) {
      const auto col = static_cast<Eigen::Index>(k);
      out += format_double(c.t[k]);
      for (Eigen::Index i = 0; i < c.nonlinear_x.rows(); ++i) out += "," + format_double(c.nonlinear_x(i, col)) + "," + format_double(c.linear_x(i, col));
      for (Eigen::Index i = 0; i < c.nonlinear_y.rows(); ++i) out += "," + format_double(c.nonlinear_y(i, col)) + "," + format_double(c.linear_y(i, col));
      out += "\n";
    }
    return out;
  }
  if (format == "json") {
    head["t"] = c.t;
    head["nonlinear_x"] = json_matrix(c.nonlinear_x.transpose());
    head["linear_x"] = json_matrix(c.linear_x.transpose());
    head["nonlinear_y"] = json_matrix(c.nonlinear_y.transpose());
    head["linear_y"] = json_matrix(c.linear_y.transpose());
    head["max_state_deviation"] = json_vector(c.max_state_deviation);
    head["max_output_deviation"] = json_vector(c.max_output_deviation);
    Json sw = Json::array();
    for (std::size_t k = 0; k < sweep.size(); ++k) sw.push_back(Json{{"amplitude", amplitudes[k]}, {"max_output_deviation", sweep[k]}});
    head["sweep"] = sw;
    require_finite(head);
    return head.dump(2) + "\n";
  }
  std::string out = title + "\n  largest deviation, linear - nonlinear:";
  for (std::size_t i = 0; i < states.size(); ++i) out += " " + std::string(states[i]) + " " + format_short(c.max_state_deviation[static_cast<Eigen::Index>(i)]);
  out += "\n";
  for (std::size_t k = 0; k < sweep.size(); ++k) {
    out += "  amplitude " + format_short(amplitudes[k]) + ": largest output deviation " + format_short(sweep[k]);
    if (k > 0 && sweep[k - 1] > 0.0 && amplitudes[k - 1] > 0.0 && amplitudes[k] != amplitudes[k - 1]) {
      out += " (grows as amplitude^" + format_short(std::log(sweep[k] / sweep[k - 1]) / std::log(amplitudes[k] / amplitudes[k - 1]), 3) + ")";
    }
    out += "\n";
  }
  out += pad("t [s]", 11);
  for (const auto& o : outputs) out += pad(std::string(o.name) + " nonlin", 16) + pad(std::string(o.name) + " linear", 16);
  out += "\n";
  const std::size_t step = std::max<std::size_t>(1, (c.t.size() + 19) / 20);
  for (std::size_t k = 0; k < c.t.size(); k += step) {
    out += pad(format_short(c.t[k]), 11);
    for (Eigen::Index i = 0; i < c.nonlinear_y.rows(); ++i) {
      out += pad(format_short(c.nonlinear_y(i, static_cast<Eigen::Index>(k))), 16) + pad(format_short(c.linear_y(i, static_cast<Eigen::Index>(k))), 16);
    }
    out += "\n";
  }
  return out;
}

}  // namespace plantkit::apps
