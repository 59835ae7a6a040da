#include "common/plot.hpp"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "common/cli.hpp"
#include "plantkit/format.hpp"

extern char** environ;

namespace plantkit::apps {
namespace {

namespace fs = std::filesystem;

// Okabe-Ito: distinguishable by colour-blind readers and in greyscale print.
constexpr const char* kPalette[] = {"#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00", "#56B4E9", "#000000", "#F0E442"};

/// A gnuplot string literal: double quotes, with \ and " escaped (no enhanced-text markup is on).
std::string literal(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '\\' || c == '"') out += '\\';
    out += (c == '\n' || c == '\r') ? ' ' : c;
  }
  return out + "\"";
}

std::string number(double v) { return std::isfinite(v) ? format_double(v) : std::string("NaN"); }

std::string style_of(const Curve& c, int color) {
  const std::string lc = std::string(" lc rgb ") + literal(kPalette[color % 8]);
  switch (c.style) {
    case Curve::Style::line: return "with lines lw 2" + lc;
    case Curve::Style::dashed: return "with lines lw 2 dt 2" + lc;
    case Curve::Style::crosses: return "with points pt 2 ps 2 lw 2" + lc;
    case Curve::Style::circles: return "with points pt 6 ps 2 lw 2" + lc;
    case Curve::Style::dots: return "with points pt 7 ps 0.6" + lc;
  }
  return "with lines" + lc;
}

bool executable(const fs::path& p) { return ::access(p.c_str(), X_OK) == 0 && !fs::is_directory(p); }

