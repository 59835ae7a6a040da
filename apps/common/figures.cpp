#include "common/figures.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

namespace plantkit::apps {
namespace {

std::string channel_label(const ChannelNames& c) { return c.output + "/" + c.input; }

std::vector<double> to_vector(const Eigen::Ref<const Eigen::VectorXd>& v) { return {v.data(), v.data() + v.size()}; }

/// v at w by linear interpolation in log w (w ascending, > 0), clamped at the ends.
double at_frequency(const std::vector<double>& w, const Eigen::VectorXd& v, double x) {
  if (w.empty()) return 0.0;
  const auto it = std::lower_bound(w.begin(), w.end(), x);
  if (it == w.begin()) return v[0];
  if (it == w.end()) return v[static_cast<Eigen::Index>(w.size() - 1)];
  const auto k = static_cast<Eigen::Index>(it - w.begin());
  const double w0 = w[static_cast<std::size_t>(k - 1)], w1 = w[static_cast<std::size_t>(k)];
  if (!(w0 > 0.0) || w1 == w0) return v[k];
  const double s = std::log(x / w0) / std::log(w1 / w0);
  return v[k - 1] + s * (v[k] - v[k - 1]);
}

void add_points(Curve& c, const Eigen::VectorXcd& z) {
  for (Eigen::Index k = 0; k < z.size(); ++k) {
    c.x.push_back(z[k].real());
    c.y.push_back(z[k].imag());
  }
}

}  // namespace

std::string axis_label(std::string_view name, std::string_view unit) {
  return unit.empty() ? std::string(name) : std::string(name) + " [" + std::string(unit) + "]";
}

Figure bode_figure(const std::string& title, const std::vector<double>& w, const std::vector<ChannelNames>& channels,
                   const std::vector<Eigen::VectorXd>& db, const std::vector<Eigen::VectorXd>& deg,
                   const std::vector<std::optional<LoopMargins>>& margins, double sample_time) {
  Figure fig;
  fig.title = title;
  Panel mag, phase;
  mag.x_label = phase.x_label = "w [rad/s]";
  mag.y_label = "|G| [dB]";
  phase.y_label = "phase [deg]";
  mag.log_x = phase.log_x = true;
  mag.y_lines.push_back(0.0);
  double lo = 0.0, hi = 0.0;
  for (std::size_t c = 0; c < channels.size(); ++c) {
    const std::string name = channel_label(channels[c]);
    mag.curves.push_back({name, w, to_vector(db[c]), Curve::Style::line, static_cast<int>(c)});
    phase.curves.push_back({name, w, to_vector(deg[c]), Curve::Style::line, static_cast<int>(c)});
    if (deg[c].size() > 0) {
      lo = c == 0 ? deg[c].minCoeff() : std::min(lo, deg[c].minCoeff());
      hi = c == 0 ? deg[c].maxCoeff() : std::max(hi, deg[c].maxCoeff());
    }
    if (c >= margins.size() || !margins[c]) continue;
    const LoopMargins& m = *margins[c];
    if (m.gain_margin && m.gain_margin->frequency > 0.0) {
      mag.marks.push_back({m.gain_margin->frequency, at_frequency(w, db[c], m.gain_margin->frequency),
                           "GM " + format_short(m.gain_margin->gain_margin_db, 3) + " dB (" + name + ")"});
    }
    if (m.phase_margin && m.phase_margin->frequency > 0.0) {
      phase.marks.push_back({m.phase_margin->frequency, at_frequency(w, deg[c], m.phase_margin->frequency),
                             "PM " + format_short(m.phase_margin->phase_margin_deg, 3) + " deg (" + name + ")"});
    }
  }
  // The -180 deg lines (odd multiples of 180) that the phase reaches or nearly reaches.
  for (double k = std::ceil((lo - 180.0) / 360.0 - 1e-9); -180.0 + 360.0 * k <= hi + 30.0 && k < std::ceil((lo - 180.0) / 360.0) + 8; ++k) {
    if (-180.0 + 360.0 * k >= lo - 30.0) phase.y_lines.push_back(-180.0 + 360.0 * k);
  }
  if (sample_time > 0.0) {
    mag.x_lines.push_back(std::numbers::pi / sample_time);
    phase.x_lines.push_back(std::numbers::pi / sample_time);
  }
  fig.panels = {mag, phase};
  return fig;
}

Figure nyquist_figure(const std::string& title, const std::vector<ChannelNames>& channels,
                      const std::vector<Eigen::VectorXcd>& values) {
  Figure fig;
  Panel p;
  p.x_label = "Re G";
  p.y_label = "Im G";
  p.equal_axes = true;
  p.x_lines.push_back(0.0);
  p.y_lines.push_back(0.0);
  p.marks.push_back({-1.0, 0.0, "-1"});
  std::vector<double> mags;
  double biggest = 0.0;
  for (std::size_t c = 0; c < channels.size(); ++c) {
    Curve pos{channel_label(channels[c]), {}, {}, Curve::Style::line, static_cast<int>(c)};
    Curve neg{"", {}, {}, Curve::Style::dashed, static_cast<int>(c)};
    for (Eigen::Index k = 0; k < values[c].size(); ++k) {
      const std::complex<double> g = values[c][k];
      pos.x.push_back(g.real());
      pos.y.push_back(g.imag());
      neg.x.push_back(g.real());
      neg.y.push_back(-g.imag());
      mags.push_back(std::abs(g));
      biggest = std::max(biggest, std::abs(g));
    }
    p.curves.push_back(std::move(pos));
    p.curves.push_back(std::move(neg));
  }
  fig.title = title;
  // A square window (equal axes) around the curves, the origin and -1; a curve that runs off
  // (an integrator) is cut at a few times its median size, and the title says so.
  double limit = std::numeric_limits<double>::infinity();
  if (!mags.empty()) {
    std::nth_element(mags.begin(), mags.begin() + static_cast<std::ptrdiff_t>(mags.size() / 2), mags.end());
    const double window = std::max(2.0, 4.0 * mags[mags.size() / 2]);
    if (biggest > 1.5 * window) {
      limit = window;
      fig.title += " (shown within |Re|, |Im| <= " + format_short(window, 3) + "; |G| reaches " + format_short(biggest, 3) + ")";
    }
  }
  double x_lo = -1.0, x_hi = 0.0, y_lo = 0.0, y_hi = 0.0;
  for (const Curve& c : p.curves) {
    for (std::size_t k = 0; k < c.x.size(); ++k) {
      if (!(std::abs(c.x[k]) <= limit && std::abs(c.y[k]) <= limit)) continue;
      x_lo = std::min(x_lo, c.x[k]);
      x_hi = std::max(x_hi, c.x[k]);
      y_lo = std::min(y_lo, c.y[k]);
      y_hi = std::max(y_hi, c.y[k]);
    }
  }
  const double half = 0.55 * std::max(x_hi - x_lo, y_hi - y_lo), xc = 0.5 * (x_lo + x_hi), yc = 0.5 * (y_lo + y_hi);
  if (std::isfinite(half) && half > 0.0) {
    p.x_range = std::pair{xc - half, xc + half};
    p.y_range = std::pair{yc - half, yc + half};
  }
  fig.panels = {p};
  fig.panel_height = 640;
  fig.width = 800;
  return fig;
}

Figure pzmap_figure(const std::string& title, const std::vector<ChannelNames>& channels,
                    const std::vector<TransferFunction>& tfs, double sample_time) {
  Figure fig;
  fig.title = title;
  for (std::size_t c = 0; c < channels.size(); ++c) {
    const TransferFunction& tf = tfs[c];
    Panel p;
    p.x_label = "Re " + std::string(sample_time > 0.0 ? "z" : "s") + " (" + channel_label(channels[c]) + ")";
    p.y_label = "Im " + std::string(sample_time > 0.0 ? "z" : "s");
    p.unit_circle = sample_time > 0.0;
    p.x_lines.push_back(0.0);
    p.y_lines.push_back(0.0);
    Curve poles{"poles", {}, {}, Curve::Style::crosses, 0}, zeros{"zeros", {}, {}, Curve::Style::circles, 1};
    Curve cp{"cancelled pole", {}, {}, Curve::Style::crosses, 6}, cz{"cancelling zero", {}, {}, Curve::Style::circles, 6};
    add_points(poles, tf.poles);
    add_points(zeros, tf.zeros);
    add_points(cp, tf.cancelled);
    add_points(cz, tf.cancelled);
    // A window around every point, the imaginary axis (or the unit circle) included.
    double re_lo = sample_time > 0.0 ? -1.0 : 0.0, re_hi = sample_time > 0.0 ? 1.0 : 0.0, im = sample_time > 0.0 ? 1.0 : 0.0;
    for (const Curve* k : {&poles, &zeros, &cp}) {
      for (std::size_t i = 0; i < k->x.size(); ++i) {
        re_lo = std::min(re_lo, k->x[i]);
        re_hi = std::max(re_hi, k->x[i]);
        im = std::max(im, std::abs(k->y[i]));
      }
    }
    const double span = std::max({re_hi - re_lo, 2.0 * im, 1e-300});
    const double half = std::max(im, 0.25 * span) * 1.2 + 0.05 * span;
    p.x_range = std::pair{re_lo - 0.1 * span, re_hi + 0.1 * span};
    p.y_range = std::pair{-half, half};
    if (!std::isfinite(p.x_range->first) || !std::isfinite(p.x_range->second) || !std::isfinite(half)) {
      p.x_range.reset();
      p.y_range.reset();
    }
    p.curves = {poles, zeros, cp, cz};
    fig.panels.push_back(std::move(p));
  }
  return fig;
}

Figure time_figure(const std::string& title, const std::vector<double>& t, const std::vector<ChannelNames>& channels,
                   const std::vector<Eigen::RowVectorXd>& rows, const std::vector<std::optional<StepInfo>>& infos, bool impulse) {
  Figure fig;
  fig.title = title;
  for (std::size_t c = 0; c < channels.size(); ++c) {
    const ChannelNames& ch = channels[c];
    Panel p;
    p.x_label = "t [s]";
    p.y_label = axis_label(ch.output, ch.output_unit);
    const std::string in = ch.input_unit.empty() ? ch.input : "1 " + ch.input_unit + " in " + ch.input;
    p.curves.push_back({std::string(impulse ? "impulse of " : "step of ") + in, t, to_vector(rows[c].transpose()),
                        Curve::Style::line, static_cast<int>(c)});
    if (c < infos.size() && infos[c]) {
      const StepInfo& i = *infos[c];
      p.y_lines.push_back(i.steady_state);
      if (i.settling_time) {
        p.x_lines.push_back(*i.settling_time);
        p.marks.push_back({*i.settling_time, i.steady_state, "settled (2 %) at " + format_short(*i.settling_time, 3) + " s"});
      }
      if (i.overshoot_percent > 0.0) {
        p.marks.push_back({i.peak_time, i.peak, "peak " + format_short(i.peak, 3) + " (" + format_short(i.overshoot_percent, 3) + " % overshoot)"});
      }
    }
    fig.panels.push_back(std::move(p));
  }
  fig.panel_height = channels.size() > 2 ? 260 : 320;
  return fig;
}

Figure compare_figure(const std::string& title, const LinearComparison& c, const std::vector<SignalInfo>& outputs) {
  Figure fig;
  fig.title = title;
  for (std::size_t i = 0; i < outputs.size(); ++i) {
    const auto row = static_cast<Eigen::Index>(i);
    Panel p;
    p.x_label = "t [s]";
    p.y_label = axis_label(outputs[i].name, outputs[i].unit);
    p.curves.push_back({"nonlinear plant", c.t, to_vector(c.nonlinear_y.row(row).transpose()), Curve::Style::line, 0});
    p.curves.push_back({"linear model", c.t, to_vector(c.linear_y.row(row).transpose()), Curve::Style::dashed, 1});
    fig.panels.push_back(std::move(p));
  }
  return fig;
}

Figure trajectory_figure(const std::string& title, const Trajectory& tr, const std::vector<SignalInfo>& states,
                         const std::vector<SignalInfo>& inputs) {
  Figure fig;
  fig.title = title;
  for (std::size_t i = 0; i < states.size(); ++i) {
    Panel p;
    p.x_label = "t [s]";
    p.y_label = axis_label(states[i].name, states[i].unit);
    Curve c{std::string(states[i].name), tr.t, {}, Curve::Style::line, static_cast<int>(i)};
    for (Eigen::Index k = 0; k < tr.x.cols(); ++k) c.y.push_back(tr.x(static_cast<Eigen::Index>(i), k));
    p.curves.push_back(std::move(c));
    fig.panels.push_back(std::move(p));
  }
  Panel u;
  u.x_label = "t [s]";
  u.y_label = inputs.size() == 1 ? axis_label(inputs[0].name, inputs[0].unit) : "inputs";
  for (std::size_t j = 0; j < inputs.size(); ++j) {
    Curve c{axis_label(inputs[j].name, inputs[j].unit), tr.t, {}, Curve::Style::line, static_cast<int>(states.size() + j)};
    for (Eigen::Index k = 0; k < tr.u.cols(); ++k) c.y.push_back(tr.u(static_cast<Eigen::Index>(j), k));
    u.curves.push_back(std::move(c));
  }
  fig.panels.push_back(std::move(u));
  fig.panel_height = 200;
  return fig;
}

Figure roa_figure(const std::string& title, const std::vector<Eigen::VectorXd>& x0, const std::vector<std::string>& outcome,
                  const std::vector<double>& time, const std::vector<SignalInfo>& states) {
  std::vector<std::size_t> varying;
  for (std::size_t i = 0; i < states.size(); ++i) {
    for (const auto& x : x0) {
      if (x[static_cast<Eigen::Index>(i)] != x0.front()[static_cast<Eigen::Index>(i)]) {
        varying.push_back(i);
        break;
      }
    }
  }
  if (varying.empty() && !states.empty()) varying.push_back(0);
  Figure fig;
  fig.title = title;
  Panel p;
  const std::size_t a = varying.empty() ? 0 : varying[0];
  const bool plane = varying.size() >= 2;
  p.x_label = states.empty() ? "x" : axis_label(states[a].name, states[a].unit);
  p.y_label = plane ? axis_label(states[varying[1]].name, states[varying[1]].unit) : "time of the outcome [s]";
  const std::vector<std::pair<std::string, int>> kinds{{"converged", 2}, {"escaped", 1}, {"undecided", 6}};
  for (const auto& [kind, color] : kinds) {
    Curve c{kind, {}, {}, Curve::Style::dots, color};
    for (std::size_t k = 0; k < x0.size(); ++k) {
      if (outcome[k] != kind) continue;
      c.x.push_back(x0[k][static_cast<Eigen::Index>(a)]);
      c.y.push_back(plane ? x0[k][static_cast<Eigen::Index>(varying[1])] : time[k]);
    }
    p.curves.push_back(std::move(c));
  }
  if (varying.size() > 2) fig.title += " (the first two of the varied states)";
  fig.panels = {p};
  fig.panel_height = 600;
  fig.width = 800;
  return fig;
}

}  // namespace plantkit::apps
