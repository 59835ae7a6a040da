// The programs' number, vector and parameter parsing on arbitrary text. Oracle: a parsed number
// is finite, 0 or normal, and equals strtod's reading of the same text; a refusal is a
// UsageError whose message is one line naming the option; nothing else escapes.

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <limits>
#include <string>

#include "common/cli.hpp"
#include "fuzz_common.hpp"
#include "plantkit/plants/manipulator.hpp"

namespace {

void one_line(const std::string& message, const char* option) {
  if (message.find('\n') != std::string::npos) fuzz::fail("multi-line message: " + message);
  if (message.find(option) == std::string::npos) fuzz::fail("message does not name " + std::string(option) + ": " + message);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  const int mode = data[0] % 3;
  const std::string text(reinterpret_cast<const char*>(data + 1), size - 1);
  try {
    switch (mode) {
      case 0: {
        const double v = plantkit::apps::parse_number(text, "--opt");
        if (!std::isfinite(v) || (v != 0.0 && std::abs(v) < std::numeric_limits<double>::min())) {
          fuzz::fail("parse_number returned a non-finite or subnormal value for '" + text + "'");
        }
        if (text.find('\0') == std::string::npos) {
          const double ref = std::strtod(text.c_str(), nullptr);
          if (ref != v) fuzz::fail("parse_number('" + text + "') differs from strtod");
        }
        break;
      }
      case 1: {
        const Eigen::VectorXd v = plantkit::apps::parse_vector(text, "--x0", 3, {"a", "b", "c"});
        if (v.size() != 3 || !v.allFinite()) fuzz::fail("parse_vector returned a bad vector");
        break;
      }
      default: {
        std::vector<std::string> settings;
        std::size_t start = 0;
        while (start <= text.size() && settings.size() < 8) {
          const std::size_t nl = text.find('\n', start);
          settings.push_back(text.substr(start, nl == std::string::npos ? std::string::npos : nl - start));
          if (nl == std::string::npos) break;
          start = nl + 1;
        }
        const auto p = plantkit::apps::parse_parameters<plantkit::ManipulatorParams>(settings, "manipulator");
        for (const auto& info : plantkit::ManipulatorParams::info()) fuzz::require_finite(p.*info.member, "parameter");
        break;
      }
    }
  } catch (const plantkit::apps::UsageError& e) {
    one_line(e.what(), mode == 0 ? "--opt" : mode == 1 ? "--x0" : "param");
  } catch (const std::exception& e) {
    fuzz::fail(std::string("undocumented exception: ") + e.what());
  }
  return 0;
}
