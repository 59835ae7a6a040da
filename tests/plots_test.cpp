// The plots of the programs: every plotting command writes a valid PNG or SVG of the size asked,
// the data gnuplot draws is the data --format csv prints (and the CSV is the JSON's numbers), and
// a missing or failing gnuplot is the documented error with nothing half-written.

#include <sys/stat.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "app_runner.hpp"

using namespace apps_test;
namespace fs = std::filesystem;

namespace {

fs::path temp_dir() {
  static const fs::path dir = [] {
    char tmpl[] = "/tmp/plantkit_plots_test_XXXXXX";
    const char* d = mkdtemp(tmpl);
    REQUIRE(d != nullptr);
    return fs::path(d);
  }();
  return dir;
}

struct Size {
  int width = 0, height = 0;
};

/// The size in the IHDR chunk of a PNG file, if it is one (signature, IHDR first, IEND last).
std::optional<Size> png_size(const fs::path& p) {
  const std::string d = slurp(p);
  static const std::string signature = "\x89PNG\r\n\x1a\n";
  if (d.size() < 45 || d.compare(0, 8, signature) != 0 || d.compare(12, 4, "IHDR") != 0) return std::nullopt;
  if (d.compare(d.size() - 8, 4, "IEND") != 0) return std::nullopt;  // complete
  const auto be32 = [&](std::size_t at) {
    std::uint32_t v = 0;
    for (std::size_t k = 0; k < 4; ++k) v = (v << 8) | static_cast<unsigned char>(d[at + k]);
    return static_cast<int>(v);
  };
  return Size{be32(16), be32(20)};
}

/// The width and height attributes of a complete SVG file.
std::optional<Size> svg_size(const fs::path& p) {
  const std::string d = slurp(p);
  std::smatch m;
  if (d.find("<svg") == std::string::npos || d.find("</svg>") == std::string::npos) return std::nullopt;
  if (!std::regex_search(d, m, std::regex("<svg[^>]*width=\"([0-9]+)\"[^>]*height=\"([0-9]+)\""))) return std::nullopt;
  return Size{std::stoi(m[1]), std::stoi(m[2])};
}

/// An executable shell script in the temporary folder.
fs::path script(const std::string& name, const std::string& body) {
  const fs::path p = temp_dir() / name;
  std::ofstream(p) << "#!/bin/sh\n" << body;
  fs::permissions(p, fs::perms::owner_all);
  return p;
}

/// Columns of a CSV text by header name.
std::map<std::string, std::vector<double>> csv_columns(const std::string& text) {
  std::stringstream in(text);
  std::string line;
  std::getline(in, line);
  std::vector<std::string> names;
  std::stringstream h(line);
  for (std::string n; std::getline(h, n, ',');) names.push_back(n);
  std::map<std::string, std::vector<double>> out;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::stringstream r(line);
    std::size_t k = 0;
    for (std::string v; std::getline(r, v, ','); ++k) out[names.at(k)].push_back(std::stod(v));
  }
  return out;
}

/// The data blocks ($d0, $d1, ...) of a gnuplot script: x and y of each.
std::vector<std::pair<std::vector<double>, std::vector<double>>> data_blocks(const std::string& gp) {
  std::vector<std::pair<std::vector<double>, std::vector<double>>> out;
  std::stringstream in(gp);
  bool inside = false;
  for (std::string line; std::getline(in, line);) {
    if (!inside && line.rfind("$d", 0) == 0 && line.find("<< EOD") != std::string::npos) {
      out.emplace_back();
      inside = true;
    } else if (inside && line == "EOD") {
      inside = false;
    } else if (inside) {
      std::stringstream r(line);
      double x = 0, y = 0;
      r >> x >> y;
      out.back().first.push_back(x);
      out.back().second.push_back(y);
    }
  }
  return out;
}

const std::vector<std::string> kPlants{"plantkit-dc-motor", "plantkit-cart-pendulum", "plantkit-manipulator"};

std::vector<std::vector<std::string>> plotting_commands(const std::string& plant) {
  const std::string zeros = plant == "plantkit-dc-motor" ? "0,0,0" : plant == "plantkit-cart-pendulum" ? "0.1,0,0,0" : "0,0";
  const std::string first = plant == "plantkit-dc-motor" ? "V=1" : "theta=0.05";
  std::vector<std::vector<std::string>> cmds{{"bode"}, {"nyquist"}, {"margin"}, {"step"}, {"impulse"}, {"pzmap"},
                                             {"compare", "--perturb", first, "--t-end", "0.5"},
                                             {"simulate", "--x0", zeros, "--t-end", "0.5"}};
  if (plant == "plantkit-cart-pendulum") {
    cmds.push_back({"roa", "--controller", "lqr", "--q", "1,1,1,1", "--r", "1", "--grid", "theta=-0.5:0.5:3,x=-1:1:2", "--t-end", "3"});
  }
  return cmds;
}

}  // namespace

