#include "common/control_options.hpp"

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <iostream>
#include <memory>

#include "common/cli.hpp"
#include "common/signals.hpp"
#include "plantkit/format.hpp"

namespace plantkit::apps {

namespace {

std::vector<std::string_view> split(std::string_view text, char sep) {
  std::vector<std::string_view> out;
  std::size_t start = 0;
  for (;;) {
    const std::size_t at = text.find(sep, start);
    out.push_back(text.substr(start, at == std::string_view::npos ? std::string_view::npos : at - start));
    if (at == std::string_view::npos) return out;
    start = at + 1;
  }
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

}  // namespace

Eigen::MatrixXd parse_matrix(std::string_view text, std::string_view option, Eigen::Index rows, Eigen::Index cols) {
  const std::string opt(option);
  if (trim(text).empty()) throw UsageError(opt + ": empty value; expected a " + std::to_string(rows) + "x" + std::to_string(cols) + " matrix such as \"1,0;0,1\"");
  const auto row_texts = split(text, ';');
  if (static_cast<Eigen::Index>(row_texts.size()) != rows) {
    throw UsageError(opt + ": " + std::to_string(row_texts.size()) + " rows, expected " + std::to_string(rows) +
                     " (rows are separated by ';', entries by ',')");
  }
  Eigen::MatrixXd M(rows, cols);
  for (Eigen::Index i = 0; i < rows; ++i) {
    const auto entries = split(row_texts[static_cast<std::size_t>(i)], ',');
    if (static_cast<Eigen::Index>(entries.size()) != cols) {
      throw UsageError(opt + ": row " + std::to_string(i) + " has " + std::to_string(entries.size()) + " entries, expected " +
                       std::to_string(cols));
    }
    for (Eigen::Index j = 0; j < cols; ++j) {
      M(i, j) = parse_number(entries[static_cast<std::size_t>(j)], opt + " entry (" + std::to_string(i) + "," + std::to_string(j) + ")");
    }
  }
  return M;
}

std::vector<std::complex<double>> parse_poles(std::string_view text, std::string_view option) {
  const std::string opt(option);
  if (trim(text).empty()) throw UsageError(opt + ": empty value; expected poles such as -2,-3,-1+2j,-1-2j");
  std::vector<std::complex<double>> out;
  std::size_t k = 0;
  for (std::string_view entry : split(text, ',')) {
    const std::string what = opt + " entry " + std::to_string(k++);
    entry = trim(entry);
    if (entry.empty()) throw UsageError(what + ": empty");
    if (entry.back() != 'j' && entry.back() != 'i') {
      out.emplace_back(parse_number(entry, what), 0.0);
      continue;
    }
    const std::string_view body = entry.substr(0, entry.size() - 1);
    // The sign that starts the imaginary part: the last + or - not at the start and not after an exponent's e.
    std::size_t at = std::string_view::npos;
    for (std::size_t i = body.size(); i-- > 1;) {
      if ((body[i] == '+' || body[i] == '-') && body[i - 1] != 'e' && body[i - 1] != 'E') {
        at = i;
        break;
      }
    }
    const std::string_view re = at == std::string_view::npos ? std::string_view() : body.substr(0, at);
    std::string_view im = at == std::string_view::npos ? body : body.substr(at);
    const std::string imag_text = (im == "+" || im == "-" || im.empty()) ? std::string(im) + "1" : std::string(im);
    out.emplace_back(re.empty() ? 0.0 : parse_number(re, what + " (real part)"), parse_number(imag_text, what + " (imaginary part)"));
  }
  return out;
}

std::vector<StateRange> parse_grid(std::string_view text, std::string_view option) {
  const std::string opt(option);
  if (trim(text).empty()) throw UsageError(opt + ": empty value; expected NAME=LOWER:UPPER:POINTS,...");
  std::vector<StateRange> out;
  for (std::string_view entry : split(text, ',')) {
    entry = trim(entry);
    const std::size_t eq = entry.find('=');
    const auto parts = eq == std::string_view::npos ? std::vector<std::string_view>{} : split(entry.substr(eq + 1), ':');
    if (eq == std::string_view::npos || eq == 0 || parts.size() != 3) {
      throw UsageError(opt + ": " + quote_text(entry) + " is not NAME=LOWER:UPPER:POINTS");
    }
    StateRange r;
    r.state = std::string(trim(entry.substr(0, eq)));
    r.lower = parse_number(parts[0], opt + " " + r.state + " lower");
    r.upper = parse_number(parts[1], opt + " " + r.state + " upper");
    const double n = parse_number(parts[2], opt + " " + r.state + " points");
    if (!(n >= 1 && n <= 1e6 && n == std::floor(n))) throw UsageError(opt + " " + r.state + " points: must be a whole number in [1, 1e6]");
    if (!(r.lower <= r.upper)) throw UsageError(opt + " " + r.state + ": lower must not exceed upper");
    if (n > 1 && !(r.upper > r.lower)) throw UsageError(opt + " " + r.state + ": several points need upper > lower");
    r.points = static_cast<int>(n);
    out.push_back(r);
  }
  return out;
}

void add_lqr_options(CLI::App& app, DesignArgs& a, const std::string& states, const std::string& inputs) {
  a.q_opt = app.add_option("--q", a.q, "state weight Q as its diagonal, one value per state: " + states);
  a.q_matrix_opt = app.add_option("--q-matrix", a.q_matrix, "state weight Q as a full symmetric matrix, rows separated by ';'")->excludes(a.q_opt);
  a.r_opt = app.add_option("--r", a.r, "input weight R as its diagonal, one value per input: " + inputs);
  a.r_matrix_opt = app.add_option("--r-matrix", a.r_matrix, "input weight R as a full symmetric matrix")->excludes(a.r_opt);
  a.n_opt = app.add_option("--n", a.n, "cross weight N (states x inputs), rows separated by ';' (default 0)");
}

void add_place_options(CLI::App& app, DesignArgs& a) {
  a.poles_opt = app.add_option("--poles", a.poles, "closed-loop poles, one per state, complex ones as a+bj in conjugate pairs: -2,-3,-1+2j,-1-2j");
}

void add_controller_options(CLI::App& app, DesignArgs& a, const std::string& states, const std::string& inputs) {
  a.controller_opt = app.add_option("--controller", a.controller,
                                    "the feedback u = u0 - K (x - x0) about the operating point: lqr (--q, --r), place (--poles) or k (--k)")
                         ->check(CLI::IsMember({"lqr", "place", "k"}));
  add_lqr_options(app, a, states, inputs);
  add_place_options(app, a);
  a.k_opt = app.add_option("--k", a.k, "the gain K itself (inputs x states), rows separated by ';'");
}

Weights parse_weights(const DesignArgs& a, Eigen::Index nx, Eigen::Index nu) {
  Weights w;
  const auto one = [](CLI::Option* diag, CLI::Option* full, const std::string& dtext, const std::string& ftext,
                      const char* dname, const char* fname, Eigen::Index n) -> Eigen::MatrixXd {
    const bool d = diag && diag->count() > 0, f = full && full->count() > 0;
    if (!d && !f) throw UsageError(std::string("give the weight with ") + dname + " (its diagonal) or " + fname);
    if (f) return parse_matrix(ftext, fname, n, n);
    const auto v = split(dtext, ',');
    if (static_cast<Eigen::Index>(v.size()) != n) {
      throw UsageError(std::string(dname) + ": " + std::to_string(v.size()) + " values, expected " + std::to_string(n) + " (the diagonal)");
    }
    Eigen::VectorXd diag_v(n);
    for (Eigen::Index i = 0; i < n; ++i) diag_v(i) = parse_number(v[static_cast<std::size_t>(i)], std::string(dname) + "[" + std::to_string(i) + "]");
    return diag_v.asDiagonal();
  };
  w.Q = one(a.q_opt, a.q_matrix_opt, a.q, a.q_matrix, "--q", "--q-matrix", nx);
  w.R = one(a.r_opt, a.r_matrix_opt, a.r, a.r_matrix, "--r", "--r-matrix", nu);
  w.N = a.n_opt && a.n_opt->count() > 0 ? parse_matrix(a.n, "--n", nx, nu) : Eigen::MatrixXd::Zero(nx, nu);
  return w;
}

void add_roa_options(CLI::App& app, RoaArgs& a, const std::string& states) {
  app.add_option("--grid", a.grid, "initial states: NAME=LOWER:UPPER:POINTS,... over the states " + states +
                                       " (the others at the equilibrium)")
      ->required();
  a.samples_opt = app.add_option("--samples", a.samples, "instead of the grid, this many points drawn uniformly from its box (seeded)");
  app.add_option("--seed", a.seed, "seed of --samples")->capture_default_str();
  app.add_option("--t-end", a.t_end, "simulated time per run [s]")->capture_default_str();
  app.add_option("--dt", a.dt, "interval at which the state is checked [s]")->capture_default_str();
  app.add_option("--dwell", a.dwell, "time the state must stay within the tolerance to count as converged [s]")->capture_default_str();
  app.add_option("--tolerance", a.tolerance, "converged: |x_i - x0_i| <= tolerance for every state (one value, or one per state)")
      ->capture_default_str();
  app.add_option("--bound", a.bounds, "escaped: |x_i - x0_i| > bound, NAME=VALUE (repeatable; default 10 times the half-width of each gridded state's range)");
  app.add_option("--threads", a.threads, "worker threads, 0 = one per core")->capture_default_str();
  app.add_option("--time-limit", a.time_limit, "wall-clock limit of the sweep [s], 0 = none (the runs not done are undecided)")
      ->capture_default_str();
}

RoaOptions parse_roa(const RoaArgs& a, const std::vector<std::string_view>& states, const Eigen::VectorXd& x_eq) {
  RoaOptions o;
  o.ranges = parse_grid(a.grid, "--grid");
  const auto whole = [](const std::string& text, const char* what, double hi) {
    const double v = parse_number(text, what);
    if (!(v >= 0 && v <= hi && v == std::floor(v))) throw UsageError(std::string(what) + ": must be a whole number in [0, " + format_short(hi) + "]");
    return v;
  };
  o.samples = static_cast<std::size_t>(whole(a.samples, "--samples", 1e6));
  double points = 1;
  for (const StateRange& r : o.ranges) points *= r.points;
  if (o.samples == 0 && points > 1e6) throw UsageError("--grid: " + format_short(points) + " points; at most 10^6 (one output row each)");
  o.seed = static_cast<unsigned>(whole(a.seed, "--seed", 4294967295.0));
  o.threads = static_cast<unsigned>(whole(a.threads, "--threads", 1024));
  o.time_limit = parse_number(a.time_limit, "--time-limit");
  if (!(o.time_limit >= 0)) throw UsageError("--time-limit: must be >= 0");
  o.t_end = parse_number(a.t_end, "--t-end");
  o.dt = parse_number(a.dt, "--dt");
  o.dwell = parse_number(a.dwell, "--dwell");
  if (!(o.t_end > 0)) throw UsageError("--t-end: must be > 0");
  if (!(o.dt > 0 && o.dt <= o.t_end)) throw UsageError("--dt: must be in (0, --t-end]");
  if (o.t_end / o.dt > 1e6) throw UsageError("--dt: more than 10^6 checks per run");
  if (!(o.dwell >= 0 && o.dwell < o.t_end)) throw UsageError("--dwell: must be in [0, --t-end)");
  const auto tol = split(a.tolerance, ',');
  if (tol.size() != 1 && tol.size() != states.size()) throw UsageError("--tolerance: give one value or one per state");
  for (std::size_t i = 0; i < tol.size(); ++i) {
    const double v = parse_number(tol[i], "--tolerance");
    if (!(v > 0)) throw UsageError("--tolerance: must be > 0");
    o.tolerance.push_back(v);
  }
  std::vector<double> bound(states.size(), std::numeric_limits<double>::infinity());
  for (const StateRange& r : o.ranges) {
    for (std::size_t i = 0; i < states.size(); ++i) {
      if (states[i] != r.state) continue;
      const double half = std::max(std::abs(r.lower - x_eq(static_cast<Eigen::Index>(i))), std::abs(r.upper - x_eq(static_cast<Eigen::Index>(i))));
      if (half > 0) bound[i] = 10.0 * half;
    }
  }
  for (const std::string& b : a.bounds) {
    const std::size_t eq = b.find('=');
    if (eq == std::string::npos || eq == 0) throw UsageError("--bound " + quote_text(b) + ": expected NAME=VALUE");
    const std::string name = b.substr(0, eq);
    std::size_t i = 0;
    while (i < states.size() && states[i] != name) ++i;
    if (i == states.size()) throw UsageError("--bound: no state named " + quote_text(name) + "; states: " + join(states));
    const double v = parse_number(std::string_view(b).substr(eq + 1), "--bound " + name);
    if (!(v > 0)) throw UsageError("--bound " + name + ": must be > 0");
    bound[i] = v;
  }
  o.bounds = bound;
  for (std::size_t i = 0; i < states.size(); ++i) {
    const double t = o.tolerance.size() == 1 ? o.tolerance[0] : o.tolerance[i];
    if (!(bound[i] > t)) throw UsageError("--bound " + std::string(states[i]) + ": must be above the tolerance");
  }
  return o;
}

std::function<bool(std::size_t, std::size_t)> terminal_count_progress(std::string label) {
  if (!::isatty(STDERR_FILENO)) return {};
  auto last = std::make_shared<std::chrono::steady_clock::time_point>();
  return [label = std::move(label), last](std::size_t done, std::size_t total) {
    const auto now = std::chrono::steady_clock::now();
    if (done < total && now - *last < std::chrono::milliseconds(500)) return true;
    *last = now;
    std::cerr << "\r\033[K" << label << ": " << done << " of " << total << " runs ("
              << format_short(100.0 * static_cast<double>(done) / static_cast<double>(total), 3) << " %)"
              << (done == total ? "\r\033[K" : "") << std::flush;
    return true;
  };
}

}  // namespace plantkit::apps
