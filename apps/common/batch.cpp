#include "common/batch.hpp"

#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>

#include "common/control_options.hpp"
#include "plantkit/format.hpp"

namespace plantkit::apps {

namespace {

std::size_t whole_number(std::string_view text, const std::string& what) {
  std::size_t v = 0;
  const auto res = std::from_chars(text.data(), text.data() + text.size(), v);
  if (text.empty() || res.ec != std::errc() || res.ptr != text.data() + text.size()) {
    throw UsageError(what + ": " + quote_text(text) + " is not a whole number");
  }
  return v;
}

std::string kind(const nlohmann::json& v) {
  return v.is_null() ? "null" : v.is_boolean() ? "a boolean" : v.is_number() ? "a number" : v.is_string() ? "a string"
                                                                        : v.is_array() ? "an array" : "an object";
}

}  // namespace

Shard parse_shard(const std::string& text) {
  const std::size_t slash = text.find('/');
  if (slash == std::string::npos) throw UsageError("--shard: " + quote_text(text) + " is not I/N (such as 0/4)");
  Shard s;
  s.index = whole_number(std::string_view(text).substr(0, slash), "--shard: I");
  s.count = whole_number(std::string_view(text).substr(slash + 1), "--shard: N");
  if (s.count == 0) throw UsageError("--shard: N must be at least 1");
  if (s.index >= s.count) {
    throw UsageError("--shard: I = " + std::to_string(s.index) + " must be below N = " + std::to_string(s.count) + " (shards 0 to N-1)");
  }
  return s;
}

namespace {

// Reads the next line (without its '\n') into `line`; false at the end of the input. A line
// longer than `cap` bytes is refused rather than read on (a device such as /dev/zero has none).
bool next_line(std::streambuf& in, std::string& line, std::size_t cap, std::size_t number) {
  line.clear();
  for (;;) {
    const int c = in.sbumpc();
    if (c == std::char_traits<char>::eof()) return !line.empty();
    if (c == '\n') return true;
    if (line.size() == cap) {
      throw UsageError("line " + std::to_string(number) + ": longer than " + std::to_string(cap >> 20) + " MiB (one case per line)");
    }
    line += static_cast<char>(c);
  }
}

}  // namespace

void read_json_lines(std::istream& in, const std::function<void(std::size_t, std::size_t, const nlohmann::json&)>& each) {
  std::streambuf* buf = in.rdbuf();
  if (buf == nullptr) throw UsageError("the input cannot be read");
  std::string line;
  std::size_t number = 0, index = 0;
  while (next_line(*buf, line, std::size_t{1} << 20, number + 1)) {
    ++number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.find_first_not_of(" \t") == std::string::npos) continue;
    const std::string at = "line " + std::to_string(number) + ": ";
    nlohmann::json j = nlohmann::json::parse(line, nullptr, false);
    if (j.is_discarded()) throw UsageError(at + "not JSON: " + quote_text(line.size() > 80 ? line.substr(0, 77) + "..." : line));
    if (!j.is_object()) throw UsageError(at + "expected one JSON object {...} per line, not " + kind(j));
    try {
      each(number, index, j);
    } catch (const std::invalid_argument& e) {
      throw UsageError(at + e.what());
    }
    ++index;
  }
}

void read_json_lines(const std::string& path, const std::function<void(std::size_t, std::size_t, const nlohmann::json&)>& each) {
  if (path.empty() || path == "-") return read_json_lines(std::cin, each);
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw UsageError(quote_text(path) + ": is a directory, not a file of cases");
  std::ifstream file(path, std::ios::binary);
  if (!file) throw UsageError(quote_text(path) + ": cannot be read");
  read_json_lines(file, each);
}

