#include "common/cli.hpp"

#include <charconv>
#include <cmath>
#include <iostream>
#include <system_error>

#include "common/signals.hpp"
#include "plantkit/format.hpp"

namespace plantkit::apps {

double parse_number(std::string_view text, std::string_view what) {
  std::string_view t = text;
  while (!t.empty() && t.front() == ' ') t.remove_prefix(1);
  while (!t.empty() && t.back() == ' ') t.remove_suffix(1);
  if (!t.empty() && t.front() == '+') t.remove_prefix(1);
  double v = 0.0;
  const auto res = std::from_chars(t.data(), t.data() + t.size(), v);
  if (t.empty() || res.ec == std::errc::invalid_argument || res.ptr != t.data() + t.size()) {
    throw UsageError(std::string(what) + ": '" + std::string(text) + "' is not a number");
  }
  if (res.ec == std::errc::result_out_of_range || !std::isfinite(v)) {
    throw UsageError(std::string(what) + ": '" + std::string(text) + "' is not a finite number");
  }
  return v;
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
  if (static_cast<int>(values.size()) != expected) {
    const std::string list = join(names);
    throw UsageError(std::string(option) + ": expected " + std::to_string(expected) +
                     (expected == 1 ? " value" : " comma-separated values") + " (" + list +
                     "), got " + std::to_string(values.size()));
  }
  return Eigen::Map<const Eigen::VectorXd>(values.data(), expected);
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

}  // namespace

int run_program(CLI::App& app, int argc, char** argv, const std::function<std::string()>& body) {
  const std::string program = app.get_name();
  try {
    app.parse(argc, argv);
    const std::string out = body();
    std::cout << out << std::flush;
    return std::cout ? 0 : 1;
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == static_cast<int>(CLI::ExitCodes::Success)) return app.exit(e);
    std::cerr << program << ": error: " << one_line(e.what()) << " (see --help)\n";
    return 2;
  } catch (const std::invalid_argument& e) {
    std::cerr << program << ": error: " << one_line(e.what()) << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << program << ": numerical failure: " << one_line(e.what()) << "\n";
    return 1;
  }
}

}  // namespace plantkit::apps
