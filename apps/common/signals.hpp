#pragma once
// Lists of signal names and labels for messages and reports.

#include <array>
#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

#include "plantkit/plant.hpp"

namespace plantkit::apps {

template <std::size_t N>
std::vector<std::string_view> names(const std::array<SignalInfo, N>& a) {
  std::vector<std::string_view> out;
  for (const auto& s : a) out.push_back(s.name);
  return out;
}

template <std::size_t N>
std::vector<SignalInfo> infos(const std::array<SignalInfo, N>& a) {
  return {a.begin(), a.end()};
}

/// Names with a suffix, as matrix labels: "theta'".
template <std::size_t N>
std::vector<std::string> labels(const std::array<SignalInfo, N>& a, std::string_view suffix = "") {
  std::vector<std::string> out;
  for (const auto& s : a) out.push_back(std::string(s.name) + std::string(suffix));
  return out;
}

inline std::string join(const std::vector<std::string_view>& items, std::string_view sep = ",") {
  std::string out;
  for (auto i : items) {
    if (!out.empty()) out += sep;
    out += i;
  }
  return out;
}

}  // namespace plantkit::apps
