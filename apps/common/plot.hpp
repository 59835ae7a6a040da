#pragma once
// Figures drawn by gnuplot, as PNG or SVG files, without a display. The programs' only plotting
// code: the library never plots. A figure is data (panels of curves and marks); write_plot turns
// it into one gnuplot script with the data inline and runs gnuplot on it.

#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <CLI/CLI.hpp>

namespace plantkit::apps {

/// One data series of a panel.
struct Curve {
  enum class Style { line, dashed, crosses, circles, dots };
  std::string label;  ///< the legend entry; empty: none
  std::vector<double> x, y;
  Style style = Style::line;
  int color = -1;  ///< an index into the figure palette (the same index, the same colour); -1: the next one
};

/// A marked point with a text beside it.
struct Mark {
  double x = 0.0, y = 0.0;
  std::string text;
};

/// One set of axes.
struct Panel {
  std::string x_label, y_label;  ///< with their units: "t [s]"
  bool log_x = false;
  bool equal_axes = false;  ///< one unit is as long on both axes (complex planes)
  std::optional<std::pair<double, double>> x_range, y_range;
  std::vector<Curve> curves;
  std::vector<Mark> marks;
  std::vector<double> x_lines, y_lines;  ///< dotted reference lines: x = v, y = v
  bool unit_circle = false;              ///< draws |z| = 1
};

/// Panels stacked top to bottom under one title.
struct Figure {
  std::string title;
  std::vector<Panel> panels;
  int width = 900;
  int panel_height = 320;  ///< the image is panel_height * panels + 60 pixels high
  int fixed_height = 0;    ///< > 0: the image's height instead
  int height() const;
};

/// Where a program draws its figure: --plot FILE.png|FILE.svg and --plot-size WIDTHxHEIGHT.
struct PlotTarget {
  std::string file;       ///< empty: no plot
  std::string size_text;  ///< as typed; empty: the figure's own size
  int width = 0, height = 0;
  explicit operator bool() const { return !file.empty(); }
};

/// Adds --plot and --plot-size to a subcommand; `what` names the figure in --help.
void add_plot_options(CLI::App& cmd, PlotTarget& target, const std::string& what);

/// Checks a typed target before any work: the extension, the folder, the size (each side 100 to
/// 10000 pixels) and gnuplot present (require_plotting). Nothing to do without --plot.
/// @throws UsageError naming the option.
void check_plot(PlotTarget& target);

enum class PlotFormat { png, svg };

/// The format of a --plot file from its extension (.png or .svg, any case).
/// @throws UsageError naming `option` for another extension, or a folder that does not exist.
PlotFormat plot_format(const std::string& path, const std::string& option = "--plot");

/// The gnuplot program: $PLANTKIT_GNUPLOT if set, else "gnuplot" on the PATH.
std::string gnuplot_program();

/// Checks, before any work, that a plot can be written: the extension (as plot_format) and gnuplot
/// present. @throws UsageError, "--plot needs gnuplot, which was not found ...", if it is absent.
void require_plotting(const std::string& path, const std::string& option = "--plot");

/// The gnuplot script that draws `fig` into `output` (data inline).
std::string gnuplot_script(const Figure& fig, const std::string& output, PlotFormat format);

/// Draws `fig` into `path` (PNG or SVG by its extension). gnuplot writes a temporary file in the
/// same folder, renamed to `path` only when gnuplot succeeded, so no half-written file is left.
/// @throws UsageError if gnuplot is absent; std::runtime_error with gnuplot's message if it fails.
void write_plot(const Figure& fig, const std::string& path);
/// The same at the target's size (when it has one); nothing without a file.
void write_plot(const Figure& fig, const PlotTarget& target);

}  // namespace plantkit::apps
