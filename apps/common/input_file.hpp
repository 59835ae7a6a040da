#pragma once
// `simulate --input FILE.csv`: a recorded or designed input signal, read and checked whole before
// anything is computed.

#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

namespace plantkit::apps {

/// The rows of an input file: a header `t,<input names>` (the plant's names, in its order), then
/// one row per time, times strictly increasing, every number finite; blank lines are ignored.
struct InputTable {
  std::vector<double> t;
  std::vector<Eigen::VectorXd> u;  ///< one value per input, per row
};

/// Reads `path`. @throws UsageError naming the file and the line of the first problem: a missing
/// or unreadable file, a header other than `t,<inputs>`, a row with the wrong number of fields, a
/// field that is not a finite number, a time not after the previous row's, a file without rows,
/// or a first row after `t0` (the signal must start by the start time).
InputTable read_input_csv(const std::string& path, const std::vector<std::string_view>& inputs, double t0);

}  // namespace plantkit::apps
