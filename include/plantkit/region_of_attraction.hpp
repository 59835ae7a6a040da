#pragma once
/// @file
/// How far from an equilibrium a controller still works on the nonlinear plant: the closed loop
/// is simulated from every point of a grid (or of a seeded random sample) over named state
/// ranges, and each run is classified as converged, escaped or undecided. The runs go to the
/// ensemble pool (ensemble.hpp), one Simulator per thread; the result does not depend on the
/// number of threads.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <exception>
#include <functional>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "plantkit/ensemble.hpp"
#include "plantkit/plant.hpp"
#include "plantkit/simulate.hpp"

namespace plantkit {

/// One axis of the set of initial states: state `state` from `lower` to `upper`, `points` values
/// (both ends included; points = 1 takes `lower`).
struct StateRange {
  std::string state;  ///< the state's name (P::states[i].name)
  double lower = 0.0, upper = 0.0;
  int points = 1;
};

/// What happened to one run.
enum class Outcome {
  converged,  ///< within `tolerance` of the equilibrium for the last `dwell` seconds up to t_end
  escaped,    ///< left the bounds (or the simulation blew up)
  undecided,  ///< neither by t_end (or the run hit a work limit)
};

/// "converged", "escaped", "undecided".
inline std::string_view to_string(Outcome o) {
  switch (o) {
    case Outcome::converged: return "converged";
    case Outcome::escaped: return "escaped";
    case Outcome::undecided: return "undecided";
  }
  return "undecided";
}

/// The options of region_of_attraction().
struct RoaOptions {
  std::vector<StateRange> ranges;  ///< the axes; states not named start at the equilibrium
  /// 0: the full grid of the ranges' points. N > 0: N points drawn uniformly from the box of the
  /// ranges with `seed` (the ranges' point counts are then ignored).
  std::size_t samples = 0;
  unsigned seed = 1;
  double t_end = 10.0;  ///< simulated time per run [s], > 0
  double dt = 0.01;     ///< interval at which the state is checked [s], > 0
  double dwell = 1.0;   ///< time the state must stay within tolerance to count as converged [s]
  /// Converged: |x_i - xeq_i| <= tolerance_i for every state (one value: every state; empty: 1e-3).
  std::vector<double> tolerance;
  /// Escaped: |x_i - xeq_i| > bound_i for some state (one value per state, infinite = none;
  /// empty: none, only a blow-up escapes). The run stops there (an event; not with dopri5).
  std::vector<double> bounds;
  unsigned threads = 0;  ///< 0: std::thread::hardware_concurrency()
  /// Wall-clock seconds for the whole sweep, 0 = none: when spent, the runs not started are
  /// undecided and `cancelled` is set (each run also gets it as its own time limit).
  double time_limit = 0.0;
  /// Per run (its progress callback is not used). A run that spends a limit is undecided; the
  /// default step limit of a run is 10^5 here (an escaping closed loop can become violent).
  SimulationOptions simulation = [] {
    SimulationOptions o;
    o.max_total_steps = 100'000;
    return o;
  }();
  /// Called now and then with (runs done, runs in all) from a worker thread, serialised; false cancels
  /// the sweep (the runs not started are undecided).
  std::function<bool(std::size_t, std::size_t)> progress;
};

/// One initial state and what became of it.
template <int NX>
struct RoaPoint {
  Eigen::Matrix<double, NX, 1> x0;
  Outcome outcome = Outcome::undecided;
  /// converged: the time from which the state stayed within tolerance; escaped: the first time
  /// beyond the bounds; undecided: the time reached.
  double time = 0.0;
};

/// The classification of every point (in the order of the grid: the first range varies slowest)
/// and the counts.
template <int NX>
struct RegionOfAttraction {
  std::vector<RoaPoint<NX>> points;
  std::size_t converged = 0, escaped = 0, undecided = 0;
  bool cancelled = false;
  /// converged / points: the estimated fraction of the box from which the controller recovers.
  double fraction() const { return points.empty() ? 0.0 : static_cast<double>(converged) / static_cast<double>(points.size()); }
};

namespace detail {

/// The initial states of the sweep, in order. @throws std::invalid_argument for an unknown state,
/// a range that is not finite or not ordered, points < 1 or a grid above 10^8 points.
template <Plant P>
std::vector<typename P::State> roa_initial_states(const typename P::State& x_eq, const RoaOptions& opt) {
  std::vector<int> index;
  for (const StateRange& r : opt.ranges) {
    int i = -1;
    for (int k = 0; k < P::nx; ++k)
      if (P::states[static_cast<std::size_t>(k)].name == r.state) i = k;
    if (i < 0) throw std::invalid_argument("region_of_attraction: no state named '" + r.state + "'");
    if (std::find(index.begin(), index.end(), i) != index.end()) {
      throw std::invalid_argument("region_of_attraction: state '" + r.state + "' has two ranges");
    }
    if (!std::isfinite(r.lower) || !std::isfinite(r.upper) || !(r.lower <= r.upper)) {
      throw std::invalid_argument("region_of_attraction: the range of '" + r.state + "' must be finite with lower <= upper");
    }
    if (r.points < 1) throw std::invalid_argument("region_of_attraction: the range of '" + r.state + "' needs at least 1 point");
    if (r.points > 1 && !(r.upper > r.lower)) {
      throw std::invalid_argument("region_of_attraction: the range of '" + r.state + "' has several points but no width");
    }
    index.push_back(i);
  }
  if (opt.ranges.empty()) throw std::invalid_argument("region_of_attraction: no state ranges");
  std::vector<typename P::State> out;
  if (opt.samples > 0) {
    if (opt.samples > 100'000'000) throw std::invalid_argument("region_of_attraction: more than 10^8 samples");
    std::mt19937_64 gen(opt.seed);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    out.reserve(opt.samples);
    for (std::size_t k = 0; k < opt.samples; ++k) {
      typename P::State x = x_eq;
      for (std::size_t a = 0; a < index.size(); ++a) {
        const StateRange& r = opt.ranges[a];
        x(index[a]) = r.lower + (r.upper - r.lower) * u(gen);
      }
      out.push_back(x);
    }
    return out;
  }
  double total = 1.0;
  for (const StateRange& r : opt.ranges) total *= r.points;
  if (total > 1e8) throw std::invalid_argument("region_of_attraction: the grid has more than 10^8 points");
  out.reserve(static_cast<std::size_t>(total));
  std::vector<int> at(index.size(), 0);
  for (std::size_t k = 0; k < static_cast<std::size_t>(total); ++k) {
    typename P::State x = x_eq;
    for (std::size_t a = 0; a < index.size(); ++a) {
      const StateRange& r = opt.ranges[a];
      x(index[a]) = r.points == 1 ? r.lower : r.lower + (r.upper - r.lower) * at[a] / (r.points - 1);
    }
    out.push_back(x);
    for (std::size_t a = index.size(); a-- > 0;) {  // the last range varies fastest
      if (++at[a] < opt.ranges[a].points) break;
      at[a] = 0;
    }
  }
  return out;
}

inline std::vector<double> per_state(const std::vector<double>& v, int nx, double fallback, const char* what) {
  if (v.empty()) return std::vector<double>(static_cast<std::size_t>(nx), fallback);
  if (v.size() == 1) return std::vector<double>(static_cast<std::size_t>(nx), v[0]);
  if (v.size() != static_cast<std::size_t>(nx)) {
    throw std::invalid_argument(std::string("region_of_attraction: ") + what + " needs one value or one per state");
  }
  return v;
}

}  // namespace detail

/// Simulates the closed loop x' = f(x, controller(t, x)) from every initial state of `opt` and
/// classifies each run. The result is the same for any number of threads.
/// @throws std::invalid_argument for bad options (names the option); whatever the controller or
///         the plant throws (the first such exception, after every thread has stopped).
template <DoublePlant P, class Controller>
RegionOfAttraction<P::nx> region_of_attraction(const P& plant, const typename P::State& x_eq, const Controller& controller,
                                               const RoaOptions& opt) {
  if (!x_eq.allFinite()) throw std::invalid_argument("region_of_attraction: the equilibrium is not finite");
  if (!(opt.t_end > 0.0) || !std::isfinite(opt.t_end)) throw std::invalid_argument("region_of_attraction: t_end must be > 0");
  if (!(opt.dt > 0.0) || !(opt.dt <= opt.t_end)) throw std::invalid_argument("region_of_attraction: dt must be in (0, t_end]");
  if (!(opt.dwell >= 0.0) || !(opt.dwell < opt.t_end)) throw std::invalid_argument("region_of_attraction: dwell must be in [0, t_end)");
  if (opt.t_end / opt.dt > 1e7) throw std::invalid_argument("region_of_attraction: more than 10^7 checks per run (dt too small)");
  const std::vector<double> tol = detail::per_state(opt.tolerance, P::nx, 1e-3, "tolerance");
  const std::vector<double> bound = detail::per_state(opt.bounds, P::nx, std::numeric_limits<double>::infinity(), "bounds");
  for (int i = 0; i < P::nx; ++i) {
    if (!(tol[static_cast<std::size_t>(i)] > 0.0) || !std::isfinite(tol[static_cast<std::size_t>(i)])) {
      throw std::invalid_argument("region_of_attraction: the tolerance must be finite and > 0");
    }
    if (!(bound[static_cast<std::size_t>(i)] > tol[static_cast<std::size_t>(i)])) {
      throw std::invalid_argument("region_of_attraction: every bound must be above its tolerance");
    }
  }
  const std::vector<typename P::State> starts = detail::roa_initial_states<P>(x_eq, opt);
  const std::vector<double> times = output_times(0.0, opt.t_end, opt.dt);

  RegionOfAttraction<P::nx> result;
  result.points.resize(starts.size());
  SimulationOptions sim = opt.simulation;
  sim.progress = nullptr;
  if (!(opt.time_limit >= 0.0)) throw std::invalid_argument("region_of_attraction: time_limit must be >= 0");
  if (opt.time_limit > 0.0 && (sim.time_limit == 0.0 || sim.time_limit > opt.time_limit)) sim.time_limit = opt.time_limit;

  // Which of x_eq's neighbourhoods a state is in.
  const auto inside = [&](const auto& x, const std::vector<double>& lim) {
    for (int i = 0; i < P::nx; ++i)
      if (!(std::abs(x(i) - x_eq(i)) <= lim[static_cast<std::size_t>(i)])) return false;
    return true;
  };
  const auto classify = [&](const Trajectory& tr, bool complete, RoaPoint<P::nx>& pt) {
    const std::size_t n = tr.t.size();
    for (std::size_t k = 0; k < n; ++k) {
      if (!inside(tr.x.col(static_cast<Eigen::Index>(k)), bound)) {
        pt.outcome = Outcome::escaped;
        pt.time = tr.t[k];
        return;
      }
    }
    pt.time = n ? tr.t[n - 1] : 0.0;
    if (!complete) return;
    std::size_t k = n;
    while (k > 0 && inside(tr.x.col(static_cast<Eigen::Index>(k - 1)), tol)) --k;
    if (k < n && tr.t[n - 1] - tr.t[k] >= opt.dwell) {
      pt.outcome = Outcome::converged;
      pt.time = tr.t[k];
    }
  };

  // A run stops as soon as it leaves the bounds (an event), so that an escaping run costs no
  // more than the time it takes to escape.
  std::vector<Event<P>> events;
  const bool bounded = std::any_of(bound.begin(), bound.end(), [](double b) { return std::isfinite(b); });
  if (bounded && sim.method != Method::dopri5) {
    events.push_back({[&bound, &x_eq](double, const typename P::State& x) {
                        double margin = std::numeric_limits<double>::max();
                        for (int i = 0; i < P::nx; ++i) {
                          const double b = bound[static_cast<std::size_t>(i)];
                          if (std::isfinite(b)) margin = std::min(margin, b - std::abs(x(i) - x_eq(i)));
                        }
                        return margin;
                      },
                      Direction::falling, EventAction::stop, "escape"});
  }

  // The runs go to the ensemble pool; a failed simulation is classified from what it computed
  // (a blow-up escapes), a run not started (the sweep was cancelled) is undecided.
  const auto case_of = [&](std::size_t k) { return EnsembleCase<P, Controller>{plant, starts[k], controller, events}; };
  const auto reduce = detail::Overloaded{
      [&](std::size_t, const Trajectory& tr) {
        RoaPoint<P::nx> pt;
        if (tr.stopped_by_event) {
          pt.outcome = Outcome::escaped;
          pt.time = tr.events.back().t;
        } else {
          classify(tr, true, pt);
        }
        return pt;
      },
      [&](std::size_t, const SimulationError& e) {
        RoaPoint<P::nx> pt;
        classify(e.trajectory(), false, pt);
        if (pt.outcome != Outcome::escaped && e.flag() == "STATE_NOT_FINITE") {
          pt.outcome = Outcome::escaped;
          pt.time = e.time();
        }
        return pt;
      }};
  EnsembleOptions ens;
  ens.threads = opt.threads;
  ens.time_limit = opt.time_limit;
  ens.progress = opt.progress;
  EnsembleResult<RoaPoint<P::nx>> runs = simulate_ensemble(starts.size(), case_of, times, reduce, sim, ens);
  const std::size_t total = starts.size();
  for (std::size_t k = 0; k < total; ++k) {
    EnsembleRun<RoaPoint<P::nx>>& run = runs.runs[k];
    if (run.exception) std::rethrow_exception(run.exception);  // the controller's or the plant's own
    if (run.value) result.points[k] = *run.value;
  }
  result.cancelled = runs.cancelled;
  for (std::size_t k = 0; k < total; ++k) {
    RoaPoint<P::nx>& pt = result.points[k];
    pt.x0 = starts[k];
    (pt.outcome == Outcome::converged ? result.converged : pt.outcome == Outcome::escaped ? result.escaped : result.undecided)++;
  }
  return result;
}

}  // namespace plantkit