TEST_CASE("plots: every plotting command of every plant writes a complete PNG and SVG of the size asked", "[apps][plots]") {
  for (const auto& plant : kPlants) {
    for (auto args : plotting_commands(plant)) {
      for (const char* ext : {".png", ".svg"}) {
        const fs::path file = temp_dir() / (plant + "_" + args[0] + ext);
        fs::remove(file);
        std::vector<std::string> a = args;
        a.insert(a.end(), {"--plot", file.string(), "--plot-size", "640x480"});
        const Run r = run(plant, a);
        INFO(plant << " " << args[0] << ext << ": " << r.err);
        REQUIRE(r.rc == 0);
        CHECK(!r.out.empty());  // the report is printed as without --plot
        const auto size = std::string(ext) == ".png" ? png_size(file) : svg_size(file);
        REQUIRE(size);
        CHECK(size->width == 640);
        CHECK(size->height == 480);
        CHECK(!fs::exists(file.parent_path() / ("." + file.filename().string() + ".partial")));
      }
    }
  }
}

TEST_CASE("plots: the default size is 900 wide and 320 high per panel plus 60", "[apps][plots]") {
  const fs::path bode = temp_dir() / "default_bode.png", step = temp_dir() / "default_step.png";
  REQUIRE(run("plantkit-cart-pendulum", {"bode", "--plot", bode.string()}).rc == 0);
  REQUIRE(run("plantkit-cart-pendulum", {"step", "--plot", step.string()}).rc == 0);
  const auto b = png_size(bode), s = png_size(step);
  REQUIRE(b);
  REQUIRE(s);
  CHECK(b->width == 900);
  CHECK(b->height == 2 * 320 + 60);  // magnitude and phase
  CHECK(s->height == 2 * 320 + 60);  // one panel per channel: theta/u and x/u
}

TEST_CASE("plots: what gnuplot draws is the CSV, and the CSV is the JSON's numbers", "[apps][plots]") {
  const fs::path copy = temp_dir() / "drawn.gp";
  const fs::path fake = script("gnuplot_copy", "cp \"$1\" '" + copy.string() + "'\nexec gnuplot \"$1\"\n");
  const std::vector<std::string> env{"PLANTKIT_GNUPLOT=" + fake.string()};

  SECTION("bode") {
    const Run r = run("plantkit-cart-pendulum", {"bode", "--format", "csv", "--plot", (temp_dir() / "b.svg").string()}, env);
    REQUIRE(r.rc == 0);
    const auto csv = csv_columns(r.out);
    const auto blocks = data_blocks(slurp(copy));
    REQUIRE(blocks.size() == 4);  // |G| of theta/u and x/u, then their phases
    const std::array<std::string, 4> columns{"theta/u_db", "x/u_db", "theta/u_deg", "x/u_deg"};
    for (std::size_t k = 0; k < 4; ++k) {
      CHECK(blocks[k].first == csv.at("w"));
      CHECK(blocks[k].second == csv.at(columns[k]));
    }
    const json j = run_json("plantkit-cart-pendulum", {"bode", "--format", "json"});
    CHECK(j["frequencies"].get<std::vector<double>>() == csv.at("w"));
    CHECK(j["channels"][0]["magnitude_db"].get<std::vector<double>>() == csv.at("theta/u_db"));
    CHECK(j["channels"][1]["phase_deg"].get<std::vector<double>>() == csv.at("x/u_deg"));
  }
  SECTION("step") {
    const Run r = run("plantkit-manipulator", {"step", "--format", "csv", "--plot", (temp_dir() / "s.png").string()}, env);
    REQUIRE(r.rc == 0);
    const auto csv = csv_columns(r.out);
    const auto blocks = data_blocks(slurp(copy));
    REQUIRE(blocks.size() == 1);
    CHECK(blocks[0].first == csv.at("t"));
    CHECK(blocks[0].second == csv.at("theta/u"));
    const json j = run_json("plantkit-manipulator", {"step", "--format", "json"});
    CHECK(j["t"].get<std::vector<double>>() == csv.at("t"));
    CHECK(j["channels"][0]["y"].get<std::vector<double>>() == csv.at("theta/u"));
  }
  SECTION("nyquist") {
    const Run r = run("plantkit-dc-motor", {"nyquist", "--format", "csv", "--plot", (temp_dir() / "n.png").string()}, env);
    REQUIRE(r.rc == 0);
    const auto csv = csv_columns(r.out);
    const auto blocks = data_blocks(slurp(copy));
    REQUIRE(blocks.size() == 4);  // theta/V and its mirror, omega/V and its mirror
    CHECK(blocks[0].first == csv.at("theta/V_re"));
    CHECK(blocks[0].second == csv.at("theta/V_im"));
    std::vector<double> mirror = csv.at("omega/V_im");
    for (double& v : mirror) v = -v;
    CHECK(blocks[3].second == mirror);
  }
  SECTION("pzmap") {
    const Run r = run("plantkit-cart-pendulum", {"pzmap", "--format", "csv", "--plot", (temp_dir() / "p.png").string()}, env);
    REQUIRE(r.rc == 0);
    const auto blocks = data_blocks(slurp(copy));
    // theta/u: two poles, no zeros, the cart's two modes cancelled (drawn twice: x and o);
    // x/u: four poles, two zeros, nothing cancelled.
    REQUIRE(blocks.size() == 5);
    CHECK(blocks[0].first.size() == 2);
    CHECK(blocks[1].first.size() == 2);
    CHECK(blocks[2].first.size() == 2);
    CHECK(blocks[3].first.size() == 4);
    CHECK(blocks[4].first.size() == 2);
    CHECK(std::count(r.out.begin(), r.out.end(), '\n') == 1 + 4 + 2 + 2 + 4 + 2);
  }
}

