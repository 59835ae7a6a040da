#pragma once
// Option parsing and the error discipline shared by the programs:
// usage errors exit 2, numerical failures exit 1, nothing reaches stdout on either.

#include <functional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include <CLI/CLI.hpp>
#include <Eigen/Core>

#include "plantkit/simulation.hpp"
#include "plantkit/parameters.hpp"
#include "plantkit/plant.hpp"

namespace plantkit::apps {

/// A bad command line: reported on one line, exit 2.
struct UsageError : std::invalid_argument {
  using std::invalid_argument::invalid_argument;
};

/// `text` in single quotes for messages, control and non-ASCII bytes written \xNN: one line.
std::string quote_text(std::string_view text);

/// Parses a number written the way users write decimals, all of `text` (spaces around it allowed):
/// [+|-] digits [. digits] [(e|E) [+|-] digits], or [+|-] . digits [...]: "2", "-0.5", "+.5",
/// "1e-3", "6.02E23". Refused, with one line naming `what` and the text: an empty value, any
/// other form ("+-1", "0x10", "1,5", "1 kg"), inf and nan, values that overflow (above
/// 1.8e308) and values that underflow (not 0 but below 2.2e-308, subnormals included).
/// @throws UsageError
double parse_number(std::string_view text, std::string_view what);

/// Parses "v1,v2,...". @throws UsageError if a value is not a finite number or the count is not
/// `expected` (any count when expected < 0); the message names the option and lists the
/// expected entries.
Eigen::VectorXd parse_vector(std::string_view text, std::string_view option, int expected,
                             const std::vector<std::string_view>& names);

/// Applies "NAME=VALUE" settings to a parameter struct.
template <class Params>
Params parse_parameters(const std::vector<std::string>& settings, std::string_view plant) {
  Params p;
  for (const auto& s : settings) {
    const auto eq = s.find('=');
    if (eq == std::string::npos || eq == 0) {
      throw UsageError("--param " + quote_text(s) + ": expected NAME=VALUE, NAME one of " +
                       parameter_names<Params>());
    }
    const std::string name = s.substr(0, eq);
    bool known = false;
    for (const auto& info : Params::info()) known = known || info.name == name;
    if (!known) {
      throw UsageError("--param: unknown parameter " + quote_text(name) + " for " + std::string(plant) +
                       "; known parameters: " + parameter_names<Params>());
    }
    const double v = parse_number(std::string_view(s).substr(eq + 1), "--param " + name);
    try {
      set_parameter(p, name, v, plant);
    } catch (const std::invalid_argument& e) {
      throw UsageError(e.what());
    }
  }
  return p;
}

/// A progress line on stderr for long runs, only when stderr is a terminal: "label: t = ... of
/// ... (12 %), 3.1 s", rewritten in place at most twice a second and erased when the run ends.
/// Empty (no calls, no cost) when stderr is not a terminal.
std::function<bool(const SimulationProgress&)> terminal_progress(std::string label);

/// Adds --format with the allowed values to `app`.
CLI::Option* add_format_option(CLI::App& app, std::string& format, std::vector<std::string> allowed);

/// Runs `body` (which returns the whole stdout text) under the programs' error discipline:
/// --help and --version print and exit 0; a CLI11 parse error, UsageError or
/// std::invalid_argument prints "<program>: error: <message>" on stderr and exits 2; any other
/// exception prints "<program>: numerical failure: <message>" and exits 1. Stdout is written
/// only on success, all at once; a failed write (a full disk, /dev/full) prints
/// "<program>: error: cannot write to stdout: <reason>" and exits 1.
int run_program(CLI::App& app, int argc, char** argv, const std::function<std::string()>& body);

}  // namespace plantkit::apps
