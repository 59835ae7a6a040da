// plantkit-exercises: every exercise of the seed notes (shared/seed), in order, answered from the
// models. Every number printed is computed from the plant classes (exercises/exercises.cpp).

#include "common/cli.hpp"
#include "exercises/exercises.hpp"
#include "exercises/figures.hpp"
#include "plantkit/version.hpp"

using namespace plantkit;
using namespace plantkit::apps;

int main(int argc, char** argv) {
  CLI::App app{"plantkit-exercises: every exercise of the seed notes, answered from the models",
               "plantkit-exercises"};
  app.set_version_flag("--version", version_line());
  std::string format = "text", plots;
  add_format_option(app, format, {"text", "json"});
  app.add_option("--plots", plots, "also write each exercise's figures (PNG) and an index.md showing them into DIR (needs gnuplot)");
  return run_program(app, argc, argv, [&]() -> std::string {
    const std::vector<Exercise> all = all_exercises();
    if (!plots.empty()) write_exercise_figures(all, plots);
    if (format == "json") {
      Json list = Json::array();
      for (const auto& e : all) list.push_back(exercise_json(e));
      Json out;
      out["exercises"] = list;
      require_finite(out);
      return out.dump(2) + "\n";
    }
    std::string out;
    for (const auto& e : all) out += section(e);
    return out;
  });
}
