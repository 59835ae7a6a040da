#include "common/model_setup.hpp"

#include <algorithm>
#include <cmath>

#include "plantkit/frequency.hpp"

namespace plantkit::apps {

double positive_value(const std::string& text, const std::string& option) {
  const double v = parse_number(text, option);
  if (!(v > 0.0)) throw UsageError(option + " must be > 0, not " + text);
  return v;
}

int point_count(const std::string& text, const std::string& option) {
  const double p = parse_number(text, option);
  if (!(p >= 2.0 && p <= 1e6) || p != std::floor(p)) throw UsageError(option + " must be a whole number from 2 to 1000000, not " + text);
  return static_cast<int>(p);
}

void add_frequency_grid_options(CLI::App& cmd, FrequencyGridArgs& a) {
  a.w_opt = cmd.add_option("--w", a.w, "the frequencies [rad/s], comma-separated, ascending, >= 0");
  a.w_min_opt = cmd.add_option("--w-min", a.w_min, "lowest frequency [rad/s] of a log-spaced grid (with --w-max)")->excludes(a.w_opt);
  a.w_max_opt = cmd.add_option("--w-max", a.w_max, "highest frequency [rad/s] of a log-spaced grid (with --w-min)")->excludes(a.w_opt);
  a.w_min_opt->needs(a.w_max_opt);
  a.w_max_opt->needs(a.w_min_opt);
  cmd.add_option("--points", a.points, "frequencies of the grid, >= 2 (the automatic grid adds points at resonances)")->capture_default_str();
}

void check_frequency_grid(const FrequencyGridArgs& a) {
  point_count(a.points, "--points");
  if (a.w_opt->count() > 0) {
    const Eigen::VectorXd w = parse_vector(a.w, "--w", -1, {});
    if (w.size() == 0) throw UsageError("--w needs at least one frequency");
    for (Eigen::Index k = 0; k < w.size(); ++k) {
      if (!(w[k] >= 0.0)) throw UsageError("--w: the frequency " + format_double(w[k]) + " is negative");
      if (k > 0 && !(w[k] > w[k - 1])) throw UsageError("--w: the frequencies must be ascending, and " + format_double(w[k]) + " follows " + format_double(w[k - 1]));
    }
  }
  if (a.w_min_opt->count() > 0) {
    const double lo = positive_value(a.w_min, "--w-min"), hi = positive_value(a.w_max, "--w-max");
    if (!(hi > lo)) throw UsageError("--w-max (" + a.w_max + ") must exceed --w-min (" + a.w_min + ")");
  }
}

std::vector<double> frequency_grid(const StateSpace& sys, const FrequencyGridArgs& a) {
  const int points = point_count(a.points, "--points");
  if (a.w_opt->count() > 0) {
    const Eigen::VectorXd w = parse_vector(a.w, "--w", -1, {});
    return {w.data(), w.data() + w.size()};
  }
  if (a.w_min_opt->count() > 0) {
    const double lo = positive_value(a.w_min, "--w-min"), hi = positive_value(a.w_max, "--w-max");
    std::vector<double> w(static_cast<std::size_t>(points));
    const double ratio = std::log(hi / lo);
    for (int k = 0; k < points; ++k) w[static_cast<std::size_t>(k)] = lo * std::exp(ratio * k / (points - 1));
    w.back() = hi;
    return w;
  }
  return plantkit::frequency_grid(sys, points);
}


}  // namespace plantkit::apps
