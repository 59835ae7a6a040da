#include "common/frequency_report.hpp"

#include "common/figures.hpp"

#include <algorithm>
#include <array>
#include <cstdio>
#include <stdexcept>

#include "plantkit/matrix_equations.hpp"

namespace plantkit::apps {
namespace {

std::string label(const ChannelNames& c) { return c.output + "/" + c.input; }

std::string fixed(double v, int width) {
  std::string s = format_short(v);
  if (static_cast<int>(s.size()) < width) s.insert(0, static_cast<std::size_t>(width) - s.size(), ' ');
  return s;
}

Json optional_number(const std::optional<double>& v) { return v ? Json(*v) : Json(nullptr); }


/// Two real series per channel over w, the same layout for Bode (dB, deg) and Nyquist (Re, Im):
/// CSV (w, then <out>/<in><suffix> per series and channel), JSON ("frequencies", then per channel
/// its names, `extra` and the two series under `keys`) or text (at most 20 rows).
struct SeriesPair {
  std::array<const char*, 2> csv_suffix, keys;
  const char* units;  ///< for the text header: "dB, deg"
  std::vector<Eigen::VectorXd> a, b;
  std::vector<Json> extra;  ///< per channel, keys before the two series (may be empty)
};

std::string series_report(const StateSpace& sys, const std::vector<ChannelNames>& channels, const std::vector<double>& w,
                          const SeriesPair& d, const std::string& format, Json head, const std::string& title) {
  const auto at = [](const Eigen::VectorXd& v, std::size_t k) { return v[static_cast<Eigen::Index>(k)]; };
  if (format == "csv") {
    std::string out = "w";
    for (const ChannelNames& c : channels) out += "," + label(c) + d.csv_suffix[0] + "," + label(c) + d.csv_suffix[1];
    out += "\n";
    for (std::size_t k = 0; k < w.size(); ++k) {
      out += format_double(w[k]);
      for (std::size_t c = 0; c < channels.size(); ++c) out += "," + format_double(at(d.a[c], k)) + "," + format_double(at(d.b[c], k));
      out += "\n";
    }
    return out;
  }
  if (format == "json") {
    head["sample_time"] = sys.sample_time();
    head["frequencies"] = w;
    Json chans = Json::array();
    for (std::size_t c = 0; c < channels.size(); ++c) {
      Json ch{{"output", channels[c].output}, {"input", channels[c].input}};
      if (c < d.extra.size()) ch.update(d.extra[c]);
      ch[d.keys[0]] = json_vector(d.a[c]);
      ch[d.keys[1]] = json_vector(d.b[c]);
      chans.push_back(ch);
    }
    head["channels"] = chans;
    require_finite(head);
    return head.dump(2) + "\n";
  }
  std::string out = title + "\n  w [rad/s]   ";
  for (const ChannelNames& c : channels) {
    std::string h = label(c) + " [" + d.units + "]";
    h.resize(std::max<std::size_t>(h.size() + 2, 26), ' ');
    out += h;
  }
  out += "\n";
  const std::size_t step = std::max<std::size_t>(1, (w.size() + 19) / 20);
  for (std::size_t k = 0; k < w.size(); k += step) {
    out += fixed(w[k], 11) + "  ";
    for (std::size_t c = 0; c < channels.size(); ++c) out += fixed(at(d.a[c], k), 11) + " " + fixed(at(d.b[c], k), 11) + "   ";
    out += "\n";
  }
  out += "(" + std::to_string(w.size()) + " frequencies; every one with --format csv or json)\n";
  return out;
}

}  // namespace

std::string bode_report(const StateSpace& sys, const std::vector<ChannelNames>& channels, const std::vector<double>& w,
                        const std::string& format, Json head, const std::string& title, const PlotTarget& plot) {
  const FrequencyResponse r = frequency_response(sys, w);
  SeriesPair d{{"_db", "_deg"}, {"magnitude_db", "phase_deg"}, "dB, deg", {}, {}, {}};
  for (Eigen::Index i = 0; i < sys.ny(); ++i) {
    for (Eigen::Index j = 0; j < sys.nu(); ++j) {
      d.a.push_back(r.magnitude_db(i, j));
      d.b.push_back(r.phase_deg(i, j));
      d.extra.push_back(Json{{"magnitude", json_vector(r.channel(i, j).cwiseAbs())}});
    }
  }
  if (plot) {
    std::vector<std::optional<LoopMargins>> m;
    for (Eigen::Index i = 0; i < sys.ny(); ++i) {
      for (Eigen::Index j = 0; j < sys.nu(); ++j) {
        try {
          m.push_back(margins(sys.channel(i, j)));
        } catch (const std::exception&) {
          m.push_back(std::nullopt);  // the diagram without marks: margin reports why
        }
      }
    }
    write_plot(bode_figure(title, w, channels, d.a, d.b, m, sys.sample_time()), plot);
  }
  return series_report(sys, channels, w, d, format, std::move(head), title);
}

std::string nyquist_report(const StateSpace& sys, const std::vector<ChannelNames>& channels, const std::vector<double>& w,
                           const std::string& format, Json head, const std::string& title, const PlotTarget& plot) {
  const FrequencyResponse r = frequency_response(sys, w);
  SeriesPair d{{"_re", "_im"}, {"re", "im"}, "Re, Im", {}, {}, {}};
  std::vector<Eigen::VectorXcd> g;
  for (Eigen::Index i = 0; i < sys.ny(); ++i) {
    for (Eigen::Index j = 0; j < sys.nu(); ++j) {
      g.push_back(r.channel(i, j));
      d.a.push_back(g.back().real());
      d.b.push_back(g.back().imag());
    }
  }
  if (plot) write_plot(nyquist_figure(title, channels, g), plot);
  return series_report(sys, channels, w, d, format, std::move(head), title);
}

std::string margin_report(const StateSpace& sys, const std::vector<ChannelNames>& channels, const std::string& format,
                          Json head, const std::string& title, const PlotTarget& plot) {
  Json chans = Json::array();
  std::vector<std::optional<LoopMargins>> all;
  std::string text = title + "\n";
  std::size_t c = 0;
  for (Eigen::Index i = 0; i < sys.ny(); ++i) {
    for (Eigen::Index j = 0; j < sys.nu(); ++j, ++c) {
      const StateSpace L = sys.channel(i, j);
      const LoopMargins m = margins(L);
      all.push_back(m);
      std::optional<double> ms;
      if (m.closed_loop_stable) ms = sensitivity_peak(L).gain;
      Json gc = Json::array(), pc = Json::array();
      for (const GainCrossover& g : m.gain_crossovers) {
        gc.push_back(Json{{"frequency", g.frequency}, {"phase_margin_deg", g.phase_margin_deg}, {"delay_margin", optional_number(g.delay_margin)}});
      }
      for (const PhaseCrossover& p : m.phase_crossovers) {
        pc.push_back(Json{{"frequency", p.frequency}, {"gain_margin", p.gain_margin}, {"gain_margin_db", p.gain_margin_db}});
      }
      Json crossings = Json::array();
      for (const GainCrossover& g : m.gain_crossovers) crossings.push_back(Json{{"kind", "gain"}, {"frequency", g.frequency}});
      for (const PhaseCrossover& p : m.phase_crossovers) crossings.push_back(Json{{"kind", "phase"}, {"frequency", p.frequency}});
      chans.push_back(Json{
          {"output", channels[c].output},
          {"input", channels[c].input},
          {"closed_loop_stable", m.closed_loop_stable},
          {"gain_margin", m.gain_margin ? Json(m.gain_margin->gain_margin) : Json(nullptr)},
          {"gain_margin_db", m.gain_margin ? Json(m.gain_margin->gain_margin_db) : Json(nullptr)},
          {"gain_margin_frequency", m.gain_margin ? Json(m.gain_margin->frequency) : Json(nullptr)},
          {"phase_margin_deg", m.phase_margin ? Json(m.phase_margin->phase_margin_deg) : Json(nullptr)},
          {"phase_margin_frequency", m.phase_margin ? Json(m.phase_margin->frequency) : Json(nullptr)},
          {"delay_margin", m.delay_margin ? optional_number(m.delay_margin->delay_margin) : Json(nullptr)},
          {"sensitivity_peak", optional_number(ms)},
          {"crossings", crossings},
          {"gain_crossovers", gc},
          {"phase_crossovers", pc}});
      text += "loop " + label(channels[c]) + " (u = -y): closed loop " + (m.closed_loop_stable ? "stable" : "NOT stable") + "\n";
      text += "  gain margin:  " +
              (m.gain_margin ? format_short(m.gain_margin->gain_margin_db) + " dB at " + format_short(m.gain_margin->frequency) + " rad/s"
                             : std::string("none (no phase crossover)")) +
              "\n";
      text += "  phase margin: " +
              (m.phase_margin ? format_short(m.phase_margin->phase_margin_deg) + " deg at " + format_short(m.phase_margin->frequency) + " rad/s"
                              : std::string("none (no gain crossover)")) +
              "\n";
      if (m.delay_margin) text += "  delay margin: " + format_short(*m.delay_margin->delay_margin) + " s\n";
      if (ms) text += "  Ms = " + format_short(*ms) + " (max |1 / (1 + L)|)\n";
      for (const GainCrossover& g : m.gain_crossovers) {
        text += "    |L| = 1 at " + format_short(g.frequency) + " rad/s, phase margin " + format_short(g.phase_margin_deg) + " deg\n";
      }
      for (const PhaseCrossover& p : m.phase_crossovers) {
        text += "    L real < 0 at " + format_short(p.frequency) + " rad/s, gain margin " + format_short(p.gain_margin_db) + " dB\n";
      }
    }
  }
  if (plot) {
    const std::vector<double> w = frequency_grid(sys, 400);
    const FrequencyResponse r = frequency_response(sys, w);
    std::vector<Eigen::VectorXd> db, deg;
    for (Eigen::Index i = 0; i < sys.ny(); ++i) {
      for (Eigen::Index j = 0; j < sys.nu(); ++j) {
        db.push_back(r.magnitude_db(i, j));
        deg.push_back(r.phase_deg(i, j));
      }
    }
    write_plot(bode_figure(title, w, channels, db, deg, all, sys.sample_time()), plot);
  }
  if (format == "json") {
    head["sample_time"] = sys.sample_time();
    head["loops"] = chans;
    require_finite(head);
    return head.dump(2) + "\n";
  }
  return text;
}

}  // namespace plantkit::apps
