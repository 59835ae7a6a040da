#include "exercises/figures.hpp"

#include <filesystem>
#include <fstream>

#include "common/cli.hpp"

namespace plantkit::apps {

std::string figure_file(const std::string& id, const std::string& what) {
  std::string name = "exercise_" + id;
  for (char& c : name)
    if (c == '.') c = '_';
  return name + "_" + what + ".png";
}

void write_exercise_figures(const std::vector<Exercise>& exercises, const std::string& dir) {
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (!fs::is_directory(dir)) throw UsageError("--plots " + quote_text(dir) + ": cannot create the folder" + (ec ? ": " + ec.message() : std::string()));
  require_plotting((fs::path(dir) / "check.png").string(), "--plots");
  std::string index = "# The exercises of the notes, answered by plantkit\n\n"
                      "Made by `plantkit-exercises --plots " + dir + "`; every figure is computed from the models.\n";
  for (const Exercise& e : exercises) {
    index += "\n## Exercise " + e.id + ": " + e.title + "\n\n" + e.question + "\n";
    if (!e.equations.empty()) {
      index += "\nEquations of motion, as implemented:\n\n```\n";
      for (const auto& eq : e.equations) index += eq + "\n";
      index += "```\n";
    }
    index += "\nThe answer, as `plantkit-exercises` prints it:\n\n```\n" + e.text + "```\n";
    if (!e.figures) continue;
    for (const ExerciseFigure& f : e.figures(dir)) {
      index += "\n![" + f.file.substr(0, f.file.size() - 4) + "](" + f.file + ")\n\n" + f.caption + "\n";
    }
  }
  // Written whole, then renamed: never a half-written index.
  const fs::path target = fs::path(dir) / "index.md", partial = fs::path(dir) / ".index.md.partial";
  {
    std::ofstream out(partial);
    out << index;
    if (!out) throw std::runtime_error("--plots: cannot write " + partial.string());
  }
  fs::rename(partial, target, ec);
  if (ec) throw std::runtime_error("--plots: cannot write " + target.string() + ": " + ec.message());
}

}  // namespace plantkit::apps
