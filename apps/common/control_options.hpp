#pragma once
// The options of the control-design subcommands (lqr, place, simulate --controller, roa): the
// typed text and its parsing into weights, poles, gains and grids. Every parse error is a
// UsageError (exit 2) that names the option.

#include <complex>
#include <string>
#include <string_view>
#include <vector>

#include <CLI/CLI.hpp>
#include <Eigen/Core>

#include "common/cli.hpp"
#include "plantkit/matrix_equations.hpp"
#include "plantkit/region_of_attraction.hpp"

namespace plantkit::apps {

/// "10,0;0,1" (rows separated by ';', entries by ','): a rows x cols matrix.
/// @throws UsageError naming `option` if a number is bad or the shape is not rows x cols.
Eigen::MatrixXd parse_matrix(std::string_view text, std::string_view option, Eigen::Index rows, Eigen::Index cols);

/// "-2,-3,-1+2j,-1-2j": real numbers and complex ones written a+bj, a-bj or bj (i for j also).
/// @throws UsageError naming `option` and the entry.
std::vector<std::complex<double>> parse_poles(std::string_view text, std::string_view option);

/// "theta=-1.5:1.5:61,theta_dot=-6:6:49": name=lower:upper:points per axis.
/// @throws UsageError for a bad entry (the state names are checked by region_of_attraction).
std::vector<StateRange> parse_grid(std::string_view text, std::string_view option);

/// The typed options of a controller: which design and its figures.
struct DesignArgs {
  std::string controller = "lqr";  ///< lqr, place or k (simulate and roa)
  std::string q, q_matrix, r, r_matrix, n, poles, k;
  CLI::Option *q_opt = nullptr, *q_matrix_opt = nullptr, *r_opt = nullptr, *r_matrix_opt = nullptr,
              *n_opt = nullptr, *poles_opt = nullptr, *k_opt = nullptr, *controller_opt = nullptr;
};

/// --q/--q-matrix, --r/--r-matrix, --n on `app`.
void add_lqr_options(CLI::App& app, DesignArgs& args, const std::string& states, const std::string& inputs);
/// --poles on `app`.
void add_place_options(CLI::App& app, DesignArgs& args);
/// --controller lqr|place|k with the options of each and --k.
void add_controller_options(CLI::App& app, DesignArgs& args, const std::string& states, const std::string& inputs);

/// Q (nx x nx), R (nu x nu) and N (nx x nu, zero if not given) from the typed options.
struct Weights {
  Eigen::MatrixXd Q, R, N;
};
/// @throws UsageError if neither or both of --q and --q-matrix are given (likewise R) or a
///         value is bad.
Weights parse_weights(const DesignArgs& args, Eigen::Index nx, Eigen::Index nu);

/// Runs a design call: a ControlError about the arguments (a weight that is not symmetric or
/// definite, poles that cannot be asked for) becomes a UsageError (exit 2); one about the
/// problem (no stabilising solution) stays a numerical failure (exit 1).
template <class F>
auto design(F&& f) {
  try {
    return f();
  } catch (const ControlError& e) {
    if (e.bad_input()) throw UsageError(e.what());
    throw;
  }
}

/// The roa figures as typed.
struct RoaArgs {
  std::string grid, samples = "0", seed = "1", t_end = "10", dt = "0.01", dwell = "1", tolerance = "1e-3", threads = "0",
              time_limit = "0", format = "csv";
  std::vector<std::string> bounds;
  CLI::Option *samples_opt = nullptr;
};
void add_roa_options(CLI::App& app, RoaArgs& args, const std::string& states);
/// The RoaOptions for a plant with these state names (bounds: by name; not given: 10 times the
/// half-width of the state's range for the gridded states, none for the others).
RoaOptions parse_roa(const RoaArgs& args, const std::vector<std::string_view>& states, const Eigen::VectorXd& x_eq);

/// "\r<label>: 120 of 2989 runs (4 %)" on stderr at most twice a second, only when it is a terminal.
std::function<bool(std::size_t, std::size_t)> terminal_count_progress(std::string label);

}  // namespace plantkit::apps