TEST_CASE("plots: without gnuplot --plot is refused before any work: exit 2, one line, nothing written", "[apps][plots][errors]") {
  const fs::path file = temp_dir() / "never.png";
  for (const std::vector<std::string>& env : {std::vector<std::string>{"PLANTKIT_GNUPLOT=/nonexistent/gnuplot"},
                                              std::vector<std::string>{"PATH=/nonexistent", "PLANTKIT_GNUPLOT="}}) {
    const Run r = run("plantkit-cart-pendulum", {"bode", "--plot", file.string()}, env);
    INFO(env[0] << ": " << r.err);
    CHECK(r.rc == 2);
    CHECK(r.out.empty());
    CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1);
    CHECK(r.err.find("--plot needs gnuplot, which was not found") != std::string::npos);
    CHECK(!fs::exists(file));
    const Run e = run("plantkit-exercises", {"--plots", (temp_dir() / "never").string()}, env);
    CHECK(e.rc == 2);
    CHECK(e.out.empty());
    CHECK(e.err.find("--plots needs gnuplot") != std::string::npos);
    CHECK(!fs::exists(temp_dir() / "never" / "index.md"));
  }
}

TEST_CASE("plots: a gnuplot that fails leaves no file, exit 1 with its message", "[apps][plots][errors]") {
  const fs::path file = temp_dir() / "failed.png";
  // Writes half a file where it was told to, then fails.
  const fs::path fake = script("gnuplot_fails",
                               "out=$(sed -n 's/^set output \"\\(.*\\)\"$/\\1/p' \"$1\")\n"
                               "printf 'half' > \"$out\"\necho 'line 7: all points y value undefined!' >&2\nexit 1\n");
  const Run r = run("plantkit-dc-motor", {"step", "--plot", file.string()}, {"PLANTKIT_GNUPLOT=" + fake.string()});
  CHECK(r.rc == 1);
  CHECK(r.out.empty());
  CHECK(r.err.find("gnuplot failed: line 7: all points y value undefined!") != std::string::npos);
  CHECK(!fs::exists(file));
  CHECK(!fs::exists(temp_dir() / ".failed.png.partial"));
}

TEST_CASE("plots: bad --plot and --plot-size values are refused with exit 2 naming them", "[apps][plots][errors]") {
  const std::vector<std::pair<std::vector<std::string>, std::string>> bad{
      {{"bode", "--plot", (temp_dir() / "b.pdf").string()}, "must end in .png or .svg"},
      {{"bode", "--plot", "/nonexistent/folder/b.png"}, "does not exist"},
      {{"step", "--plot", (temp_dir() / "s.png").string(), "--plot-size", "640"}, "expected WIDTHxHEIGHT"},
      {{"step", "--plot", (temp_dir() / "s.png").string(), "--plot-size", "640x20"}, "100 to 10000 pixels"},
      {{"step", "--plot-size", "640x480"}, "--plot-size requires --plot"},
  };
  for (const auto& [args, message] : bad) {
    const Run r = run("plantkit-cart-pendulum", args);
    INFO(args[0] << " ...: " << r.err);
    CHECK(r.rc == 2);
    CHECK(r.out.empty());
    CHECK(r.err.find(message) != std::string::npos);
  }
}

TEST_CASE("plots: plantkit-exercises --plots DIR writes every figure its index shows, with every exercise", "[apps][plots][exercises]") {
  const fs::path dir = temp_dir() / "exercises";
  const Run r = run("plantkit-exercises", {"--plots", dir.string()});
  INFO(r.err);
  REQUIRE(r.rc == 0);
  CHECK(r.out == run("plantkit-exercises", {}).out);  // the answers are printed as without --plots
  const std::string index = slurp(dir / "index.md");
  for (const char* id : {"1.1", "1.2", "1.3", "1.4", "1.5"}) CHECK(index.find(std::string("## Exercise ") + id + ":") != std::string::npos);
  const std::regex image("!\\[[^\\]]*\\]\\(([^)]+)\\)");
  int images = 0;
  for (auto it = std::sregex_iterator(index.begin(), index.end(), image); it != std::sregex_iterator(); ++it, ++images) {
    const fs::path f = dir / (*it)[1].str();
    INFO(f);
    CHECK(png_size(f));
  }
  // pole-zero map, step responses and the comparison for each; a simulation for 1.2 and 1.3.
  CHECK(images == 5 * 3 + 2);
}