/// The full path of the gnuplot program, or empty if there is none.
std::string find_gnuplot() {
  const std::string prog = gnuplot_program();
  if (prog.find('/') != std::string::npos) return executable(prog) ? prog : std::string();
  const char* path = std::getenv("PATH");
  std::stringstream dirs(path ? path : "/usr/bin:/bin");
  for (std::string d; std::getline(dirs, d, ':');) {
    const fs::path candidate = fs::path(d.empty() ? "." : d) / prog;
    if (executable(candidate)) return candidate.string();
  }
  return "";
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// A temporary folder, removed with the object.
struct TempDir {
  fs::path path;
  TempDir() {
    const char* tmp = std::getenv("TMPDIR");
    std::string tmpl = (fs::path(tmp && *tmp ? tmp : "/tmp") / "plantkit_plot_XXXXXX").string();
    if (::mkdtemp(tmpl.data()) == nullptr) throw std::runtime_error("--plot: cannot create a temporary folder in " + tmpl);
    path = tmpl;
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
};

}  // namespace

int Figure::height() const {
  if (fixed_height > 0) return fixed_height;
  return panel_height * static_cast<int>(std::max<std::size_t>(1, panels.size())) + 60;
}

void add_plot_options(CLI::App& cmd, PlotTarget& target, const std::string& what) {
  CLI::Option* file = cmd.add_option("--plot", target.file, "also draw the " + what + " into FILE.png or FILE.svg (needs gnuplot)");
  cmd.add_option("--plot-size", target.size_text, "the image's WIDTHxHEIGHT in pixels (default: 900 wide, 320 high per panel + 60)")
      ->needs(file);
}

void check_plot(PlotTarget& target) {
  if (!target) return;
  if (!target.size_text.empty()) {
    const std::string& s = target.size_text;
    const std::size_t x = s.find_first_of("xX");
    const auto side = [&](const std::string& part, const char* which) {
      if (part.empty() || part.size() > 5 || part.find_first_not_of("0123456789") != std::string::npos) {
        throw UsageError("--plot-size " + quote_text(s) + ": expected WIDTHxHEIGHT in pixels, like 900x600");
      }
      const int v = std::stoi(part);
      if (v < 100 || v > 10000) throw UsageError("--plot-size " + quote_text(s) + ": the " + which + " must be 100 to 10000 pixels");
      return v;
    };
    if (x == std::string::npos) throw UsageError("--plot-size " + quote_text(s) + ": expected WIDTHxHEIGHT in pixels, like 900x600");
    target.width = side(s.substr(0, x), "width");
    target.height = side(s.substr(x + 1), "height");
  }
  require_plotting(target.file);
}

void write_plot(const Figure& fig, const PlotTarget& target) {
  if (!target) return;
  if (target.width > 0) {
    Figure sized = fig;
    sized.width = target.width;
    sized.fixed_height = target.height;
    write_plot(sized, target.file);
    return;
  }
  write_plot(fig, target.file);
}

PlotFormat plot_format(const std::string& path, const std::string& option) {
  std::string ext = fs::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (ext != ".png" && ext != ".svg") {
    throw UsageError(option + " " + quote_text(path) + ": the file name must end in .png or .svg");
  }
  const fs::path dir = fs::path(path).parent_path();
  if (!dir.empty() && !fs::is_directory(dir)) throw UsageError(option + " " + quote_text(path) + ": the folder " + quote_text(dir.string()) + " does not exist");
  return ext == ".png" ? PlotFormat::png : PlotFormat::svg;
}

std::string gnuplot_program() {
  const char* p = std::getenv("PLANTKIT_GNUPLOT");
  return p && *p ? std::string(p) : std::string("gnuplot");
}

void require_plotting(const std::string& path, const std::string& option) {
  plot_format(path, option);
  if (find_gnuplot().empty()) {
    throw UsageError(option + " needs gnuplot, which was not found (" + quote_text(gnuplot_program()) +
                     "): install it (Debian: apt-get install gnuplot-nox) or set PLANTKIT_GNUPLOT to its path; "
                     "--format csv prints the data behind the plot");
  }
}

std::string gnuplot_script(const Figure& fig, const std::string& output, PlotFormat format) {
  std::string s;
  const std::string size = std::to_string(fig.width) + "," + std::to_string(fig.height());
  s += format == PlotFormat::png ? "set terminal pngcairo size " + size + " noenhanced font \"Sans,10\"\n"
                                 : "set terminal svg size " + size + " noenhanced font \"Sans,10\" background \"white\"\n";
  s += "set output " + literal(output) + "\n";
  s += "set termoption noenhanced\nset encoding utf8\nset grid lc rgb \"#d0d0d0\"\nset key outside right top\nset lmargin at screen 0.09\nset rmargin at screen 0.76\n";
  s += "set multiplot layout " + std::to_string(std::max<std::size_t>(1, fig.panels.size())) + ",1 title " + literal(fig.title) + "\n";
  int block = 0;
  for (const Panel& p : fig.panels) {
    s += "unset logscale\nunset label\nunset arrow\nunset object\nset size noratio\nset autoscale\n";
    s += "set xlabel " + literal(p.x_label) + "\nset ylabel " + literal(p.y_label) + "\n";
    if (p.log_x) s += "set logscale x\nset format x \"%g\"\n";
    else s += "set format x \"% h\"\n";
    if (p.equal_axes) s += "set size ratio -1\n";
    if (p.x_range) s += "set xrange [" + number(p.x_range->first) + ":" + number(p.x_range->second) + "]\n";
    if (p.y_range) s += "set yrange [" + number(p.y_range->first) + ":" + number(p.y_range->second) + "]\n";
    for (double v : p.x_lines) s += "set arrow from first " + number(v) + ", graph 0 to first " + number(v) + ", graph 1 nohead dt 3 lc rgb \"#808080\"\n";
    for (double v : p.y_lines) s += "set arrow from graph 0, first " + number(v) + " to graph 1, first " + number(v) + " nohead dt 3 lc rgb \"#808080\"\n";
    if (p.unit_circle) s += "set object circle at 0,0 size first 1 fc rgb \"#808080\" dt 3 front\n";
    int tag = 1;
    for (const Mark& m : p.marks) {
      s += "set label " + std::to_string(tag++) + " " + literal(m.text) + " at first " + number(m.x) + ", first " + number(m.y) +
           " point pt 7 ps 1 lc rgb \"#000000\" offset 1,1 front\n";
    }
    std::vector<std::string> plots;
    int next_color = 0;
    for (const Curve& c : p.curves) {
      const int color = c.color >= 0 ? c.color : next_color++;
      std::size_t n = 0;
      std::string data = "$d" + std::to_string(block) + " << EOD\n";
      for (std::size_t k = 0; k < std::min(c.x.size(), c.y.size()); ++k) {
        if (!std::isfinite(c.x[k]) || !std::isfinite(c.y[k]) || (p.log_x && !(c.x[k] > 0.0))) continue;
        data += number(c.x[k]) + " " + number(c.y[k]) + "\n";
        ++n;
      }
      if (n == 0) continue;  // gnuplot refuses an empty data block
      s += data + "EOD\n";
      plots.push_back("$d" + std::to_string(block++) + " using 1:2 " + style_of(c, color) +
                      (c.label.empty() ? std::string(" notitle") : " title " + literal(c.label)));
    }
    if (plots.empty()) {
      // Axes without data (a channel without zeros and poles): one invisible point keeps them.
      s += "$d" + std::to_string(block) + " << EOD\n0 0\nEOD\n";
      plots.push_back("$d" + std::to_string(block++) + " using 1:2 with dots lc rgb \"#ffffff\" notitle");
    }
    s += "plot ";
    for (std::size_t k = 0; k < plots.size(); ++k) s += (k ? ", \\\n     " : "") + plots[k];
    s += "\n";
  }
  s += "unset multiplot\nset output\n";
  return s;
}

void write_plot(const Figure& fig, const std::string& path) {
  const PlotFormat format = plot_format(path);
  const std::string gnuplot = find_gnuplot();
  if (gnuplot.empty()) require_plotting(path);  // throws the documented message
  TempDir tmp;
  const fs::path target = fs::absolute(path);
  const fs::path partial = target.parent_path() / ("." + target.filename().string() + ".partial");
  const fs::path script = tmp.path / "figure.gp", log = tmp.path / "gnuplot.log";
  {
    std::ofstream out(script);
    out << gnuplot_script(fig, partial.string(), format);
    if (!out) throw std::runtime_error("--plot: cannot write the gnuplot script to " + script.string());
  }
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&actions, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
  posix_spawn_file_actions_adddup2(&actions, 1, 2);
  std::string arg0 = gnuplot, arg1 = script.string();
  char* argv[] = {arg0.data(), arg1.data(), nullptr};
  pid_t pid = 0;
  const int spawned = posix_spawn(&pid, gnuplot.c_str(), &actions, nullptr, argv, environ);
  posix_spawn_file_actions_destroy(&actions);
  if (spawned != 0) throw UsageError("--plot: cannot run gnuplot (" + gnuplot + "): " + std::string(std::strerror(spawned)));
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  std::error_code ec;
  const bool ok = WIFEXITED(status) && WEXITSTATUS(status) == 0 && fs::exists(partial) && fs::file_size(partial, ec) > 0;
  if (!ok) {
    fs::remove(partial, ec);
    std::string msg = slurp(log);
    // gnuplot's first line that says what went wrong.
    std::string first;
    std::stringstream lines(msg);
    for (std::string l; std::getline(lines, l);) {
      if (l.find_first_not_of(" \t^") != std::string::npos) first = l;
      if (l.find("rror") != std::string::npos || l.find("warning") != std::string::npos) break;
    }
    throw std::runtime_error("--plot " + path + ": gnuplot failed" + (first.empty() ? std::string() : ": " + first));
  }
  fs::rename(partial, target, ec);
  if (ec) {
    fs::remove(partial, ec);
    throw std::runtime_error("--plot: cannot write " + path);
  }
}

}  // namespace plantkit::apps
