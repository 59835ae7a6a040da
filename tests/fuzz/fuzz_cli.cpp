// Whole command lines of the per-plant programs, run in-process: one argument per line of the
// input, the first line choosing the program. Simulations get small work limits (appended, any
// given are dropped), so that every input runs quickly. Oracle: the exit code is 0, 1 or 2 (no
// crash, no sanitizer report, no other escape); libFuzzer's -timeout catches a hang.

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cstdlib>
#include <cstddef>
#include <cstdint>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "common/plant_app.hpp"
#include "fuzz_common.hpp"
#include "plantkit/plants/cart_pendulum.hpp"
#include "plantkit/plants/dc_motor.hpp"
#include "plantkit/plants/manipulator.hpp"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  // The programs' output goes nowhere: stdout to /dev/null, std::cerr into a string buffer
  // (libFuzzer and the sanitizers write to file descriptor 2 directly and stay visible).
  const int null = ::open("/dev/null", O_WRONLY);
  if (null >= 0) ::dup2(null, STDOUT_FILENO);
  // `batch` without a file reads stdin: an empty one (its cases are fuzzed by fuzz_batch).
  const int empty = ::open("/dev/null", O_RDONLY);
  if (empty >= 0) ::dup2(empty, STDIN_FILENO);
  static std::ostringstream sink;
  std::cerr.rdbuf(sink.rdbuf());
  // --plot builds its figure and script, then runs a "gnuplot" that draws nothing: the programs
  // report that as a failed plot (exit 1), and no file is ever written.
  ::setenv("PLANTKIT_GNUPLOT", "/bin/true", 1);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::vector<std::string> args;
  std::string cur;
  for (size_t i = 0; i < size && args.size() < 24; ++i) {
    const char c = static_cast<char>(data[i]);
    if (c == '\n') {
      args.push_back(cur);
      cur.clear();
    } else if (c != '\0') {
      cur += c;
    }
  }
  if (!cur.empty() || args.empty()) args.push_back(cur);
  const std::string program = args.front();
  std::vector<std::string> argv_strings{"plantkit-" + program};
  bool simulate = false;
  for (size_t i = 1; i < args.size(); ++i) {
    // No device or kernel file as the batch's input (a terminal would wait for a line).
    for (const char* dir : {"/dev", "/proc", "/sys"})
      if (args[i].rfind(dir, 0) == 0) return 0;
    if (args[i] == "--max-steps" || args[i] == "--time-limit") {
      ++i;  // drop it and its value
      continue;
    }
    simulate = simulate || args[i] == "simulate" || args[i] == "roa" || args[i] == "batch";
    argv_strings.push_back(args[i]);
    if (args[i] == "--plot" && i + 1 < args.size()) {
      // A file name that would be drawn goes to one fixed place; others are refused as typed.
      std::string ext = args[i + 1].size() >= 4 ? args[i + 1].substr(args[i + 1].size() - 4) : "";
      std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
      argv_strings.push_back(ext == ".png" || ext == ".svg" ? "/tmp/plantkit_fuzz_plot" + ext : args[i + 1]);
      ++i;
    }
  }
  if (simulate) {
    const bool roa = std::find(argv_strings.begin(), argv_strings.end(), "roa") != argv_strings.end();
    if (roa) {
      argv_strings.insert(argv_strings.end(), {"--time-limit", "2", "--threads", "1"});
    } else {
      argv_strings.insert(argv_strings.end(), {"--max-steps", "20000", "--time-limit", "5"});
      if (std::find(argv_strings.begin(), argv_strings.end(), "batch") != argv_strings.end()) {
        argv_strings.insert(argv_strings.end(), {"--threads", "1"});
      }
    }
  }
  std::vector<char*> argv;
  for (auto& s : argv_strings) argv.push_back(s.data());
  argv.push_back(nullptr);
  const int argc = static_cast<int>(argv_strings.size());
  int rc = 0;
  try {
    if (program == "dc-motor") {
      rc = plantkit::apps::plant_main<plantkit::DcMotor<>>(argc, argv.data(), {"plantkit-dc-motor", "fuzz", false});
    } else if (program == "cart-pendulum") {
      rc = plantkit::apps::plant_main<plantkit::CartPendulum<>>(argc, argv.data(), {"plantkit-cart-pendulum", "fuzz", false});
    } else {
      rc = plantkit::apps::plant_main<plantkit::Manipulator<>>(argc, argv.data(), {"plantkit-manipulator", "fuzz", true});
    }
  } catch (const std::exception& e) {
    fuzz::fail(std::string("escaped the program: ") + e.what());
  }
  if (rc < 0 || rc > 2) fuzz::fail("exit code " + std::to_string(rc));
  return 0;
}
