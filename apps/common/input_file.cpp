#include "common/input_file.hpp"

#include <cmath>
#include <fstream>

#include "common/cli.hpp"
#include "plantkit/format.hpp"

namespace plantkit::apps {

namespace {

std::vector<std::string> fields(const std::string& line) {
  std::vector<std::string> out(1);
  for (char c : line) {
    if (c == ',') out.emplace_back();
    else out.back() += c;
  }
  for (auto& f : out) {  // surrounding blanks are not part of a field
    const auto a = f.find_first_not_of(" \t"), b = f.find_last_not_of(" \t");
    f = a == std::string::npos ? "" : f.substr(a, b - a + 1);
  }
  return out;
}

}  // namespace

InputTable read_input_csv(const std::string& path, const std::vector<std::string_view>& inputs, double t0) {
  std::ifstream in(path);
  if (!in) throw UsageError("--input " + quote_text(path) + ": cannot be read");
  const auto at = [&](std::size_t line) { return "--input " + path + ":" + std::to_string(line) + ": "; };
  std::string expected = "t";
  for (const auto& name : inputs) expected += "," + std::string(name);
  InputTable table;
  std::string line;
  std::size_t number = 0;
  bool header = false;
  while (std::getline(in, line)) {
    ++number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.find_first_not_of(" \t") == std::string::npos) continue;
    const std::vector<std::string> f = fields(line);
    if (!header) {
      std::string got;
      for (std::size_t i = 0; i < f.size(); ++i) got += (i ? "," : "") + f[i];
      if (got != expected) throw UsageError(at(number) + "the header must be '" + expected + "', not " + quote_text(line));
      header = true;
      continue;
    }
    if (f.size() != inputs.size() + 1) {
      throw UsageError(at(number) + std::to_string(f.size()) + " fields, expected " + std::to_string(inputs.size() + 1) + " (" +
                       expected + ")");
    }
    const auto number_of = [&](std::size_t i) {
      const std::string what = at(number) + (i == 0 ? std::string("t") : std::string(inputs[i - 1]));
      return parse_number(f[i], what);
    };
    const double t = number_of(0);
    if (!table.t.empty() && !(t > table.t.back())) {
      throw UsageError(at(number) + "t = " + format_double(t) + " does not come after the previous row's t = " + format_double(table.t.back()));
    }
    Eigen::VectorXd u(static_cast<Eigen::Index>(inputs.size()));
    for (std::size_t i = 0; i < inputs.size(); ++i) u(static_cast<Eigen::Index>(i)) = number_of(i + 1);
    table.t.push_back(t);
    table.u.push_back(u);
  }
  if (!header) throw UsageError("--input " + path + ": empty (expected the header '" + expected + "' and rows)");
  if (table.t.empty()) throw UsageError("--input " + path + ": no rows after the header");
  if (table.t.front() > t0) {
    throw UsageError("--input " + path + ": the first row is at t = " + format_double(table.t.front()) +
                     ", after the start time " + format_double(t0) + " (the signal must be defined from the start)");
  }
  return table;
}

}  // namespace plantkit::apps