namespace field {

void check_known(const nlohmann::json& object, std::initializer_list<std::string_view> known, std::string_view what) {
  for (const auto& [key, value] : object.items()) {
    bool ok = false;
    for (std::string_view k : known) ok = ok || key == k;
    if (ok) continue;
    std::string list;
    for (std::string_view k : known) list += (list.empty() ? "" : ", ") + std::string(k);
    throw UsageError(std::string(what) + "unknown field " + quote_text(key) + "; the fields are " + list);
  }
}

double number(const nlohmann::json& v, std::string_view what) {
  if (!v.is_number()) throw UsageError(std::string(what) + ": expected a number, not " + kind(v));
  const double x = v.get<double>();
  if (!std::isfinite(x)) throw UsageError(std::string(what) + ": overflows (above the largest double)");
  if (x != 0.0 && std::abs(x) < std::numeric_limits<double>::min()) {
    throw UsageError(std::string(what) + ": " + format_double(x) + " underflows: it is not 0 but below the smallest normal double");
  }
  return x + 0.0;
}

Eigen::VectorXd vector(const nlohmann::json& v, std::string_view what, int expected, const std::vector<std::string_view>& names) {
  const std::string w(what);
  std::string list;
  for (const auto& n : names) list += (list.empty() ? "" : ", ") + std::string(n);
  if (v.is_number() && expected == 1) return Eigen::VectorXd::Constant(1, number(v, w));
  if (!v.is_array()) throw UsageError(w + ": expected an array of " + std::to_string(expected) + " numbers (" + list + "), not " + kind(v));
  if (static_cast<int>(v.size()) != expected) {
    throw UsageError(w + ": " + std::to_string(v.size()) + " numbers, expected " + std::to_string(expected) + " (" + list + ")");
  }
  Eigen::VectorXd out(expected);
  for (int i = 0; i < expected; ++i) {
    out(i) = number(v[static_cast<std::size_t>(i)], w + "[" + std::to_string(i) + "]");
  }
  return out;
}

Eigen::MatrixXd matrix(const nlohmann::json& v, std::string_view what, Eigen::Index rows, Eigen::Index cols) {
  const std::string w(what), shape = std::to_string(rows) + " x " + std::to_string(cols);
  if (!v.is_array() || static_cast<Eigen::Index>(v.size()) != rows) {
    throw UsageError(w + ": expected " + shape + " numbers as an array of " + std::to_string(rows) + " rows");
  }
  Eigen::MatrixXd out(rows, cols);
  for (Eigen::Index i = 0; i < rows; ++i) {
    const auto& row = v[static_cast<std::size_t>(i)];
    if (!row.is_array() || static_cast<Eigen::Index>(row.size()) != cols) {
      throw UsageError(w + "[" + std::to_string(i) + "]: expected a row of " + std::to_string(cols) + " numbers (" + shape + ")");
    }
    for (Eigen::Index j = 0; j < cols; ++j) {
      out(i, j) = number(row[static_cast<std::size_t>(j)], w + "[" + std::to_string(i) + "][" + std::to_string(j) + "]");
    }
  }
  return out;
}

Eigen::MatrixXd weight(const nlohmann::json& v, std::string_view what, Eigen::Index n) {
  const std::string w(what);
  if (v.is_array() && !v.empty() && v[0].is_array()) return matrix(v, w, n, n);
  if ((v.is_number() && n == 1) || (v.is_array() && static_cast<Eigen::Index>(v.size()) == n)) {
    Eigen::VectorXd d(n);
    for (Eigen::Index i = 0; i < n; ++i) d(i) = number(v.is_number() ? v : v[static_cast<std::size_t>(i)], w + "[" + std::to_string(i) + "]");
    return d.asDiagonal();
  }
  throw UsageError(w + ": expected the diagonal (" + std::to_string(n) + " numbers) or the " + std::to_string(n) + " x " +
                   std::to_string(n) + " matrix as an array of rows");
}

std::vector<std::complex<double>> poles(const nlohmann::json& v, std::string_view what) {
  const std::string w(what);
  if (!v.is_array() || v.empty()) throw UsageError(w + ": expected an array of poles (numbers, {\"re\", \"im\"} or \"a+bj\")");
  std::vector<std::complex<double>> out;
  for (std::size_t k = 0; k < v.size(); ++k) {
    const auto& p = v[k];
    const std::string at = w + "[" + std::to_string(k) + "]";
    if (p.is_object()) {
      check_known(p, {"re", "im"}, at + ": ");
      if (!p.contains("re")) throw UsageError(at + ": the pole {\"re\", \"im\"} needs re");
      out.emplace_back(number(p["re"], at + ".re"), p.contains("im") ? number(p["im"], at + ".im") : 0.0);
    } else if (p.is_string()) {
      const auto one = parse_poles(p.get<std::string>(), at);
      if (one.size() != 1) throw UsageError(at + ": one pole per entry");
      out.push_back(one.front());
    } else {
      out.emplace_back(number(p, at), 0.0);
    }
  }
  return out;
}

}  // namespace field

}  // namespace plantkit::apps
