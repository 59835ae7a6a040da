#pragma once
/// @file
/// Many independent simulations at once: ensembles over parameter sets, initial states or inputs,
/// run on a pool of threads with one Simulator per thread (its CVODE memory re-initialised between
/// runs, never shared). Every result is in the order of the cases and the same, bit for bit, for
/// any number of threads; a run that fails is reported in its slot and never stops the others;
/// long ensembles report progress and can be cancelled. For large ensembles the caller reduces
/// each run to what it needs (a final state, a classification), or folds the runs in order
/// (fold_ensemble), so that memory stays bounded.

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstddef>
#include <exception>
#include <functional>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <type_traits>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "plantkit/plant.hpp"
#include "plantkit/simulate.hpp"
#include "plantkit/simulation.hpp"

namespace plantkit {

/// One run of an ensemble: the plant (with the run's parameters), its initial state, its input
/// (an open-loop signal or a controller, called as input(t, x)) and the events to record or stop at.
template <Plant P, class InputFn>
struct EnsembleCase {
  P plant;
  typename P::State x0;
  InputFn input;
  std::vector<Event<P>> events = {};
  /// This run's output times (from its first, the start time); empty: the ensemble's `times`.
  std::vector<double> times = {};
};

/// How an ensemble runs.
struct EnsembleOptions {
  unsigned threads = 0;  ///< worker threads; 0: std::thread::hardware_concurrency()
  /// Wall-clock seconds for the whole ensemble, 0 = none. When spent, the runs under way are
  /// cancelled (their slots fail with CANCELLED) and the runs not started are not run.
  double time_limit = 0.0;
  /// Called about every 1 % of the runs and after the last, with (runs finished, runs in all),
  /// from a worker thread, one call at a time, with increasing counts. Returning false cancels
  /// the ensemble as above.
  std::function<bool(std::size_t, std::size_t)> progress;
  /// If set, the ensemble is cancelled as soon as it reads true (it is read between runs and
  /// every 4096 evaluations of f within a run): set it from any thread.
  const std::atomic<bool>* cancel = nullptr;
};

/// What became of one run.
enum class RunStatus {
  done,     ///< the simulation reached its last time; `value` holds its result
  failed,   ///< it threw: `error` (a SimulationError) or `exception` (anything else) says why
  not_run,  ///< the ensemble was cancelled before it started
};

/// One slot of an ensemble, in the order of the cases.
template <class R>
struct EnsembleRun {
  RunStatus status = RunStatus::not_run;
  /// The run's result: for a run that is done; for a failed one too if the reduction takes the
  /// SimulationError (see simulate_ensemble).
  std::optional<R> value;
  /// A failed simulation: the flag, the time reached and the message. Its partial trajectory is
  /// kept when the ensemble keeps trajectories (no reduction), and left empty otherwise.
  std::optional<SimulationError> error;
  std::exception_ptr exception;  ///< any other exception the run threw (a bad x0, the controller's own)
  std::string message;           ///< what() of the failure, empty for a run that is done
};

/// Every run of an ensemble, in the order of the cases, and the counts.
template <class R>
struct EnsembleResult {
  std::vector<EnsembleRun<R>> runs;
  std::size_t done = 0, failed = 0, not_run = 0;
  bool cancelled = false;  ///< by progress, `cancel` or the time limit
};

/// The counts of a folded ensemble (fold_ensemble).
struct EnsembleSummary {
  std::size_t done = 0, failed = 0, not_run = 0;
  bool cancelled = false;
  /// The most runs held at once between their end and their turn in the fold: never more than
  /// the window (so memory does not grow with the number of runs).
  std::size_t peak_pending = 0;
};

namespace detail {

/// The reduction that keeps the whole trajectory (moved into the slot, not copied).
struct KeepTrajectory {
  Trajectory operator()(std::size_t, const Trajectory& tr) const { return tr; }
};

template <class CaseFn>
using ensemble_case_t = std::decay_t<std::invoke_result_t<const CaseFn&, std::size_t>>;

template <class C>
struct ensemble_case_traits;
template <class P, class InputFn>
struct ensemble_case_traits<EnsembleCase<P, InputFn>> {
  using plant = P;
  using input = InputFn;
};

/// The pool behind simulate_ensemble and fold_ensemble. Workers take the runs in order from a
/// shared counter, each with its own Simulator; `store(k, run)` receives run k's slot (called
/// from the worker, concurrently for different k) and may block until k may be stored.
template <class CaseFn, class Reduce, class Store>
void run_ensemble_pool(std::size_t n, const CaseFn& case_of, const std::vector<double>& times, const Reduce& reduce,
                       const SimulationOptions& simulation, const EnsembleOptions& opt, bool keep_partial,
                       std::atomic<bool>& stop, const Store& store) {
  using Case = ensemble_case_t<CaseFn>;
  using P = typename ensemble_case_traits<Case>::plant;
  using R = std::decay_t<std::invoke_result_t<const Reduce&, std::size_t, const Trajectory&>>;
  if (!(opt.time_limit >= 0.0)) throw std::invalid_argument("simulate_ensemble: time_limit must be >= 0");
  // The shared times are refused once here rather than in every slot (a case's own times are
  // checked by its run, and a bad one fails that slot only).
  for (std::size_t k = 0; k < times.size(); ++k) {
    if (!std::isfinite(times[k]) || (k > 0 && !(times[k] > times[k - 1]))) {
      throw std::invalid_argument("simulate_ensemble: times[" + std::to_string(k) +
                                  "] must be finite and after the one before");
    }
  }
  const auto started = std::chrono::steady_clock::now();
  const auto should_stop = [&] {
    if (stop.load(std::memory_order_relaxed)) return true;
    if ((opt.cancel && opt.cancel->load(std::memory_order_relaxed)) ||
        (opt.time_limit > 0.0 &&
         std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count() > opt.time_limit)) {
      stop = true;
    }
    return stop.load(std::memory_order_relaxed);
  };
  // Each run is cancelled from within too: its progress callback reads the same flags.
  SimulationOptions sim = simulation;
  sim.progress = [&](const SimulationProgress&) { return !should_stop(); };
  std::atomic<std::size_t> next{0}, finished{0};
  std::mutex progress_mutex;
  std::size_t reported = 0;  // the count of the last progress call, under progress_mutex
  const std::size_t report_every = std::max<std::size_t>(1, n / 100);
  std::exception_ptr pool_error;  // a failure of the pool itself (out of memory), not of a run
  const auto work = [&] {
    try {
      std::optional<Simulator<P>> simulator;
      for (;;) {
        const std::size_t k = next.fetch_add(1);
        if (k >= n) return;
        EnsembleRun<R> run;
        if (!should_stop()) {
          try {
            Case c = case_of(k);
            if (simulator) {
              simulator->reset_plant(std::move(c.plant));
            } else {
              simulator.emplace(std::move(c.plant), sim);
            }
            Trajectory tr = simulator->run(c.x0, c.input, c.times.empty() ? times : c.times, c.events);
            if constexpr (std::is_same_v<Reduce, KeepTrajectory>) {
              run.value.emplace(std::move(tr));
            } else {
              run.value.emplace(reduce(k, tr));
            }
            run.status = RunStatus::done;
          } catch (const SimulationError& e) {
            run.status = RunStatus::failed;
            run.message = e.what();
            if constexpr (std::is_invocable_v<const Reduce&, std::size_t, const SimulationError&>) {
              run.value.emplace(reduce(k, e));
            }
            run.error.emplace(keep_partial ? e : SimulationError(e.what(), e.flag(), e.time(), Trajectory{}));
          } catch (const std::exception& e) {
            run.status = RunStatus::failed;
            run.message = e.what();
            run.exception = std::current_exception();
          } catch (...) {
            run.status = RunStatus::failed;
            run.message = "an exception that is not a std::exception";
            run.exception = std::current_exception();
          }
        }
        store(k, std::move(run));
        const std::size_t d = finished.fetch_add(1) + 1;
        if (opt.progress && (d % report_every == 0 || d == n)) {
          const std::lock_guard<std::mutex> lock(progress_mutex);
          const std::size_t now = finished.load();  // read under the lock: the calls' counts increase
          if (!stop.load() && now > reported) {
            reported = now;
            if (!opt.progress(now, n)) stop = true;
          }
        }
      }
    } catch (...) {
      const std::lock_guard<std::mutex> lock(progress_mutex);
      if (!pool_error) pool_error = std::current_exception();
      stop = true;
    }
  };
  unsigned threads = opt.threads ? opt.threads : std::max(1u, std::thread::hardware_concurrency());
  threads = static_cast<unsigned>(std::min<std::size_t>(threads, std::max<std::size_t>(1, n)));
  std::vector<std::thread> pool;
  for (unsigned i = 1; i < threads; ++i) pool.emplace_back(work);
  work();
  for (auto& t : pool) t.join();
  if (pool_error) std::rethrow_exception(pool_error);
}

/// A callable with the call operators of all of fs (a reduction for runs done and failed).
template <class... F>
struct Overloaded : F... {
  using F::operator()...;
};
template <class... F>
Overloaded(F...) -> Overloaded<F...>;

template <class R>
void count_run(const EnsembleRun<R>& run, std::size_t& done, std::size_t& failed, std::size_t& not_run) {
  (run.status == RunStatus::done ? done : run.status == RunStatus::failed ? failed : not_run)++;
}

}  // namespace detail

/// Runs case_of(0), ..., case_of(n - 1) (each an EnsembleCase: plant, x0, input) from times[0]
/// through every time of `times`, and reduces each trajectory to reduce(k, trajectory). If
/// `reduce` can also be called as reduce(k, const SimulationError&), a failed simulation's slot
/// gets that value too (a classification of the partial trajectory, say).
///
/// case_of and reduce are called from the worker threads, concurrently: they must be safe to call
/// so (a pure function of k is). Each run's result depends on its case alone, so the slots are the
/// same, bit for bit, for any number of threads and equal those of a serial loop of simulate().
/// The runs' own progress callbacks are taken over (to cancel them); `simulation` is otherwise
/// the options of every run.
/// @throws std::invalid_argument for bad options or times (empty, not finite, not increasing);
///         a run's own failures are in its slot.
template <class CaseFn, class Reduce>
auto simulate_ensemble(std::size_t n, const CaseFn& case_of, const std::vector<double>& times, const Reduce& reduce,
                       const SimulationOptions& simulation = {}, const EnsembleOptions& options = {}) {
  using R = std::decay_t<std::invoke_result_t<const Reduce&, std::size_t, const Trajectory&>>;
  EnsembleResult<R> result;
  result.runs.resize(n);
  std::atomic<bool> stop{false};
  detail::run_ensemble_pool(n, case_of, times, reduce, simulation, options, std::is_same_v<R, Trajectory>, stop,
                            [&](std::size_t k, EnsembleRun<R>&& run) { result.runs[k] = std::move(run); });
  for (const auto& run : result.runs) detail::count_run(run, result.done, result.failed, result.not_run);
  result.cancelled = stop.load();
  return result;
}

/// The same, keeping every trajectory.
template <class CaseFn>
EnsembleResult<Trajectory> simulate_ensemble(std::size_t n, const CaseFn& case_of, const std::vector<double>& times,
                                             const SimulationOptions& simulation = {},
                                             const EnsembleOptions& options = {}) {
  return simulate_ensemble(n, case_of, times, detail::KeepTrajectory{}, simulation, options);
}

/// The common ensembles: the cross of nothing, one list zipped with another. `plants` and `x0`
/// each hold one entry (shared by every run) or n (one per run); the input is shared.
/// @throws std::invalid_argument if a list is empty or the lengths are neither 1 nor the same n.
template <DoublePlant P, class InputFn, class Reduce>
  requires ContinuousPlant<P>
auto simulate_ensemble(const std::vector<P>& plants, const std::vector<typename P::State>& x0, const InputFn& input,
                       const std::vector<double>& times, const Reduce& reduce, const SimulationOptions& simulation = {},
                       const EnsembleOptions& options = {}) {
  if (plants.empty() || x0.empty()) throw std::invalid_argument("simulate_ensemble: no plants or no initial states");
  const std::size_t n = std::max(plants.size(), x0.size());
  if ((plants.size() != 1 && plants.size() != n) || (x0.size() != 1 && x0.size() != n)) {
    throw std::invalid_argument("simulate_ensemble: " + std::to_string(plants.size()) + " plants and " +
                                std::to_string(x0.size()) + " initial states: each must be 1 or the same number");
  }
  const auto case_of = [&](std::size_t k) {
    return EnsembleCase<P, InputFn>{plants[plants.size() == 1 ? 0 : k], x0[x0.size() == 1 ? 0 : k], input};
  };
  return simulate_ensemble(n, case_of, times, reduce, simulation, options);
}

/// As above, keeping every trajectory.
template <DoublePlant P, class InputFn>
  requires ContinuousPlant<P>
EnsembleResult<Trajectory> simulate_ensemble(const std::vector<P>& plants, const std::vector<typename P::State>& x0,
                                             const InputFn& input, const std::vector<double>& times,
                                             const SimulationOptions& simulation = {},
                                             const EnsembleOptions& options = {}) {
  return simulate_ensemble(plants, x0, input, times, detail::KeepTrajectory{}, simulation, options);
}

/// A reduction: the state at the last time reached.
struct FinalState {
  Eigen::VectorXd operator()(std::size_t, const Trajectory& tr) const {
    return tr.x.cols() ? Eigen::VectorXd(tr.x.col(tr.x.cols() - 1)) : Eigen::VectorXd();
  }
};

/// Runs the ensemble as simulate_ensemble does and hands every slot, in the order of the cases, to
/// fold(k, EnsembleRun&&), one call at a time (fold need not be thread-safe), while at most
/// `window` finished runs wait for their turn: memory stays bounded whatever n. The folds see the
/// same slots in the same order for any number of threads, so an accumulation (a sum, a mean and
/// variance) is the same bit for bit. window = 0 takes 8 per thread.
template <class CaseFn, class Reduce, class Fold>
EnsembleSummary fold_ensemble(std::size_t n, const CaseFn& case_of, const std::vector<double>& times,
                              const Reduce& reduce, Fold&& fold, const SimulationOptions& simulation = {},
                              const EnsembleOptions& options = {}, std::size_t window = 0) {
  using R = std::decay_t<std::invoke_result_t<const Reduce&, std::size_t, const Trajectory&>>;
  const unsigned threads = options.threads ? options.threads : std::max(1u, std::thread::hardware_concurrency());
  if (window == 0) window = 8 * static_cast<std::size_t>(threads);
  EnsembleSummary summary;
  std::vector<std::optional<EnsembleRun<R>>> ring(window);
  std::size_t folded = 0, pending = 0;
  std::mutex mutex;
  std::condition_variable turn;
  std::exception_ptr fold_error;
  std::atomic<bool> stop{false};
  const auto store = [&](std::size_t k, EnsembleRun<R>&& run) {
    std::unique_lock<std::mutex> lock(mutex);
    // Run k waits until it fits in the window. The run at `folded` never waits, so this ends.
    turn.wait(lock, [&] { return k < folded + window; });
    ring[k % window].emplace(std::move(run));
    summary.peak_pending = std::max(summary.peak_pending, ++pending);
    bool advanced = false;
    while (folded < n && ring[folded % window]) {
      EnsembleRun<R> next = std::move(*ring[folded % window]);
      ring[folded % window].reset();
      --pending;
      detail::count_run(next, summary.done, summary.failed, summary.not_run);
      if (!fold_error) {
        try {
          fold(folded, std::move(next));
        } catch (...) {
          fold_error = std::current_exception();
          stop = true;
        }
      }
      ++folded;
      advanced = true;
    }
    if (advanced) turn.notify_all();
  };
  detail::run_ensemble_pool(n, case_of, times, reduce, simulation, options, false, stop, store);
  if (fold_error) std::rethrow_exception(fold_error);
  summary.cancelled = stop.load();
  return summary;
}

}  // namespace plantkit
