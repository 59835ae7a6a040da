#include "common/cli.hpp"

#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cstring>
#include <memory>
#include <cmath>
#include <iostream>
#include <limits>
#include <optional>
#include <system_error>

#include "common/signals.hpp"
#include "plantkit/format.hpp"

namespace plantkit::apps {

namespace {

bool is_digit(char c) { return c >= '0' && c <= '9'; }

// The decimal forms users write: [+-] digits [. digits] [e|E [+-] digits], or [+-] . digits [...].
// Returns the decimal exponent of the leading non-zero digit (for overflow and underflow
// messages), or nothing if `t` is not of that form. *zero is set when every digit is 0.
std::optional<long> decimal_form(std::string_view t, bool* zero) {
  std::size_t i = 0;
  if (i < t.size() && (t[i] == '+' || t[i] == '-')) ++i;
  long lead = 0;  // exponent of the first non-zero digit, before the e part
  bool seen_nonzero = false, any_digit = false;
  long int_digits = 0;
  for (; i < t.size() && is_digit(t[i]); ++i, ++int_digits) {
    any_digit = true;
    if (!seen_nonzero && t[i] != '0') seen_nonzero = true, lead = -int_digits;
  }
  lead += int_digits - 1;  // first non-zero digit among the integer digits
  if (i < t.size() && t[i] == '.') {
    ++i;
    for (long k = 1; i < t.size() && is_digit(t[i]); ++i, ++k) {
      any_digit = true;
      if (!seen_nonzero && t[i] != '0') seen_nonzero = true, lead = -k;
    }
  }
  if (!any_digit) return std::nullopt;
  long exponent = 0;
  if (i < t.size() && (t[i] == 'e' || t[i] == 'E')) {
    ++i;
    bool negative = false;
    if (i < t.size() && (t[i] == '+' || t[i] == '-')) negative = t[i++] == '-';
    if (i == t.size() || !is_digit(t[i])) return std::nullopt;
    for (; i < t.size() && is_digit(t[i]); ++i) exponent = std::min(exponent * 10 + (t[i] - '0'), 100000L);
    if (negative) exponent = -exponent;
  }
  if (i != t.size()) return std::nullopt;
  *zero = !seen_nonzero;
  return lead + exponent;
}

bool spells_non_finite(std::string_view t) {
  if (!t.empty() && (t.front() == '+' || t.front() == '-')) t.remove_prefix(1);
  std::string lower;
  for (char c : t) lower += static_cast<char>(c >= 'A' && c <= 'Z' ? c - 'A' + 'a' : c);
  return lower == "inf" || lower == "infinity" || lower == "nan";
}

}  // namespace

std::string quote_text(std::string_view text) {
  std::string shown = "'";
  for (const char c : text) {
    const auto b = static_cast<unsigned char>(c);
    if (b >= 0x20 && b < 0x7f) {
      shown += c;
    } else {
      static const char hex[] = "0123456789abcdef";
      shown += std::string("\\x") + hex[b >> 4] + hex[b & 15];
    }
  }
  return shown + "'";
}

double parse_number(std::string_view text, std::string_view what) {
  std::string_view t = text;
  while (!t.empty() && (t.front() == ' ' || t.front() == '\t')) t.remove_prefix(1);
  while (!t.empty() && (t.back() == ' ' || t.back() == '\t')) t.remove_suffix(1);
  const std::string shown = quote_text(text);
  if (t.empty()) throw UsageError(std::string(what) + ": empty value; expected a number such as 0.5 or -2e-3");
  if (spells_non_finite(t)) throw UsageError(std::string(what) + ": " + shown + " is not a finite number");
  bool zero = false;
  const std::optional<long> lead = decimal_form(t, &zero);
  if (!lead) {
    throw UsageError(std::string(what) + ": " + shown + " is not a number (write decimals such as 0.5, -2, 1e-3)");
  }
  std::string_view digits = t;
  if (digits.front() == '+') digits.remove_prefix(1);  // from_chars takes '-' only
  double v = 0.0;
  const auto res = std::from_chars(digits.data(), digits.data() + digits.size(), v);
  const bool parsed = res.ec == std::errc() && res.ptr == digits.data() + digits.size();
  const bool out_of_range = res.ec == std::errc::result_out_of_range;
  if (!parsed && !out_of_range) throw UsageError(std::string(what) + ": " + shown + " is not a number");
  if ((out_of_range && *lead > 0) || (parsed && !std::isfinite(v))) {
    throw UsageError(std::string(what) + ": " + shown + " overflows: its magnitude is above the largest double, 1.7976931348623157e+308");
  }
  if (!zero && (out_of_range || v == 0.0 || std::abs(v) < std::numeric_limits<double>::min())) {
    throw UsageError(std::string(what) + ": " + shown +
                     " underflows: it is not 0 but below the smallest normal double, 2.2250738585072014e-308");
  }
  return v + 0.0;  // no -0
}

Eigen::VectorXd parse_vector(std::string_view text, std::string_view option, int expected,
                             const std::vector<std::string_view>& names) {
  std::vector<double> values;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = text.find(',', start);
    const std::string_view item = text.substr(start, comma == std::string_view::npos ? text.npos : comma - start);
    values.push_back(parse_number(item, std::string(option) + " entry " + std::to_string(values.size() + 1)));
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  if (expected >= 0 && static_cast<int>(values.size()) != expected) {
    const std::string list = join(names);
    throw UsageError(std::string(option) + ": expected " + std::to_string(expected) +
                     (expected == 1 ? " value" : " comma-separated values") + " (" + list +
                     "), got " + std::to_string(values.size()));
  }
  return Eigen::Map<const Eigen::VectorXd>(values.data(), static_cast<Eigen::Index>(values.size()));
}

CLI::Option* add_format_option(CLI::App& app, std::string& format, std::vector<std::string> allowed) {
  std::string desc = "output format:";
  for (const auto& a : allowed) desc += " " + a;
  return app.add_option("--format", format, desc)
      ->check(CLI::IsMember(allowed))
      ->capture_default_str();
}

namespace {

std::string one_line(std::string s) {
  for (char& c : s) {
    if (c == '\n' || c == '\r') c = ' ';
  }
  return s;
}

// Whether a progress line is on the terminal now (erased before any other stderr output).
bool progress_shown = false;

void erase_progress() {
  if (progress_shown) std::cerr << "\r\033[K" << std::flush;
  progress_shown = false;
}

// Writes all of `out` to stdout: an empty string, or why it could not.
std::string write_stdout(const std::string& out) {
  std::size_t done = 0;
  while (done < out.size()) {
    const ssize_t n = ::write(STDOUT_FILENO, out.data() + done, out.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return n < 0 ? std::strerror(errno) : "nothing was written";
    done += static_cast<std::size_t>(n);
  }
  return "";
}

}  // namespace

std::function<bool(const SimulationProgress&)> terminal_progress(std::string label) {
  if (!::isatty(STDERR_FILENO)) return {};
  auto last = std::make_shared<double>(0.0);
  return [label = std::move(label), last](const SimulationProgress& p) {
    if (p.elapsed - *last < 0.5) return true;
    *last = p.elapsed;
    const double span = p.t_end - p.t_start;
    const double percent = span > 0.0 ? 100.0 * std::clamp((p.t - p.t_start) / span, 0.0, 1.0) : 0.0;
    std::cerr << "\r\033[K" << label << ": t = " << format_short(p.t, 4) << " of " << format_short(p.t_end, 4) << " ("
              << format_short(percent, 3) << " %), " << format_short(p.elapsed, 3) << " s" << std::flush;
    progress_shown = true;
    return true;
  };
}

int run_program(CLI::App& app, int argc, char** argv, const std::function<std::string()>& body) {
  const std::string program = app.get_name();
  try {
    app.parse(argc, argv);
    const std::string out = body();
    erase_progress();
    const std::string failed = write_stdout(out);
    if (failed.empty()) return 0;
    std::cerr << program << ": error: cannot write to stdout: " << failed << "\n";
    return 1;
  } catch (const CLI::ParseError& e) {
    erase_progress();
    if (e.get_exit_code() == static_cast<int>(CLI::ExitCodes::Success)) return app.exit(e);
    std::cerr << program << ": error: " << one_line(e.what()) << " (see --help)\n";
    return 2;
  } catch (const std::invalid_argument& e) {
    erase_progress();
    std::cerr << program << ": error: " << one_line(e.what()) << "\n";
    return 2;
  } catch (const std::exception& e) {
    erase_progress();
    std::cerr << program << ": numerical failure: " << one_line(e.what()) << "\n";
    return 1;
  }
}

}  // namespace plantkit::apps
