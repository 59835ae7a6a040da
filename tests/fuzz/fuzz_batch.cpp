// The batch mode's input, JSON Lines, read and checked as `plantkit-cart-pendulum batch` does,
// then each case's run set up (the controller designed on its plant, its output times made).
// Oracle: a malformed input ends in a UsageError (exit 2) naming its line, a case's design in a
// std::exception kept in its slot; nothing crashes, no sanitizer report, no other escape.

#include <cstddef>
#include <cstdint>
#include <exception>
#include <sstream>
#include <string>

#include "common/commands/batch.hpp"
#include "fuzz_common.hpp"
#include "plantkit/plants/cart_pendulum.hpp"
#include "plantkit/plants/manipulator.hpp"

namespace {

template <class P>
void one(const std::string& text) {
  std::istringstream in(text);
  try {
    plantkit::apps::read_json_lines(in, [](std::size_t, std::size_t index, const nlohmann::json& j) {
      const auto c = plantkit::apps::read_batch_case<P>(j, index);
      if (c.t_end / c.dt > 2e4) return;  // keep each input fast: at most 2e4 output times made
      try {
        const auto run = plantkit::apps::batch_run(c);
        if (run.times.empty() || !(run.times.back() <= c.t_end * (1 + 1e-12))) __builtin_trap();
      } catch (const std::exception&) {
        // a design without a solution, an operating point the plant refuses: the case's slot
      }
    });
  } catch (const plantkit::apps::UsageError& e) {
    if (std::string(e.what()).rfind("line ", 0) != 0) __builtin_trap();  // every refusal names its line
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  const std::string text(reinterpret_cast<const char*>(data) + 1, size - 1);
  if (data[0] & 1) one<plantkit::Manipulator<>>(text);
  else one<plantkit::CartPendulum<>>(text);
  return 0;
}
