#pragma once
// Running the programs of the build as a user runs them: exit code, stdout and stderr.

#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

namespace apps_test {

using nlohmann::json;

struct Run {
  int rc;
  std::string out, err;
};

inline std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

inline std::string quote(const std::string& arg) {
  std::string q = "'";
  for (char c : arg) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

/// Runs a program of the build with arguments (and environment settings NAME=VALUE first).
inline Run run(const std::string& program, const std::vector<std::string>& args, const std::vector<std::string>& env = {}) {
  static const std::filesystem::path dir = [] {
    char tmpl[] = "/tmp/plantkit_apps_test_XXXXXX";
    const char* d = mkdtemp(tmpl);
    REQUIRE(d != nullptr);
    return std::filesystem::path(d);
  }();
  std::string cmd;
  for (const auto& e : env) cmd += quote(e) + " ";
  cmd = (env.empty() ? std::string() : "env " + cmd) + quote(std::string(PLANTKIT_BIN_DIR) + "/" + program);
  for (const auto& a : args) cmd += " " + quote(a);
  cmd += " >" + quote((dir / "out").string()) + " 2>" + quote((dir / "err").string()) + " </dev/null";
  const int status = std::system(cmd.c_str());
  REQUIRE(WIFEXITED(status));
  return {WEXITSTATUS(status), slurp(dir / "out"), slurp(dir / "err")};
}

inline json run_json(const std::string& program, const std::vector<std::string>& args) {
  const Run r = run(program, args);
  INFO(program << " stderr: " << r.err);
  REQUIRE(r.rc == 0);
  return json::parse(r.out);
}

}  // namespace apps_test
