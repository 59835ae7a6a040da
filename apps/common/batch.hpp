#pragma once
// The plant-independent half of `plantkit-<plant> batch`: the shard option, reading JSON Lines,
// and reading typed fields out of one case's object. Every error is a UsageError whose message
// the caller prefixes with the line ("line 7: x0: ...").

#include <complex>
#include <cstddef>
#include <functional>
#include <initializer_list>
#include <istream>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "common/cli.hpp"

namespace plantkit::apps {

/// `--shard I/N`: the cases i with i mod N = I.
struct Shard {
  std::size_t index = 0, count = 1;
  bool takes(std::size_t i) const { return i % count == index; }
};
/// "I/N" with whole numbers 0 <= I < N. @throws UsageError naming --shard.
Shard parse_shard(const std::string& text);

/// Reads JSON Lines from `path` (stdin if it is empty or "-") and calls each(line, index, object)
/// for every case in order: `line` is the 1-based line of the file, `index` the 0-based number of
/// the case (blank lines are skipped and not counted). A line that is not one JSON object is a
/// UsageError "line L: ...", as is whatever `each` throws as std::invalid_argument.
void read_json_lines(const std::string& path, const std::function<void(std::size_t, std::size_t, const nlohmann::json&)>& each);
/// The same from a stream. A line longer than 1 MiB is refused (exit 2) rather than read on.
void read_json_lines(std::istream& in, const std::function<void(std::size_t, std::size_t, const nlohmann::json&)>& each);

/// The typed fields of a case. `what` names the field in messages ("x0", "controller.q").
namespace field {

/// @throws UsageError naming a field of `object` that is not one of `known`.
void check_known(const nlohmann::json& object, std::initializer_list<std::string_view> known, std::string_view what);
/// A finite JSON number (not a boolean, not subnormal).
double number(const nlohmann::json& v, std::string_view what);
/// `expected` numbers: an array, or one number when expected is 1; `names` list the entries.
Eigen::VectorXd vector(const nlohmann::json& v, std::string_view what, int expected, const std::vector<std::string_view>& names);
/// rows x cols numbers as an array of rows.
Eigen::MatrixXd matrix(const nlohmann::json& v, std::string_view what, Eigen::Index rows, Eigen::Index cols);
/// An n x n weight: its diagonal (an array of n numbers, or one number when n is 1) or the matrix.
Eigen::MatrixXd weight(const nlohmann::json& v, std::string_view what, Eigen::Index n);
/// Poles: numbers, {"re": a, "im": b} objects or strings "a+bj".
std::vector<std::complex<double>> poles(const nlohmann::json& v, std::string_view what);

}  // namespace field

}  // namespace plantkit::apps
