#pragma once
// The exercises of the seed notes (shared/seed), each answered from the models: its text, the
// equations as implemented, the answer for people and for programs, and its figures.

#include <functional>
#include <string>
#include <vector>

#include "common/report.hpp"

namespace plantkit::apps {

/// A figure of an exercise, written into a folder: its file name there and a caption.
struct ExerciseFigure {
  std::string file, caption;
};

/// One answered exercise, in both renderings.
struct Exercise {
  std::string id, title, question;
  std::vector<std::string> equations;  // as the model implements them
  std::string text;                    // the answer for people (after the equations)
  Json json = Json::object();          // the answer for programs (extra keys)
  /// Writes the exercise's figures into a folder (gnuplot needed) and says which.
  std::function<std::vector<ExerciseFigure>(const std::string& dir)> figures = {};
};

/// Every exercise, in the order of the notes, answered.
std::vector<Exercise> all_exercises();

/// "== Exercise 1.1: DC motor ==", the question, the equations and the answer, as text.
std::string section(const Exercise& e);
/// The exercise as JSON: id, title, question, equations and its own keys.
Json exercise_json(const Exercise& e);

}  // namespace plantkit::apps
